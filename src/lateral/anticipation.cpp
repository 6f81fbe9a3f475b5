#include "hitchpilot/lateral/anticipation.hpp"

#include "hitchpilot/core/sampled.hpp"
#include "hitchpilot/lateral/articulation_plan.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hitchpilot {

namespace {

// Below this shortfall of the profile against the path's own articulation
// the path is within reach and the plan would only reproduce the profile.
constexpr double kPlanShortfallRad = 1e-3;

// The plan's grid: a twentieth of the trailer wheelbase, within [5, 20] cm,
// fine against the distance over which the articulation settles.
double plan_step_m(const VehicleGeometry& g) { return std::clamp(0.05 * g.trailer_wheelbase_m, 0.05, 0.2); }

}  // namespace

std::vector<double> path_articulation_profile(const VehicleGeometry& g, const std::vector<double>& kb,
                                              double step_m, double gear) {
  const std::size_t n = kb.size();
  std::vector<double> phi(n);
  for (std::size_t i = 0; i < n; ++i) phi[i] = steady_state_articulation(g, kb[i]);
  const double M = g.hitch_offset_m, L2 = g.trailer_wheelbase_m;
  if (std::abs(M) < kMinTransientHitchOffsetM || n < 2) return phi;
  // The tractor curvature is left free up to well past its reach: where the
  // path changes faster than full steering allows, clamping it here would
  // integrate a late, causal profile; the rate passes that follow plan that
  // change ahead instead. The bound only keeps the value finite.
  const double k_max = 10.0 * g.max_curvature_per_m();
  // dphi/ds per metre of the trailer's travel, on the path (body curvature k).
  auto rate = [&](double p, double k) {
    const double c = std::cos(p), s = std::sin(p);
    const double den = M * (c + k * L2 * s);
    double k1 = std::abs(den) > 1e-9 ? (s - k * L2 * c) / den : std::copysign(k_max, (s - k * L2 * c) * M);
    k1 = std::clamp(k1, -k_max, k_max);
    const double trailer_speed = std::max(c + M * k1 * s, 0.1);  // per unit tractor speed
    return gear * (k1 * (1.0 + (M / L2) * c) - s / L2) / trailer_speed;
  };
  // Stable direction: decaying over |M| backward in s when gear * M > 0.
  const bool from_end = gear * M > 0.0;
  // Explicit steps well inside the stability bound of a decay over |M|.
  const int sub = std::max(1, static_cast<int>(std::ceil(step_m / (0.25 * std::abs(M)))));
  const double h = step_m / sub;
  for (std::size_t j = 1; j < n; ++j) {
    const std::size_t from = from_end ? n - j : j - 1, to = from_end ? n - 1 - j : j;
    double p = phi[from];
    for (int q = 0; q < sub; ++q) {
      const double f = static_cast<double>(q) / sub;
      const double k = kb[from] + f * (kb[to] - kb[from]);
      p += (from_end ? -h : h) * rate(p, k);
      p = std::clamp(p, -0.5 * kPi, 0.5 * kPi);
    }
    phi[to] = p;
  }
  return phi;
}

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
                                           double limit_rad, double rate_fraction, bool hitch_transient,
                                           bool plan_beyond_reach, double cruise_speed_mps,
                                           const PlanStart* start, double rate_share,
                                           int plan_max_iterations) {
  if (!(rate_fraction >= 0.0 && rate_fraction <= 1.0))
    throw std::invalid_argument("anticipation: must be in [0, 1]");
  if (!(rate_share > 0.0 && rate_share <= 1.0))
    throw std::invalid_argument("articulation_plan_rate_share: must be in (0, 1]");
  if (plan_max_iterations < 1) throw std::invalid_argument("articulation_plan_max_iterations: must be >= 1");
  if (!(limit_rad > 0.0)) throw std::invalid_argument("anticipation: articulation limit must be > 0");
  const double length = segment.length_m();
  // A start behind the segment (on the straight extension before it) is
  // planned from where it is: the tables then begin there, at most one
  // segment length back (the tables' size is bounded by the segment's).
  origin_m_ = start && start->s_m < 0.0 && std::isfinite(start->s_m) ? std::max(start->s_m, -length) : 0.0;
  const double span = length - origin_m_;
  // A tenth of the distance over which full steering changes the
  // articulation by 0.05 rad, and at most 10 cm: fine enough that the
  // interpolated profile rises at the planned rate.
  step_m_ = std::clamp(0.05 / g.max_curvature_per_m() / 10.0, 0.01, 0.1);
  const auto n = static_cast<std::size_t>(std::ceil(span / step_m_)) + 1;
  step_m_ = n > 1 ? span / static_cast<double>(n - 1) : 1.0;
  const double gear = sign_of(segment.direction());

  // Steady-state need at each sample. The knot curvature is body heading per
  // metre of travel; per metre of the trailer's forward motion it carries the gear's sign.
  std::vector<double> need(n), up(n), down(n), body_curvature(n);
  for (std::size_t i = 0; i < n; ++i) {
    // Clamped: i * step can round past the end, where at() continues straight.
    const double k =
        segment.at(std::min(origin_m_ + static_cast<double>(i) * step_m_, length)).curvature_per_m;
    body_curvature[i] = gear * k;
    need[i] = steady_state_articulation(g, body_curvature[i]);
  }
  if (hitch_transient) need = path_articulation_profile(g, body_curvature, step_m_, gear);
  const std::vector<double> unclamped = need;
  for (double& phi : need) phi = std::clamp(phi, -limit_rad, limit_rad);
  // Backward passes: the lowest articulation from which a rise at the
  // planned rate still meets every later need, and the highest from which a fall does.
  up = need;
  down = need;
  for (std::size_t j = n - 1; rate_fraction > 0.0 && j-- > 0;) {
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
  if (!plan_beyond_reach || rate_fraction <= 0.0) return;
  double shortfall = 0.0;
  for (std::size_t i = 0; i < n; ++i) shortfall = std::max(shortfall, std::abs(articulation_rad_[i] - unclamped[i]));
  if (shortfall < kPlanShortfallRad && !start) return;
  // A plan from a start state begins at the sample nearest to it; the
  // vehicle is not expected behind that point.
  std::size_t first = 0;
  if (start && start->s_m > 0.0)
    first = static_cast<std::size_t>(
        std::lround(std::min((start->s_m - origin_m_) / step_m_, static_cast<double>(n - 1))));
  std::vector<double> path_curvature(n - first);
  for (std::size_t i = first; i < n; ++i) path_curvature[i - first] = gear * body_curvature[i];
  ArticulationPlanSettings ps;
  ps.max_iterations = plan_max_iterations;
  ps.gear = gear;
  ps.limit_rad = limit_rad;
  ps.steer_fraction = rate_fraction;
  if (start) {
    ps.start_offset_m = start->offset_m;
    ps.start_heading_rad = start->heading_rad;
    ps.start_articulation_rad = std::clamp(start->articulation_rad, -limit_rad, limit_rad);
  } else {
    // The path's own articulation where the segment starts: after a cusp the
    // vehicle arrives with the previous segment's end, not with the profile's
    // early rise.
    ps.start_articulation_rad = std::clamp(unclamped.front(), -limit_rad, limit_rad);
  }
  // The actuator's rate at the cruise speed, per metre of the trailer's
  // travel (about the tractor's, to the trailer-speed factor cos phi + M k sin phi).
  if (cruise_speed_mps > 0.0) ps.max_steer_change_per_m = rate_share * g.max_steer_rate_radps / cruise_speed_mps;
  const ArticulationPlan plan = plan_articulation(g, path_curvature, step_m_, plan_step_m(g), ps);
  // Kept for a failed solve too: what a failure cost is what a caller
  // bounding reset() needs to know.
  plan_summary_.iterations = plan.iterations;
  plan_summary_.solve_time_ms = plan.solve_time_ms;
  plan_summary_.attempted = plan.attempted;
  plan_summary_.solved = plan.solved;
  if (!plan.solved) return;
  double sum_sq = 0.0;
  for (double e : plan.offset_m) {
    sum_sq += e * e;
    plan_summary_.offset_max_m = std::max(plan_summary_.offset_max_m, std::abs(e));
  }
  plan_summary_.offset_rms_m = std::sqrt(sum_sq / static_cast<double>(plan.offset_m.size()));
  for (std::size_t i = 0; i + 1 < plan.tractor_curvature_per_m.size(); ++i)
    plan_summary_.max_steer_change_per_m =
        std::max(plan_summary_.max_steer_change_per_m,
                 std::abs(std::atan(g.tractor_wheelbase_m * plan.tractor_curvature_per_m[i + 1]) -
                          std::atan(g.tractor_wheelbase_m * plan.tractor_curvature_per_m[i])) /
                     plan.step_m);
  offset_m_.resize(n);
  heading_offset_rad_.resize(n);
  planned_steer_rad_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double s = static_cast<double>(i > first ? i - first : 0) * step_m_;
    const double phi = interpolate_uniform(plan.articulation_rad, plan.step_m, s);
    articulation_rad_[i] = phi;
    curvature_per_m_[i] = gear * steady_state_trailer_curvature(g, phi);
    offset_m_[i] = interpolate_uniform(plan.offset_m, plan.step_m, s);
    heading_offset_rad_[i] = interpolate_uniform(plan.heading_offset_rad, plan.step_m, s);
    planned_steer_rad_[i] =
        std::atan(g.tractor_wheelbase_m * interpolate_uniform(plan.tractor_curvature_per_m, plan.step_m, s));
  }
}

