#pragma once
// The part of every path-tracking controller that is not its steering law:
// measurement checks, progress along the segments, gear changes, the speed
// profile and the safe stops. Concrete controllers supply steer().

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "hitchpilot/control/controller.hpp"
#include "hitchpilot/control/measurement_filter.hpp"
#include "hitchpilot/control/speed_profile.hpp"
#include "hitchpilot/path/path_progress.hpp"

namespace hitchpilot {

/// End retries of the paper's controller when TrackingParams::end_retries is empty.
inline constexpr int kDefaultEndRetries = 2;

/// A measured speed beyond this is taken as a sensor fault (kInvalidMeasurement).
inline constexpr double kMaxPlausibleSpeedMps = 100.0;
/// The fastest cruise speed TrackingParams::validate() takes: well below
/// kMaxPlausibleSpeedMps, so the vehicle's own speed is never a "sensor fault".
inline constexpr double kMaxCruiseSpeedMps = 0.5 * kMaxPlausibleSpeedMps;

struct TrackingParams {
  SpeedLimits speed;
  /// Control point: signed distance ahead of the trailer axle centre along the
  /// trailer axis (0: the axle centre, the paper's choice; < 0 towards the rear).
  double control_offset_m = 0.0;
  /// Beyond this distance from the path the controller stops (kLostPath).
  double lost_path_m = 10.0;
  /// Speed below which the vehicle counts as stopped (gear changes, the end).
  /// Once the end's settle window has started, it counts as stopped up to
  /// 1 cm/s or this, whichever is higher (a stopped rig's speed dithers).
  double stopped_speed_mps = 1e-3;
  /// Speed magnitude of a forward correction maneuver, as a fraction of cruise.
  double correction_speed_fraction = 1.0;
  /// Standing past the end of the path by more than this, the vehicle creeps
  /// back to it instead of finishing, steering held, when the kinematic
  /// model says that creep turns the articulation by at most 0.15 rad and
  /// not out of the safe range, and from at most
  /// max(2 overshoot_tolerance, 0.5 (L2 + |M|)) past it; else (a hand-over
  /// beyond the end, a wheel at a lock) it pulls away and approaches again
  /// when an end retry is left, or finishes there, the end missed. Sensor
  /// and actuator delays make every stop planned from measurements late by
  /// about speed x delay (12 cm at 1.2 m/s and 0.1 s); a dock cannot accept
  /// that. Must exceed the distance a creep-speed stop overshoots by
  /// (creep x delay), or it hunts. A creep back stops short of the end by
  /// that much; the vehicle drives on from there, and from an approach's
  /// second creep back on, that stop is judged where it stands, within
  /// this tolerance, so a long delay does not make it hunt.
  double overshoot_tolerance_m = 0.03;
  /// Standing at the end, the stop is judged from the mean measured position
  /// over this long rather than from one sample, which a 2 cm sensor would
  /// misplace by its noise. 0 judges at once.
  double end_settle_s = 0.5;
  /// Standing at the end (along the path within overshoot_tolerance_m) but
  /// farther than end_tolerance_m from the end point, judged over the settle
  /// window, the vehicle pulls away along the final segment in the other gear
  /// and makes the approach again, as a driver who misses a dock does; at
  /// most this many times, then it finishes where it stands. 0: one approach,
  /// as in the paper. In [0, 10]. Empty: each controller's default,
  /// kDefaultEndRetries for the paper's method and 0 for the peers, whose
  /// laws leave an offset at the end that a new approach repeats (and the
  /// tractor-only ones cannot reverse a trailer out and back).
  std::optional<int> end_retries;
  /// Distance from the path's end point, lateral and along, within which an
  /// approach is accepted (see end_retries); in (0, 1] m and above the stop
  /// tolerance. Judged on the settle window's mean moved away from the end
  /// point by three standard errors of that mean, so a noisy sensor does not
  /// accept a stop that is only within tolerance by its noise (a clean one
  /// judges the mean).
  double end_tolerance_m = 0.05;
  /// How far a retry pulls away along the final segment, in metres of the
  /// control point's travel; empty: two vehicle lengths, 2 (L1 + L2), long
  /// enough for the trailer to realign behind the tractor and for the law to
  /// settle again on the way back. Always capped at the final segment's length.
  std::optional<double> retry_distance_m;
  /// Share of each measurement the state estimate takes (MeasurementFilter);
  /// 1 uses the measurements as they come. In (0, 1]. The default averages a
  /// noisy sensor over about 20 control periods; a model-explained motion
  /// passes unchanged, but what the model does not explain (tyre slip, a
  /// push) is followed with a lag of about period / gain (docs/controller.md).
  double measurement_filter_gain = 0.05;
  /// Delay the controller predicts across, in s: how old a measurement is
  /// when it arrives plus how long a command takes to reach the actuators.
  /// Each step carries the (filtered) measured state forward by this long
  /// with the kinematic model and the commands it sent over that time, and
  /// decides for where the vehicle will be when its command acts (a Smith
  /// predictor). The measured speed stays as it is: stops and gear changes
  /// are still judged on it. 0, the default, uses the measurement as it is.
  /// In [0, 1] s. The commands are kept for control periods down to 0.1 ms
  /// (the scenario reader's shortest); at shorter ones the oldest kept
  /// stands in for those dropped (docs/latency.md).
  double latency_compensation_s = 0.0;

