#pragma once
// The kinematic extended bicycle model with an off-axle hitch
// (algorithm.md section 1), its integrators and the poses of its points.

#include "hitchpilot/core/pose.hpp"
#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot {

/// State of the articulated vehicle. The tractor reference is the centre of
/// its rear axle; articulation phi = tractor heading - trailer heading.
struct VehicleState {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;       ///< th1, tractor heading.
  double articulation_rad = 0.0;  ///< phi = th1 - th2.

  Pose2 tractor() const { return {x_m, y_m, heading_rad}; }
  double trailer_heading() const { return heading_rad - articulation_rad; }
};

/// Time derivative of the state for signed rear-axle speed v and tractor
/// curvature kappa = tan(delta)/L1.
struct StateRate {
  double dx = 0.0, dy = 0.0, dheading = 0.0, darticulation = 0.0;
};

StateRate kinematic_rate(const VehicleGeometry& g, const VehicleState& s, double speed_mps,
                         double curvature_per_m);

/// d(phi)/dt alone: the quantity the predictive stage inverts.
double articulation_rate(const VehicleGeometry& g, double articulation_rad, double speed_mps,
                         double curvature_per_m);

/// One explicit Euler step (cheap; used where dt is short, e.g. the prediction).
VehicleState euler_step(const VehicleGeometry& g, const VehicleState& s, double speed_mps,
                        double curvature_per_m, double dt_s);

/// One classical Runge-Kutta step with speed and curvature held over dt.
VehicleState rk4_step(const VehicleGeometry& g, const VehicleState& s, double speed_mps,
                      double curvature_per_m, double dt_s);

/// Signed speed of the trailer axle centre along the trailer's body axis.
double trailer_axle_speed(const VehicleGeometry& g, double articulation_rad, double speed_mps,
                          double curvature_per_m);

/// Point poses. Every pose carries the heading of the body the point is on.
Pose2 hitch_pose(const VehicleGeometry& g, const VehicleState& s);   ///< heading th1
Pose2 trailer_axle_pose(const VehicleGeometry& g, const VehicleState& s);  ///< heading th2
Pose2 tractor_front_axle_pose(const VehicleGeometry& g, const VehicleState& s);
/// A point on the trailer axis at signed distance offset_m ahead of the axle
/// centre (negative: behind it, e.g. the trailer's rear for docking).
Pose2 trailer_point_pose(const VehicleGeometry& g, const VehicleState& s, double offset_m);

/// The state whose trailer axle centre and heading are `trailer` at articulation phi.
VehicleState state_from_trailer(const VehicleGeometry& g, const Pose2& trailer, double articulation_rad);

}  // namespace hitchpilot
