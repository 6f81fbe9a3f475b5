#include "hitchpilot/path/path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace hitchpilot {

namespace {

constexpr double kMinKnotSpacingM = 1e-6;
constexpr double kJoinToleranceM = 1e-6;

// 5-point Gauss-Legendre nodes and weights on [-1, 1].
constexpr std::array<double, 5> kGlX = {-0.9061798459386640, -0.5384693101056831, 0.0,
                                        0.5384693101056831, 0.9061798459386640};
constexpr std::array<double, 5> kGlW = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                        0.4786286704993665, 0.2369268850561891};

double speed_integral(const QuinticHermite& q, double a, double b) {
  const double half = 0.5 * (b - a), mid = 0.5 * (a + b);
  double sum = 0.0;
  for (int i = 0; i < 5; ++i) sum += kGlW[i] * norm(q.d1(mid + half * kGlX[i]));
  return half * sum;
}

Vec2 left_normal(Vec2 t) { return {-t.y, t.x}; }

// The constructor refuses pieces whose parametric speed nears zero; this floor
// only keeps a divide finite should a query land exactly on such a point.
constexpr double kMinParametricSpeed = 1e-9;

Vec2 unit_tangent(const QuinticHermite& q, double u) {
  const Vec2 d = q.d1(u);
  return (1.0 / std::max(norm(d), kMinParametricSpeed)) * d;
}

}  // namespace

SegmentSpec reversed(const SegmentSpec& spec) {
  SegmentSpec r;
  r.direction = spec.direction == Direction::kForward ? Direction::kBackward : Direction::kForward;
  r.knots.assign(spec.knots.rbegin(), spec.knots.rend());
  for (Knot& k : r.knots) k.curvature_per_m = -k.curvature_per_m;
  return r;
}

PathSegment::PathSegment(const SegmentSpec& spec, const std::string& field)
    : direction_(spec.direction), knots_(spec.knots) {
  if (knots_.size() < 2) throw PathError(field + ".knots", "a segment needs at least two knots");
  for (std::size_t i = 0; i < knots_.size(); ++i) {
    const Knot& k = knots_[i];
    if (!all_finite(k.x_m, k.y_m, k.heading_rad, k.curvature_per_m))
      throw PathError(field + ".knots[" + std::to_string(i) + "]", "every value must be a finite number");
    // norm() squares coordinates (pose.hpp): far beyond any local frame they
    // overflow, and a valid line would be refused for a reason it does not have.
    if (!(std::abs(k.x_m) <= kMaxPathCoordinateM && std::abs(k.y_m) <= kMaxPathCoordinateM))
      throw PathError(field + ".knots[" + std::to_string(i) + "]",
                      "x and y must be within +-1e12 m (a local frame; the scenario format keeps them within 1e6 m)");
  }
  const double sgn = travel_sign();
  pieces_.reserve(knots_.size() - 1);
  piece_start_s_.assign(1, 0.0);
  for (std::size_t i = 0; i + 1 < knots_.size(); ++i) {
    const Knot& a = knots_[i];
    const Knot& b = knots_[i + 1];
    const Vec2 pa{a.x_m, a.y_m}, pb{b.x_m, b.y_m};
    const double chord = norm(pb - pa);
    if (chord < kMinKnotSpacingM)
      throw PathError(field + ".knots[" + std::to_string(i + 1) + "]",
                      "repeats the position of the knot before it");
    // Travel tangent: the body heading, turned around in reverse.
    const Vec2 ta = sgn * unit(a.heading_rad), tb = sgn * unit(b.heading_rad);
    const std::string pair = "knots[" + std::to_string(i) + "] to knots[" + std::to_string(i + 1) + "]";
    // Each knot's travel direction must point along the chord, or the piece
    // starts by driving away from the next knot and turns back on itself.
    if (dot(pb - pa, ta) <= 1e-9 * chord || dot(pb - pa, tb) <= 1e-9 * chord)
      throw PathError(field + ".knots[" + std::to_string(i + 1) + "]",
                      "from " + pair + " the headings do not point along the way from one knot to the next (" +
                          std::string(to_string(direction_)) +
                          " segment; in reverse the next knot lies behind the body heading), or the turn between "
                          "them is 90 deg or more: add knots");
    pieces_.emplace_back(HermiteEnds{pa, chord * ta, chord * chord * a.curvature_per_m * left_normal(ta),
                                     pb, chord * tb, chord * chord * b.curvature_per_m * left_normal(tb)});
    const QuinticHermite& q = pieces_.back();
    double s = 0.0;
    s_table_.push_back(0.0);
    auto push_speed = [&](double u) {
      const Vec2 d = q.d1(u);
      const double v = norm(d);
      speed_table_.push_back(v);
      speed_rate_table_.push_back(dot(d, q.d2(u)) / std::max(v, kMinParametricSpeed));
    };
    push_speed(0.0);
    for (int k = 0; k < kTable; ++k) {
      s += speed_integral(q, static_cast<double>(k) / kTable, static_cast<double>(k + 1) / kTable);
      s_table_.push_back(s);
      push_speed(static_cast<double>(k + 1) / kTable);
    }
    // A piece much longer than its chord, or one whose parametric speed
    // nearly vanishes, loops or cusps inside: the knot curvatures do not fit
    // the knot spacing. Projection needs a regular curve, so refuse it.
    double min_speed = std::numeric_limits<double>::infinity();
    for (int k = 0; k <= 4 * kTable; ++k) min_speed = std::min(min_speed, norm(q.d1(static_cast<double>(k) / (4 * kTable))));
    // Written negated so that a NaN (curvatures so large the spline overflows) is refused too.
    if (!(s <= 3.0 * chord) || !(min_speed >= 0.05 * chord))
      throw PathError(field + ".knots[" + std::to_string(i + 1) + "]",
                      "the spline from " + pair + " loops or turns back (" + std::to_string(s) +
                          " m long for a chord of " + std::to_string(chord) +
                          " m): the curvatures are too large for the knot spacing");
    piece_start_s_.push_back(piece_start_s_.back() + s);
  }
}

