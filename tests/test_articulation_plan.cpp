// The articulation plan for paths beyond the controller's reach
// (lateral/articulation_plan.hpp): that it is a trajectory of the vehicle
// model, that it keeps its limits, that it leaves a reachable path alone, and
// what it does for the paper's controller closed loop.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/io/scenario_json.hpp"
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

double max_abs(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

ArticulationPlan plan_segment(const VehicleGeometry& g, const PathSegment& seg, double gear, double limit_rad,
                              double plan_step_m) {
  const SampledSegment path = sample(seg, 0.05);
  ArticulationPlanSettings s;
  s.gear = gear;
  s.limit_rad = limit_rad;
  return plan_articulation(g, path.curvature, path.step_m, plan_step_m, s);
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
  const ArticulationPlan plan = plan_segment(g, seg, 1.0, 0.9, 0.1);
  ASSERT_TRUE(plan.solved);
  const double planned_worst = max_abs(plan.offset_m);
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
  std::printf("forward replay: planned offsets up to %.1f mm, model within %.2f mm of them\n",
              1000.0 * planned_worst, 1000.0 * worst_gap);
  // The plan's second-order 0.1 m steps against the continuous model.
  EXPECT_LT(worst_gap, 0.05 * planned_worst);
  EXPECT_LT(worst_gap, 0.005);
}

TEST(ArticulationPlan, ReversingPlanIsATrajectoryOfTheVehicleModel) {
  // The gear = -1 model against the Cartesian one. Reversing open loop
  // diverges, so drive the plan backwards in time: start from its end state
  // and go forward with the same tractor curvatures; the kinematic model
  // retraces a path when the speed changes sign, and forward it is stable.
  VehicleGeometry g;
  g.tractor_wheelbase_m = 2.93;
  g.trailer_wheelbase_m = 6.3;
  g.hitch_offset_m = 0.14;
  g.max_steer_rad = 0.6;
  const PathSegment seg({Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, kHalfPi, 0}, {-19, -25, kHalfPi, 0}}},
                        "docking");
  const ArticulationPlan plan = plan_segment(g, seg, -1.0, 0.8, 0.05);
  ASSERT_TRUE(plan.solved);
  const double planned_worst = max_abs(plan.offset_m);
  EXPECT_GT(planned_worst, 0.02) << "the docking turn should be beyond reach at 0.8 rad";

  const std::size_t last = plan.offset_m.size() - 1;
  const Projection end = seg.at(static_cast<double>(last) * plan.step_m);
  const double travel = end.heading_rad + kPi;  // reversing: travel = body + pi
  const Vec2 axle = end.point + plan.offset_m[last] * Vec2{-std::sin(travel), std::cos(travel)};
  const double body = end.heading_rad + plan.heading_offset_rad[last];
  VehicleState x = state_from_trailer(g, {axle.x, axle.y, body}, plan.articulation_rad[last]);
  PathCursor cursor = end.cursor;
  double worst_gap = 0.0;
  for (int k = 0; k < 200000; ++k) {
    const Pose2 a = trailer_axle_pose(g, x);
    const Projection p = seg.project_near(a.position(), a.heading_rad, cursor);
    cursor = p.cursor;
    if (p.s_m < 0.5) break;
    worst_gap = std::max(worst_gap, std::abs(p.lateral_error_m - lookup(plan.offset_m, plan.step_m, p.s_m)));
    const auto i = std::min(static_cast<std::size_t>(p.s_m / plan.step_m), last - 1);
    x = rk4_step(g, x, 1.0, plan.tractor_curvature_per_m[i], 0.002);
  }
  std::printf("reversing replay: planned offsets up to %.1f mm, model within %.2f mm of them\n",
              1000.0 * planned_worst, 1000.0 * worst_gap);
  // Second order in the plan's step: 11.6, 4.0 and 1.6 mm at 20, 10 and 5 cm.
  EXPECT_LT(worst_gap, 0.1 * planned_worst);
  EXPECT_LT(worst_gap, 0.003);
}

TEST(ArticulationPlan, KeepsItsLimitsAndStart) {
  const VehicleGeometry g = turn_vehicle();
  const SampledSegment path = sample(PathSegment(forward_turn(), "turn"), 0.05);
  ArticulationPlanSettings s;
  s.gear = 1.0;
  s.limit_rad = 0.5;
  s.steer_fraction = 0.8;
  s.start_articulation_rad = 0.05;
  s.max_steer_change_per_m = 0.3;
  const ArticulationPlan plan = plan_articulation(g, path.curvature, path.step_m, 0.2, s);
  ASSERT_TRUE(plan.solved);
  const double kmax = 0.8 * g.max_curvature_per_m();
  double fastest = 0.0;
  for (std::size_t i = 0; i < plan.articulation_rad.size(); ++i) {
    EXPECT_LE(std::abs(plan.articulation_rad[i]), 0.5 + 1e-7) << i;
    EXPECT_LE(std::abs(plan.tractor_curvature_per_m[i]), kmax + 1e-7) << i;
    if (i == 0) continue;
    const double change = std::abs(std::atan(g.tractor_wheelbase_m * plan.tractor_curvature_per_m[i]) -
                                   std::atan(g.tractor_wheelbase_m * plan.tractor_curvature_per_m[i - 1]));
    fastest = std::max(fastest, change / plan.step_m);
  }
  EXPECT_LE(fastest, 0.3 + 1e-6);
  EXPECT_GT(fastest, 0.29) << "the turn should need the whole steering rate";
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
  const double worst = max_abs(plan.offset_m);
  std::printf("within reach: planned offsets up to %.2f mm\n", 1000.0 * worst);
  EXPECT_LT(worst, 2e-3);
  // And the anticipation does not plan there at all.
  const AnticipatedCurvature a(g, seg, 0.8, 1.0, true, true);
  EXPECT_FALSE(a.planned());
}

