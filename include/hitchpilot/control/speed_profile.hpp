#pragma once
// The longitudinal reference shared by every controller: cruise, and stop at
// the end of each segment (gear changes, path end) within the deceleration
// limit.

#include <algorithm>
#include <cmath>

namespace hitchpilot {

struct SpeedLimits {
  double cruise_mps = 1.0;        ///< Magnitude, from the scenario's `speed`.
  double max_decel_mps2 = 0.4;    ///< Braking used to plan the stops.
  double creep_mps = 0.05;        ///< Floor near a stop, so the stop is reached in finite time.
  double stop_tolerance_m = 0.01; ///< A stop counts as reached this close to its point.
};

/// Speed magnitude to command with remaining_m of travel to the next stop.
inline double speed_to_stop(const SpeedLimits& l, double remaining_m) {
  if (remaining_m <= l.stop_tolerance_m) return 0.0;
  const double braking = std::sqrt(2.0 * l.max_decel_mps2 * (remaining_m - l.stop_tolerance_m));
  return std::clamp(braking, l.creep_mps, l.cruise_mps);
}

}  // namespace hitchpilot
