// Paths against geometric truths: knots, derivatives, arc length of known
// curves, projections onto lines and circles, continuity on a path that
// comes back near itself, and refusal of unusable knots.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "hitchpilot/path/path.hpp"
#include "hitchpilot/path/path_progress.hpp"

using namespace hitchpilot;

namespace {

constexpr double kHalfPi = 0.5 * kPi;

// A circle of radius R around (0, R), counter-clockwise from the origin,
// with a knot every 45 deg.
SegmentSpec circle(double R, int knots, Direction d) {
  SegmentSpec s{d, {}};
  for (int i = 0; i < knots; ++i) {
    const double a = -kHalfPi + i * kPi / 4.0;
    const double travel = a + kHalfPi;
    const double body = d == Direction::kForward ? travel : travel + kPi;
    s.knots.push_back({R * std::cos(a), R * std::sin(a) + R, wrap_angle(body), 1.0 / R});
  }
  return s;
}

// The field a Path refuses the specs by, or "accepted".
std::string field_of(const std::vector<SegmentSpec>& specs) {
  try {
    Path p(specs);
  } catch (const PathError& e) {
    return e.field();
  }
  return "accepted";
}

double polyline_length(const PathSegment& seg, double s0, double s1, int n) {
  double len = 0.0;
  Vec2 prev = seg.at(s0).point;
  for (int i = 1; i <= n; ++i) {
    const Vec2 p = seg.at(s0 + (s1 - s0) * i / n).point;
    len += norm(p - prev);
    prev = p;
  }
  return len;
}

}  // namespace

TEST(QuinticHermite, MatchesItsEndConditions) {
  const HermiteEnds e{{1, 2}, {3, -1}, {0.5, 2}, {6, 4}, {-2, 5}, {1, -3}};
  const QuinticHermite q(e);
  auto near = [](Vec2 a, Vec2 b) { return norm(a - b) < 1e-12; };
  EXPECT_TRUE(near(q.position(0), e.p0));
  EXPECT_TRUE(near(q.position(1), e.p1));
  EXPECT_TRUE(near(q.d1(0), e.d0));
  EXPECT_TRUE(near(q.d1(1), e.d1));
  EXPECT_TRUE(near(q.d2(0), e.a0));
  EXPECT_TRUE(near(q.d2(1), e.a1));
  // Derivatives agree with finite differences of the position inside.
  const double u = 0.37, h = 1e-6;
  const Vec2 fd1 = (1.0 / (2 * h)) * (q.position(u + h) - q.position(u - h));
  const Vec2 fd2 = (1.0 / (h * h)) * (q.position(u + h) - 2.0 * q.position(u) + q.position(u - h));
  EXPECT_LT(norm(fd1 - q.d1(u)), 1e-6);
  EXPECT_LT(norm(fd2 - q.d2(u)), 1e-3);
}

TEST(PathSegment, PassesItsKnotsWithTheirHeadingAndCurvature) {
  for (Direction d : {Direction::kForward, Direction::kBackward}) {
    // Reversing, the knots lie behind the body heading: mirror them through the origin.
    const double m = d == Direction::kForward ? 1.0 : -1.0;
    const SegmentSpec spec{d, {{0, 0, 0.1, 0.0}, {m * 10, m * 3, 0.6, 0.05}, {m * 18, m * 12, 1.2, -0.02}, {m * 20, m * 25, 1.5, 0.0}}};
    const PathSegment seg(spec, "path[0]");
    for (const Knot& k : spec.knots) {
      const Projection p = seg.project_global({k.x_m, k.y_m}, k.heading_rad);
      EXPECT_NEAR(p.lateral_error_m, 0.0, 1e-9);
      EXPECT_NEAR(norm(p.point - Vec2{k.x_m, k.y_m}), 0.0, 1e-6);
      EXPECT_NEAR(wrap_angle(p.heading_rad - k.heading_rad), 0.0, 1e-6) << to_string(d);
      EXPECT_NEAR(p.curvature_per_m, k.curvature_per_m, 1e-6) << to_string(d);
    }
  }
}

