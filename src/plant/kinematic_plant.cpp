#include "hitchpilot/plant/plant.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "hitchpilot/vehicle/steering_actuator.hpp"

namespace hitchpilot {

KinematicPlant::KinematicPlant(const VehicleGeometry& g, const Settings& settings)
    : g_(g.checked()), settings_(settings) {
  // The dynamic plants' field names, for the same two settings.
  if (!(settings_.step_s >= kMinPlantStepS) || !std::isfinite(settings_.step_s))
    throw std::invalid_argument("step: must be at least 1e-06 s");
  if (!(settings_.max_accel_mps2 > 0.0) || !std::isfinite(settings_.max_accel_mps2))
    throw std::invalid_argument("max_accel: must be > 0");
}

void KinematicPlant::reset(const VehicleState& s, double steer_rad, double speed_mps) {
  state_ = s;
  steer_ = clamp_abs(steer_rad, g_.max_steer_rad);
  speed_ = speed_mps;
}

void require_advance_interval(double dt_s) {
  // Negated so that a NaN is refused too. A negative interval ran the plant
  // backwards, a huge one overflowed its substep count.
  if (!(dt_s > 0.0 && dt_s <= kMaxAdvanceS)) {
    char text[120];
    std::snprintf(text, sizeof text, "dt_s: must be in (0, %g] s, got %g", kMaxAdvanceS, dt_s);
    throw std::invalid_argument(text);
  }
}

void KinematicPlant::advance(const PlantCommand& cmd, double dt_s) {
  require_advance_interval(dt_s);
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

VehicleState disturbed_state(const VehicleGeometry& g, const VehicleState& s, double lateral_push_m,
                             double heading_kick_rad) {
  const Pose2 axle = trailer_axle_pose(g, s);
  const Vec2 left{-std::sin(axle.heading_rad), std::cos(axle.heading_rad)};
  const Vec2 moved = axle.position() + lateral_push_m * left;
  // Rebuilding from the trailer axle makes it the centre of the turn.
  return state_from_trailer(g, {moved.x, moved.y, axle.heading_rad + heading_kick_rad}, s.articulation_rad);
}

void KinematicPlant::disturb(double lateral_push_m, double heading_kick_rad) {
  state_ = disturbed_state(g_, state_, lateral_push_m, heading_kick_rad);
}

}  // namespace hitchpilot
