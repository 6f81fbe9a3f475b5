#include "hitchpilot/path/path_progress.hpp"

namespace hitchpilot {

void PathProgress::reset(Vec2 point, double heading, std::size_t index) {
  const PathSegment& seg = path_->segment(index);
  segment_ = index;
  has_leg_end_ = false;
  projection_ = seg.project_global(point, heading);
}

const Projection& PathProgress::update(Vec2 point, double heading) {
  projection_ = segment().project_near(point, heading, projection_.cursor);
  return projection_;
}

void PathProgress::advance(Vec2 point, double heading) {
  if (on_last_segment()) return;
  ++segment_;
  has_leg_end_ = false;
  // The joining knot is where the vehicle stopped: search from the start of
  // the new segment rather than globally, so a segment that comes back past
  // the cusp cannot capture the projection.
  projection_ = segment().project_near(point, heading, PathCursor{0, 0.0, 0.0});
}

void PathProgress::start_segment(std::size_t index, Vec2 point, double heading, double near_s_m) {
  const PathSegment& seg = path_->segment(index);
  segment_ = index;
  has_leg_end_ = false;
  projection_ = seg.project_near(point, heading, seg.at(near_s_m).cursor);
}

}  // namespace hitchpilot
