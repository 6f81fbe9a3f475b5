// Prints docs/plants.md's open-loop tables: the dynamic and the MuJoCo plant
// driven with the same commands as the kinematic plant, the largest gap of
// each over the run. Run: scripts/plant_gaps.sh.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include "hitchpilot/plant/dynamic_plant.hpp"
#include "hitchpilot/plant/plant.hpp"
#include "hitchpilot/plant/mujoco_plant.hpp"

using namespace hitchpilot;

namespace {

struct Case {
  std::string label;
  VehicleGeometry geometry;
  DynamicPlantSettings settings;
  double speed_mps;
  double duration_s;
  std::function<double(double)> steer_rad;  ///< Of time since the start.
  double reverse_after_s = 0.0;             ///< > 0: the speed command turns to -speed_mps then (a cusp).
};

struct Gap {
  double tractor_m = 0, trailer_m = 0, articulation_rad = 0, max_slip_rad = 0;
};

double distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

// The same 20 ms commands to the kinematic plant and to `other`, both started
// at the origin at the case's speed.
template <class P>
Gap open_loop_gap(const Case& c, P& other) {
  KinematicPlant kin(c.geometry, {});
  kin.reset({}, 0.0, c.speed_mps);
  other.reset({}, 0.0, c.speed_mps);
  Gap gap;
  const double dt = 0.02;
  for (int k = 0; k * dt < c.duration_s; ++k) {
    const bool reversed = c.reverse_after_s > 0.0 && k * dt >= c.reverse_after_s;
    const PlantCommand cmd{c.steer_rad(k * dt), reversed ? -c.speed_mps : c.speed_mps};
    kin.advance(cmd, dt);
    other.advance(cmd, dt);
    const VehicleState a = kin.state(), b = other.state();
    gap.tractor_m = std::max(gap.tractor_m, distance(a.tractor(), b.tractor()));
    gap.trailer_m = std::max(gap.trailer_m, distance(trailer_axle_pose(c.geometry, a), trailer_axle_pose(c.geometry, b)));
    gap.articulation_rad = std::max(gap.articulation_rad, std::abs(a.articulation_rad - b.articulation_rad));
    // The plant reports its last substep's slip: sampled once per command.
    if constexpr (std::is_same_v<P, DynamicPlant>) gap.max_slip_rad = std::max(gap.max_slip_rad, other.max_slip_angle_rad());
  }
  return gap;
}

double straight(double) { return 0.0; }
double sinusoid(double t) { return 0.15 * std::sin(2.0 * kPi * t / 12.0); }
double small_sine(double t) { return 0.05 * std::sin(t); }
// A 0.25 rad step after 9 m of straight, so the same 54 m path at any speed.
std::function<double(double)> step_after_9m(double speed_mps) {
  return [speed_mps](double t) { return t * speed_mps < 9.0 ? 0.0 : 0.25; };
}

VehicleGeometry semi_geometry() {
  VehicleGeometry g;
  g.tractor_wheelbase_m = 3.8, g.trailer_wheelbase_m = 8.2, g.hitch_offset_m = -0.3;
  return g;
}

std::vector<Case> cases(double step_s) {
  const VehicleGeometry pickup;
  DynamicPlantSettings d;
  d.step_s = step_s;
  DynamicPlantSettings empty = d;
  empty.payload_mass_kg = 0.0;
  DynamicPlantSettings semi = d;
  semi.preset = "semi-trailer";
  return {
      {"pickup, 1 m/s, delta = 0.15 sin(2 pi t / 12 s), 40 s", pickup, d, 1.0, 40.0, sinusoid},
      {"same, 20 s", pickup, d, 1.0, 20.0, sinusoid},
      {"same, empty trailer, 40 s", pickup, empty, 1.0, 40.0, sinusoid},
      {"pickup, -1 m/s, delta = 0.05 sin t, 6 s", pickup, d, -1.0, 6.0, small_sine},
      {"semi-trailer tridem (L1 3.8, L2 8.2, M -0.3), 1 m/s, the sinusoid, 40 s", semi_geometry(), semi, 1.0, 40.0,
       sinusoid},
      {"pickup, 9 m/s, delta = 0.25 after 9 m, 6 s (54 m)", pickup, d, 9.0, 6.0, step_after_9m(9.0)},
      {"pickup, 5 m/s, same path", pickup, d, 5.0, 54.0 / 5.0, step_after_9m(5.0)},
      {"pickup, 1 m/s, same path", pickup, d, 1.0, 54.0, step_after_9m(1.0)},
      {"pickup, 1 m/s straight ahead, 40 s", pickup, d, 1.0, 40.0, straight},
      // The speed ramps down through zero at the plants' max_accel: the
      // gap there is how far the plant overshoots the kinematic turning point.
      {"pickup, straight, 1 m/s then -1 m/s from 8 s (a cusp), 14 s", pickup, d, 1.0, 14.0, straight, 8.0},
  };
}

}  // namespace

int main() {
  std::printf("### Dynamic plant (1 ms RK4 step, its default)\n\n");
  // Max slip: the largest |slip angle| over the axles, sampled at the end of each command.
  std::printf("| case | tractor gap | trailer-axle gap | articulation gap | max slip |\n|---|---|---|---|---|\n");
  for (const Case& c : cases(DynamicPlantSettings{}.step_s)) {
    DynamicPlant p(c.geometry, c.settings);
    const Gap g = open_loop_gap(c, p);
    std::printf("| %s | %.3f m | %.3f m | %.3f rad | %.3f rad |\n", c.label.c_str(), g.tractor_m, g.trailer_m,
                g.articulation_rad, g.max_slip_rad);
  }
  std::printf("\n### MuJoCo plant (2 ms step, what a scenario gets by default)\n\n");
  std::printf("| case | tractor gap | trailer-axle gap | articulation gap |\n|---|---|---|---|\n");
  for (const Case& c : cases(0.002)) {
    MujocoPlant p(c.geometry, c.settings);
    const Gap g = open_loop_gap(c, p);
    std::printf("| %s | %.3f m | %.3f m | %.3f rad |\n", c.label.c_str(), g.tractor_m, g.trailer_m, g.articulation_rad);
  }
  return 0;
}
