#include "hitchpilot/scenario/scenario.hpp"

namespace hitchpilot {

VehicleState initial_state(const Scenario& sc) {
  if (sc.start.reference == StartSpec::Reference::kTrailer)
    return state_from_trailer(sc.vehicle, sc.start.pose, sc.start.articulation_rad);
  return {sc.start.pose.x_m, sc.start.pose.y_m, sc.start.pose.heading_rad, sc.start.articulation_rad};
}

}  // namespace hitchpilot
