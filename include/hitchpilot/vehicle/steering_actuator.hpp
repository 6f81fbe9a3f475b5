#pragma once
// The steering actuator shared by plants and predictions: saturation and a
// rate limit, with no lag (the dynamic plant adds its own lag).

#include <algorithm>

#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot {

/// Clamps x to [-limit, limit].
inline double clamp_abs(double x, double limit) { return std::clamp(x, -limit, limit); }

/// Steering angle after dt_s, moving from current_rad toward command_rad no
/// faster than the rate limit and never beyond the saturation.
inline double steer_toward(const VehicleGeometry& g, double current_rad, double command_rad,
                           double dt_s) {
  const double target = clamp_abs(command_rad, g.max_steer_rad);
  const double max_step = g.max_steer_rate_radps * dt_s;
  return clamp_abs(current_rad + std::clamp(target - current_rad, -max_step, max_step),
                   g.max_steer_rad);
}

}  // namespace hitchpilot
