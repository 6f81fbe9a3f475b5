// The articulation plan for paths beyond the controller's reach
// (lateral/articulation_plan.hpp): that it is a trajectory of the vehicle
// model, that it keeps its limits, that it leaves a reachable path alone, and
// what it does for the paper's controller closed loop.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "hitchpilot/lateral/anticipation.hpp"
#include "hitchpilot/lateral/articulation_plan.hpp"
#include "hitchpilot/path/path.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "hitchpilot/vehicle/kinematic_model.hpp"

namespace hitchpilot {
namespace {

constexpr double kHalfPi = 0.5 * kPi;

struct SampledSegment {
  std::vector<double> curvature;
  double step_m = 0.0;
};

SampledSegment sample(const PathSegment& seg, double step) {
  const auto n = static_cast<std::size_t>(std::ceil(seg.length_m() / step)) + 1;
  SampledSegment out;
  out.step_m = seg.length_m() / static_cast<double>(n - 1);
  for (std::size_t i = 0; i < n; ++i)
    out.curvature.push_back(seg.at(std::min(static_cast<double>(i) * out.step_m, seg.length_m())).curvature_per_m);
  return out;
}

double lookup(const std::vector<double>& t, double step, double s) {
  const double x = std::clamp(s / step, 0.0, static_cast<double>(t.size() - 1));
  const auto i = std::min(static_cast<std::size_t>(x), t.size() - 2);
  return t[i] + (x - static_cast<double>(i)) * (t[i + 1] - t[i]);
}

// A forward 90 deg turn within 6 m: beyond what full steering gives a
// 7 m trailer wheelbase, hitched 0.6 m behind the tractor's axle.
VehicleGeometry turn_vehicle() {
  VehicleGeometry g;
  g.tractor_wheelbase_m = 3.0;
  g.trailer_wheelbase_m = 7.0;
  g.hitch_offset_m = 0.6;
  g.max_steer_rad = 0.55;
  return g;
}
SegmentSpec forward_turn() {
  return {Direction::kForward, {{0, 0, 0, 0}, {15, 0, 0, 0}, {21, 6, kHalfPi, 0}, {21, 30, kHalfPi, 0}}};
}

TEST(ArticulationPlan, IsATrajectoryOfTheVehicleModel) {
  // Independent of the plan's Frenet transcription: drive the Cartesian model
  // (RK4) open loop with the plan's tractor curvature, held over each plan
  // interval as the plan holds it and looked up at the trailer axle's own
  // projection on the path, and compare the axle's lateral error with the
  // plan's offset. Forward, where an open-loop drive does not diverge.
  const VehicleGeometry g = turn_vehicle();
  const PathSegment seg(forward_turn(), "turn");
  const SampledSegment path = sample(seg, 0.05);
  ArticulationPlanSettings s;
  s.gear = 1.0;
  s.limit_rad = 0.9;
  const ArticulationPlan plan = plan_articulation(g, path.curvature, path.step_m, 0.1, s);
  ASSERT_TRUE(plan.solved);
  double planned_worst = 0.0;
  for (double e : plan.offset_m) planned_worst = std::max(planned_worst, std::abs(e));
  EXPECT_GT(planned_worst, 0.05) << "the turn should be beyond reach, so the plan leaves the path";

  VehicleState x = state_from_trailer(g, {0.0, 0.0, 0.0}, 0.0);
  PathCursor cursor{0, 0.0, 0.0};
  double worst_gap = 0.0;
  const double dt = 0.002, v = 1.0;
  for (int k = 0; k < 200000; ++k) {
    const Pose2 axle = trailer_axle_pose(g, x);
    const Projection p = seg.project_near(axle.position(), axle.heading_rad, cursor);
    cursor = p.cursor;
    if (p.s_m > seg.length_m() - 0.5) break;
    worst_gap = std::max(worst_gap, std::abs(p.lateral_error_m - lookup(plan.offset_m, plan.step_m, p.s_m)));
    const auto i = std::min(static_cast<std::size_t>(p.s_m / plan.step_m), plan.tractor_curvature_per_m.size() - 1);
    x = rk4_step(g, x, v, plan.tractor_curvature_per_m[i], dt);
  }
  // The plan's second-order 0.1 m steps against the continuous model
  // (measured: 1.9 mm, for 155 mm planned; 0.9 mm with 5 cm steps).
  EXPECT_LT(worst_gap, 0.05 * planned_worst);
  EXPECT_LT(worst_gap, 0.005);
}

TEST(ArticulationPlan, KeepsItsLimitsAndStart) {
  const VehicleGeometry g = turn_vehicle();
  const SampledSegment path = sample(PathSegment(forward_turn(), "turn"), 0.05);
  ArticulationPlanSettings s;
  s.gear = 1.0;
  s.limit_rad = 0.5;
  s.steer_fraction = 0.8;
  s.start_articulation_rad = 0.05;
  const ArticulationPlan plan = plan_articulation(g, path.curvature, path.step_m, 0.2, s);
  ASSERT_TRUE(plan.solved);
  const double kmax = 0.8 * g.max_curvature_per_m();
  for (std::size_t i = 0; i < plan.articulation_rad.size(); ++i) {
    EXPECT_LE(std::abs(plan.articulation_rad[i]), 0.5 + 1e-7) << i;
    EXPECT_LE(std::abs(plan.tractor_curvature_per_m[i]), kmax + 1e-7) << i;
  }
  EXPECT_NEAR(plan.offset_m.front(), 0.0, 1e-9);
  EXPECT_NEAR(plan.heading_offset_rad.front(), 0.0, 1e-9);
  EXPECT_NEAR(plan.articulation_rad.front(), 0.05, 1e-9);
}

TEST(ArticulationPlan, StaysOnAPathWithinReach) {
  // A gentle reversing S-bend the paper's rig holds: the best plan is the path.
  VehicleGeometry g;
  const PathSegment seg({Direction::kBackward, {{0, 0, 0, 0}, {-20, 1.5, 0.1, 0}, {-40, 0, 0, 0}}}, "s");
  const SampledSegment path = sample(seg, 0.05);
  ArticulationPlanSettings s;
  s.gear = -1.0;
  const ArticulationPlan plan = plan_articulation(g, path.curvature, path.step_m, 0.2, s);
  ASSERT_TRUE(plan.solved);
  double worst = 0.0;
  for (double e : plan.offset_m) worst = std::max(worst, std::abs(e));
  EXPECT_LT(worst, 2e-3);
  // And the anticipation does not plan there at all.
  const AnticipatedCurvature a(g, seg, 0.8, 1.0, true, true);
  EXPECT_FALSE(a.planned());
}

TEST(ArticulationPlan, RefusesTooFewSamples) {
  const ArticulationPlan plan = plan_articulation(VehicleGeometry{}, {0.0}, 0.1, 0.2, {});
  EXPECT_FALSE(plan.solved);
  EXPECT_TRUE(plan.offset_m.empty());
}

Scenario docking() {
  // The paper's docking path (scenarios/docking.json), beyond the reach of
  // its rig at the controller's articulation limit.
  Scenario sc;
  sc.name = "docking";
  sc.vehicle.tractor_wheelbase_m = 2.93;
  sc.vehicle.trailer_wheelbase_m = 6.3;
  sc.vehicle.hitch_offset_m = 0.14;
  sc.vehicle.max_steer_rad = 0.6;
  sc.vehicle.max_steer_rate_radps = 0.698;
  sc.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, kHalfPi, 0}, {-19, -25, kHalfPi, 0}}}};
  sc.duration_s = 150.0;
  return sc;
}

TEST(ArticulationPlan, ThePaperControllerDocksCloserWithIt) {
  // Closed loop on the paper's docking path. Measured: 16 against 77 mm rms,
  // 43 against 249 mm at worst.
  const Scenario sc = docking();
  Scenario unplanned = sc;
  unplanned.predictive.plan_beyond_reach = false;
  const RunSummary a = run_scenario(sc).summary, b = run_scenario(unplanned).summary;
  ASSERT_TRUE(a.reached_end);
  ASSERT_TRUE(b.reached_end);
  EXPECT_EQ(a.corrections, 0);
  EXPECT_LT(a.lateral_error.rms, 0.4 * b.lateral_error.rms);
  EXPECT_LT(a.lateral_error.max_abs, 0.08);
  EXPECT_GT(b.lateral_error.max_abs, 0.15);
}

TEST(ArticulationPlan, IsDeterministic) {
  const Scenario sc = docking();
  const RunResult a = run_scenario(sc), b = run_scenario(sc);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    ASSERT_EQ(a.trace[i].state.x_m, b.trace[i].state.x_m) << i;
    ASSERT_EQ(a.trace[i].steer_command_rad, b.trace[i].steer_command_rad) << i;
  }
}

}  // namespace
}  // namespace hitchpilot