TEST(ArticulationPlan, StartsFromAGivenStateAndJoinsThePath) {
  // Reversing along a straight from 0.4 m off it, turned 0.05 rad and
  // articulated 0.1 rad: the plan starts exactly there and ends on the path.
  VehicleGeometry g;
  const PathSegment seg({Direction::kBackward, {{0, 0, 0, 0}, {-30, 0, 0, 0}}}, "line");
  const SampledSegment path = sample(seg, 0.05);
  ArticulationPlanSettings s;
  s.gear = -1.0;
  s.start_offset_m = 0.4;
  s.start_heading_rad = 0.05;
  s.start_articulation_rad = 0.1;
  s.max_steer_change_per_m = g.max_steer_rate_radps / 1.0;
  const ArticulationPlan plan = plan_articulation(g, path.curvature, path.step_m, 0.2, s);
  ASSERT_TRUE(plan.solved);
  EXPECT_NEAR(plan.offset_m.front(), 0.4, 1e-9);
  EXPECT_NEAR(plan.heading_offset_rad.front(), 0.05, 1e-9);
  EXPECT_NEAR(plan.articulation_rad.front(), 0.1, 1e-9);
  // Joined: the second half of the segment is on the path.
  double late = 0.0;
  for (std::size_t i = plan.offset_m.size() / 2; i < plan.offset_m.size(); ++i)
    late = std::max(late, std::abs(plan.offset_m[i]));
  std::printf("join from 0.4 m: offset over the second half of 30 m at most %.2f mm\n", 1000.0 * late);
  EXPECT_LT(late, 5e-3);
  // A start the plan's model cannot express is refused, not planned.
  s.start_offset_m = std::nan("");
  EXPECT_FALSE(plan_articulation(g, path.curvature, path.step_m, 0.2, s).solved);
  s.start_offset_m = 0.4;
  s.start_heading_rad = 1.3;  // across the path: beyond kPlanMaxHeadingRad
  EXPECT_FALSE(plan_articulation(g, path.curvature, path.step_m, 0.2, s).solved);
}

// The controller reset with the scenario's own start.
Measurement start_measurement(const Scenario& sc) {
  Measurement m;
  m.state = initial_state(sc);
  m.steer_rad = sc.start.steer_rad;
  return m;
}

Scenario shipped(const std::string& name) {
  return io::load_scenario_file(std::string(HITCHPILOT_SOURCE_DIR) + "/scenarios/" + name + ".json");
}

// The control point of the scenario's start, projected on its first segment.
Projection start_projection(const Scenario& sc, const Path& path) {
  const Pose2 cp = trailer_point_pose(sc.vehicle, start_measurement(sc).state, sc.predictive.tracking.control_offset_m);
  return path.segment(0).project_global(cp.position(), cp.heading_rad);
}

// The paper's controller for the scenario, reset on its own start.
struct ResetController {
  std::unique_ptr<Controller> owner;
  PredictiveTrailerController* controller = nullptr;
};
ResetController reset_on_start(const Scenario& sc, const Path& path) {
  ResetController r{make_controller(sc, path)};
  r.controller = dynamic_cast<PredictiveTrailerController*>(r.owner.get());
  if (r.controller) r.controller->reset(start_measurement(sc));
  return r;
}

TEST(ArticulationPlan, ResetPlansTheJoinFromTheMeasuredStart) {
  // The shipped starts are parallel to the path; the last case turns one.
  for (const char* name : {"short-trailer-lane-change", "circle-forward", "line-backward", "turned"}) {
    SCOPED_TRACE(name);
    Scenario sc = shipped(std::string(name) == "turned" ? "short-trailer-lane-change" : name);
    if (std::string(name) == "turned") {
      sc.start.pose.heading_rad = 0.08;
      sc.start.articulation_rad = -0.05;
    }
    const Path path(sc.path);
    const ResetController c = reset_on_start(sc, path);
    ASSERT_NE(c.controller, nullptr);
    const AnticipatedCurvature* plan = c.controller->start_plan();
    ASSERT_NE(plan, nullptr);
    ASSERT_TRUE(plan->planned());
    // The plan starts where the control point is, in the errors' own
    // convention and sign: the lateral law then sees no error against it.
    const Projection at = start_projection(sc, path);
    const AnticipatedCurvature::PlannedOffset d = plan->offset_at(at.s_m);
    EXPECT_NEAR(d.offset_m, at.lateral_error_m, 2e-3) << "at s = " << at.s_m;
    EXPECT_NEAR(d.heading_rad, at.heading_error_rad, 2e-3);
    if (std::string(name) == "turned") EXPECT_GT(std::abs(at.heading_error_rad), 0.05);
    EXPECT_NEAR(plan->articulation_at(at.s_m), start_measurement(sc).state.articulation_rad, 2e-3);
  }
}

