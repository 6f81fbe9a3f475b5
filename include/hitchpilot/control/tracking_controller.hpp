#pragma once
// The part of every path-tracking controller that is not its steering law:
// measurement checks, progress along the segments, gear changes, the speed
// profile and the safe stops. Concrete controllers supply steer().

#include <string>

#include "hitchpilot/control/controller.hpp"
#include "hitchpilot/control/speed_profile.hpp"
#include "hitchpilot/path/path_progress.hpp"

namespace hitchpilot {

/// A measured speed beyond this is taken as a sensor fault (kInvalidMeasurement).
inline constexpr double kMaxPlausibleSpeedMps = 100.0;

struct TrackingParams {
  SpeedLimits speed;
  /// Control point: signed distance ahead of the trailer axle centre along the
  /// trailer axis (0: the axle centre, the paper's choice; < 0 towards the rear).
  double control_offset_m = 0.0;
  /// Beyond this distance from the path the controller stops (kLostPath).
  double lost_path_m = 10.0;
  /// Speed below which the vehicle counts as stopped (gear changes, the end).
  double stopped_speed_mps = 1e-3;
  /// Speed magnitude of a forward correction maneuver, as a fraction of cruise.
  double correction_speed_fraction = 1.0;
  /// Standing past the end of the path by more than this, the vehicle creeps
  /// back to it instead of finishing. Sensor and actuator delays make every
  /// stop planned from measurements late by about speed x delay (12 cm at
  /// 1.2 m/s and 0.1 s); a dock cannot accept that. Must exceed the distance
  /// a creep-speed stop overshoots by (creep x delay), or it hunts.
  double overshoot_tolerance_m = 0.03;
  /// Standing at the end, the stop is judged from the mean measured position
  /// over this long rather than from one sample, which a 2 cm sensor would
  /// misplace by its noise. 0 judges at once.
  double end_settle_s = 0.5;

  /// Empty when usable, else "field: reason" for the first bad field.
  std::string validate() const;
};

class TrackingController : public Controller {
 public:
  /// Throws std::invalid_argument ("field: reason") for unusable parameters.
  TrackingController(const VehicleGeometry& g, const Path& path, const TrackingParams& params);
  void reset(const Measurement& m) override;
  Command step(const Measurement& m) noexcept final;

  const VehicleGeometry& geometry() const { return g_; }
  const TrackingParams& tracking_params() const { return params_; }

 protected:
  /// What a concrete controller decides at each step.
  struct SteeringDecision {
    double steer_rad = 0.0;
    DrivingMode mode = DrivingMode::kForward;
    double gear = 1.0;  ///< Direction it wants to move in: +1 or -1.
    double articulation_target_rad = 0.0;
  };
  /// `motion_sign` is the sign of the measured speed, or when standing still
  /// the gear last chosen (the new segment's at a cusp): steering for the way
  /// the vehicle actually moves.
  virtual SteeringDecision steer(const Measurement& m, const PathProgress& progress,
                                 double motion_sign) noexcept = 0;
  virtual void on_reset() {}

  Pose2 control_point(const VehicleState& s) const {
    return trailer_point_pose(g_, s, params_.control_offset_m);
  }

 private:
  Command safe_stop(ControlStatus why, const Measurement& m);

  VehicleGeometry g_;
  TrackingParams params_;
  PathProgress progress_;
  bool finished_ = false;
  bool reapproaching_ = false;  ///< creeping back to the end after overshooting it
  bool settling_ = false;       ///< standing at the end, averaging the remaining distance
  double settle_start_s_ = 0.0, settle_sum_m_ = 0.0;
  int settle_count_ = 0;
  double last_gear_ = 1.0;
  double last_steer_rad_ = 0.0;
  double last_time_s_ = 0.0;
  double last_speed_command_mps_ = 0.0;
};

}  // namespace hitchpilot
