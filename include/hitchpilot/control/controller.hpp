#pragma once
// The interface every path-tracking controller implements, so plants,
// simulations and comparisons can swap them.

#include <cstddef>
#include <string_view>

#include "hitchpilot/vehicle/kinematic_model.hpp"

namespace hitchpilot {

/// What the controller is told at each control period. Units: metres,
/// radians, seconds; world frame, angles counter-clockwise from +x.
struct Measurement {
  /// When the pose was measured, on a clock that does not go back while
  /// driving. The same time and pose again is one sample read twice: the
  /// speed command, the filter's estimate and the end's judgement take it
  /// once. A stack whose pose comes slower than its loop either repeats it
  /// so, or stamps each call with the loop's time and states the pose's age
  /// as `latency_compensation`. Another pose at the same time restarts the
  /// filter from it. A time that goes back restarts the filter and the
  /// latency's commands, and the wait at the end if it goes back before the
  /// wait began. Either counts as one 20 ms period for the speed command.
  double time_s = 0.0;
  /// Tractor rear-axle pose and articulation (tractor heading minus trailer
  /// heading; within (-2 pi, 2 pi) on any branch, so 2 pi - 0.05 is taken as
  /// -0.05; beyond that it is a broken sensor and gives kArticulationUnsafe).
  VehicleState state;
  double speed_mps = 0.0;   ///< Signed speed of the tractor rear axle (< 0 reversing).
  double steer_rad = 0.0;   ///< Measured road-wheel angle.
};

enum class DrivingMode { kForward, kBackward, kCorrection, kStopped };
const char* to_string(DrivingMode m);

/// Why a command is what it is. Anything but kOk and kFinished is a safe stop:
/// speed 0 and the steering held. Only kFinished lasts (until reset()): after
/// any other safe stop, the next valid measurement drives on, its speed
/// command ramping up again from 0. A stack that wants a stop to hold until
/// an operator clears it keeps that state itself.
enum class ControlStatus {
  kOk,
  /// The vehicle stopped at the end of the path and the end was judged: within
  /// end_tolerance, or missed with no retry left (TrackingParams::end_retries;
  /// the peers retry none by default). Command::end_within_tolerance and
  /// Command::end_miss_m tell which.
  kFinished,
  kInvalidMeasurement,   ///< A non-finite value in the measurement.
  kLostPath,             ///< The control point is too far from the path.
  kArticulationUnsafe,   ///< |articulation| beyond the safe range.
  kNumericalFailure,     ///< The law produced a non-finite value (a defect; reported, never passed on).
  kNotReset,             ///< step() before reset(): no progress along the path to follow yet.
};
const char* to_string(ControlStatus s);

struct Command {
  double steer_rad = 0.0;    ///< Road-wheel angle to command, within max_steer.
  double speed_mps = 0.0;    ///< Signed target speed of the rear axle.
  DrivingMode mode = DrivingMode::kStopped;
  ControlStatus status = ControlStatus::kOk;
  double articulation_target_rad = 0.0;  ///< phi_des where the controller has one, else 0.
  std::size_t segment = 0;   ///< Index of the path segment being driven.
  /// Approaches of the path's end retried so far (TrackingParams::end_retries).
  int end_retries = 0;
  /// Once the end has been judged for good (from the first kFinished until
  /// reset()): whether the stop was accepted within end_tolerance, judged
  /// on the settle window's mean moved away from the end point by three
  /// standard errors. False before, and when the end was missed with no
  /// retry left; a noisy sensor that leaves the window undecided gives false
  /// even with end_miss_m below the tolerance.
  bool end_within_tolerance = false;
  /// Once the end has been judged for good: the distance, in metres, of the
  /// settle window's mean control point from the path's end point, along
  /// and across the final segment. 0 before.
  double end_miss_m = 0.0;
};

/// A path-tracking controller bound to one vehicle and one path.
/// step() is deterministic, never throws and never returns a non-finite
/// value; for lombard2026 and the four geometric peers it is also
/// allocation-free. The NMPC peer is not: each step is an IPOPT solve, which
/// allocates, and solves are serialised process-wide (docs/nmpc.md).
/// Call reset() before the first step() (before it, step() returns a safe
/// stop, ControlStatus::kNotReset).
class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string_view name() const = 0;
  /// Forget all progress and start again from this measurement (its
  /// articulation taken on its branch as step() takes it). The speed command
  /// starts from the measured speed when the vehicle moves faster than
  /// 1 cm/s, or than TrackingParams::stopped_speed_mps where that is
  /// higher (a hand-over from a driver), else from 0. Not part of
  /// the control step: it may allocate and plan (lombard2026 plans its join
  /// from an off-path start, tens to hundreds of ms; PredictiveParams::plan_from_start).
  /// A non-finite speed, steering or time is taken as 0; a non-finite pose
  /// (x, y, heading, articulation) throws std::invalid_argument
  /// ("measurement.state: ...") before anything changes: the run cannot be
  /// placed on the path (reset once the vehicle is localised).
  virtual void reset(const Measurement& m) = 0;
  /// As reset(m), but starting on segment `segment` of the path (0 is the
  /// first): a re-engagement mid-mission, after an operator took over on
  /// segment 2 say, picks up there rather than on the first segment, which
  /// may pass the same place in the other gear. Throws std::out_of_range
  /// ("segment: ...") for an index past the path's last segment, before
  /// anything changes. Every shipped controller overrides it; the default,
  /// for a controller that can only start at the beginning, is reset(m) for
  /// segment 0 and refuses any other with std::invalid_argument. (A class
  /// that overrides only reset(m) hides this overload from its own callers:
  /// `using Controller::reset;` brings it back.)
  virtual void reset(const Measurement& m, std::size_t segment);
  virtual Command step(const Measurement& m) noexcept = 0;
};

}  // namespace hitchpilot
