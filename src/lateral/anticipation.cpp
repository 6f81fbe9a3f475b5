#include "hitchpilot/lateral/anticipation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hitchpilot {

ArticulationRates max_articulation_rates(const VehicleGeometry& g, double phi, double gear) {
  const double L2 = g.trailer_wheelbase_m;
  // The hitch offset's lever on the trailer is bounded to keep the rate
  // positive for any hitch the geometry allows (|M| < L2 in practice).
  const double lever = std::max(1.0 + (g.hitch_offset_m / L2) * std::cos(phi), 0.1);
  const double steer = g.max_curvature_per_m() * lever;
  const double drift = gear * std::sin(phi) / L2;
  return {std::max(steer - drift, 0.0), std::max(steer + drift, 0.0)};
}

AnticipatedCurvature::AnticipatedCurvature(const VehicleGeometry& g, const PathSegment& segment,
                                           double limit_rad, double rate_fraction) {
  if (!(rate_fraction > 0.0 && rate_fraction <= 1.0))
    throw std::invalid_argument("anticipation: must be in (0, 1]");
  if (!(limit_rad > 0.0)) throw std::invalid_argument("anticipation: articulation limit must be > 0");
  const double length = segment.length_m();
  // A tenth of the distance over which full steering changes the
  // articulation by 0.05 rad, and at most 10 cm: fine enough that the
  // interpolated profile rises at the planned rate.
  step_m_ = std::clamp(0.05 / g.max_curvature_per_m() / 10.0, 0.01, 0.1);
  const auto n = static_cast<std::size_t>(std::ceil(length / step_m_)) + 1;
  step_m_ = n > 1 ? length / static_cast<double>(n - 1) : 1.0;
  const double gear = sign_of(segment.direction());

  // Steady-state need at each sample. The knot curvature is body heading per
  // metre of travel; per metre of the trailer's forward motion it carries the gear's sign.
  std::vector<double> need(n), up(n), down(n);
  for (std::size_t i = 0; i < n; ++i) {
    // Clamped: i * step can round past the end, where at() continues straight.
    const double k = segment.at(std::min(static_cast<double>(i) * step_m_, length)).curvature_per_m;
    need[i] = std::clamp(steady_state_articulation(g, gear * k), -limit_rad, limit_rad);
  }
  // Backward passes: the lowest articulation from which a rise at the
  // planned rate still meets every later need, and the highest from which a fall does.
  up[n - 1] = down[n - 1] = need[n - 1];
  for (std::size_t j = n - 1; j-- > 0;) {
    const ArticulationRates ru = max_articulation_rates(g, up[j + 1], gear);
    const ArticulationRates rd = max_articulation_rates(g, down[j + 1], gear);
    up[j] = std::max(need[j], up[j + 1] - rate_fraction * ru.up_per_m * step_m_);
    down[j] = std::min(need[j], down[j + 1] + rate_fraction * rd.down_per_m * step_m_);
  }
  curvature_per_m_.resize(n);
  articulation_rad_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    // An S-bend can ask for both at once: the larger demand wins, as it is
    // the one that cannot be made up later.
    const double rise = up[i] - need[i], fall = need[i] - down[i];
    const double phi = rise >= fall ? up[i] : down[i];
    articulation_rad_[i] = phi;
    curvature_per_m_[i] = gear * steady_state_trailer_curvature(g, phi);
  }
}

double AnticipatedCurvature::interpolate(const std::vector<double>& table, double s_m) const {
  const double x = std::clamp(s_m / step_m_, 0.0, static_cast<double>(table.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(x), table.size() - 1);
  if (i + 1 >= table.size()) return table.back();
  const double f = x - static_cast<double>(i);
  return table[i] + f * (table[i + 1] - table[i]);
}

double AnticipatedCurvature::curvature_at(double s_m) const { return interpolate(curvature_per_m_, s_m); }
double AnticipatedCurvature::articulation_at(double s_m) const { return interpolate(articulation_rad_, s_m); }

}  // namespace hitchpilot
