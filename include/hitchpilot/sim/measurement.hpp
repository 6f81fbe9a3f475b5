#pragma once
// Measurement imperfections for the closed loop (docs/plants.md): Gaussian
// noise on pose and articulation, a measurement delay and an actuation delay,
// seeded and reproducible. Delays are whole control periods (rounded).

#include <cstdint>
#include <deque>
#include <random>

#include "hitchpilot/control/controller.hpp"
#include "hitchpilot/plant/plant.hpp"

namespace hitchpilot {

struct MeasurementSettings {
  double position_noise_m = 0.0;       ///< Std. dev. of x and y noise (each).
  double heading_noise_rad = 0.0;      ///< Std. dev. of tractor heading noise.
  double articulation_noise_rad = 0.0; ///< Std. dev. of articulation noise.
  double delay_s = 0.0;                ///< Measurement delay.
  double actuation_delay_s = 0.0;      ///< Delay between the controller's command and the plant.
  std::uint64_t seed = 1;

  /// True when any imperfection is configured (else the loop is untouched).
  bool active() const {
    return position_noise_m > 0.0 || heading_noise_rad > 0.0 || articulation_noise_rad > 0.0 || delay_s > 0.0 ||
           actuation_delay_s > 0.0;
  }
};

/// Standard normal deviates from mt19937_64 by the Box-Muller transform, with
/// the uniform conversion written out here (std::normal_distribution is
/// implementation-defined; this sequence is fixed by the seed alone).
class GaussianSource {
 public:
  explicit GaussianSource(std::uint64_t seed) : rng_(seed) {}
  double next();

 private:
  double uniform01();  ///< In (0, 1].
  std::mt19937_64 rng_;
  bool have_spare_ = false;
  double spare_ = 0.0;
};

/// The measurement path from plant to controller: delays by whole control
/// periods, then adds noise. Noise is drawn at the sampling instant.
class MeasurementChannel {
 public:
  MeasurementChannel(const MeasurementSettings& s, double control_period_s);
  /// Feeds the true measurement at time t and returns what the controller sees.
  Measurement observe(const Measurement& truth);
  int delay_steps() const { return delay_steps_; }

 private:
  MeasurementSettings s_;
  int delay_steps_ = 0;
  GaussianSource noise_;
  std::deque<Measurement> buffer_;
};

/// Commands pass through a FIFO of whole control periods.
class ActuationDelay {
 public:
  ActuationDelay(double delay_s, double control_period_s, const PlantCommand& initial);
  /// Pushes the controller's command, returns the one the plant applies now.
  PlantCommand push(const PlantCommand& cmd);
  int delay_steps() const { return steps_; }

 private:
  int steps_ = 0;
  std::deque<PlantCommand> queue_;
};

/// Whole control periods in a delay (rounded to nearest, >= 0).
int delay_periods(double delay_s, double control_period_s);

}  // namespace hitchpilot
