// Random feasible paths for sweeps (docs/sweep.md, "Random paths").

#include <algorithm>
#include <cmath>

#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/path/feasibility.hpp"
#include "hitchpilot/sweep/sweep.hpp"

namespace hitchpilot {

namespace {

// A draft is redrawn this many times before the curvature is scaled down,
// and given up for a straight line after kMaxAttempts in all.
constexpr int kAttemptsPerScale = 8;
constexpr double kScaleStep = 0.75;
constexpr int kMaxAttempts = 64;
// Substeps per piece when integrating the curvature profile into knots.
constexpr int kIntegrationSteps = 64;
// Knots sit about this many trailer lengths apart (but at least kMinPieceM):
// closer knots would ask the articulation to swing faster than a trailer of
// that length can follow, however gentle each curvature value is.
constexpr double kPieceTrailerLengths = 1.2;
constexpr double kMinPieceM = 8.0;
// From straight to the full curvature bound takes at least this many trailer
// wheelbases of travel. The bound alone is a steady state: curvature that
// changes faster asks the articulation to swing faster than the steering can
// make it (dphi/ds is about kappa_tractor - sin(phi)/L2), and a path the
// vehicle cannot follow measures the path, not the controller.
constexpr double kRampTrailerLengths = 2.0;
// A piece turns by at most this much, well inside Path's 90 deg refusal.
constexpr double kMaxPieceTurnRad = 1.2;
// The spline is checked at 5 cm spacing against 99 % of the bound: between
// two samples the curvature can rise above both by about k'' h^2 / 8, far
// below 1 % for curvature that varies over metres, so the bound holds at any
// spacing.
constexpr double kSampledBoundShare = 0.99;

struct Draft {
  std::vector<SegmentSpec> segments;
  std::vector<double> bounds;  // |body curvature| bound per segment
};

// Integrates a body curvature linear in s from kb0 to kb1 over `length`,
// in gear `sign`: the body heading turns by the file's curvature, sign * kb,
// per metre of travel (exactly a quadratic in s), and the point moves along
// the travel tangent (midpoint rule, ample at kIntegrationSteps).
Knot advance(const Knot& from, double kb0, double kb1, double length, double sign) {
  auto heading_at = [&](double s) {
    return from.heading_rad + sign * (kb0 * s + 0.5 * (kb1 - kb0) * s * s / length);
  };
  double x = from.x_m, y = from.y_m;
  const double ds = length / kIntegrationSteps;
  for (int i = 0; i < kIntegrationSteps; ++i) {
    const double h = heading_at((i + 0.5) * ds);
    x += sign * ds * std::cos(h);
    y += sign * ds * std::sin(h);
  }
  return {x, y, heading_at(length), sign * kb1};
}

// What a path is made of, drawn once per path: redrawing it with the
// curvature would favour the layouts that pass most easily (one short
// segment) over the ones the spec asks for as often.
struct Layout {
  std::vector<Direction> gears;
  std::vector<double> lengths_m;
  double heading0_rad = 0.0;
};

Layout draw_layout(const VehicleGeometry& g, const RandomPathSpec& spec, SampleRng& rng) {
  Layout l;
  const int n_segments = rng.uniform_int(spec.min_segments, spec.max_segments);
  l.gears.push_back(rng.uniform01() < spec.backward_probability ? Direction::kBackward : Direction::kForward);
  for (int j = 1; j < n_segments; ++j) {
    const bool cusp = rng.uniform01() < spec.cusp_probability;
    const Direction prev = l.gears.back();
    l.gears.push_back(cusp ? (prev == Direction::kForward ? Direction::kBackward : Direction::kForward) : prev);
  }
  for (int j = 0; j < n_segments; ++j)
    l.lengths_m.push_back(
        std::max(rng.uniform(spec.segment_length_m), spec.min_trailer_lengths * g.trailer_wheelbase_m));
  l.heading0_rad = rng.uniform(-kPi, kPi);
  return l;
}

Draft draw(const VehicleGeometry& g, const Layout& layout, const PathCurvatureBound& bound, double scale,
           SampleRng& rng) {
  const std::vector<Direction>& gears = layout.gears;
  const std::size_t n_segments = gears.size();
  auto bound_of = [&](Direction d) { return d == Direction::kForward ? bound.forward_per_m : bound.backward_per_m; };

  Draft out;
  double kb = scale * bound_of(gears[0]) * rng.uniform(-1.0, 1.0);
  Knot at{0.0, 0.0, layout.heading0_rad, 0.0};
  for (std::size_t j = 0; j < n_segments; ++j) {
    const double sign = sign_of(gears[j]);
    const double b = bound_of(gears[j]);
    const double length = layout.lengths_m[j];
    const double piece_target =
        std::min(std::max(kPieceTrailerLengths * g.trailer_wheelbase_m, kMinPieceM), kMaxPieceTurnRad / b);
    const int pieces = std::max(1, static_cast<int>(std::ceil(length / piece_target)));
    SegmentSpec seg;
    seg.direction = gears[j];
    at.curvature_per_m = sign * kb;
    seg.knots.push_back(at);
    for (int p = 0; p < pieces; ++p) {
      // A joint serves both of its segments: its curvature obeys the tighter bound.
      const bool last = p + 1 == pieces;
      const double next_bound = last && j + 1 < n_segments ? std::min(b, bound_of(gears[j + 1])) : b;
      // A random walk within the bound, with steps no larger than the ramp allows.
      const double step = scale * b * (length / pieces) / (kRampTrailerLengths * g.trailer_wheelbase_m);
      const double kb_next = std::clamp(kb + step * rng.uniform(-1.0, 1.0), -scale * next_bound, scale * next_bound);
      at = advance(at, kb, kb_next, length / pieces, sign);
      kb = kb_next;
      seg.knots.push_back(at);
    }
    out.segments.push_back(seg);
    out.bounds.push_back(b);
  }
  return out;
}

// Whether a draft builds, its splines (not only its knots) respect the
// bound, and the scenario reader's feasibility check finds no error in it,
// so that every sample can be written as a scenario file and replayed.
bool acceptable(const Draft& d, const VehicleGeometry& g) {
  try {
    const Path path(d.segments);
    for (std::size_t j = 0; j < path.segment_count(); ++j)
      if (max_body_curvature(path.segment(j)) > kSampledBoundShare * d.bounds[j]) return false;
    return !check_feasibility(path, g).has_errors();
  } catch (const PathError&) {
    return false;
  }
}

}  // namespace

PathCurvatureBound path_curvature_bound(const VehicleGeometry& g, const RandomPathSpec& spec) {
  PredictiveParams p;
  const double limit = *p.resolved(g).max_desired_articulation_rad;
  auto curvature_at = [&](double phi) {
    // Past the articulation where the trailer axis lines up with the hitch
    // circle the formula changes sign; the limits here never reach it, but a
    // bound must not come out negative should a geometry push it there.
    return std::max(0.0, steady_state_trailer_curvature(g, phi));
  };
  PathCurvatureBound b;
  b.articulation_limit_rad = limit;
  b.forward_per_m = curvature_at(spec.forward_articulation_fraction * limit);
  b.backward_per_m = curvature_at(spec.backward_articulation_fraction * limit);
  return b;
}

double max_body_curvature(const PathSegment& segment, double step_m) {
  const double length = segment.length_m();
  const int n = std::max(1, static_cast<int>(std::ceil(length / step_m)));
  double worst = 0.0;
  for (int i = 0; i <= n; ++i)
    worst = std::max(worst, std::abs(segment.at(length * static_cast<double>(i) / n).curvature_per_m));
  return worst;
}

RandomPath random_feasible_path(const VehicleGeometry& g, const RandomPathSpec& spec, SampleRng& rng) {
  const PathCurvatureBound bound = path_curvature_bound(g, spec);
  RandomPath out;
  const Layout layout = draw_layout(g, spec, rng);
  double scale = 1.0;
  for (int attempt = 1; attempt <= kMaxAttempts; ++attempt) {
    if (attempt > 1 && (attempt - 1) % kAttemptsPerScale == 0) scale *= kScaleStep;
    Draft d = draw(g, layout, bound, scale, rng);
    out.attempts = attempt;
    if (!acceptable(d, g)) continue;
    out.segments = std::move(d.segments);
    break;
  }
  if (out.segments.empty()) {
    // Not reached in the shipped sweeps (the scaled-down drafts pass). The
    // same layout with straight segments is feasible for every vehicle and
    // keeps the sample's segments, gears and lengths.
    out.segments = draw(g, layout, bound, 0.0, rng).segments;
    out.attempts = kMaxAttempts + 1;
  }
  const Path path(out.segments);
  out.length_m = path.total_length_m();
  for (std::size_t j = 1; j < out.segments.size(); ++j)
    if (out.segments[j].direction != out.segments[j - 1].direction) ++out.cusps;
  return out;
}

}  // namespace hitchpilot
