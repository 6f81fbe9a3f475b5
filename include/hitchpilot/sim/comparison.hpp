#pragma once
// Controllers side by side: every scenario with every controller on one
// plant, reduced to the figures users choose a controller by.

#include <string>
#include <vector>

#include "hitchpilot/sim/simulation.hpp"

namespace hitchpilot {

struct ComparisonRow {
  RunSummary summary;            ///< scenario, controller, plant, errors, step time, ...
  double steer_rate_rms_radps = 0.0;  ///< Steering effort: rms of the measured steering rate.
};

/// RMS of the finite-difference rate of x over t (0 for fewer than two samples).
double rms_rate(const std::vector<double>& t_s, const std::vector<double>& x);

/// Runs one scenario with one controller on one plant ("" keeps the
/// scenario's). Throws std::invalid_argument for unknown names.
ComparisonRow compare_one(const Scenario& sc, const std::string& controller, const std::string& plant,
                          const ProgressCallback& progress = {});

}  // namespace hitchpilot