double PathSegment::piece_arc_length(std::size_t piece, double u) const {
  u = std::isfinite(u) ? std::clamp(u, 0.0, 1.0) : 0.0;
  const int k = std::min(kTable - 1, static_cast<int>(u * kTable));
  const double* s = &s_table_[piece * (kTable + 1)];
  const double* v = &speed_table_[piece * (kTable + 1)];
  const double* a = &speed_rate_table_[piece * (kTable + 1)];
  constexpr double h = 1.0 / kTable;
  const double t = (u - k * h) / h;
  const double t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
  // Quintic Hermite basis on [0, 1] (values, first and second derivatives at both ends).
  const double h0 = 1 - 10 * t3 + 15 * t4 - 6 * t5, h1 = t - 6 * t3 + 8 * t4 - 3 * t5,
               h2 = 0.5 * t2 - 1.5 * t3 + 1.5 * t4 - 0.5 * t5, h3 = 0.5 * t3 - t4 + 0.5 * t5,
               h4 = -4 * t3 + 7 * t4 - 3 * t5, h5 = 10 * t3 - 15 * t4 + 6 * t5;
  return h0 * s[k] + h1 * h * v[k] + h2 * h * h * a[k] + h3 * h * h * a[k + 1] + h4 * h * v[k + 1] +
         h5 * s[k + 1];
}

double PathSegment::arc_length(const PathCursor& c) const {
  if (c.beyond_m < 0.0) return c.beyond_m;
  if (c.beyond_m > 0.0) return length_m() + c.beyond_m;
  return piece_start_s_[c.piece] + piece_arc_length(c.piece, c.u);
}