TEST(ArticulationPlan, AStartBehindTheSegmentIsPlannedFromThere) {
  // circle-forward starts 2 m before its path, on the straight extension.
  const Scenario sc = shipped("circle-forward");
  const Path path(sc.path);
  const Projection at = start_projection(sc, path);
  ASSERT_LT(at.s_m, -1.0);
  const PlanStart start{at.s_m, at.lateral_error_m, at.heading_error_rad, 0.0};
  const AnticipatedCurvature a(sc.vehicle, path.segment(0), 0.8, 1.0, true, true, sc.speed_mps, &start);
  ASSERT_TRUE(a.planned());
  EXPECT_NEAR(a.offset_at(at.s_m).offset_m, at.lateral_error_m, 2e-3);
  // Ahead of the start the plan moves toward the path, not away from it.
  EXPECT_LT(std::abs(a.offset_at(at.s_m + 10.0).offset_m), std::abs(at.lateral_error_m));
}

TEST(ArticulationPlan, AStartFarBehindTheSegmentIsNotJoinedAlongAPlan) {
  // 100 m behind a 20 m segment: no join of it, and the tables stay bounded
  // by the segment's length whatever start a caller gives.
  Scenario sc = shipped("short-trailer-lane-change");
  sc.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-20, 0, 0, 0}}}};
  sc.start.pose = {100.0, 0.3, 0.0};
  const Path path(sc.path);
  const ResetController c = reset_on_start(sc, path);
  ASSERT_NE(c.controller, nullptr);
  EXPECT_EQ(c.controller->start_plan(), nullptr);
  const PlanStart far{-1e7, 0.3, 0.0, 0.0};
  const AnticipatedCurvature a(sc.vehicle, path.segment(0), 0.8, 1.0, true, true, 1.0, &far);
  ASSERT_TRUE(a.planned());
  EXPECT_NEAR(a.offset_at(-20.0).offset_m, 0.3, 1e-6);
}

TEST(ArticulationPlan, AStartTheFirstStepCallsLostIsNotPlanned) {
  // circle-forward's start moved across its path, to just inside and just
  // beyond lost_path (10 m): inside, the join is planned; beyond, the first
  // step stops with kLostPath, so reset() plans nothing (a solve from there
  // failed after its iteration limit, seconds on this 157 m circle).
  Scenario sc = shipped("circle-forward");
  const Path path(sc.path);
  const double lost_m = sc.predictive.tracking.lost_path_m;
  for (const double off_m : {lost_m - 1.0, lost_m + 1.0}) {
    SCOPED_TRACE(off_m);
    sc.start.pose = {0.0, -off_m, 0.0};  // the circle: its first point the origin, heading +x, centre (0, 20)
    const Projection at = start_projection(sc, path);
    ASSERT_NEAR(std::abs(at.lateral_error_m), off_m, 0.05);
    const ResetController c = reset_on_start(sc, path);
    ASSERT_NE(c.controller, nullptr);
    const Command first = c.controller->step(start_measurement(sc));
    if (off_m < lost_m) {
      EXPECT_NE(c.controller->start_plan(), nullptr);
      EXPECT_EQ(first.status, ControlStatus::kOk);
    } else {
      EXPECT_EQ(c.controller->start_plan(), nullptr);
      EXPECT_EQ(first.status, ControlStatus::kLostPath);
    }
  }
}

