#include "hitchpilot/path/path_progress.hpp"

namespace hitchpilot {

void PathProgress::reset(Vec2 point, double heading) {
  segment_ = 0;
  projection_ = segment().project_global(point, heading);
}

const Projection& PathProgress::update(Vec2 point, double heading) {
  projection_ = segment().project_near(point, heading, projection_.cursor);
  return projection_;
}

void PathProgress::advance(Vec2 point, double heading) {
  if (on_last_segment()) return;
  ++segment_;
  // The joining knot is where the vehicle stopped: search from the start of
  // the new segment rather than globally, so a segment that comes back past
  // the cusp cannot capture the projection.
  projection_ = segment().project_near(point, heading, PathCursor{0, 0.0, 0.0});
}

}  // namespace hitchpilot