Projection PathSegment::make_projection(const PathCursor& c, Vec2 point, double body_heading) const {
  Projection r;
  r.cursor = c;
  Vec2 t;
  if (c.beyond_m != 0.0) {
    const bool before = c.beyond_m < 0.0;
    const QuinticHermite& q = before ? pieces_.front() : pieces_.back();
    const double ue = before ? 0.0 : 1.0;
    t = unit_tangent(q, ue);
    r.point = q.position(ue) + c.beyond_m * t;
    r.curvature_per_m = 0.0;
    r.s_m = before ? c.beyond_m : length_m() + c.beyond_m;
  } else {
    const QuinticHermite& q = pieces_[c.piece];
    const Vec2 d = q.d1(c.u), a = q.d2(c.u);
    const double speed = std::max(norm(d), kMinParametricSpeed);
    t = (1.0 / speed) * d;  // unit_tangent(q, c.u), without evaluating d1 again
    r.point = q.position(c.u);
    r.curvature_per_m = cross(d, a) / (speed * speed * speed);
    r.s_m = piece_start_s_[c.piece] + piece_arc_length(c.piece, c.u);
  }
  const double travel_heading = std::atan2(t.y, t.x);
  r.heading_rad = wrap_angle(direction_ == Direction::kForward ? travel_heading : travel_heading + kPi);
  r.lateral_error_m = cross(t, point - r.point);
  r.heading_error_rad = wrap_angle(body_heading - r.heading_rad);
  return r;
}

Projection PathSegment::at(double s) const {
  PathCursor c;
  if (s <= 0.0 || s >= length_m()) {
    c.piece = s <= 0.0 ? 0 : pieces_.size() - 1;
    c.u = s <= 0.0 ? 0.0 : 1.0;
    c.beyond_m = s <= 0.0 ? s : s - length_m();
  } else {
    const auto it = std::upper_bound(piece_start_s_.begin(), piece_start_s_.end(), s);
    c.piece = static_cast<std::size_t>(std::distance(piece_start_s_.begin(), it) - 1);
    const double target = s - piece_start_s_[c.piece];
    const double* table = &s_table_[c.piece * (kTable + 1)];
    const int k = static_cast<int>(std::upper_bound(table, table + kTable + 1, target) - table) - 1;
    const int kk = std::clamp(k, 0, kTable - 1);
    const double frac = (target - table[kk]) / std::max(table[kk + 1] - table[kk], 1e-15);
    double u = (kk + std::clamp(frac, 0.0, 1.0)) / kTable;
    for (int i = 0; i < 6; ++i) {
      const double err = piece_arc_length(c.piece, u) - target;
      u = std::clamp(u - err / std::max(norm(pieces_[c.piece].d1(u)), kMinParametricSpeed), 0.0, 1.0);
      if (std::abs(err) < 1e-12) break;
    }
    c.u = u;
  }
  const Projection p = make_projection(c, {0.0, 0.0}, 0.0);
  return p;
}

Projection PathSegment::project_near(Vec2 point, double body_heading, const PathCursor& hint) const {
  std::size_t piece = std::min(hint.piece, pieces_.size() - 1);
  double u = hint.beyond_m < 0.0 ? 0.0 : (hint.beyond_m > 0.0 ? 1.0 : std::clamp(hint.u, 0.0, 1.0));
  if (!std::isfinite(u)) u = 0.0;
  int crossings = 0;
  PathCursor c{piece, u, 0.0};
  for (int iter = 0; iter < 30; ++iter) {
    const QuinticHermite& q = pieces_[piece];
    const Vec2 r = q.position(u) - point;
    const Vec2 d = q.d1(u), a = q.d2(u);
    const double g = dot(r, d);
    const double dd = std::max(dot(d, d), kMinParametricSpeed);
    double h = dd + dot(r, a);
    if (h < 0.1 * dd) h = dd;  // far from convex: fall back to a gradient step.
    const double du = std::clamp(-g / h, -0.5, 0.5);
    double un = u + du;
    if (un < 0.0) {
      if (piece == 0) {
        // The closest point lies on the extension before the start, if the
        // point is behind the start tangent.
        const Vec2 t = unit_tangent(q, 0.0);
        const double along = dot(point - q.position(0.0), t);
        c = {0, 0.0, along < 0.0 ? along : 0.0};
        if (u == 0.0 || along < 0.0) break;
        u = 0.0;
        continue;
      }
      if (u == 0.0 && ++crossings > 4) break;
      const double len_here = norm(q.d1(0.0));
      --piece;
      const double len_prev = norm(pieces_[piece].d1(1.0));
      u = std::clamp(1.0 + un * len_here / std::max(len_prev, 1e-12), 0.0, 1.0);
      c = {piece, u, 0.0};
      continue;
    }
    if (un > 1.0) {
      if (piece + 1 == pieces_.size()) {
        const Vec2 t = unit_tangent(q, 1.0);
        const double along = dot(point - q.position(1.0), t);
        c = {piece, 1.0, along > 0.0 ? along : 0.0};
        if (u == 1.0 || along > 0.0) break;
        u = 1.0;
        continue;
      }
      if (u == 1.0 && ++crossings > 4) break;
      const double len_here = norm(q.d1(1.0));
      ++piece;
      const double len_next = norm(pieces_[piece].d1(0.0));
      u = std::clamp((un - 1.0) * len_here / std::max(len_next, 1e-12), 0.0, 1.0);
      c = {piece, u, 0.0};
      continue;
    }
    u = un;
    c = {piece, u, 0.0};
    if (std::abs(du) < 1e-12) break;
  }
  return make_projection(c, point, body_heading);
}

