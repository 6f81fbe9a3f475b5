#pragma once
// Error statistics over a run, as scenario-format.md defines them.

#include <vector>

namespace hitchpilot {

struct ErrorStats {
  double rms = 0.0;
  double max_abs = 0.0;
  double final_abs = 0.0;
  /// Mean |error| over the samples at or after t.back() - window_s, the one
  /// exactly window_s before the end included despite rounding (all of a
  /// shorter run).
  double steady_state = 0.0;
};

/// Statistics of samples (t[i], e[i]), t increasing. Empty input gives zeros.
ErrorStats error_stats(const std::vector<double>& t_s, const std::vector<double>& e,
                       double window_s = 20.0);

struct Percentiles {
  double median = 0.0;
  double p99 = 0.0;
};
/// Median and 99th percentile (nearest rank) of the values; zeros when empty.
Percentiles percentiles(std::vector<double> values);

}  // namespace hitchpilot