TEST(ArticulationPlan, ResetReportsWhyItPlannedTheJoinOrNot) {
  // docking reverses from (0, 0) toward -x: every outcome of reset() but a
  // non-finite start (below), from starts that reach its check and no earlier one.
  const Scenario docking = shipped("docking");
  const Path path(docking.path);
  ASSERT_GT(path.segment(0).length_m(), docking.predictive.tracking.lost_path_m);
  struct Case {
    const char* what;
    void (*edit)(Scenario&);
    StartPlanOutcome outcome;
  };
  const Case cases[] = {
      {"on the path", [](Scenario&) {}, StartPlanOutcome::kOnProfile},
      {"0.5 m off", [](Scenario& s) { s.start.pose.y_m = 0.5; }, StartPlanOutcome::kPlanned},
      {"0.5 m off, no join planned",
       [](Scenario& s) { s.start.pose.y_m = 0.5, s.predictive.plan_from_start = false; }, StartPlanOutcome::kDisabled},
      {"0.5 m off, no plans",
       [](Scenario& s) { s.start.pose.y_m = 0.5, s.predictive.plan_beyond_reach = false; }, StartPlanOutcome::kDisabled},
      {"0.5 m off, no anticipation",
       [](Scenario& s) { s.start.pose.y_m = 0.5, s.predictive.anticipation = 0.0; }, StartPlanOutcome::kDisabled},
      {"turned 1.25 rad", [](Scenario& s) { s.start.pose.heading_rad = 1.25; }, StartPlanOutcome::kOutsideModel},
      {"articulated 0.9 rad", [](Scenario& s) { s.start.articulation_rad = 0.9; }, StartPlanOutcome::kOutsideModel},
      // Reversing toward -x, +x is behind the start: 100 m is more than the segment.
      {"100 m behind", [](Scenario& s) { s.start.pose.x_m = 100.0; }, StartPlanOutcome::kBehindSegment},
      {"12 m off", [](Scenario& s) { s.start.pose.y_m = 12.0; }, StartPlanOutcome::kLost},
      // The dock at (-19, -25), reversing toward -y: 5 cm before it, 0.3 m aside.
      {"at the end, 0.3 m off", [](Scenario& s) { s.start.pose = {-18.7, -24.95, 0.5 * kPi}; },
       StartPlanOutcome::kNothingToPlan},
      // The join needs more than 3 iterations (11 to 27 on kinematic-1000's starts: scripts/reset_cost.sh).
      {"0.5 m off, 3 iterations",
       [](Scenario& s) { s.start.pose.y_m = 0.5, s.predictive.plan_max_iterations = 3; },
       StartPlanOutcome::kSolverFailed},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.what);
    Scenario sc = docking;
    k.edit(sc);
    const ResetController c = reset_on_start(sc, path);
    ASSERT_NE(c.controller, nullptr);
    const StartPlanReport& r = c.controller->start_plan_report();
    EXPECT_EQ(r.outcome, k.outcome) << to_string(r.outcome);
    const bool solved_or_tried = k.outcome == StartPlanOutcome::kPlanned || k.outcome == StartPlanOutcome::kSolverFailed;
    EXPECT_EQ(c.controller->start_plan() != nullptr, k.outcome == StartPlanOutcome::kPlanned);
    if (k.outcome == StartPlanOutcome::kPlanned) {
      EXPECT_EQ(r.iterations, c.controller->start_plan()->plan_summary().iterations);
      EXPECT_GT(r.iterations, 3);
    }
    // A failed solve still says what it cost: all of its iterations.
    if (k.outcome == StartPlanOutcome::kSolverFailed) EXPECT_EQ(r.iterations, 3);
    if (solved_or_tried) {
      EXPECT_GT(r.solve_time_ms, 0.0);
    } else {
      EXPECT_EQ(r.iterations, 0);
      EXPECT_EQ(r.solve_time_ms, 0.0);
    }
    // The limit holds for the plan made when the controller is built too:
    // docking's turn is beyond reach, planned at the default and not in 3.
    const AnticipatedCurvature* beyond = c.controller->anticipation(0);
    ASSERT_NE(beyond, nullptr);
    if (!sc.predictive.plan_beyond_reach || sc.predictive.anticipation == 0.0) continue;
    EXPECT_EQ(beyond->planned(), sc.predictive.plan_max_iterations > 3);
    EXPECT_EQ(beyond->plan_summary().solved, beyond->planned());
    EXPECT_TRUE(beyond->plan_summary().attempted);
    EXPECT_GT(beyond->plan_summary().iterations, 0);
  }
}

TEST(ArticulationPlan, TheReportFollowsTheLastReset) {
  Scenario sc = shipped("docking");
  const Path path(sc.path);
  sc.start.pose.y_m = 0.5;
  PredictiveTrailerController c(sc.vehicle, path, predictive_params(sc));
  EXPECT_EQ(c.start_plan_report().outcome, StartPlanOutcome::kNotReset);
  c.reset(start_measurement(sc));
  EXPECT_EQ(c.start_plan_report().outcome, StartPlanOutcome::kPlanned);
  Measurement bad = start_measurement(sc);
  bad.state.articulation_rad = std::numeric_limits<double>::quiet_NaN();
  // A pose not yet localised is refused before anything changes: the
  // report and the plan stay the last reset's.
  const int planned_iterations = c.start_plan_report().iterations;
  EXPECT_THROW(c.reset(bad), std::invalid_argument);
  EXPECT_EQ(c.start_plan_report().outcome, StartPlanOutcome::kPlanned);
  EXPECT_EQ(c.start_plan_report().iterations, planned_iterations);
  EXPECT_NE(c.start_plan(), nullptr);
  sc.start.pose.y_m = 0.0;
  c.reset(start_measurement(sc));
  EXPECT_EQ(c.start_plan_report().outcome, StartPlanOutcome::kOnProfile);
  // A refused segment changes nothing, the report included.
  sc.start.pose.y_m = 0.5;
  EXPECT_THROW(c.reset(start_measurement(sc), 99), std::out_of_range);
  EXPECT_EQ(c.start_plan_report().outcome, StartPlanOutcome::kOnProfile);
}

TEST(ArticulationPlan, AnIterationLimitAsHighAsWhatAPlanTookLeavesItUnchanged) {
  // IPOPT's iterates do not depend on max_iter: docking's turn planned at
  // the default and at exactly the iterations it took is the same plan; one
  // fewer, and it is not used.
  const Scenario sc = shipped("docking");
  const Path path(sc.path);
  const PredictiveParams p = predictive_params(sc).resolved(sc.vehicle);
  auto plan = [&](int limit) {
    return AnticipatedCurvature(sc.vehicle, path.segment(0), *p.max_desired_articulation_rad, p.anticipation,
                                p.hitch_transient, true, p.tracking.speed.cruise_mps, nullptr, p.plan_steer_rate_share,
                                limit);
  };
  const AnticipatedCurvature a = plan(PredictiveParams{}.plan_max_iterations);
  ASSERT_TRUE(a.planned());
  const int took = a.plan_summary().iterations;
  ASSERT_LT(took, PredictiveParams{}.plan_max_iterations);
  const AnticipatedCurvature b = plan(took);
  ASSERT_TRUE(b.planned());
  EXPECT_EQ(b.plan_summary().iterations, took);
  ASSERT_EQ(a.samples(), b.samples());
  for (std::size_t i = 0; i < a.samples(); ++i) {
    const double s = a.origin_m() + static_cast<double>(i) * a.step_m();
    ASSERT_EQ(a.articulation_at(s), b.articulation_at(s)) << "at s = " << s;
    ASSERT_EQ(a.offset_at(s).offset_m, b.offset_at(s).offset_m) << "at s = " << s;
  }
  EXPECT_FALSE(plan(took - 1).planned());
}

