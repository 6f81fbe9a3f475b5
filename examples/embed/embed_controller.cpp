// Embedding the hitchpilot controller in a vehicle loop.
//
// A vehicle stack owns its own localisation and actuators; hitchpilot only
// turns a measurement (pose of the tractor's rear axle, articulation, speed,
// steering angle) into a command (road-wheel angle, signed speed, a status).
// Here the "vehicle" is the kinematic plant, standing in for your CAN bus.
//
// Units: metres, radians, seconds; world frame x east, y north, angles
// counter-clockwise from +x. The speed is signed: < 0 when reversing.

#include <cmath>
#include <cstdio>

#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/path/feasibility.hpp"
#include "hitchpilot/plant/plant.hpp"

using namespace hitchpilot;

int main() {
  // 1. The vehicle, as measured on the yard truck (paper's geometry).
  VehicleGeometry geometry;
  geometry.tractor_wheelbase_m = 2.93;
  geometry.trailer_wheelbase_m = 6.30;
  geometry.hitch_offset_m = 0.14;  // ball hitch 14 cm behind the rear axle
  geometry.max_steer_rad = 0.6;
  geometry.max_steer_rate_radps = 0.698;
  if (const std::string why = geometry.validate(); !why.empty()) {
    std::fprintf(stderr, "bad geometry: %s\n", why.c_str());
    return 2;
  }

  // 2. The path of the trailer axle: reverse 12 m, turn 90 deg, reverse into the dock.
  //    Knots: x, y, trailer heading, curvature. Building it validates the knots.
  const double dock_x_m = -19.0, dock_y_m = -25.0;
  const Path path({{Direction::kBackward,
                    {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, 0.5 * kPi, 0}, {dock_x_m, dock_y_m, 0.5 * kPi, 0}}}});
  //    The controller follows any path it is given; whether this vehicle can
  //    hold it (curvature, the articulation at a cusp) is checked here.
  if (const FeasibilityReport report = check_feasibility(path, geometry); report.has_errors()) {
    std::fprintf(stderr, "path refused: %s\n", report.first_error()->message.c_str());
    return 2;
  }

  // 3. The controller. Everything not set is derived from the geometry.
  PredictiveParams params;
  params.tracking.speed.cruise_mps = 1.0;
  PredictiveTrailerController controller(geometry, path, params);

  // Stand-in for the real vehicle.
  KinematicPlant vehicle(geometry, {});
  vehicle.reset(state_from_trailer(geometry, {0.0, 0.0, 0.0}, 0.0), 0.0, 0.0);

  const double period_s = 0.02;  // 50 Hz control loop
  Measurement m{0.0, vehicle.state(), vehicle.speed_mps(), vehicle.steer_rad()};
  controller.reset(m);

  for (int k = 0; k < 15000; ++k) {
    m = {k * period_s, vehicle.state(), vehicle.speed_mps(), vehicle.steer_rad()};
    const Command cmd = controller.step(m);  // never throws, never NaN, no allocation

    switch (cmd.status) {
      case ControlStatus::kOk:
        break;
      case ControlStatus::kFinished: {
        // Stopped at the end and judged; with the retries spent it may still
        // be outside end_tolerance, which the command says.
        const Pose2 axle = trailer_axle_pose(geometry, m.state);
        if (!cmd.end_within_tolerance) {
          std::fprintf(stderr, "stopped %.3f m from the dock: not judged within the tolerance\n", cmd.end_miss_m);
          return 1;
        }
        std::printf("docked after %.1f s, %.3f m from the dock point: trailer axle at (%.3f, %.3f), heading %.4f rad\n",
                    m.time_s, cmd.end_miss_m, axle.x_m, axle.y_m, axle.heading_rad);
        return 0;
      }
      case ControlStatus::kInvalidMeasurement:
      case ControlStatus::kLostPath:
      case ControlStatus::kArticulationUnsafe:
      case ControlStatus::kNumericalFailure:
      case ControlStatus::kNotReset:
        // The command is already a safe stop (speed 0, steering held). It does
        // not last: the next valid measurement would drive on, so the stack
        // applies it and holds the vehicle for the operator.
        vehicle.advance({cmd.steer_rad, cmd.speed_mps}, period_s);
        std::fprintf(stderr, "controller stopped the vehicle: %s\n", to_string(cmd.status));
        return 1;
    }
    if (k % 500 == 0)
      std::printf("t=%6.1f s  mode=%-10s steer=%+.3f rad  speed=%+.2f m/s  phi=%+.3f rad\n", m.time_s,
                  to_string(cmd.mode), cmd.steer_rad, cmd.speed_mps, m.state.articulation_rad);
    vehicle.advance({cmd.steer_rad, cmd.speed_mps}, period_s);  // your actuators here
  }
  std::fprintf(stderr, "did not reach the dock in time\n");
  return 1;
}
