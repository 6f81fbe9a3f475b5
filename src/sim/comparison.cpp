#include "hitchpilot/sim/comparison.hpp"

#include <cmath>

namespace hitchpilot {

double rms_rate(const std::vector<double>& t, const std::vector<double>& x) {
  if (t.size() < 2 || x.size() != t.size()) return 0.0;
  double sq = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    const double dt = t[i] - t[i - 1];
    if (dt <= 0.0) continue;
    const double r = (x[i] - x[i - 1]) / dt;
    sq += r * r;
    ++n;
  }
  return n ? std::sqrt(sq / static_cast<double>(n)) : 0.0;
}

ComparisonRow compare_one(const Scenario& sc, const std::string& controller, const std::string& plant,
                          const ProgressCallback& progress) {
  const RunResult r = run_scenario(sc, controller, plant, progress);
  std::vector<double> t, steer;
  t.reserve(r.trace.size());
  steer.reserve(r.trace.size());
  for (const TraceRow& row : r.trace) t.push_back(row.t_s), steer.push_back(row.steer_rad);
  return {r.summary, rms_rate(t, steer)};
}

}  // namespace hitchpilot
