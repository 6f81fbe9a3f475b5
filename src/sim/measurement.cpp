#include "hitchpilot/sim/measurement.hpp"

#include <cmath>

namespace hitchpilot {

double GaussianSource::uniform01() {
  // 53 random bits -> (0, 1]: never 0, so log() below is finite.
  return (static_cast<double>(rng_() >> 11) + 1.0) * 0x1.0p-53;
}

double GaussianSource::next() {
  if (have_spare_) {
    have_spare_ = false;
    return spare_;
  }
  const double u1 = uniform01(), u2 = uniform01();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double a = 2.0 * 3.14159265358979323846 * u2;
  spare_ = r * std::sin(a);
  have_spare_ = true;
  return r * std::cos(a);
}

int delay_periods(double delay_s, double control_period_s) {
  if (!(delay_s > 0.0) || !(control_period_s > 0.0)) return 0;
  return static_cast<int>(std::lround(delay_s / control_period_s));
}

MeasurementChannel::MeasurementChannel(const MeasurementSettings& s, double control_period_s)
    : s_(s), delay_steps_(delay_periods(s.delay_s, control_period_s)), noise_(s.seed) {}

Measurement MeasurementChannel::observe(const Measurement& truth) {
  buffer_.push_back(truth);
  // Until the delay has elapsed the oldest sample (the initial state) is repeated.
  while (static_cast<int>(buffer_.size()) > delay_steps_ + 1) buffer_.pop_front();
  Measurement m = buffer_.front();
  m.time_s = truth.time_s;
  // Always four draws per sample so the sequence does not depend on which
  // noises are enabled.
  const double nx = noise_.next(), ny = noise_.next(), nh = noise_.next(), na = noise_.next();
  m.state.x_m += s_.position_noise_m * nx;
  m.state.y_m += s_.position_noise_m * ny;
  m.state.heading_rad += s_.heading_noise_rad * nh;
  m.state.articulation_rad += s_.articulation_noise_rad * na;
  return m;
}

ActuationDelay::ActuationDelay(double delay_s, double control_period_s, const PlantCommand& initial)
    : steps_(delay_periods(delay_s, control_period_s)), queue_(static_cast<std::size_t>(steps_), initial) {}

PlantCommand ActuationDelay::push(const PlantCommand& cmd) {
  queue_.push_back(cmd);
  const PlantCommand out = queue_.front();
  queue_.pop_front();
  return out;
}

}  // namespace hitchpilot
