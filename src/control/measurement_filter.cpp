#include "hitchpilot/control/measurement_filter.hpp"

#include <cmath>

#include "hitchpilot/core/pose.hpp"
#include "hitchpilot/vehicle/kinematic_model.hpp"

namespace hitchpilot {

bool same_sample(const Measurement& a, const Measurement& b) {
  // The pose and its time: speed and steering may come from faster sensors.
  return a.time_s == b.time_s && a.state.x_m == b.state.x_m && a.state.y_m == b.state.y_m &&
         a.state.heading_rad == b.state.heading_rad && a.state.articulation_rad == b.state.articulation_rad;
}

void MeasurementFilter::reset(const Measurement& m) {
  started_ = true;
  last_ = m;
  estimate_ = m.state;
}

Measurement MeasurementFilter::update(const Measurement& m) {
  const double dt = m.time_s - last_.time_s;
  // The same sample read twice (a slower sensor than the loop): the estimate
  // stands, rather than being thrown away for it. Another sample with the
  // same time restarts from it, as a step back in time does.
  if (gain_ < 1.0 && started_ && dt == 0.0 && same_sample(m, last_)) {
    Measurement out = m;
    out.state = estimate_;
    return out;
  }
  if (gain_ >= 1.0 || !started_ || !(dt > 0.0) || dt > 0.5) {
    reset(m);
    return m;
  }
  // Predict over the period with what the vehicle did during it: the speed
  // and steering measured at its start.
  const double kappa = std::tan(last_.steer_rad) / g_.tractor_wheelbase_m;
  const VehicleState predicted = euler_step(g_, estimate_, last_.speed_mps, kappa, dt);
  // Written from the measurement, so angles stay on its branch (a heading
  // that counts whole turns keeps counting them).
  const VehicleState& z = m.state;
  const double keep = 1.0 - gain_;
  estimate_.x_m = z.x_m + keep * (predicted.x_m - z.x_m);
  estimate_.y_m = z.y_m + keep * (predicted.y_m - z.y_m);
  estimate_.heading_rad = z.heading_rad + keep * wrap_angle(predicted.heading_rad - z.heading_rad);
  estimate_.articulation_rad = z.articulation_rad + keep * wrap_angle(predicted.articulation_rad - z.articulation_rad);
  last_ = m;
  Measurement out = m;
  out.state = estimate_;
  return out;
}

}  // namespace hitchpilot