TEST(ArticulationPlan, TheIterationLimitIsRefusedOutsideItsRange) {
  const Scenario sc = shipped("docking");
  const Path path(sc.path);
  for (const int bad : {0, -1, PredictiveParams::kMaxPlanIterations + 1}) {
    SCOPED_TRACE(bad);
    PredictiveParams p = predictive_params(sc);
    p.plan_max_iterations = bad;
    try {
      PredictiveTrailerController c(sc.vehicle, path, p);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("articulation_plan_max_iterations"), std::string::npos) << e.what();
    }
  }
  PredictiveParams edge = predictive_params(sc);
  edge.plan_max_iterations = PredictiveParams::kMaxPlanIterations;
  EXPECT_NO_THROW(PredictiveTrailerController(sc.vehicle, path, edge));
}

TEST(ArticulationPlan, NoStartPlanOnThePath) {
  const Scenario sc = shipped("docking");
  const Path path(sc.path);
  const ResetController c = reset_on_start(sc, path);
  ASSERT_NE(c.controller, nullptr);
  EXPECT_EQ(c.controller->start_plan(), nullptr);
}

TEST(ArticulationPlan, JoiningAlongTheStartPlanCutsTheError) {
  // The 2.4 m trailer reversing into a lane change from 0.3 m off the path:
  // most of its error is the join (docs/controller.md).
  const Scenario sc = shipped("short-trailer-lane-change");
  Scenario unplanned = sc;
  unplanned.predictive.plan_from_start = false;
  const RunSummary a = run_scenario(sc).summary, b = run_scenario(unplanned).summary;
  std::printf("short trailer: lateral rms %.1f mm joining along the start plan, %.1f mm without\n",
              1000.0 * a.lateral_error.rms, 1000.0 * b.lateral_error.rms);
  ASSERT_TRUE(a.reached_end);
  ASSERT_TRUE(b.reached_end);
  EXPECT_FALSE(a.jackknifed);
  EXPECT_EQ(a.corrections, 0);
  EXPECT_LT(a.lateral_error.rms, 0.85 * b.lateral_error.rms);
  EXPECT_LT(a.lateral_error.steady_state, 0.02);
}

TEST(ArticulationPlan, RefusesTooFewSamples) {
  const ArticulationPlan plan = plan_articulation(VehicleGeometry{}, {0.0}, 0.1, 0.2, {});
  EXPECT_FALSE(plan.solved);
  EXPECT_TRUE(plan.offset_m.empty());
}

Scenario docking() {
  // The paper's docking path, beyond the reach of its rig at the
  // controller's articulation limit.
  return io::load_scenario_file(std::string(HITCHPILOT_SOURCE_DIR) + "/scenarios/docking.json");
}

TEST(ArticulationPlan, ThePaperControllerDocksCloserWithIt) {
  // Closed loop on the paper's docking path.
  const Scenario sc = docking();
  Scenario unplanned = sc;
  unplanned.predictive.plan_beyond_reach = false;
  const RunSummary a = run_scenario(sc).summary, b = run_scenario(unplanned).summary;
  std::printf("docking: lateral rms %.1f mm, max %.1f mm with the plan; %.1f and %.1f without\n",
              1000.0 * a.lateral_error.rms, 1000.0 * a.lateral_error.max_abs, 1000.0 * b.lateral_error.rms,
              1000.0 * b.lateral_error.max_abs);
  ASSERT_TRUE(a.reached_end);
  ASSERT_TRUE(b.reached_end);
  EXPECT_EQ(a.corrections, 0);
  EXPECT_LT(a.lateral_error.rms, 0.4 * b.lateral_error.rms);
  EXPECT_LT(a.lateral_error.max_abs, 0.08);
  EXPECT_GT(b.lateral_error.max_abs, 0.15);
}

// A run's control point against the plan it followed on segment 0: the
// deviation from the plan's offsets at the same arc length, and the
// articulation's largest shortfall behind a rising plan articulation.
struct PlanTracking {
  double rms_m = 0.0, worst_m = 0.0, behind_rad = 0.0, behind_at_m = 0.0;
  int rows = 0;
};

PlanTracking tracking_of_plan(const Scenario& sc, const Path& path, const AnticipatedCurvature& plan,
                              const RunResult& r) {
  PlanTracking t;
  double sum = 0.0;
  for (const TraceRow& row : r.trace) {
    if (row.segment != 0) continue;
    const Pose2 cp = trailer_point_pose(sc.vehicle, row.state, 0.0);
    const Projection at = path.segment(0).project_global(cp.position(), cp.heading_rad);
    const double off = at.lateral_error_m - plan.offset_at(at.s_m).offset_m;
    sum += off * off;
    t.worst_m = std::max(t.worst_m, std::abs(off));
    ++t.rows;
    // Behind: |phi| short of a rising |plan phi| (the plan reverses the
    // articulation to the negative side through the turn).
    const double phi_plan = plan.articulation_at(at.s_m);
    const double short_of = std::abs(phi_plan) - std::abs(row.state.articulation_rad);
    if (std::abs(phi_plan) > 0.2 && short_of > t.behind_rad) t.behind_rad = short_of, t.behind_at_m = at.s_m;
  }
  t.rms_m = t.rows ? std::sqrt(sum / t.rows) : 0.0;
  return t;
}