TEST(PathSegment, CurvatureIsTheDerivativeOfHeadingAlongArcLength) {
  for (Direction d : {Direction::kForward, Direction::kBackward}) {
    const double m = d == Direction::kForward ? 1.0 : -1.0;
    const PathSegment seg({d, {{0, 0, 0.0, 0.0}, {m * 10, m * 4, 0.8, 0.1}, {m * 14, m * 14, 1.6, 0.0}}}, "path[0]");
    for (double s = 1.0; s < seg.length_m() - 1.0; s += 1.7) {
      const double h = 1e-4;
      const double dheading = wrap_angle(seg.at(s + h).heading_rad - seg.at(s - h).heading_rad) / (2 * h);
      EXPECT_NEAR(seg.at(s).curvature_per_m, dheading, 1e-5) << "s=" << s;
      // Unit speed: points h apart in s are h apart in space.
      EXPECT_NEAR(norm(seg.at(s + h).point - seg.at(s).point), h, 1e-9);
    }
  }
}

TEST(PathSegment, ArcLengthOfAStraightLineAndOfACircle) {
  const PathSegment line({Direction::kForward, {{0, 0, 0.6435, 0}, {4, 3, 0.6435, 0}}}, "p");
  EXPECT_NEAR(line.length_m(), 5.0, 1e-9);
  const PathSegment c(circle(20.0, 9, Direction::kForward), "p");
  // An independent measure: a fine polyline over the spline.
  EXPECT_NEAR(c.length_m(), polyline_length(c, 0.0, c.length_m(), 20000), 1e-4);
  // The spline is close to the true circle it interpolates.
  EXPECT_NEAR(c.length_m(), 2 * kPi * 20.0, 0.01 * 2 * kPi * 20.0);
  for (double s = 0.0; s < c.length_m(); s += 3.0) EXPECT_NEAR(norm(c.at(s).point - Vec2{0, 20}), 20.0, 0.05);
}

TEST(PathSegment, ProjectionOntoALineInBothDirections) {
  const PathSegment fwd({Direction::kForward, {{0, 0, 0, 0}, {50, 0, 0, 0}}}, "p");
  Projection p = fwd.project_global({12.0, 1.5}, 0.1);
  EXPECT_NEAR(p.s_m, 12.0, 1e-9);
  EXPECT_NEAR(p.lateral_error_m, 1.5, 1e-12);  // left of the path, facing +x
  EXPECT_NEAR(p.heading_error_rad, 0.1, 1e-12);
  // The same line driven backward from x = 50 to x = 0, body facing +x: the
  // travel faces -x, so y > 0 is now on the right.
  const PathSegment bwd({Direction::kBackward, {{50, 0, 0, 0}, {0, 0, 0, 0}}}, "p");
  p = bwd.project_global({12.0, 1.5}, 0.1);
  EXPECT_NEAR(p.s_m, 38.0, 1e-9);
  EXPECT_NEAR(p.lateral_error_m, -1.5, 1e-12);
  EXPECT_NEAR(p.heading_error_rad, 0.1, 1e-12);
  // Past either end the projection continues on the end tangent.
  p = fwd.project_global({55.0, -0.5}, 0.0);
  EXPECT_NEAR(p.s_m, 55.0, 1e-9);
  EXPECT_NEAR(p.lateral_error_m, -0.5, 1e-12);
  p = fwd.project_global({-3.0, 0.2}, 0.0);
  EXPECT_NEAR(p.s_m, -3.0, 1e-9);
}

TEST(PathSegment, ProjectionOntoACircle) {
  const PathSegment c(circle(20.0, 9, Direction::kForward), "p");
  for (double a = -1.4; a < 4.5; a += 0.7) {
    for (double d : {-2.0, 0.0, 1.0}) {
      // Outside the counter-clockwise circle is on the right of travel.
      const Vec2 q = Vec2{0, 20} + (20.0 + d) * unit(a);
      const Projection p = c.project_global(q, a + kHalfPi);
      EXPECT_NEAR(p.lateral_error_m, -d, 0.05) << a;
      EXPECT_NEAR(p.heading_error_rad, 0.0, 0.01) << a;
    }
  }
}

TEST(PathSegment, ProjectionStaysOnItsPassOfAHairpin) {
  // Out along y = 0, a U-turn, and back along y = 4. A point driving out
  // along y = 2.1 is nearer the return leg than the outward one, yet its
  // projection must stay on the outward pass it started on.
  const PathSegment seg({Direction::kForward, {{0, 0, 0, 0}, {30, 0, 0, 0}, {32, 2, kHalfPi, 0.5}, {30, 4, kPi, 0}, {0, 4, kPi, 0}}}, "p");
  PathCursor cursor = seg.project_global({0.0, 0.0}, 0.0).cursor;
  double last_s = 0.0;
  for (double x = 0.0; x <= 25.0; x += 0.05) {
    const Projection p = seg.project_near({x, 2.1}, 0.0, cursor);
    cursor = p.cursor;
    EXPECT_NEAR(p.s_m, x, 1e-6);
    EXPECT_NEAR(p.lateral_error_m, 2.1, 1e-9);
    EXPECT_GE(p.s_m, last_s);
    last_s = p.s_m;
  }
}