double AnticipatedCurvature::planned_steer_at(double s_m) const {
  if (planned_steer_rad_.size() < 2) return 0.0;
  return interpolate_uniform(planned_steer_rad_, step_m_, s_m - origin_m_);
}

AnticipatedCurvature::PlannedOffset AnticipatedCurvature::offset_at(double s_m) const {
  if (offset_m_.size() < 2) return {};
  // One index for both tables: the lookup runs at every predicted step.
  double x = std::clamp((s_m - origin_m_) / step_m_, 0.0, static_cast<double>(offset_m_.size() - 1));
  if (!(x >= 0.0)) x = 0.0;
  const auto i = std::min(static_cast<std::size_t>(x), offset_m_.size() - 2);
  const double f = x - static_cast<double>(i);
  return {offset_m_[i] + f * (offset_m_[i + 1] - offset_m_[i]),
          heading_offset_rad_[i] + f * (heading_offset_rad_[i + 1] - heading_offset_rad_[i])};
}

double AnticipatedCurvature::curvature_at(double s_m) const {
  return interpolate_uniform(curvature_per_m_, step_m_, s_m - origin_m_);
}
double AnticipatedCurvature::articulation_at(double s_m) const {
  return interpolate_uniform(articulation_rad_, step_m_, s_m - origin_m_);
}

}  // namespace hitchpilot