  /// Empty when usable, else "field: reason" for the first bad field.
  std::string validate() const;
};

/// Length of a retry's pull-away leg: retry_distance_m, or 2 (L1 + L2) when
/// empty, capped at the final segment's length.
double retry_pull_away_m(const VehicleGeometry& g, const TrackingParams& p, double final_segment_length_m);

class TrackingController : public Controller {
 public:
  /// Throws std::invalid_argument ("field: reason") for unusable parameters.
  TrackingController(const VehicleGeometry& g, const Path& path, const TrackingParams& params);
  TrackingController(const TrackingController&) = delete;
  TrackingController& operator=(const TrackingController&) = delete;
  /// Starts on the path's first segment (Controller::reset). Final: a
  /// controller adds to it in on_reset(), which both overloads call.
  void reset(const Measurement& m) final { reset(m, 0); }
  /// Starts on segment `segment` of the given path instead
  /// (Controller::reset). The control point is projected on that segment
  /// alone, its closest point anywhere along it. The retry legs after the
  /// final segment are the controller's own: an index past the path's last
  /// segment throws std::out_of_range before anything changes. Any other
  /// throw (from on_reset(): std::bad_alloc, say) leaves the controller not
  /// reset: step() stops with kNotReset until a reset() completes.
  void reset(const Measurement& m, std::size_t segment) final;
  Command step(const Measurement& m) noexcept final;

  /// m carried forward across TrackingParams::latency_compensation_s with
  /// the commands step() returned before m.time_s (m itself when the latency
  /// is 0). Its pose, articulation and steering are predicted; time and
  /// speed stay m's. The command active when the span starts is the last one
  /// sent at or before it (before the first, the steering and the speed
  /// measured at reset). A step() back in time starts the commands kept
  /// again, with the last one sent standing in for the whole span. m must be
  /// finite. Allocation-free.
  Measurement across_latency(const Measurement& m) const noexcept;

  const VehicleGeometry& geometry() const { return g_; }
  const TrackingParams& tracking_params() const { return params_; }
  /// The path the controller drives: the given one, followed when end
  /// retries are enabled by its final segment reversed (the pull-away leg)
  /// and the final segment again (the new approach). Segment indices in the
  /// PathProgress handed to steer() refer to it; Command::segment reports the
  /// given path's index (the retry legs lie on its final segment).
  const Path& tracked_path() const { return path_; }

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
  /// After reset(): the measurement it was given and the progress it set up
  /// (the control point's projection on the segment the run starts on).
  /// May allocate: reset() is not the control step.
  virtual void on_reset(const Measurement& /*m*/, const PathProgress& /*progress*/) {}

