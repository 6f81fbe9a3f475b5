#pragma once
// The longitudinal reference shared by every controller: cruise, and stop at
// the end of each segment (gear changes, path end) within the deceleration
// limit.

#include <algorithm>
#include <cmath>

namespace hitchpilot {

struct SpeedLimits {
  double cruise_mps = 1.0;        ///< Magnitude, from the scenario's `speed`.
  double max_accel_mps2 = 0.4;    ///< Largest change of the commanded speed when speeding up.
  double max_decel_mps2 = 0.4;    ///< Braking used to plan the stops.
  double creep_mps = 0.05;        ///< Floor near a stop, so the stop is reached in finite time.
  double stop_tolerance_m = 0.01; ///< A stop counts as reached this close to its point.
};

/// Speed magnitude to command with remaining_m of travel to the next stop.
inline double speed_to_stop(const SpeedLimits& l, double remaining_m) {
  if (remaining_m <= l.stop_tolerance_m) return 0.0;
  const double braking = std::sqrt(2.0 * l.max_decel_mps2 * (remaining_m - l.stop_tolerance_m));
  // A cruise slower than the creep speed is simply the speed all the way.
  return std::min(std::max(braking, l.creep_mps), l.cruise_mps);
}

/// The signed speed to command next: toward `target_mps`, changing the
/// previous command by at most the acceleration (speeding up) or deceleration
/// (slowing down) limit over dt_s (plus at most 1e-9 m/s to land on the
/// target), so gear changes and stops are gentle.
inline double ramp_speed(const SpeedLimits& l, double previous_mps, double target_mps, double dt_s) {
  const bool slowing = std::abs(target_mps) < std::abs(previous_mps) || target_mps * previous_mps < 0.0;
  const double step = (slowing ? l.max_decel_mps2 : l.max_accel_mps2) * std::max(dt_s, 0.0);
  const double next = std::clamp(target_mps, previous_mps - step, previous_mps + step);
  // Within rounding of the target, land on it: the sums of earlier commands
  // carry rounding (up to 3e-12 m/s measured, at a 0.1 ms period), which the
  // clamp would leave for one more period (a stop that is not 0, a standing
  // vehicle not kStopped). The limit is exceeded by at most kLandMps per call.
  constexpr double kLandMps = 1e-9;
  return std::abs(next - target_mps) <= kLandMps ? target_mps : next;
}

}  // namespace hitchpilot