const AnticipatedCurvature& plan_of(const Controller& c) {
  const auto* p = dynamic_cast<const PredictiveTrailerController*>(&c);
  if (!p || !p->anticipation(0) || !p->anticipation(0)->planned()) throw std::logic_error("no plan on segment 0");
  return *p->anticipation(0);
}

TEST(ArticulationPlan, TheDockingRunTracksItsPlan) {
  // What is left of the docking error is the tracking of the plan
  // (docs/controller.md): the run's deviation from the plan's offsets at the
  // same arc length, and the articulation's lag behind the plan.
  const Scenario sc = docking();
  const Path path(sc.path);
  const auto c = make_controller(sc, path);
  const AnticipatedCurvature& plan = plan_of(*c);
  const PlanTracking t = tracking_of_plan(sc, path, plan, run_scenario(sc));
  ASSERT_GT(t.rows, 100);
  std::printf("docking against its plan: offset from the plan rms %.1f mm, max %.1f mm; articulation at most "
              "%.3f rad short of the plan's (at s = %.1f m); the plan's own offset rms %.1f mm\n",
              1000.0 * t.rms_m, 1000.0 * t.worst_m, t.behind_rad, t.behind_at_m,
              1000.0 * plan.plan_summary().offset_rms_m);
  EXPECT_LT(t.rms_m, 0.02);
  EXPECT_LT(t.worst_m, 0.05);
}

TEST(ArticulationPlan, TheSteeringFeedForwardHoldsTheRunToItsPlan) {
  // With the plan's steering fed forward, a vehicle on the plan is given the
  // plan's steering, so the clean closed loop stays closer to the
  // (rate-bounded) plan than the feedback alone holds it to the same plan.
  Scenario fed = docking();
  fed.predictive.plan_steering_feed_forward = true;
  Scenario alone = docking();
  alone.predictive.plan_steering_feed_forward = false;
  alone.predictive.plan_steer_rate_limit = true;
  const Path path(fed.path);
  const auto c_fed = make_controller(fed, path);
  const auto c_alone = make_controller(alone, path);
  const AnticipatedCurvature& plan = plan_of(*c_fed);
  // The same rate-bounded plan for both runs.
  ASSERT_EQ(plan.plan_summary().offset_rms_m, plan_of(*c_alone).plan_summary().offset_rms_m);
  // Bounded by its share of the actuator's rate, and using it: the
  // unbounded plan asks 2.5 times the full rate.
  const double share = fed.predictive.plan_steer_rate_share;
  EXPECT_LE(plan.plan_summary().max_steer_change_per_m, share * fed.vehicle.max_steer_rate_radps / fed.speed_mps * 1.001);
  EXPECT_GT(plan.plan_summary().max_steer_change_per_m, 0.9 * share * fed.vehicle.max_steer_rate_radps / fed.speed_mps);
  const RunResult r_fed = run_scenario(fed), r_alone = run_scenario(alone);
  const PlanTracking a = tracking_of_plan(fed, path, plan, r_fed), b = tracking_of_plan(alone, path, plan, r_alone);
  std::printf("docking against its rate-bounded plan: offset from the plan rms %.1f / max %.1f mm with the steering "
              "fed forward, %.1f / %.1f mm without; lateral rms %.1f against %.1f mm; the plan's own %.1f mm\n",
              1000.0 * a.rms_m, 1000.0 * a.worst_m, 1000.0 * b.rms_m, 1000.0 * b.worst_m,
              1000.0 * r_fed.summary.lateral_error.rms, 1000.0 * r_alone.summary.lateral_error.rms,
              1000.0 * plan.plan_summary().offset_rms_m);
  EXPECT_TRUE(r_fed.summary.reached_end);
  EXPECT_EQ(r_fed.summary.corrections, 0);
  EXPECT_LT(a.rms_m, 0.5 * b.rms_m);
  EXPECT_LT(r_fed.summary.lateral_error.rms, r_alone.summary.lateral_error.rms);
}

