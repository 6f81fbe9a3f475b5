#pragma once
// Progress along a multi-segment path: the segment being driven and a
// projection of the control point that stays continuous between calls.

#include <cstddef>

#include "hitchpilot/path/path.hpp"

namespace hitchpilot {

class PathProgress {
 public:
  explicit PathProgress(const Path& path) : path_(&path) {}

  /// Starts on segment `index` (0: the first) from its closest point to
  /// `point`. Throws std::out_of_range for an index past the path.
  void reset(Vec2 point, double body_heading_rad, std::size_t index = 0);
  /// Re-projects after the point moved (continuously) since the last call.
  const Projection& update(Vec2 point, double body_heading_rad);
  /// Moves on to the next segment, starting from its first knot.
  void advance(Vec2 point, double body_heading_rad);
  /// Jumps to segment `index` (any, forward or back), projecting near arc
  /// length `near_s_m` on it; clears the leg end. Throws std::out_of_range
  /// for an index past the path.
  void start_segment(std::size_t index, Vec2 point, double body_heading_rad, double near_s_m);
  /// Makes the current segment end at arc length `end_s_m` for remaining_m()
  /// (a leg that stops part way along); cleared by advance(), reset() and
  /// start_segment().
  void set_leg_end(double end_s_m) { leg_end_m_ = end_s_m; has_leg_end_ = true; }

  std::size_t segment_index() const { return segment_; }
  const PathSegment& segment() const { return path_->segment(segment_); }
  bool on_last_segment() const { return segment_ + 1 == path_->segment_count(); }
  const Projection& projection() const { return projection_; }
  /// Distance to the end of the segment (or of the leg, see set_leg_end).
  double remaining_m() const { return (has_leg_end_ ? leg_end_m_ : segment().length_m()) - projection_.s_m; }
  const Path& path() const { return *path_; }

 private:
  const Path* path_;
  std::size_t segment_ = 0;
  Projection projection_;
  double leg_end_m_ = 0.0;
  bool has_leg_end_ = false;
};

}  // namespace hitchpilot
