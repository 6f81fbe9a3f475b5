#include "hitchpilot/plant/plant.hpp"

#include <algorithm>
#include <cmath>

#include "hitchpilot/vehicle/steering_actuator.hpp"

namespace hitchpilot {

KinematicPlant::KinematicPlant(const VehicleGeometry& g, const Settings& settings)
    : g_(g), settings_(settings) {}

void KinematicPlant::reset(const VehicleState& s, double steer_rad, double speed_mps) {
  state_ = s;
  steer_ = clamp_abs(steer_rad, g_.max_steer_rad);
  speed_ = speed_mps;
}

void KinematicPlant::advance(const PlantCommand& cmd, double dt_s) {
  const int n = std::max(1, static_cast<int>(std::ceil(dt_s / settings_.step_s - 1e-9)));
  const double h = dt_s / n;
  for (int i = 0; i < n; ++i) {
    const double steer_end = steer_toward(g_, steer_, cmd.steer_rad, h);
    const double dv = std::clamp(cmd.speed_mps - speed_, -settings_.max_accel_mps2 * h,
                                 settings_.max_accel_mps2 * h);
    const double speed_end = speed_ + dv;
    // Steering and speed ramp linearly over the substep; holding their
    // midpoint values keeps the step second-order accurate.
    const double steer_mid = 0.5 * (steer_ + steer_end);
    const double speed_mid = 0.5 * (speed_ + speed_end);
    state_ = rk4_step(g_, state_, speed_mid, std::tan(steer_mid) / g_.tractor_wheelbase_m, h);
    steer_ = steer_end;
    speed_ = speed_end;
  }
}

}  // namespace hitchpilot