TEST(ArticulationPlan, AVehicleOnThePlanIsGivenThePlansSteering) {
  // Reversing (docking) and forward (a 90 deg turn within 6 m): the vehicle
  // put on the plan at arc length s, its projection checked against the
  // plan's offset and heading; one step of the controller then commands the
  // plan's steering there, which Algorithm 1 alone does not.
  Scenario forward;
  forward.name = "forward-turn";
  forward.vehicle = turn_vehicle();
  forward.path = {forward_turn()};
  forward.duration_s = 60.0;
  for (const Scenario& base : {docking(), forward}) {
    SCOPED_TRACE(base.name);
    Scenario fed = base;
    fed.predictive.plan_steering_feed_forward = true;
    Scenario alone = base;
    alone.predictive.plan_steering_feed_forward = false;
    alone.predictive.plan_steer_rate_limit = true;  // the same plan
    const Path path(base.path);
    const PathSegment& seg = path.segment(0);
    const double travel_sign = sign_of(seg.direction());
    double worst_fed = 0.0, worst_alone = 0.0;
    int samples = 0;
    // reset() starts each sample afresh.
    const auto c_fed = make_controller(fed, path);
    const auto c_alone = make_controller(alone, path);
    const AnticipatedCurvature& plan = plan_of(*c_fed);
    for (double fraction : {0.2, 0.3, 0.4, 0.5, 0.6}) {
      const double s = fraction * seg.length_m();
      const Projection on = seg.at(s);
      const AnticipatedCurvature::PlannedOffset off = plan.offset_at(s);
      // Left of the travel direction by the planned offset.
      const double travel = on.heading_rad + (travel_sign < 0.0 ? kPi : 0.0);
      const Pose2 axle{on.point.x - off.offset_m * std::sin(travel), on.point.y + off.offset_m * std::cos(travel),
                       on.heading_rad + off.heading_rad};
      const Projection check = seg.project_global(axle.position(), axle.heading_rad);
      ASSERT_NEAR(check.lateral_error_m, off.offset_m, 1e-3);
      ASSERT_NEAR(check.heading_error_rad, off.heading_rad, 1e-3);
      const double steer_plan = plan.planned_steer_at(s);
      const Measurement m{0.0, state_from_trailer(base.vehicle, axle, plan.articulation_at(s)),
                          travel_sign * base.speed_mps, steer_plan};
      c_fed->reset(m);
      c_alone->reset(m);
      const Command a = c_fed->step(m), b = c_alone->step(m);
      ASSERT_EQ(a.status, ControlStatus::kOk);
      worst_fed = std::max(worst_fed, std::abs(a.steer_rad - steer_plan));
      worst_alone = std::max(worst_alone, std::abs(b.steer_rad - steer_plan));
      ++samples;
    }
    std::printf("%s: on the plan, the command is at most %.4f rad from the plan's steering with the feed-forward, "
                "%.4f rad without\n",
                base.name.c_str(), worst_fed, worst_alone);
    EXPECT_EQ(samples, 5);
    EXPECT_LT(worst_fed, 0.01);
    EXPECT_GT(worst_alone, 0.03);
  }
}

TEST(ArticulationPlan, TheSteeringFeedForwardLeavesJoinsAlone) {
  // line-backward: a join (start plan), no plan beyond reach. cusps-farm-
  // trailer: a plan beyond reach on its first segment, which the join from
  // the start serves, so no feed-forward there either.
  for (const char* name : {"line-backward", "cusps-farm-trailer"}) {
    SCOPED_TRACE(name);
    Scenario sc = shipped(name);
    sc.predictive.plan_steering_feed_forward = false;
    Scenario fed = sc;
    fed.predictive.plan_steering_feed_forward = true;
    const RunResult a = run_scenario(sc), b = run_scenario(fed);
    ASSERT_EQ(a.trace.size(), b.trace.size());
    std::size_t on_first = 0;
    for (std::size_t i = 0; i < a.trace.size() && a.trace[i].segment == 0; ++i, ++on_first)
      ASSERT_EQ(a.trace[i].steer_command_rad, b.trace[i].steer_command_rad) << i;
    EXPECT_GT(on_first, 100u);
  }
}

TEST(ArticulationPlan, TheRateShareLeavesTheJoinFromTheStartAtTheFullRate) {
  // line-backward joins its line from 2 m off along a plan from the start and
  // has no segment beyond reach: the share, which bounds the plans of such
  // segments only, must change no command (the join starts at once and needs
  // the actuator's whole rate).
  Scenario full = shipped("line-backward");
  full.predictive.plan_steer_rate_share = 1.0;
  Scenario small = full;
  small.predictive.plan_steer_rate_share = 0.1;
  const RunResult a = run_scenario(full), b = run_scenario(small);
  ASSERT_TRUE(a.summary.reached_end);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) ASSERT_EQ(a.trace[i].steer_command_rad, b.trace[i].steer_command_rad) << i;
}

TEST(ArticulationPlan, TheRateLeftToTheFeedbackAbsorbsSensorNoise) {
  // Docking under 2 cm / 0.5 deg of sensor noise: fed forward along a plan
  // that uses the actuator's whole rate, a trailer the noise has put behind
  // the plan at the turn's entry cannot catch up; with half of the rate left
  // to the feedback it can. The share was chosen on seeds 1 to 3; it does not
  // win on every seed (seed 4: 15.0 against 13.1 mm), so the claim is the
  // mean and the worst case over ten seeds (on twenty it was closer on 17,
  // 13.7 against 18.9 mm on average).
  double sum_half = 0.0, sum_full = 0.0, worst_half = 0.0, worst_full = 0.0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    SCOPED_TRACE(seed);
    Scenario half = docking();
    half.measurement.position_noise_m = 0.02;
    half.measurement.heading_noise_rad = 0.0087;
    half.measurement.articulation_noise_rad = 0.0087;
    half.measurement.seed = seed;
    ASSERT_EQ(half.predictive.plan_steer_rate_share, 0.5);  // the default
    Scenario full = half;
    full.predictive.plan_steer_rate_share = 1.0;
    const RunResult a = run_scenario(half), b = run_scenario(full);
    std::printf("docking, noise seed %d: lateral rms %.1f mm with half the steering rate left to the feedback, "
                "%.1f mm with the plan at the full rate\n",
                static_cast<int>(seed), 1000.0 * a.summary.lateral_error.rms, 1000.0 * b.summary.lateral_error.rms);
    EXPECT_TRUE(a.summary.reached_end);
    EXPECT_EQ(a.summary.corrections, 0);
    EXPECT_LT(a.summary.lateral_error.rms, 0.02);
    sum_half += a.summary.lateral_error.rms, sum_full += b.summary.lateral_error.rms;
    worst_half = std::max(worst_half, a.summary.lateral_error.rms);
    worst_full = std::max(worst_full, b.summary.lateral_error.rms);
  }
  EXPECT_LT(sum_half, sum_full);
  EXPECT_LT(worst_half, worst_full);
}

