#pragma once
// Progress along a multi-segment path: the segment being driven and a
// projection of the control point that stays continuous between calls.

#include <cstddef>

#include "hitchpilot/path/path.hpp"

namespace hitchpilot {

class PathProgress {
 public:
  explicit PathProgress(const Path& path) : path_(&path) {}

  /// Starts on segment 0 from the closest point to `point`.
  void reset(Vec2 point, double body_heading_rad);
  /// Re-projects after the point moved (continuously) since the last call.
  const Projection& update(Vec2 point, double body_heading_rad);
  /// Moves on to the next segment, starting from its first knot.
  void advance(Vec2 point, double body_heading_rad);

  std::size_t segment_index() const { return segment_; }
  const PathSegment& segment() const { return path_->segment(segment_); }
  bool on_last_segment() const { return segment_ + 1 == path_->segment_count(); }
  const Projection& projection() const { return projection_; }
  double remaining_m() const { return segment().length_m() - projection_.s_m; }

 private:
  const Path* path_;
  std::size_t segment_ = 0;
  Projection projection_;
};

}  // namespace hitchpilot
