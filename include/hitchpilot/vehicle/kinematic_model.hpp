#pragma once
// The kinematic extended bicycle model with an off-axle hitch
// (algorithm.md section 1), its integrators and the poses of its points.

#include <cmath>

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

/// Cosines and sines of a state's angles: the tractor heading th1, the
/// articulation phi and the trailer heading th2 = th1 - phi. The predictive
/// loop needs each of them in several of the functions below at the same
/// state; computing them once there saves a sincos per use. The overloads
/// taking a BodyTrig give bit-for-bit the results of those that do not,
/// except for th2, which comes from the angle-difference identity (one
/// sincos fewer, equal up to rounding).
struct BodyTrig {
  double cos_heading = 1.0, sin_heading = 0.0;
  double cos_articulation = 1.0, sin_articulation = 0.0;
  double cos_trailer = 1.0, sin_trailer = 0.0;
};
inline BodyTrig body_trig(const VehicleState& s) {
  BodyTrig t;
  t.cos_heading = std::cos(s.heading_rad);
  t.sin_heading = std::sin(s.heading_rad);
  t.cos_articulation = std::cos(s.articulation_rad);
  t.sin_articulation = std::sin(s.articulation_rad);
  // cos(th1 - phi) and sin(th1 - phi).
  t.cos_trailer = t.cos_heading * t.cos_articulation + t.sin_heading * t.sin_articulation;
  t.sin_trailer = t.sin_heading * t.cos_articulation - t.cos_heading * t.sin_articulation;
  return t;
}

/// d(phi)/dt from cos(phi) and sin(phi).
inline double articulation_rate_trig(const VehicleGeometry& g, double cos_phi, double sin_phi, double v,
                                     double kappa) {
  const double L2 = g.trailer_wheelbase_m;
  return v * (kappa * (1.0 + (g.hitch_offset_m / L2) * cos_phi) - sin_phi / L2);
}

/// d(phi)/dt alone: the quantity the predictive stage inverts.
inline double articulation_rate(const VehicleGeometry& g, double articulation_rad, double speed_mps,
                                double curvature_per_m) {
  return articulation_rate_trig(g, std::cos(articulation_rad), std::sin(articulation_rad), speed_mps,
                                curvature_per_m);
}

inline StateRate kinematic_rate(const VehicleGeometry& g, const VehicleState& s, double speed_mps,
                                double curvature_per_m) {
  return {speed_mps * std::cos(s.heading_rad), speed_mps * std::sin(s.heading_rad),
          speed_mps * curvature_per_m, articulation_rate(g, s.articulation_rad, speed_mps, curvature_per_m)};
}

/// One explicit Euler step from s, whose angles' trig is t = body_trig(s).
inline VehicleState euler_step(const VehicleGeometry& g, const VehicleState& s, const BodyTrig& t,
                               double speed_mps, double curvature_per_m, double dt_s) {
  const double v = speed_mps;
  return {s.x_m + dt_s * (v * t.cos_heading), s.y_m + dt_s * (v * t.sin_heading),
          s.heading_rad + dt_s * (v * curvature_per_m),
          s.articulation_rad +
              dt_s * articulation_rate_trig(g, t.cos_articulation, t.sin_articulation, v, curvature_per_m)};
}

/// One explicit Euler step (cheap; used where dt is short, e.g. the prediction).
inline VehicleState euler_step(const VehicleGeometry& g, const VehicleState& s, double speed_mps,
                               double curvature_per_m, double dt_s) {
  const StateRate r = kinematic_rate(g, s, speed_mps, curvature_per_m);
  return {s.x_m + dt_s * r.dx, s.y_m + dt_s * r.dy, s.heading_rad + dt_s * r.dheading,
          s.articulation_rad + dt_s * r.darticulation};
}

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
/// The same from the state's trig, t = body_trig(s).
inline Pose2 trailer_point_pose(const VehicleGeometry& g, const VehicleState& s, const BodyTrig& t,
                                double offset_m) {
  const double along = offset_m - g.trailer_wheelbase_m;
  return {s.x_m - g.hitch_offset_m * t.cos_heading + along * t.cos_trailer,
          s.y_m - g.hitch_offset_m * t.sin_heading + along * t.sin_trailer, s.trailer_heading()};
}
inline Pose2 trailer_point_pose(const VehicleGeometry& g, const VehicleState& s, double offset_m) {
  // One sine and cosine per body, not three.
  const double th2 = s.trailer_heading();
  const double along = offset_m - g.trailer_wheelbase_m;
  return {s.x_m - g.hitch_offset_m * std::cos(s.heading_rad) + along * std::cos(th2),
          s.y_m - g.hitch_offset_m * std::sin(s.heading_rad) + along * std::sin(th2), th2};
}

/// The state whose trailer axle centre and heading are `trailer` at articulation phi.
VehicleState state_from_trailer(const VehicleGeometry& g, const Pose2& trailer, double articulation_rad);

}  // namespace hitchpilot