TEST(ArticulationPlan, TheSteeringFeedForwardIsTheDefaultAtTheAxleOnly) {
  // Empty, it resolves on for a control point at the trailer axle and off
  // elsewhere (the plan is the axle's motion), so an off-axle scenario builds.
  const Scenario at_axle = docking(), off_axle = shipped("docking-trailer-rear");
  ASSERT_FALSE(at_axle.predictive.plan_steering_feed_forward.has_value());
  ASSERT_FALSE(off_axle.predictive.plan_steering_feed_forward.has_value());
  EXPECT_TRUE(*at_axle.predictive.resolved(at_axle.vehicle).plan_steering_feed_forward);
  EXPECT_TRUE(at_axle.predictive.resolved(at_axle.vehicle).plan_steer_rate_limit);
  EXPECT_FALSE(*off_axle.predictive.resolved(off_axle.vehicle).plan_steering_feed_forward);
  EXPECT_FALSE(off_axle.predictive.resolved(off_axle.vehicle).plan_steer_rate_limit);
  const Path path(off_axle.path);
  EXPECT_NO_THROW((void)make_controller(off_axle, path));
  for (double bad : {0.0, -0.5, 1.5, std::nan("")}) {
    Scenario sc = at_axle;
    sc.predictive.plan_steer_rate_share = bad;
    try {
      (void)sc.predictive.resolved(sc.vehicle);
      FAIL() << "accepted a rate share of " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("articulation_plan_rate_share"), std::string::npos) << e.what();
    }
  }
}

TEST(ArticulationPlan, TheSteeringFeedForwardNeedsTheControlPointAtTheAxle) {
  Scenario sc = shipped("docking-trailer-rear");
  sc.predictive.plan_steering_feed_forward = true;
  const Path path(sc.path);
  try {
    (void)make_controller(sc, path);
    FAIL() << "accepted a control point off the axle";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("articulation_plan_feed_forward"), std::string::npos) << e.what();
  }
}

TEST(ArticulationPlan, IsDeterministic) {
  // Docking plans at construction; the short trailer, off its path, also at reset.
  for (const char* name : {"docking", "short-trailer-lane-change"}) {
    SCOPED_TRACE(name);
    const Scenario sc = shipped(name);
    const Path path(sc.path);
    const auto c = make_controller(sc, path);
    const auto* p = dynamic_cast<const PredictiveTrailerController*>(c.get());
    ASSERT_TRUE(p && p->anticipation(0) && p->anticipation(0)->planned());
    const RunResult a = run_scenario(sc), b = run_scenario(sc);
    ASSERT_EQ(a.trace.size(), b.trace.size());
    for (std::size_t i = 0; i < a.trace.size(); ++i) {
      ASSERT_EQ(a.trace[i].state.x_m, b.trace[i].state.x_m) << i;
      ASSERT_EQ(a.trace[i].steer_command_rad, b.trace[i].steer_command_rad) << i;
    }
  }
}

TEST(ArticulationPlan, PlansAndNmpcSolvesRunFromSeveralThreads) {
  // IPOPT with Debian's sequential MUMPS aborts the process when two solves
  // run at once ("PB allocation in DMUMPS_LOAD_INIT", first seen with two
  // sweep threads planning); the library's IPOPT lock must make it safe.
  const Scenario sc = docking();
  const Path path(sc.path);
  std::atomic<int> planned{0};
  auto build = [&] {
    for (int k = 0; k < 3; ++k) {
      const auto c = make_controller(sc, path);
      const auto* p = dynamic_cast<const PredictiveTrailerController*>(c.get());
      if (p && p->anticipation(0) && p->anticipation(0)->planned()) ++planned;
    }
  };
  std::atomic<int> solved{0};
  auto nmpc = [&] {
    const auto c = make_controller(sc, path, "nmpc");
    Measurement m{0.0, state_from_trailer(sc.vehicle, {-1.0, 0.2, 0.0}, 0.0), -1.0, 0.0};
    c->reset(m);
    for (int k = 0; k < 10; ++k, m.time_s += 0.02)
      if (c->step(m).status == ControlStatus::kOk) ++solved;
  };
  std::thread a(build), b(build), n(nmpc);
  a.join();
  b.join();
  n.join();
  EXPECT_EQ(planned.load(), 6);
  EXPECT_EQ(solved.load(), 10);
}

}  // namespace
}  // namespace hitchpilot