TEST(PathSegment, AStartBesideARepeatedLoopBelongsToTheFirstPass) {
  // 1.25 laps: the start (0, 0) is passed again after one lap.
  const PathSegment c(circle(20.0, 11, Direction::kForward), "p");
  const double lap = 2 * kPi * 20.0;
  for (const Vec2 q : {Vec2{-2.0, -1.5}, Vec2{0.5, 1.0}, Vec2{3.0, -0.5}}) {
    const Projection p = c.project_global(q, 0.0);
    EXPECT_LT(p.s_m, 0.5 * lap) << q.x << "," << q.y;
  }
}

TEST(PathSegment, ArcLengthRoundTrip) {
  const PathSegment seg({Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, kHalfPi, 0}, {-19, -25, kHalfPi, 0}}}, "p");
  for (double s = 0.0; s <= seg.length_m(); s += 0.9) {
    const Projection p = seg.at(s);
    EXPECT_NEAR(p.s_m, s, 1e-9);
    EXPECT_NEAR(seg.project_global(p.point, p.heading_rad).s_m, s, 1e-6);
  }
}

TEST(Path, RefusesUnusableKnotsNamingThem) {
  EXPECT_EQ(field_of({}), "path");
  EXPECT_EQ(field_of({{Direction::kForward, {{0, 0, 0, 0}}}}), "path[0].knots");
  EXPECT_EQ(field_of({{Direction::kForward, {{0, 0, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}}}}), "path[0].knots[2]");
  EXPECT_EQ(field_of({{Direction::kForward, {{0, 0, 0, 0}, {1, 0, std::nan(""), 0}}}}), "path[0].knots[1]");
  EXPECT_EQ(field_of({{Direction::kForward, {{0, 0, 0, 0}, {5, 0, 0, 0}}},
                      {Direction::kBackward, {{5, 1, 0, 0}, {0, 1, 0, 0}}}}),
            "path[1].knots[0]");
  EXPECT_EQ(field_of({{Direction::kForward, {{0, 0, 0, 0}, {5, 0, 0, 0}}},
                      {Direction::kBackward, {{5, 0, 0, 0}, {0, 0, 0, 0}}}}),
            "accepted");
}

TEST(Path, RefusesKnotsThatDisagreeWithTheirDirection) {
  // Reversing with the body facing +x, the next knot must lie behind (-x).
  EXPECT_EQ(field_of({{Direction::kBackward, {{0, 0, 0, 0}, {20, 0, 0, 0}}}}), "path[0].knots[1]");
  EXPECT_EQ(field_of({{Direction::kBackward, {{0, 0, 0, 0}, {-20, 0, 0, 0}}}}), "accepted");
  EXPECT_EQ(field_of({{Direction::kForward, {{0, 0, 0, 0}, {-20, 0, 0, 0}}}}), "path[0].knots[1]");
  // A U-turn within one piece: both headings perpendicular to the chord.
  EXPECT_EQ(field_of({{Direction::kForward, {{0, 0, 0, 0}, {0, 6, kPi, 0}}}}), "path[0].knots[1]");
  // Curvature far too large for the spacing makes the piece loop.
  EXPECT_EQ(field_of({{Direction::kForward, {{0, 0, 0, 100}, {10, 0, 0, 0}, {30, 0, 0, 0}}}}), "path[0].knots[1]");
}

TEST(PathProgress, MovesAcrossACuspWithoutConfusion) {
  // Forward out to x = 10 and backward over the same line: at the cusp both
  // segments hold the point, and progress must take the new one from its start.
  const Path path({{Direction::kForward, {{0, 0, 0, 0}, {10, 0, 0, 0}}},
                   {Direction::kBackward, {{10, 0, 0, 0}, {0, 0, 0, 0}}}});
  PathProgress progress(path);
  progress.reset({0.0, 0.0}, 0.0);
  EXPECT_NEAR(progress.update({10.0, 0.0}, 0.0).s_m, 10.0, 1e-9);
  progress.advance({10.0, 0.0}, 0.0);
  EXPECT_EQ(progress.segment_index(), 1u);
  EXPECT_NEAR(progress.projection().s_m, 0.0, 1e-9);
  EXPECT_NEAR(progress.update({7.0, 0.3}, 0.0).s_m, 3.0, 1e-9);
  EXPECT_NEAR(progress.projection().lateral_error_m, -0.3, 1e-9);  // travel faces -x
}

