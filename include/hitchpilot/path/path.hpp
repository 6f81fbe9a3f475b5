#pragma once
// Paths: segments of quintic Hermite splines through knots, each driven in one
// gear, with arc length and a continuous projection of points onto them.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "hitchpilot/core/pose.hpp"
#include "hitchpilot/path/quintic_hermite.hpp"

namespace hitchpilot {

/// A knot: the control point's position, the trailer's body heading there
/// (the same convention in both gears) and the curvature d(heading)/ds, with
/// s increasing in the direction of travel.
struct Knot {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;
  double curvature_per_m = 0.0;
  bool operator==(const Knot&) const = default;
};

struct SegmentSpec {
  Direction direction = Direction::kForward;
  std::vector<Knot> knots;
  bool operator==(const SegmentSpec&) const = default;
};

/// The same curve driven the other way, in the other gear: knots in reverse
/// order, each curvature negated (s runs the other way; the body headings do
/// not change). The quintic Hermite pieces built from it are the original
/// ones with u -> 1 - u, so the geometry is identical, not refitted.
SegmentSpec reversed(const SegmentSpec& spec);

/// Raised when a path cannot be built; field() names the offending item in
/// the scenario's terms, e.g. "path[1].knots[3]".
class PathError : public std::invalid_argument {
 public:
  PathError(std::string field, const std::string& what)
      : std::invalid_argument(field + ": " + what), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

/// Where on a segment a projection lies: a piece and its parameter, or a
/// signed distance along the straight extension beyond either end.
struct PathCursor {
  std::size_t piece = 0;
  double u = 0.0;
  double beyond_m = 0.0;  ///< < 0 before the start, > 0 past the end, else 0.
};

/// The path as seen from a point projected onto it.
struct Projection {
  double s_m = 0.0;               ///< Arc length along the segment, in travel direction.
  Vec2 point;                     ///< The closest point on the path (or its extension).
  double heading_rad = 0.0;       ///< Path body heading there.
  double curvature_per_m = 0.0;   ///< d(heading)/ds, s in travel direction.
  double lateral_error_m = 0.0;   ///< > 0 when the point is left of the path, facing travel.
  double heading_error_rad = 0.0; ///< body heading - path heading, wrapped.
  PathCursor cursor;
};

/// One segment of a path, driven in a single gear.
///
/// The spline is parametrised in the direction of travel: in reverse its
/// tangent points opposite to the body heading. Between knots i and i+1 the
/// end derivatives are P' = m t and P'' = m^2 kappa n (t the unit travel
/// tangent, n its left normal, m the chord), so each knot is passed with the
/// requested heading and curvature and with no tangential acceleration.
class PathSegment {
 public:
  /// Throws PathError naming `field` (e.g. "path[0]") when the knots are unusable.
  PathSegment(const SegmentSpec& spec, const std::string& field);

  Direction direction() const { return direction_; }
  /// The direction and knots this segment was built from.
  SegmentSpec spec() const { return {direction_, knots_}; }
  double length_m() const { return piece_start_s_.back(); }
  std::size_t piece_count() const { return pieces_.size(); }
  const std::vector<Knot>& knots() const { return knots_; }

  /// Position, heading and curvature at arc length s; outside [0, length]
  /// the segment continues as a straight line along its end tangent.
  Projection at(double s_m) const;
  /// Arc length of a cursor.
  double arc_length(const PathCursor& c) const;

  /// Projection of `point` near the cursor `hint` (local Newton search that
  /// walks across pieces): continuous in time for a point that moves a little
  /// between calls, so it never jumps to another part of a path that comes
  /// back near itself. body_heading_rad gives the heading error.
  Projection project_near(Vec2 point, double body_heading_rad, const PathCursor& hint) const;
  /// Projection onto the closest part of the whole segment (initialisation).
  Projection project_global(Vec2 point, double body_heading_rad) const;

 private:
  Projection make_projection(const PathCursor& c, Vec2 point, double body_heading_rad) const;
  double piece_arc_length(std::size_t piece, double u) const;
  double travel_sign() const { return sign_of(direction_); }

  Direction direction_;
  std::vector<Knot> knots_;
  std::vector<QuinticHermite> pieces_;
  std::vector<double> piece_start_s_;  ///< size pieces+1, last = segment length.
  /// Per piece, at u = k / kTable, k = 0..kTable: arc length (Gauss-Legendre
  /// on each interval), parametric speed |dP/du| and its derivative. Between
  /// two nodes the arc length is the quintic Hermite through both (error of
  /// order h^6 times the sixth derivative of s(u), h = 1/kTable: far below a
  /// micrometre on the pieces the constructor accepts), which costs a
  /// fraction of a quadrature per query.
  static constexpr int kTable = 16;
  std::vector<double> s_table_;
  std::vector<double> speed_table_, speed_rate_table_;
};

/// The longest path the controllers take (in all, its segments summed):
/// the paper's controller tabulates each segment every 1 to 10 cm, so its
/// memory and build time grow with the length (a 1000 km path took 6 GB and
/// a minute). The scenario reader refuses longer paths too.
inline constexpr double kMaxControllerPathLengthM = 10000.0;

/// The largest |x| or |y| of a knot that Path takes (PathError beyond it):
/// squared in the projection's arithmetic, coordinates far beyond any local
/// frame would overflow.
inline constexpr double kMaxPathCoordinateM = 1e12;

/// A whole path: segments driven in order; a change of direction between two
/// segments is a cusp where the vehicle stops and changes gear.
class Path {
 public:
  /// Throws PathError (field "path", "path[i]" or "path[i].knots[j]").
  explicit Path(const std::vector<SegmentSpec>& specs);

  std::size_t segment_count() const { return segments_.size(); }
  const PathSegment& segment(std::size_t i) const { return segments_.at(i); }
  /// Sum of the segments' lengths from segment `from` (0: the whole path) to the end.
  double total_length_m(std::size_t from = 0) const;

 private:
  std::vector<PathSegment> segments_;
};

}  // namespace hitchpilot
