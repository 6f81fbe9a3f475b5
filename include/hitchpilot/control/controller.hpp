#pragma once
// The interface every path-tracking controller implements, so plants,
// simulations and comparisons can swap them.

#include <string_view>

#include "hitchpilot/vehicle/kinematic_model.hpp"

namespace hitchpilot {

/// What the controller is told at each control period.
struct Measurement {
  double time_s = 0.0;
  VehicleState state;       ///< Tractor rear-axle pose and articulation.
  double speed_mps = 0.0;   ///< Signed speed of the tractor rear axle (< 0 reversing).
  double steer_rad = 0.0;   ///< Measured road-wheel angle.
};

enum class DrivingMode { kForward, kBackward, kCorrection, kStopped };
const char* to_string(DrivingMode m);

/// Why a command is what it is. Anything but kOk and kFinished is a safe stop:
/// speed 0 and the steering held.
enum class ControlStatus {
  kOk,
  kFinished,             ///< The end of the path is reached and the vehicle stopped.
  kInvalidMeasurement,   ///< A non-finite value in the measurement.
  kLostPath,             ///< The control point is too far from the path.
  kArticulationUnsafe,   ///< |articulation| beyond the safe range.
  kNumericalFailure,     ///< The law produced a non-finite value (a defect; reported, never passed on).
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
};

/// A path-tracking controller bound to one vehicle and one path.
/// step() is deterministic, allocation-free, never throws and never returns
/// a non-finite value.
class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string_view name() const = 0;
  /// Forget all progress and start again from this measurement. Not part of
  /// the control step: it may allocate and plan (lombard2026 plans its join
  /// from an off-path start, tens to hundreds of ms; PredictiveParams::plan_from_start).
  virtual void reset(const Measurement& m) = 0;
  virtual Command step(const Measurement& m) noexcept = 0;
};

}  // namespace hitchpilot