TEST(Reversed, IsTheSameCurveDrivenTheOtherWay) {
  // An S with uneven knots and non-zero knot curvature, in both gears.
  for (Direction dir : {Direction::kForward, Direction::kBackward}) {
    const double m = dir == Direction::kForward ? 1.0 : -1.0;
    const SegmentSpec spec{dir, {{0, 0, 0, 0.02}, {m * 9, 2, 0.3, 0.01}, {m * 20, 1, -0.25, -0.03}, {m * 26, -1, 0, 0}}};
    const PathSegment a(spec, "a"), b(reversed(spec), "b");
    EXPECT_NE(a.direction(), b.direction());
    ASSERT_NEAR(a.length_m(), b.length_m(), 1e-9);
    const double L = a.length_m();
    for (double s = 0.0; s <= L; s += 0.41) {
      const Projection p = a.at(s), q = b.at(std::min(L - s, b.length_m()));  // L may round past b's end
      EXPECT_NEAR(p.point.x, q.point.x, 1e-7) << "s=" << s;
      EXPECT_NEAR(p.point.y, q.point.y, 1e-7) << "s=" << s;
      EXPECT_NEAR(wrap_angle(p.heading_rad - q.heading_rad), 0.0, 1e-7) << "s=" << s;
      EXPECT_NEAR(p.curvature_per_m, -q.curvature_per_m, 1e-6) << "s=" << s;
    }
  }
}

TEST(PathProgress, StartSegmentJumpsNearTheGivenArcLengthAndLegEndsShortenTheSegment) {
  // A straight out and the same line back (as the retry legs are built).
  const SegmentSpec out{Direction::kForward, {{0, 0, 0, 0}, {20, 0, 0, 0}}};
  const Path path({out, reversed(out)});
  PathProgress p(path);
  p.reset({5.0, 0.1}, 0.0);
  EXPECT_NEAR(p.projection().s_m, 5.0, 1e-9);
  // Onto the reversed line near its arc length 15 (x = 5): no jump.
  p.start_segment(1, {5.0, 0.1}, 0.0, 15.0);
  EXPECT_EQ(p.segment_index(), 1u);
  EXPECT_NEAR(p.projection().s_m, 15.0, 1e-9);
  EXPECT_NEAR(p.projection().lateral_error_m, -0.1, 1e-9);  // left of travel is now -y
  EXPECT_NEAR(p.remaining_m(), 5.0, 1e-9);
  p.set_leg_end(16.0);
  EXPECT_NEAR(p.remaining_m(), 1.0, 1e-9);
  p.start_segment(0, {5.0, 0.1}, 0.0, 5.0);  // clears the leg end
  EXPECT_NEAR(p.remaining_m(), 15.0, 1e-9);
  EXPECT_THROW(p.start_segment(2, {0.0, 0.0}, 0.0, 0.0), std::out_of_range);
}

TEST(Path, CoordinatesBeyondAnyLocalFrameAreRefusedForWhatTheyAre) {
  // At 1e154 m norm() overflowed and a straight line was refused as turning
  // back; Path now names the knot and the reason.
  EXPECT_EQ(field_of({{Direction::kForward, {{-1e154, 0, 0, 0}, {1e154, 0, 0, 0}}}}), "path[0].knots[0]");
  EXPECT_EQ(field_of({{Direction::kForward, {{0, 0, 0, 0}, {0, 2e12, kPi / 2, 0}}}}), "path[0].knots[1]");
  EXPECT_EQ(field_of({{Direction::kForward, {{1e12 - 10, -1e12, 0, 0}, {1e12, -1e12, 0, 0}}}}), "accepted");
}

TEST(PathSegment, AGlobalProjectionOntoAPieceOfThousandsOfKilometresFindsThePoint) {
  // The piece's sample count overflowed an int (undefined behaviour) beyond
  // about 500 000 km; capped, the samples are coarser and the Newton step
  // still lands on the foot of the perpendicular.
  const Path path({{Direction::kForward, {{0, 0, 0, 0}, {3e9, 0, 0, 0}}}});
  const Projection p = path.segment(0).project_global({1.2345e9, 1.5}, 0.0);
  EXPECT_NEAR(p.lateral_error_m, 1.5, 1e-6);
  EXPECT_NEAR(p.point.x, 1.2345e9, 1e-3);
}
