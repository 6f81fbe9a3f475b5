#include "hitchpilot/vehicle/kinematic_model.hpp"

#include <cmath>

namespace hitchpilot {

// articulation_rate(), kinematic_rate() and euler_step() are inline in the header.

namespace {
VehicleState advance(const VehicleState& s, const StateRate& r, double h) {
  return {s.x_m + h * r.dx, s.y_m + h * r.dy, s.heading_rad + h * r.dheading,
          s.articulation_rad + h * r.darticulation};
}
}  // namespace

VehicleState rk4_step(const VehicleGeometry& g, const VehicleState& s, double v, double kappa,
                      double dt) {
  const StateRate k1 = kinematic_rate(g, s, v, kappa);
  const StateRate k2 = kinematic_rate(g, advance(s, k1, 0.5 * dt), v, kappa);
  const StateRate k3 = kinematic_rate(g, advance(s, k2, 0.5 * dt), v, kappa);
  const StateRate k4 = kinematic_rate(g, advance(s, k3, dt), v, kappa);
  const double w = dt / 6.0;
  return {s.x_m + w * (k1.dx + 2 * k2.dx + 2 * k3.dx + k4.dx),
          s.y_m + w * (k1.dy + 2 * k2.dy + 2 * k3.dy + k4.dy),
          s.heading_rad + w * (k1.dheading + 2 * k2.dheading + 2 * k3.dheading + k4.dheading),
          s.articulation_rad +
              w * (k1.darticulation + 2 * k2.darticulation + 2 * k3.darticulation + k4.darticulation)};
}

double trailer_axle_speed(const VehicleGeometry& g, double phi, double v, double kappa) {
  return v * (std::cos(phi) + g.hitch_offset_m * kappa * std::sin(phi));
}

Pose2 hitch_pose(const VehicleGeometry& g, const VehicleState& s) {
  return {s.x_m - g.hitch_offset_m * std::cos(s.heading_rad),
          s.y_m - g.hitch_offset_m * std::sin(s.heading_rad), s.heading_rad};
}

Pose2 trailer_axle_pose(const VehicleGeometry& g, const VehicleState& s) {
  const Pose2 h = hitch_pose(g, s);
  const double th2 = s.trailer_heading();
  return {h.x_m - g.trailer_wheelbase_m * std::cos(th2), h.y_m - g.trailer_wheelbase_m * std::sin(th2),
          th2};
}

Pose2 tractor_front_axle_pose(const VehicleGeometry& g, const VehicleState& s) {
  return {s.x_m + g.tractor_wheelbase_m * std::cos(s.heading_rad),
          s.y_m + g.tractor_wheelbase_m * std::sin(s.heading_rad), s.heading_rad};
}

VehicleState state_from_trailer(const VehicleGeometry& g, const Pose2& trailer, double phi) {
  const double th1 = trailer.heading_rad + phi;
  const double hx = trailer.x_m + g.trailer_wheelbase_m * std::cos(trailer.heading_rad);
  const double hy = trailer.y_m + g.trailer_wheelbase_m * std::sin(trailer.heading_rad);
  return {hx + g.hitch_offset_m * std::cos(th1), hy + g.hitch_offset_m * std::sin(th1), th1, phi};
}

}  // namespace hitchpilot