  Pose2 control_point(const VehicleState& s) const {
    return trailer_point_pose(g_, s, params_.control_offset_m);
  }
  /// Whether step() stops with kLostPath at this projection of the control
  /// point: too far across the path (lost_path), or as far before its start
  /// or past its end along the straight extensions.
  bool lost(const Projection& p) const {
    return std::abs(p.lateral_error_m) > params_.lost_path_m || std::abs(p.cursor.beyond_m) > params_.lost_path_m;
  }

 private:
  Command decide(const Measurement& raw) noexcept;
  /// On a step back in time to time_s, keeps only the last command sent.
  void rewind(double time_s) noexcept;
  /// Keeps c, sent at time_s, for across_latency().
  void remember(double time_s, const Command& c) noexcept;
  Command safe_stop(ControlStatus why, const Measurement& m);
  /// Fills what every command reports of the progress: the given path's
  /// segment index (the retry legs lie on its final segment) and the retries.
  void label(Command& c) const {
    c.segment = std::min(progress_.segment_index(), final_index_);
    c.end_retries = retries_;
    c.end_within_tolerance = finished_ && end_within_tolerance_;
    c.end_miss_m = finished_ ? end_miss_m_ : 0.0;
  }
  bool on_final_leg() const {
    return progress_.segment_index() == final_index_ || progress_.segment_index() == approach_index_;
  }

  VehicleGeometry g_;
  TrackingParams params_;
  Path path_;  ///< tracked_path(); progress_ points into it
  PathProgress progress_;
  MeasurementFilter filter_;
  std::size_t final_index_ = 0;    ///< the given path's last segment
  /// g_.max_articulation(), kept: for a vehicle whose full steering cannot
  /// hold 90 deg in reverse it is a 60-step bisection, which would cost more
  /// than the rest of a control step.
  double max_articulation_rad_ = 0.0;
  std::size_t pull_away_index_;    ///< the reversed final segment, or npos
  std::size_t approach_index_;     ///< the final segment again, or npos
  double pull_away_m_ = 0.0;       ///< length of the pull-away leg
  double max_creep_back_m_ = 0.0;  ///< farthest past the end a creep back starts from
  /// Whether creeping `distance_m` back from `from` with the steering held
  /// keeps the articulation within reach (the kinematic model; allocation-free).
  bool creep_back_keeps_articulation(const VehicleState& from, double distance_m) const noexcept;
  int retries_ = 0;                ///< retries started since reset
  bool finished_ = false;
  bool end_within_tolerance_ = false;  ///< the final judgement, once finished_
  double end_miss_m_ = 0.0;            ///< the settle window's mean miss, once finished_
  bool was_reset_ = false;      ///< reset() has run: step() has a progress to follow
  bool stepped_ = false;        ///< a command was ramped since reset (last_time_s_ is a step's)
  Measurement last_stepped_;    ///< the raw measurement of that step
  bool reapproaching_ = false;  ///< creeping back to the end after overshooting it
  /// Standing where a creep back stopped, after another creep back of the
  /// same approach: its own late stop, short of the end, is judged there.
  bool crept_back_ = false;
  int creep_backs_ = 0;  ///< creep backs since the approach began (reset, retry)
  bool settling_ = false;       ///< standing at the end, averaging the remaining distance
  double settle_start_s_ = 0.0, settle_sum_m_ = 0.0;
  // Sums of the lateral error and of both squares, for the spread of the
  // window's samples (the sensor's noise).
  double settle_lateral_sum_m_ = 0.0, settle_sq_sum_m2_ = 0.0, settle_lateral_sq_sum_m2_ = 0.0;
  int settle_count_ = 0;
  Measurement last_settle_sample_;  ///< the window's last raw sample, not to count one twice
  double last_gear_ = 1.0;
  double last_steer_rad_ = 0.0;
  double last_time_s_ = 0.0;
  double last_speed_command_mps_ = 0.0;
  // The commands sent within the latency, oldest first from sent_first_, in
  // a ring allocated at construction (empty when the latency is 0).
  struct Sent {
    double time_s, steer_rad, speed_mps;
  };
  std::vector<Sent> sent_;
  std::size_t sent_first_ = 0, sent_count_ = 0;
  const Sent& sent(std::size_t k) const { return sent_[(sent_first_ + k) % sent_.size()]; }
};

}  // namespace hitchpilot
