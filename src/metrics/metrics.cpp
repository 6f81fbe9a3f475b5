#include "hitchpilot/metrics/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace hitchpilot {

ErrorStats error_stats(const std::vector<double>& t, const std::vector<double>& e, double window_s) {
  ErrorStats s;
  if (e.empty()) return s;
  double sq = 0.0, tail = 0.0;
  std::size_t tail_n = 0;
  // Sample times carry the rounding of their period (2399 * 0.02 s is
  // 47.980000000000004), which would decide alone whether the sample exactly
  // window_s before the end is in "the last 20 s": it always is. The slack is
  // far below any control period the scenario format allows (0.1 ms).
  const double from = t.back() - window_s - 1e-9 * std::max(1.0, std::abs(t.back()));
  for (std::size_t i = 0; i < e.size(); ++i) {
    const double a = std::abs(e[i]);
    sq += e[i] * e[i];
    s.max_abs = std::max(s.max_abs, a);
    if (t[i] >= from) tail += a, ++tail_n;
  }
  s.rms = std::sqrt(sq / static_cast<double>(e.size()));
  s.final_abs = std::abs(e.back());
  s.steady_state = tail_n ? tail / static_cast<double>(tail_n) : 0.0;
  return s;
}

Percentiles percentiles(std::vector<double> v) {
  Percentiles p;
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  p.median = n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  const std::size_t rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(n)));
  p.p99 = v[std::min(n - 1, rank == 0 ? 0 : rank - 1)];
  return p;
}

}  // namespace hitchpilot
