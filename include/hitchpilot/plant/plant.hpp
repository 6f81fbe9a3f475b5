#pragma once
// The vehicle being driven in simulation, behind one interface so the closed
// loop runs against the kinematic model, a dynamic model or a physics engine.

#include <memory>
#include <string_view>

#include "hitchpilot/vehicle/kinematic_model.hpp"

namespace hitchpilot {

struct PlantCommand {
  double steer_rad = 0.0;  ///< Road-wheel angle requested.
  double speed_mps = 0.0;  ///< Signed rear-axle speed requested.
};

/// The longest interval one advance() takes: ten of the scenario reader's
/// longest control periods.
inline constexpr double kMaxAdvanceS = 10.0;

/// The shortest integration step a plant takes (its settings' step_s): with
/// kMaxAdvanceS it bounds the substeps of one advance() to 10^7 (an int).
/// The scenario reader's shortest is 1e-5 s.
inline constexpr double kMinPlantStepS = 1e-6;

/// Throws std::invalid_argument ("dt_s: ...") unless 0 < dt_s <= kMaxAdvanceS
/// (finite): every plant's advance() checks its interval with it, before
/// anything changes.
void require_advance_interval(double dt_s);

class Plant {
 public:
  virtual ~Plant() = default;
  virtual std::string_view name() const = 0;
  virtual void reset(const VehicleState& s, double steer_rad, double speed_mps) = 0;
  /// Advances by dt_s under a command held over that interval; dt_s in
  /// (0, kMaxAdvanceS] s, else std::invalid_argument and no change
  /// (require_advance_interval).
  virtual void advance(const PlantCommand& cmd, double dt_s) = 0;
  virtual VehicleState state() const = 0;
  virtual double speed_mps() const = 0;
  virtual double steer_rad() const = 0;
  /// Applies a sudden disturbance to the true vehicle (scenario.hpp's
  /// Disturbance): the whole rig is moved by lateral_push_m to the left of
  /// the trailer's body heading, then turned by heading_kick_rad about the
  /// trailer axle centre. Articulation, steering angle and each body's
  /// velocity in its own frame are unchanged, so the rig keeps driving as it
  /// was, only from elsewhere. Both values finite; (0, 0) changes nothing.
  virtual void disturb(double lateral_push_m, double heading_kick_rad) = 0;
};

/// The state after the disturbance of Plant::disturb, for plants that keep
/// their pose as a VehicleState: the trailer axle centre moves by exactly
/// lateral_push_m along the left normal of the trailer heading, both
/// headings turn by heading_kick_rad, the articulation is kept.
VehicleState disturbed_state(const VehicleGeometry& g, const VehicleState& s, double lateral_push_m,
                             double heading_kick_rad);

/// The kinematic model of algorithm.md section 1, integrated by RK4 at a fine
/// step, with the steering actuator (saturation, rate limit) and a speed that
/// follows its command within an acceleration limit.
class KinematicPlant final : public Plant {
 public:
  struct Settings {
    double step_s = 0.002;           ///< Integration step, finer than the control period.
    double max_accel_mps2 = 1.0;     ///< |dv/dt| limit of the drive and the brakes.
  };
  /// Throws std::invalid_argument naming the field of a bad geometry or setting.
  KinematicPlant(const VehicleGeometry& g, const Settings& settings);
  std::string_view name() const override { return "kinematic"; }
  void reset(const VehicleState& s, double steer_rad, double speed_mps) override;
  void advance(const PlantCommand& cmd, double dt_s) override;
  VehicleState state() const override { return state_; }
  double speed_mps() const override { return speed_; }
  double steer_rad() const override { return steer_; }
  void disturb(double lateral_push_m, double heading_kick_rad) override;

 private:
  VehicleGeometry g_;
  Settings settings_;
  VehicleState state_;
  double steer_ = 0.0, speed_ = 0.0;
};

}  // namespace hitchpilot
