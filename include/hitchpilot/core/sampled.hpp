#pragma once
// Tables sampled on a uniform grid (the feed-forward profiles and plans of
// lateral/): value i at s = i * step.

#include <algorithm>
#include <cstddef>
#include <vector>

namespace hitchpilot {

/// Linear interpolation of `table` at s_m, clamped to its ends (a NaN s_m
/// reads the first value). `table` must not be empty and step_m must be > 0.
/// Allocation-free.
inline double interpolate_uniform(const std::vector<double>& table, double step_m, double s_m) {
  double x = std::clamp(s_m / step_m, 0.0, static_cast<double>(table.size() - 1));
  if (!(x >= 0.0)) x = 0.0;  // NaN: the cast below would be undefined
  const auto i = std::min(static_cast<std::size_t>(x), table.size() - 1);
  if (i + 1 >= table.size()) return table.back();
  const double f = x - static_cast<double>(i);
  return table[i] + f * (table[i + 1] - table[i]);
}

}  // namespace hitchpilot