Projection PathSegment::project_global(Vec2 point, double body_heading) const {
  // Candidates in order of arc length: the straight extension before the
  // start (when the point is behind it), samples of every piece, and the
  // extension past the end. The earliest candidate nearly as close as the
  // closest wins: on a path that passes the same place twice (a circle driven
  // more than once) a start belongs to the first pass.
  struct Candidate {
    PathCursor cursor;
    double distance_m;
  };
  auto extension = [&](bool before) -> Candidate {
    const QuinticHermite& q = before ? pieces_.front() : pieces_.back();
    const double ue = before ? 0.0 : 1.0;
    const Vec2 t = unit_tangent(q, ue);
    const Vec2 r = point - q.position(ue);
    const double along = dot(r, t);
    const bool beyond = before ? along < 0.0 : along > 0.0;
    if (!beyond) return {{}, std::numeric_limits<double>::infinity()};
    return {{before ? 0 : pieces_.size() - 1, ue, along}, std::abs(cross(t, r))};
  };
  auto for_each_candidate = [&](auto&& visit) {
    visit(extension(true));
    for (std::size_t i = 0; i < pieces_.size(); ++i) {
      const double len = piece_start_s_[i + 1] - piece_start_s_[i];
      // Capped: a piece of thousands of km (Path takes any finite length)
      // would overflow the count; beyond the cap the sampling is coarser.
      constexpr double kMaxSamples = 1 << 20;
      const int n = std::max(8, static_cast<int>(std::ceil(std::min(len / 0.25, kMaxSamples))));
      for (int k = 0; k <= n; ++k) {
        const double u = static_cast<double>(k) / n;
        visit(Candidate{{i, u, 0.0}, norm(pieces_[i].position(u) - point)});
      }
    }
    visit(extension(false));
  };
  double best = std::numeric_limits<double>::infinity();
  for_each_candidate([&](const Candidate& c) { best = std::min(best, c.distance_m); });
  const double accept = best + std::max(0.5, 0.1 * best);
  Candidate first{{}, -1.0};
  for_each_candidate([&](const Candidate& c) {
    if (first.distance_m < 0.0 && c.distance_m <= accept) first = c;
  });
  if (first.cursor.beyond_m != 0.0) return make_projection(first.cursor, point, body_heading);
  // Walk down to the local minimum next to that sample.
  return project_near(point, body_heading, first.cursor);
}

Path::Path(const std::vector<SegmentSpec>& specs) {
  if (specs.empty()) throw PathError("path", "needs at least one segment");
  segments_.reserve(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const std::string field = "path[" + std::to_string(i) + "]";
    segments_.emplace_back(specs[i], field);
    if (i == 0) continue;
    const Knot& prev = specs[i - 1].knots.back();
    const Knot& first = specs[i].knots.front();
    if (std::hypot(prev.x_m - first.x_m, prev.y_m - first.y_m) > kJoinToleranceM ||
        std::abs(wrap_angle(prev.heading_rad - first.heading_rad)) > 1e-6)
      throw PathError(field + ".knots[0]",
                      "must repeat the last knot of path[" + std::to_string(i - 1) +
                          "] (x, y and heading): consecutive segments share their joining knot");
  }
}

double Path::total_length_m(std::size_t from) const {
  double sum = 0.0;
  for (std::size_t i = from; i < segments_.size(); ++i) sum += segments_[i].length_m();
  return sum;
}

}  // namespace hitchpilot
