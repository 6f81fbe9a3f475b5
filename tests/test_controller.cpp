// The controller's parts against their definitions: the two minimisers agree,
// the lateral stage holds the exact steady state, and the control step is
// deterministic, allocation-free and safe on bad measurements.

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <optional>
#include <string>
#include <vector>

#include "hitchpilot/control/baselines.hpp"
#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

// Counts heap allocations so the control step can be shown to make none.
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

Scenario docking_scenario() {
  Scenario s;
  s.name = "docking";
  s.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, 0.5 * kPi, 0}, {-19, -25, 0.5 * kPi, 0}}}};
  s.duration_s = 150.0;
  return s;
}

}  // namespace

TEST(Minimisers, ClosedFormAndCandidateSearchAgree) {
  for (const VehicleGeometry& g : {VehicleGeometry{}, VehicleGeometry{3.8, 10.0, -0.5, 0.6, 0.5, {}},
                                   VehicleGeometry{2.6, 2.4, 1.2, 0.6, 0.7, {}}}) {
    // The closed form inverts one Euler step; the search minimises through
    // whatever model it is given. Through an Euler model they solve the same
    // problem and must agree to the search's precision; through RK4 they
    // differ by the O(dt^2) between the integrators.
    const KinematicPrediction euler(g, false, KinematicPrediction::Integrator::kEuler);
    const KinematicPrediction rk4(g, false, KinematicPrediction::Integrator::kRk4);
    const ClosedFormMinimiser closed(g);
    const CandidateSearchMinimiser search(g);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> phi(-0.6, 0.6), dphi(-0.02, 0.02), steer(-0.5, 0.5);
    int interior = 0;
    for (int i = 0; i < 300; ++i) {
      const PredictedState x{{0, 0, 0, phi(rng)}, steer(rng)};
      const double phi_des = x.vehicle.articulation_rad + dphi(rng);
      for (double v : {1.0, -1.0}) {
        const double a = closed.solve(euler, x, phi_des, v, 0.05);
        if (std::abs(a) < g.max_steer_rad - 1e-6) ++interior;
        EXPECT_NEAR(a, search.solve(euler, x, phi_des, v, 0.05), 1e-6);
        EXPECT_NEAR(a, search.solve(rk4, x, phi_des, v, 0.05), 2e-2);
      }
    }
    EXPECT_GT(interior, 100);
  }
}

TEST(Minimisers, ClosedFormReachesTheTargetInOneEulerStep) {
  const VehicleGeometry g;
  const ClosedFormMinimiser closed(g);
  const KinematicPrediction model(g, false);
  for (double v : {1.0, -1.0}) {
    const PredictedState x{{0, 0, 0, 0.2}, 0.0};
    const double steer = closed.solve(model, x, 0.205, v, 0.05);
    const VehicleState next = euler_step(g, x.vehicle, v, std::tan(steer) / g.tractor_wheelbase_m, 0.05);
    EXPECT_NEAR(next.articulation_rad, 0.205, 1e-12);
  }
}

TEST(LateralStage, OnTheCircleTheTargetIsTheExactSteadyState) {
  const VehicleGeometry g{2.6, 2.4, 1.2, 0.6, 0.7, {}};  // a large hitch offset
  // A circle of radius 10 m; the curvature-based law reads the path ahead.
  SegmentSpec spec{Direction::kForward, {}};
  for (double a = 0.0; a < 2.01; a += 0.25) spec.knots.push_back({10 * std::sin(a), 10 - 10 * std::cos(a), a, 0.1});
  const PathSegment circle(spec, "c");
  const Projection on = circle.at(3.0);
  const Projection p = circle.project_global(on.point, on.heading_rad);  // zero errors
  ASSERT_NEAR(p.lateral_error_m, 0.0, 1e-9);
  for (const char* law : {"rear-wheel-feedback", "curvature-based"}) {
    auto l = make_lateral_law(law, 3.0);
    const TrailerLateralStage stage(g, *l, 1.0);
    const double forward = stage.desired_articulation({p, &circle, 1.0});
    EXPECT_NEAR(forward, steady_state_articulation(g, p.curvature_per_m), 2e-3) << law;
    // Reversing along the same curve turns the trailer body the other way per metre of its own travel.
    const double backward = stage.desired_articulation({p, &circle, -1.0});
    EXPECT_NEAR(backward, steady_state_articulation(g, -p.curvature_per_m), 2e-3) << law;
    EXPECT_NE(std::signbit(forward), std::signbit(backward));
  }
}

TEST(LateralStage, ReversingTheTargetStillTurnsTheTrailerBackToThePath) {
  // Reversing along -x with the body facing +x, a trailer at y = 1 is right
  // of the path as seen facing its travel. Whatever sign the law's output
  // has, holding the articulation it asks for must bring the trailer back.
  const VehicleGeometry g;
  auto law = make_lateral_law("rear-wheel-feedback", 3.0);
  const TrailerLateralStage stage(g, *law, 0.5);
  const PathSegment line({Direction::kBackward, {{50, 0, 0, 0}, {0, 0, 0, 0}}}, "p");
  const Projection right = line.project_global({20, 1.0}, 0.0);
  ASSERT_LT(right.lateral_error_m, 0.0);
  const double phi_des = stage.desired_articulation({right, &line, -1.0});
  // Check against the model, not the law: hold that articulation and reverse
  // a little; the trailer axle must move toward y = 0.
  VehicleState s = state_from_trailer(g, {20, 1.0, 0.0}, phi_des);
  const double kappa = equilibrium_tractor_curvature(g, phi_des);
  const double y0 = trailer_axle_pose(g, s).y_m;
  for (int i = 0; i < 100; ++i) s = rk4_step(g, s, -1.0, kappa, 0.01);
  EXPECT_LT(trailer_axle_pose(g, s).y_m, y0);
}

TEST(LateralStage, TargetIsLimitedAndPointsBackToThePath) {
  const VehicleGeometry g;
  auto law = make_lateral_law("rear-wheel-feedback", 3.0);
  const TrailerLateralStage stage(g, *law, 0.5);
  const PathSegment line({Direction::kForward, {{0, 0, 0, 0}, {50, 0, 0, 0}}}, "p");
  // Left of the path driving forward: turn right, i.e. a negative trailer curvature.
  Projection left = line.project_global({10, 1.0}, 0.0);
  EXPECT_LT(stage.desired_articulation({left, &line, 1.0}), 0.0);
  Projection far = line.project_global({10, 30.0}, 0.0);
  EXPECT_NEAR(stage.desired_articulation({far, &line, 1.0}), -0.5, 1e-12);
}

TEST(Controller, SameScenarioSameTrace) {
  const Scenario sc = docking_scenario();
  const RunResult a = run_scenario(sc), b = run_scenario(sc);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    ASSERT_EQ(a.trace[i].state.x_m, b.trace[i].state.x_m) << i;
    ASSERT_EQ(a.trace[i].state.articulation_rad, b.trace[i].state.articulation_rad) << i;
    ASSERT_EQ(a.trace[i].steer_command_rad, b.trace[i].steer_command_rad) << i;
  }
}

TEST(Controller, StepMakesNoAllocationAndNoNaN) {
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  PredictiveTrailerController c(sc.vehicle, path, PredictiveParams{});
  KinematicPlant plant(sc.vehicle, {});
  plant.reset(initial_state(sc), 0.0, 0.0);
  Measurement m{0.0, plant.state(), 0.0, 0.0};
  c.reset(m);
  const long before = g_allocations.load();
  for (int k = 0; k < 3000; ++k) {
    m = {k * 0.02, plant.state(), plant.speed_mps(), plant.steer_rad()};
    const Command cmd = c.step(m);
    // A NaN inside is caught by the wrapper and reported as this status.
    ASSERT_NE(cmd.status, ControlStatus::kNumericalFailure) << k;
    ASSERT_TRUE(std::isfinite(cmd.steer_rad) && std::isfinite(cmd.speed_mps));
    ASSERT_LE(std::abs(cmd.steer_rad), sc.vehicle.max_steer_rad);
    plant.advance({cmd.steer_rad, cmd.speed_mps}, 0.02);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
}

TEST(Controller, BadMeasurementsGiveASafeStop) {
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  PredictiveTrailerController c(sc.vehicle, path, PredictiveParams{});
  const Measurement good{0.0, initial_state(sc), 0.0, 0.1};
  c.reset(good);
  const double nan = std::nan("");
  std::vector<Measurement> bad(4, good);
  bad[0].state.x_m = nan;
  bad[1].speed_mps = INFINITY;
  bad[2].steer_rad = nan;
  bad[3].state.articulation_rad = nan;
  for (const Measurement& m : bad) {
    const Command cmd = c.step(m);
    EXPECT_EQ(cmd.status, ControlStatus::kInvalidMeasurement);
    EXPECT_EQ(cmd.speed_mps, 0.0);
    EXPECT_TRUE(std::isfinite(cmd.steer_rad));
  }
  Measurement jack = good;
  jack.state.articulation_rad = 1.5;
  EXPECT_EQ(c.step(jack).status, ControlStatus::kArticulationUnsafe);
  Measurement lost = good;
  lost.state.y_m += 50.0;
  const Command cmd = c.step(lost);
  EXPECT_EQ(cmd.status, ControlStatus::kLostPath);
  EXPECT_EQ(cmd.speed_mps, 0.0);
  // Back to a good measurement, it drives again.
  EXPECT_EQ(c.step(good).status, ControlStatus::kOk);
}

TEST(Controller, StatechartEntersAboveTuAndLeavesAtTl) {
  // The contract of the driving modes, read off the trace: every switch into
  // a correction had a gap above T_u, every switch back one at or below T_l.
  Scenario sc = docking_scenario();
  // With the paper's feed-forward (no anticipation) the docking turn outruns
  // the articulation and needs a correction, which is what is under test.
  sc.predictive.anticipation = 0.0;
  for (CorrectionTrigger trigger : {CorrectionTrigger::kShrink, CorrectionTrigger::kAbsolute}) {
    sc.predictive.correction_trigger = trigger;
    PredictiveParams p = sc.predictive;
    p.tracking.speed.cruise_mps = sc.speed_mps;
    const PredictiveParams r = p.resolved(sc.vehicle);
    const RunResult run = run_scenario(sc);
    int entries = 0, exits = 0;
    for (std::size_t i = 1; i < run.trace.size(); ++i) {
      const TraceRow& a = run.trace[i - 1];
      const TraceRow& b = run.trace[i];
      const double gap = correction_gap(trigger, b.state.articulation_rad, b.articulation_target_rad);
      if (a.mode == DrivingMode::kBackward && b.mode == DrivingMode::kCorrection) {
        ++entries;
        EXPECT_GT(gap, *r.correction_enter_rad) << "t=" << b.t_s;
      }
      if (a.mode == DrivingMode::kCorrection && b.mode == DrivingMode::kBackward) {
        ++exits;
        EXPECT_LE(gap, *r.correction_exit_rad) << "t=" << b.t_s;
      }
    }
    EXPECT_GE(entries, 1);
    EXPECT_EQ(entries, exits);
    EXPECT_TRUE(run.summary.reached_end);
  }
}

TEST(Controller, CorrectionGapCountsOnlyWhatReversingMustTakeBack) {
  EXPECT_DOUBLE_EQ(correction_gap(CorrectionTrigger::kShrink, 0.0, 0.6), 0.0);   // growing comes by itself
  EXPECT_DOUBLE_EQ(correction_gap(CorrectionTrigger::kShrink, 0.5, 0.2), 0.3);   // shrink on one side
  EXPECT_DOUBLE_EQ(correction_gap(CorrectionTrigger::kShrink, 0.4, -0.3), 0.4);  // back through zero first
  EXPECT_DOUBLE_EQ(correction_gap(CorrectionTrigger::kAbsolute, 0.4, -0.3), 0.7);
}

TEST(Controller, ReachedEndMeansStandingAtTheEndPoint) {
  Scenario sc;
  sc.name = "short";
  sc.path = {{Direction::kForward, {{0, 0, 0, 0}, {20, 0, 0, 0}}}};
  sc.duration_s = 60.0;
  sc.start.pose = {0.0, 0.0, 0.0};
  EXPECT_TRUE(run_scenario(sc).summary.reached_end);
  // Abeam of the end, 8 m to the side, or 5 m past it with no end retry:
  // the controller stops (nothing left to drive) but the run did not reach
  // the end.
  Scenario no_retry = sc;
  no_retry.predictive.tracking.end_retries = 0;
  for (const Pose2 start : {Pose2{20.0, 8.0, 0.0}, Pose2{25.0, 0.0, 0.0}}) {
    no_retry.start.pose = start;
    const RunSummary s = run_scenario(no_retry).summary;
    EXPECT_FALSE(s.reached_end) << start.x_m << "," << start.y_m << " " << s.end_reason;
  }
  // With its retry, 5 m past, it reverses past the end and approaches it again.
  sc.start.pose = {25.0, 0.0, 0.0};
  const RunSummary again = run_scenario(sc).summary;
  EXPECT_TRUE(again.reached_end) << again.end_reason;
  EXPECT_LT(again.end_distance_m, sc.predictive.tracking.end_tolerance_m);
}

TEST(Controller, EveryControllerStaysFiniteOnRandomPathsAndStarts) {
  // Random but valid paths (the Path constructor refuses the rest) and
  // random starts around them: whatever happens, no throw, no NaN, limits held.
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int built = 0;
  long steps = 0, ok_steps = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Direction dir = trial % 2 ? Direction::kBackward : Direction::kForward;
    const double sgn = sign_of(dir);
    SegmentSpec spec{dir, {}};
    double x = 0, y = 0, heading = 0.3 * u(rng);
    for (int k = 0; k < 4; ++k) {
      spec.knots.push_back({x, y, heading, 0.05 * u(rng)});
      const double step = 6.0 + 4.0 * std::abs(u(rng));
      x += sgn * step * std::cos(heading);
      y += sgn * step * std::sin(heading);
      heading += 0.5 * u(rng);
    }
    std::optional<Path> path;
    try {
      path.emplace(std::vector<SegmentSpec>{spec});
    } catch (const PathError&) {
      continue;
    }
    ++built;
    Scenario sc;
    sc.path = {spec};
    sc.start.pose = {3.0 * u(rng), 3.0 * u(rng), 0.5 * u(rng)};
    sc.start.articulation_rad = 0.4 * u(rng);
    // The paper's controller plans with IPOPT, when it is built (most of
    // these paths are beyond reach) and at reset() (the join from such a
    // start), which made this test the suite's slowest by far (12 s in
    // Release, 183 s under the sanitizers); one trial in four keeps both.
    sc.predictive.plan_beyond_reach = trial % 4 == 0;
    for (const std::string& name : controller_names()) {
      // The NMPC solves with IPOPT at every step (milliseconds): two trials
      // in twelve, one forward and one reversing (odd trials reverse), over
      // a shorter stretch, keep it in at a bearable cost.
      const bool nmpc = name == "nmpc";
      if (nmpc && trial % 12 != 0 && trial % 12 != 7) continue;
      auto c = make_controller(sc, *path, name);
      KinematicPlant plant(sc.vehicle, {});
      plant.reset(initial_state(sc), 0.0, 0.0);
      c->reset({0.0, plant.state(), 0.0, 0.0});
      for (int k = 0; k < (nmpc ? 100 : 400); ++k, ++steps) {
        const Command cmd = c->step({k * 0.02, plant.state(), plant.speed_mps(), plant.steer_rad()});
        // The wrapper turns a non-finite decision into this safe stop, whose
        // command is finite: the status is what tells a law's NaN.
        ASSERT_NE(cmd.status, ControlStatus::kNumericalFailure) << name << " trial " << trial << " step " << k;
        ASSERT_TRUE(std::isfinite(cmd.steer_rad) && std::isfinite(cmd.speed_mps)) << name << " trial " << trial;
        ASSERT_LE(std::abs(cmd.steer_rad), sc.vehicle.max_steer_rad);
        if (cmd.status == ControlStatus::kOk) ++ok_steps;
        plant.advance({cmd.steer_rad, cmd.speed_mps}, 0.02);
      }
    }
  }
  EXPECT_GT(built, 30);
  // Nearly every step is driven, not a safe stop: the loop checks laws at work.
  EXPECT_GT(ok_steps, 0.95 * static_cast<double>(steps)) << ok_steps << " of " << steps;
}

TEST(Controller, ParametersOutOfRangeAreRefusedByName) {
  PredictiveParams p;
  p.correction_enter_rad = 0.1;
  p.correction_exit_rad = 0.2;
  try {
    (void)p.resolved(VehicleGeometry{});
    FAIL() << "accepted T_l > T_u";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("correction_exit", 0), 0u);
  }
  p = PredictiveParams{};
  p.lateral_law = "nope";
  EXPECT_THROW((void)p.resolved(VehicleGeometry{}), std::invalid_argument);
}

TEST(Controller, DefaultsScaleWithTheVehicle) {
  const PredictiveParams small = PredictiveParams{}.resolved({2.6, 2.4, 1.2, 0.6, 0.7, {}});
  const PredictiveParams large = PredictiveParams{}.resolved({3.8, 10.0, -0.5, 0.6, 0.5, {}});
  EXPECT_LT(*small.horizon_m, *large.horizon_m);
  EXPECT_LT(*small.law_distance_m, *large.law_distance_m);
  EXPECT_LT(*small.correction_exit_rad, *small.correction_enter_rad);
}

// --- anticipation of the articulation (lateral/anticipation.hpp)

TEST(Anticipation, IsThePathsOwnCurvatureWhereNoFasterChangeIsAsked) {
  // A circle of radius 20 m: the steady articulation never changes, so there
  // is nothing to anticipate, in either gear.
  const VehicleGeometry g;
  const double k = 0.05;
  for (Direction dir : {Direction::kForward, Direction::kBackward}) {
    // Travel along the same arc; reversing, the body faces the other way.
    const double body = dir == Direction::kBackward ? kPi : 0.0;
    std::vector<Knot> knots;
    for (int i = 0; i <= 4; ++i) {
      const double a = 0.25 * kPi * i;
      knots.push_back({20.0 * std::sin(a), 20.0 - 20.0 * std::cos(a), a + body, k});
    }
    const Path path({{dir, knots}});
    const PathSegment& seg = path.segment(0);
    // The rate planning alone (the hitch transient has its own tests).
    const AnticipatedCurvature a(g, seg, 0.8, 1.0, false);
    for (double s = 0.0; s <= seg.length_m(); s += 0.37)
      EXPECT_NEAR(a.curvature_at(s), seg.at(s).curvature_per_m, 2e-3 * std::abs(k)) << "s=" << s;
  }
}

TEST(Anticipation, BuildsTheArticulationBeforeASharpTurnWithinTheModelsRate) {
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  const PathSegment& seg = path.segment(0);
  const double limit = 0.8;
  const AnticipatedCurvature a(sc.vehicle, seg, limit, 1.0, false);
  const double gear = -1.0;
  auto need = [&](double s) {
    return std::clamp(steady_state_articulation(sc.vehicle, gear * seg.at(s).curvature_per_m), -limit, limit);
  };
  // Where the turn starts (the second knot, 12 m in) the path is still
  // straight, yet the trailer must already be articulated.
  EXPECT_NEAR(need(12.0), 0.0, 1e-6);
  EXPECT_GT(std::abs(a.articulation_at(12.0)), 0.2);
  // The profile never asks for a faster change than full steering gives:
  // the model's articulation rate at either lock, per metre the trailer axle
  // travels (the profile's s is the trailer's), from the model's ODE rather
  // than the rates the profile is built with.
  const double ds = 0.02;
  const double k_max = sc.vehicle.max_curvature_per_m();
  double peak_need = 0.0, peak_s = 0.0;
  for (double s = 0.0; s + ds <= seg.length_m(); s += ds) {
    const double p0 = a.articulation_at(s), p1 = a.articulation_at(s + ds);
    double up = -1e9, down = 1e9;
    for (const double phi : {p0, p1})
      for (const double kappa : {-k_max, k_max}) {
        const double per_m = articulation_rate(sc.vehicle, phi, gear, kappa) /
                             std::abs(trailer_axle_speed(sc.vehicle, phi, gear, kappa));
        up = std::max(up, per_m), down = std::min(down, per_m);
      }
    const double slope = (p1 - p0) / ds;
    // 1 %: the profile's backward pass takes each grid step's rate at the
    // step's later end (0.1 % more where the rate changes along the step).
    EXPECT_LE(slope, 1.01 * up + 1e-9) << "s=" << s;
    EXPECT_GE(slope, 1.01 * down - 1e-9) << "s=" << s;
    if (std::abs(need(s)) > std::abs(peak_need)) peak_need = need(s), peak_s = s;
  }
  // It meets the need where the need is greatest, and asks for at least the
  // need everywhere on the rising side of the turn.
  EXPECT_NEAR(a.articulation_at(peak_s), peak_need, 0.02);
  for (double s = 0.0; s < peak_s; s += 0.25)
    EXPECT_GE(std::abs(a.articulation_at(s)) + 1e-3, std::abs(need(s))) << "s=" << s;  // grid interpolation
}

TEST(Anticipation, RefusesAShareOutsideZeroToOne) {
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  EXPECT_NO_THROW(AnticipatedCurvature(sc.vehicle, path.segment(0), 0.8, 0.0));  // the transient alone
  EXPECT_THROW(AnticipatedCurvature(sc.vehicle, path.segment(0), 0.8, -0.1), std::invalid_argument);
  EXPECT_THROW(AnticipatedCurvature(sc.vehicle, path.segment(0), 0.8, 1.5), std::invalid_argument);
  PredictiveParams p;
  p.anticipation = -0.1;
  EXPECT_THROW((void)p.resolved(sc.vehicle), std::invalid_argument);
}

TEST(Anticipation, DockingNeedsNoCorrectionAndSwingsOutLess) {
  // The measured claim of docs/controller.md, as a limit: with anticipation
  // the docking turn is taken without a correction and with a smaller
  // excursion than the paper's feed-forward.
  Scenario with = docking_scenario(), without = docking_scenario();
  without.predictive.anticipation = 0.0;
  const RunResult a = run_scenario(with), b = run_scenario(without);
  ASSERT_TRUE(a.summary.reached_end);
  ASSERT_TRUE(b.summary.reached_end);
  EXPECT_EQ(a.summary.corrections, 0);
  EXPECT_LT(a.summary.lateral_error.max_abs, 0.8 * b.summary.lateral_error.max_abs);
  EXPECT_LT(a.summary.lateral_error.rms, 0.6 * b.summary.lateral_error.rms);
}

TEST(Anticipation, ReadingTheFeedForwardWhereEachStepEndsMovesTheHorizonAStepAlongARamp) {
  // Algorithm 1's minimiser asks at each predicted step for the articulation
  // the step ends at; the feed-forward is therefore read where the step ends.
  // From a state on the profile, on a ramp of it (the articulation built
  // ahead of a turn), the terminal-articulation command then ends the horizon
  // closer to the profile's articulation there. Read where each step starts, it
  // ends one more step behind. (What is left either way is the averaging's:
  // one constant steering for the greedy sequence.)
  const VehicleGeometry g;
  const Path path({{Direction::kForward, {{0, 0, 0, 0}, {10, 0, 0, 0}, {17, 7, 0.5 * kPi, 0}}}});
  const PathSegment& seg = path.segment(0);
  const AnticipatedCurvature profile(g, seg, 0.8, 1.0, false);
  // The steepest point of the profile's rise before the turn.
  double s0 = 0.0, slope0 = 0.0;
  for (double s = 5.0; s < 10.0; s += 0.01) {
    const double slope = (profile.articulation_at(s + 0.01) - profile.articulation_at(s - 0.01)) / 0.02;
    if (std::abs(slope) > std::abs(slope0)) s0 = s, slope0 = slope;
  }
  ASSERT_GT(std::abs(slope0), 0.1) << "rad/m: the profile must ramp there";
  // The trailer axle on the path at s0, along it, articulated as the profile says.
  Scenario sc;
  sc.vehicle = g;
  sc.start.reference = StartSpec::Reference::kTrailer;
  const Projection on = seg.at(s0);
  sc.start.pose = {on.point.x, on.point.y, on.heading_rad};
  sc.start.articulation_rad = profile.articulation_at(s0);
  const PredictedState x{initial_state(sc), 0.0};

  const RearWheelFeedbackLaw law(3.0, 0.2);
  const TrailerLateralStage stage(g, law, 0.8);
  const KinematicPrediction model(g, false, KinematicPrediction::Integrator::kEuler);
  const ClosedFormMinimiser minimiser(g);
  const PredictiveSteering predictive(g, stage, model, minimiser, ControlPointModel{0.0});
  const double v = 1.0;
  double shortfall[2] = {0.0, 0.0}, advance_m = 0.0;
  for (int lead = 0; lead < 2; ++lead) {
    PredictiveSteering::Horizon h;
    h.steps = 10;
    h.step_s = 0.06;
    h.averaging = Averaging::kTerminalArticulation;
    h.feed_forward_lead = lead == 1;
    const Pose2 cp = trailer_point_pose(g, x.vehicle, 0.0);
    const PathCursor cursor = seg.project_global(cp.position(), cp.heading_rad).cursor;
    const double steer = predictive.evaluate(x, seg, cursor, 1.0, v, h, &profile).steer_rad;
    // Hold that command over the horizon, as the averaging assumes.
    PredictedState y = x;
    for (int k = 0; k < h.steps; ++k) y = model.step(y, steer, v, h.step_s);
    const Pose2 end = trailer_point_pose(g, y.vehicle, 0.0);
    const double s_end = seg.project_global(end.position(), end.heading_rad).s_m;
    shortfall[lead] = (profile.articulation_at(s_end) - y.vehicle.articulation_rad) / slope0;
    advance_m = (s_end - s0) / h.steps;  // the trailer's travel per predicted step
  }
  std::printf("horizon ends behind the profile's ramp by %.4f m with the feed-forward read at each step's end, "
              "%.4f m read at its start (the trailer's step: %.4f m)\n", shortfall[1], shortfall[0], advance_m);
  // The greedy sequence moves one step along the ramp; the lateral law's
  // feedback inside the horizon takes part of that back (the predicted
  // trailer turns earlier), so the end moves by most of a step, not all.
  EXPECT_GT(shortfall[0] - shortfall[1], 0.5 * advance_m);
  EXPECT_LT(shortfall[0] - shortfall[1], 1.2 * advance_m);
}

// --- stopping at the end despite delays (TrackingParams::overshoot_tolerance_m)

namespace {

// A 30 m straight in one gear at 1.5 m/s with 0.1 s of sensing and 0.1 s of
// actuation delay.
Scenario delayed_stop_scenario(Direction dir) {
  Scenario sc;
  sc.name = "delayed-stop";
  const double m = dir == Direction::kForward ? 1.0 : -1.0;
  sc.path = {{dir, {{0, 0, 0, 0}, {m * 30, 0, 0, 0}}}};
  sc.speed_mps = 1.5;
  sc.duration_s = 120.0;
  sc.measurement.delay_s = 0.1;
  sc.measurement.actuation_delay_s = 0.1;
  return sc;
}

}  // namespace

TEST(EndOfPath, DelaysMakeTheStopLateAndTheVehicleCreepsBack) {
  // With 0.1 s of sensing and 0.1 s of actuation delay at 1.5 m/s every stop
  // planned from measurements comes about speed x delay late. The controller
  // must come back to the end point rather than finish where it stopped.
  for (Direction dir : {Direction::kForward, Direction::kBackward}) {
    const Scenario sc = delayed_stop_scenario(dir);
    Scenario no_return = sc;
    no_return.predictive.tracking.overshoot_tolerance_m = 1.0;  // finishes wherever it stands
    const RunResult with = run_scenario(sc), without = run_scenario(no_return);
    ASSERT_TRUE(with.summary.reached_end) << with.summary.end_reason;
    EXPECT_LE(with.summary.end_distance_m, sc.predictive.tracking.overshoot_tolerance_m + 0.005);
    // The mechanism is what makes the difference: without it the stop is
    // late by about speed x total delay.
    EXPECT_GT(without.summary.end_distance_m, 0.1);
    EXPECT_FALSE(with.summary.jackknifed);
  }
}

TEST(EndOfPath, ACreepBacksOwnLateStopShortOfTheEndIsJudgedThereNotHunted) {
  // 0.5 s of delay in all: the creep back (5 cm/s) stops about 2.5 cm short
  // of the end. Approached again from there, the stop profile reaches
  // 12 cm/s and overshoots by 5 cm, past the overshoot tolerance, so the
  // vehicle crept back again: it hunted about the end until the time ran
  // out. The second creep back's stop is now judged where it stands.
  for (Direction dir : {Direction::kForward, Direction::kBackward}) {
    Scenario sc = delayed_stop_scenario(dir);
    sc.speed_mps = 1.0;
    sc.measurement.delay_s = 0.3;
    sc.measurement.actuation_delay_s = 0.2;
    const RunResult r = run_scenario(sc);
    ASSERT_TRUE(r.summary.reached_end) << r.summary.end_reason;
    EXPECT_LE(r.summary.end_distance_m, sc.predictive.tracking.overshoot_tolerance_m + 0.005);
    // Reversals of the commanded speed: creep back, drive on, creep back,
    // where the vehicle hunted dozens of times.
    int reversals = 0;
    double last_sign = 0.0;
    for (const TraceRow& row : r.trace) {
      if (row.speed_command_mps == 0.0) continue;
      const double sign = row.speed_command_mps > 0.0 ? 1.0 : -1.0;
      if (last_sign != 0.0 && sign != last_sign) ++reversals;
      last_sign = sign;
    }
    EXPECT_LE(reversals, 3) << (dir == Direction::kForward ? "forward" : "backward");
  }
}

// Engaged (or stopped) metres past the end with the wheels at a lock: a
// creep back with the steering held, as a late stop's few centimetres get,
// would jackknife the trailer (5 m at 0.6 rad did). Where the model says
// the creep would turn the articulation too far, the paper's method pulls
// away and makes the approach again; a peer, which has no retry, finishes
// there, the end missed.
TEST(EndOfPath, FarPastTheEndItApproachesAgainOrFinishesRatherThanCreepBlind) {
  const VehicleGeometry g;
  const Path path({{Direction::kForward, {{0, 0, 0, 0}, {20, 0, 0, 0}}}});
  struct Outcome {
    Command last;
    double max_articulation_rad = 0.0, moved_m = 0.0;
  };
  auto drive = [&](TrackingController& c, double past_m, double steer_rad) {
    KinematicPlant plant(g, {});
    const VehicleState start = state_from_trailer(g, {20.0 + past_m, 0.0, 0.0}, 0.05);
    plant.reset(start, steer_rad, 0.0);
    c.reset({0.0, plant.state(), 0.0, steer_rad});
    Outcome o;
    for (int k = 0; k < 10000; ++k) {
      o.last = c.step({k * 0.02, plant.state(), plant.speed_mps(), plant.steer_rad()});
      if (o.last.status != ControlStatus::kOk) break;
      plant.advance({o.last.steer_rad, o.last.speed_mps}, 0.02);
      o.max_articulation_rad = std::max(o.max_articulation_rad, std::abs(plant.state().articulation_rad));
    }
    o.moved_m = std::hypot(plant.state().x_m - start.x_m, plant.state().y_m - start.y_m);
    return o;
  };
  for (double past_m : {2.0, 5.0, 8.0}) {
    for (double steer_rad : {0.3, 0.6}) {
      PredictiveParams p;
      p.tracking.speed.cruise_mps = 1.0;
      PredictiveTrailerController paper(g, path, p);
      const Outcome again = drive(paper, past_m, steer_rad);
      EXPECT_EQ(again.last.status, ControlStatus::kFinished) << past_m << " m, " << to_string(again.last.status);
      EXPECT_TRUE(again.last.end_within_tolerance) << past_m << " m: miss " << again.last.end_miss_m;
      EXPECT_EQ(again.last.end_retries, 1) << past_m << " m";
      EXPECT_LT(again.max_articulation_rad, 0.3) << past_m << " m";

      auto peer = make_baseline_controller("stanley-trailer", g, path, BaselineParams{});
      const Outcome stopped = drive(*peer, past_m, steer_rad);
      EXPECT_EQ(stopped.last.status, ControlStatus::kFinished) << past_m << " m, " << to_string(stopped.last.status);
      EXPECT_FALSE(stopped.last.end_within_tolerance) << past_m << " m";
      EXPECT_NEAR(stopped.last.end_miss_m, past_m, 0.01) << past_m << " m";
      EXPECT_LT(stopped.moved_m, 0.01) << past_m << " m";
    }
  }
  // A late stop's distance past it is still crept back, retries or not,
  // and so is a metre at a small steering angle.
  PredictiveParams p;
  p.tracking.speed.cruise_mps = 1.0;
  p.tracking.end_retries = 0;
  PredictiveTrailerController no_retry(g, path, p);
  const Outcome crept = drive(no_retry, 0.3, 0.0);
  EXPECT_EQ(crept.last.status, ControlStatus::kFinished) << to_string(crept.last.status);
  EXPECT_TRUE(crept.last.end_within_tolerance) << crept.last.end_miss_m;
  EXPECT_NEAR(crept.moved_m, 0.3, 0.05);
  PredictiveTrailerController metre(g, path, p);
  const Outcome back = drive(metre, 1.0, 0.05);
  EXPECT_EQ(back.last.status, ControlStatus::kFinished) << to_string(back.last.status);
  EXPECT_TRUE(back.last.end_within_tolerance) << back.last.end_miss_m;
  EXPECT_EQ(back.last.end_retries, 0);
  EXPECT_NEAR(back.moved_m, 1.0, 0.05);
}

TEST(EndOfPath, AWheelSpeedJitteringAroundZeroStillEndsTheRun) {
  // A stopped vehicle's speed signal is rarely exactly zero: MuJoCo's
  // contacts creep at about +-1.2 mm/s, a wheel-speed sensor dithers. The
  // end must still be judged, at the same place as with a clean signal.
  Scenario sc;
  sc.name = "jittery-stop";
  sc.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}}}};
  const Path path(sc.path);
  const double stop_mps = TrackingParams{}.stopped_speed_mps;
  auto run = [&](double jitter_mps) {
    PredictiveTrailerController c(sc.vehicle, path, PredictiveParams{});
    KinematicPlant plant(sc.vehicle, {});
    plant.reset(initial_state(sc), 0.0, 0.0);
    c.reset({0.0, plant.state(), 0.0, 0.0});
    for (int k = 0; k < 3000; ++k) {
      // Crosses the stop threshold both ways every few samples.
      const double jitter = jitter_mps * std::sin(2.0 * kPi * k / 7.0);
      const Command cmd = c.step({k * 0.02, plant.state(), plant.speed_mps() + jitter, plant.steer_rad()});
      if (cmd.status == ControlStatus::kFinished) return std::optional<VehicleState>(plant.state());
      EXPECT_EQ(cmd.status, ControlStatus::kOk) << k;
      plant.advance({cmd.steer_rad, cmd.speed_mps}, 0.02);
    }
    return std::optional<VehicleState>();
  };
  const auto clean = run(0.0), jittery = run(1.2 * stop_mps);
  ASSERT_TRUE(clean.has_value());
  ASSERT_TRUE(jittery.has_value()) << "the settle window restarted on every jitter above the stop threshold";
  EXPECT_NEAR(jittery->x_m, clean->x_m, 0.005);
  EXPECT_NEAR(jittery->y_m, clean->y_m, 0.005);
  // A reading that swings to 15 mm/s is motion, not dither: the band is
  // bounded, and such a stop is never judged.
  EXPECT_FALSE(run(15.0 * stop_mps).has_value());
}

// --- end retries (TrackingParams::end_retries)

namespace {

// A short reversing line started 0.6 m off: too short for the law to settle,
// so one approach stops 6 cm beside the end point. Joining along a plan from
// the start (PredictiveParams::plan_from_start) would reach it within 5 mm on
// the first approach: the plan is off here, where the retry is under test.
Scenario short_dock(int retries) {
  Scenario sc;
  sc.name = "short-dock";
  sc.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}}}};
  sc.start.reference = StartSpec::Reference::kTrailer;
  sc.start.pose = {0.0, 0.6, 0.0};
  sc.duration_s = 200.0;
  sc.predictive.tracking.end_retries = retries;
  sc.predictive.plan_from_start = false;
  return sc;
}

}  // namespace

TEST(EndRetry, AMissedDockIsApproachedAgainUntilWithinTolerance) {
  const RunResult once = run_scenario(short_dock(0));
  ASSERT_TRUE(once.summary.reached_end);
  ASSERT_GT(once.summary.end_distance_m, 0.05) << "the scenario must miss on one approach";
  EXPECT_EQ(once.summary.end_retries, 0);

  const RunResult again = run_scenario(short_dock(2));
  ASSERT_TRUE(again.summary.reached_end);
  EXPECT_FALSE(again.summary.jackknifed);
  EXPECT_GE(again.summary.end_retries, 1);
  EXPECT_LE(again.summary.end_distance_m, 0.05);
  // The retry pulls away forward along the same segment, staying on it, and
  // comes back in reverse.
  bool pulled_away = false, came_back = false;
  double worst_during_retry = 0.0;
  for (const TraceRow& r : again.trace) {
    if (r.t_s <= once.summary.sim_time_s) continue;
    EXPECT_EQ(r.segment, 0u);
    if (r.speed_mps > 0.1) pulled_away = true;
    if (pulled_away && r.speed_mps < -0.1) came_back = true;
    worst_during_retry = std::max(worst_during_retry, std::abs(r.lateral_error_m));
  }
  EXPECT_TRUE(pulled_away);
  EXPECT_TRUE(came_back);
  EXPECT_LT(worst_during_retry, 0.15);
}

TEST(EndRetry, ANoisySensorDoesNotAcceptAStopOutsideTheTolerance) {
  // With a 2 cm / 0.5 deg sensor the trailer axle's measured position scatters
  // by several centimetres; the stop must be judged on the truth's side:
  // every run that finishes is within the tolerance in truth.
  int finished = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    Scenario sc = short_dock(3);
    sc.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-16, 0, 0, 0}}}};
    sc.start.pose = {0.0, 0.4, 0.0};
    sc.measurement.position_noise_m = 0.02;
    sc.measurement.heading_noise_rad = 0.0087;
    sc.measurement.articulation_noise_rad = 0.0087;
    sc.measurement.seed = seed;
    const RunSummary r = run_scenario(sc).summary;
    EXPECT_FALSE(r.jackknifed) << "seed " << seed;
    if (r.end_reason != "reached_end") continue;
    ++finished;
    EXPECT_LE(r.end_distance_m, sc.predictive.tracking.end_tolerance_m) << "seed " << seed;
  }
  EXPECT_GE(finished, 7);
}

TEST(EndRetry, ThePeersDoNotRetryUnlessAsked) {
  // Their laws leave an offset at the end that a new approach repeats. With
  // softer gains than their defaults (their defaults before 2026-12-18) the
  // first approach misses here, so a retry, when asked for, is taken.
  Scenario sc = short_dock(0);
  sc.predictive.tracking.end_retries.reset();
  sc.baseline.hitch_gain_per_m = 1.0 / sc.vehicle.tractor_wheelbase_m;
  sc.baseline.lookahead_m = std::max(0.8 * sc.vehicle.trailer_wheelbase_m, 2.0 * sc.vehicle.tractor_wheelbase_m);
  EXPECT_EQ(run_scenario(sc, "pure-pursuit-trailer").summary.end_retries, 0);
  EXPECT_GE(run_scenario(sc, "lombard2026").summary.end_retries, 1);
  sc.predictive.tracking.end_retries = 1;
  EXPECT_EQ(run_scenario(sc, "pure-pursuit-trailer").summary.end_retries, 1);
}

TEST(EndRetry, ResetAfterARetryStartsAfresh) {
  // One controller, two closed loops: the second must repeat the first.
  const Scenario sc = short_dock(2);
  const Path path(sc.path);
  auto controller = make_controller(sc, path, "");
  auto plant_a = make_plant(sc, ""), plant_b = make_plant(sc, "");
  const RunResult a = run_closed_loop(sc, path, *controller, *plant_a);
  const RunResult b = run_closed_loop(sc, path, *controller, *plant_b);
  ASSERT_GE(a.summary.end_retries, 1);
  EXPECT_EQ(a.summary.end_retries, b.summary.end_retries);
  EXPECT_EQ(a.summary.end_distance_m, b.summary.end_distance_m);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) ASSERT_EQ(a.trace[i].segment, b.trace[i].segment) << i;
}

TEST(EndRetry, RefusesUnusableParameters) {
  const Path path({{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}}}});
  for (auto bad : std::vector<void (*)(TrackingParams&)>{
           [](TrackingParams& t) { t.end_retries = -1; }, [](TrackingParams& t) { t.end_retries = 11; },
           [](TrackingParams& t) { t.end_tolerance_m = 0.0; }, [](TrackingParams& t) { t.retry_distance_m = -1.0; },
           [](TrackingParams& t) { t.measurement_filter_gain = 0.0; },
           [](TrackingParams& t) { t.end_tolerance_m = 0.5 * t.speed.stop_tolerance_m; }}) {
    PredictiveParams p;
    bad(p.tracking);
    EXPECT_THROW(PredictiveTrailerController(VehicleGeometry{}, path, p), std::invalid_argument);
  }
}

// --- the hitch offset's transient (lateral/anticipation.hpp)

TEST(HitchTransient, IsTheSteadyStateOnACircleAndForAnAxleHitch) {
  const std::vector<double> circle(200, 0.04), bend = [] {
    std::vector<double> k(200);
    for (std::size_t i = 0; i < k.size(); ++i) k[i] = 0.05 * std::sin(0.05 * static_cast<double>(i));
    return k;
  }();
  VehicleGeometry off_axle;
  off_axle.hitch_offset_m = 0.9;
  VehicleGeometry on_axle, barely_off;
  on_axle.hitch_offset_m = 0.01;  // below kMinTransientHitchOffsetM
  barely_off.hitch_offset_m = 0.03;
  for (double gear : {1.0, -1.0}) {
    const std::vector<double> a = path_articulation_profile(off_axle, circle, 0.1, gear);
    ASSERT_EQ(a.size(), circle.size());
    for (double phi : a) EXPECT_NEAR(phi, steady_state_articulation(off_axle, 0.04), 1e-9);
    const std::vector<double> b = path_articulation_profile(on_axle, bend, 0.1, gear);
    ASSERT_EQ(b.size(), bend.size());
    for (std::size_t i = 0; i < bend.size(); ++i)
      EXPECT_NEAR(b[i], steady_state_articulation(on_axle, bend[i]), 1e-12);
    // Just above the threshold the correction is about M dphi/ds: on this
    // bend (kappa = 0.05 sin(0.5 s)) dphi/ds of the steady state peaks near
    // L2 * 0.025 1/m^2 = 0.16 rad/m, so about 4.7 mrad for M = 3 cm.
    const std::vector<double> c = path_articulation_profile(barely_off, bend, 0.1, gear);
    ASSERT_EQ(c.size(), bend.size());
    double largest = 0.0, steepest = 0.0;
    for (std::size_t i = 0; i < bend.size(); ++i) {
      largest = std::max(largest, std::abs(c[i] - steady_state_articulation(barely_off, bend[i])));
      if (i > 0)
        steepest = std::max(steepest, std::abs(steady_state_articulation(barely_off, bend[i]) -
                                               steady_state_articulation(barely_off, bend[i - 1])) /
                                          0.1);
    }
    EXPECT_NEAR(largest, barely_off.hitch_offset_m * steepest, 0.05 * barely_off.hitch_offset_m * steepest);
  }
}

TEST(HitchTransient, DrivingTheModelWithTheProfileKeepsTheTrailerOnThePath) {
  // Independent of the profile's derivation: take its articulation phi(s),
  // ask the model's own articulation equation for the tractor curvature that
  // produces dphi/ds, drive the model with it (RK4) and watch the trailer
  // axle. It stays on the S-bend; with the steady state in place of the
  // profile it does not. Forward with M < 0 is the profile's stable side, so
  // an open-loop drive does not diverge.
  VehicleGeometry g;
  g.hitch_offset_m = -0.8;
  g.trailer_wheelbase_m = 5.0;
  const double step = 0.05;
  const std::size_t n = 1200;  // 60 m
  std::vector<double> kb(n);
  for (std::size_t i = 0; i < n; ++i) kb[i] = 0.06 * std::sin(2.0 * kPi * static_cast<double>(i) * step / 30.0);
  const std::vector<double> exact = path_articulation_profile(g, kb, step, 1.0);
  std::vector<double> steady(n);
  for (std::size_t i = 0; i < n; ++i) steady[i] = steady_state_articulation(g, kb[i]);

  auto worst_heading_drift = [&](const std::vector<double>& phi) {
    // The trailer's heading after travelling s is the integral of kb: compare.
    VehicleState x{0.0, 0.0, phi[0], phi[0]};  // trailer heading 0
    double trailer_s = 0.0, path_heading = 0.0, worst = 0.0;
    const double dt = 0.005, v = 1.0;
    while (trailer_s < (n - 2) * step) {
      const double f = trailer_s / step;
      const auto i = static_cast<std::size_t>(f);
      const double slope = (phi[i + 1] - phi[i]) / step;
      const double p = x.articulation_rad;
      const double L2 = g.trailer_wheelbase_m, M = g.hitch_offset_m;
      // dphi/dt = v (k1 (1 + M/L2 cos p) - sin p / L2) = slope * trailer speed, solved for k1
      // (trailer speed v (cos p + M k1 sin p) is linear in k1 too).
      const double k1 = (slope * std::cos(p) + std::sin(p) / L2) / (1.0 + (M / L2) * std::cos(p) - slope * M * std::sin(p));
      const double trailer_speed = v * (std::cos(p) + M * k1 * std::sin(p));
      x = rk4_step(g, x, v, k1, dt);
      const double k_here = kb[i] + (f - static_cast<double>(i)) * (kb[i + 1] - kb[i]);
      path_heading += k_here * trailer_speed * dt;
      trailer_s += trailer_speed * dt;
      worst = std::max(worst, std::abs(wrap_angle(x.trailer_heading() - path_heading)));
    }
    return worst;
  };
  const double with_profile = worst_heading_drift(exact), with_steady = worst_heading_drift(steady);
  EXPECT_LT(with_profile, 2e-3);
  EXPECT_GT(with_steady, 5.0 * with_profile);
}

TEST(HitchTransient, AnOffAxleHitchTracksACurvingPathCloser) {
  // Closed loop, forward and reversing, on an S-bend with a hitch 0.9 m
  // behind the axle: the transient feed-forward leaves a much smaller error
  // (measured: 4 against 50 mm rms forward, 13 against 64 reversing).
  for (Direction dir : {Direction::kForward, Direction::kBackward}) {
    Scenario sc;
    sc.name = "s-bend";
    sc.vehicle.hitch_offset_m = 0.9;
    const double m = dir == Direction::kForward ? 1.0 : -1.0;
    // Within the controller's reach (no feasibility warning): beyond it the
    // articulation limit clips the profile and the comparison says little.
    sc.path = {{dir, {{0, 0, 0, 0}, {m * 15, 2, 0.25, 0}, {m * 30, 0, -0.25, 0}, {m * 45, -2, 0, 0}, {m * 60, -2, 0, 0}}}};
    sc.duration_s = 200.0;
    sc.predictive.tracking.end_retries = 0;
    // The transient against the steady state alone: the articulation plan,
    // which models the hitch offset itself, would take over where the
    // steady state's profile falls short (test_articulation_plan.cpp).
    sc.predictive.plan_beyond_reach = false;
    Scenario plain = sc;
    plain.predictive.hitch_transient = false;
    const RunSummary a = run_scenario(sc).summary, b = run_scenario(plain).summary;
    ASSERT_TRUE(a.reached_end) << to_string(dir);
    ASSERT_TRUE(b.reached_end) << to_string(dir);
    EXPECT_LT(a.lateral_error.rms, 0.5 * b.lateral_error.rms) << to_string(dir);
  }
}

// --- latency compensation (TrackingParams::latency_compensation_s)

namespace {

Scenario delayed(Scenario sc, double sensing_s, double actuation_s, double compensated_s) {
  sc.measurement.delay_s = sensing_s;
  sc.measurement.actuation_delay_s = actuation_s;
  sc.predictive.tracking.latency_compensation_s = compensated_s;
  return sc;
}

// Largest gap between two runs' lateral errors at the control point, the
// second read `shift` rows later, over the first's rows.
double largest_gap_m(const RunResult& a, const RunResult& b, std::size_t shift) {
  double gap = 0.0;
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    const std::size_t j = std::min(i + shift, b.trace.size() - 1);
    gap = std::max(gap, std::abs(a.trace[i].lateral_error_m - b.trace[j].lateral_error_m));
  }
  return gap;
}

}  // namespace

TEST(Latency, PredictsTheStateTheSentCommandsLeadTo) {
  // Open loop against the plant itself (its own integrator, steps and
  // ramps): the state measured d periods ago, carried across d periods with
  // the commands sent since, is the state now.
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  constexpr int d = 5;
  constexpr double period = 0.02;
  PredictiveParams p;
  p.tracking.latency_compensation_s = d * period;
  PredictiveTrailerController c(sc.vehicle, path, p);
  KinematicPlant plant(sc.vehicle, {});
  plant.reset(initial_state(sc), 0.0, 0.0);
  std::vector<Measurement> truth;
  c.reset({0.0, plant.state(), 0.0, 0.0});
  double worst_m = 0.0, worst_rad = 0.0;
  for (int k = 0; k < 2500; ++k) {
    truth.push_back({k * period, plant.state(), plant.speed_mps(), plant.steer_rad()});
    if (k >= d) {
      Measurement old = truth[k - d];
      old.time_s = k * period;
      const Measurement now = c.across_latency(old);
      const VehicleState& s = truth[k].state;
      worst_m = std::max(worst_m, std::hypot(now.state.x_m - s.x_m, now.state.y_m - s.y_m));
      worst_rad = std::max({worst_rad, std::abs(now.state.heading_rad - s.heading_rad),
                            std::abs(now.state.articulation_rad - s.articulation_rad),
                            std::abs(now.steer_rad - truth[k].steer_rad)});
      // Speed and time stay the measurement's.
      EXPECT_EQ(now.speed_mps, old.speed_mps);
      EXPECT_EQ(now.time_s, old.time_s);
    }
    const Command cmd = c.step(truth[k]);
    plant.advance({cmd.steer_rad, cmd.speed_mps}, period);
  }
  EXPECT_LT(worst_m, 1e-3);
  EXPECT_LT(worst_rad, 1e-3);
  // Measured without the carry, the same states are far apart: the test sees it.
  double uncarried_m = 0.0;
  for (int k = d; k < 2500; ++k)
    uncarried_m = std::max(uncarried_m, std::hypot(truth[k - d].state.x_m - truth[k].state.x_m,
                                                   truth[k - d].state.y_m - truth[k].state.y_m));
  EXPECT_GT(uncarried_m, 0.05);
}

TEST(Latency, CompensatedDelaysOnTheKinematicPlantDriveAsWithoutThem) {
  // With the latency known, the delayed loop is the delay-free one shifted
  // by the actuation delay: the rig stands still for it, then moves as the
  // delay-free rig did.
  Scenario line;
  line.name = "line-forward-offset";
  line.path = {{Direction::kForward, {{0, 0, 0, 0}, {40, 0, 0, 0}}}};
  line.start.pose = {0.0, 1.0, 0.0};
  line.duration_s = 80.0;
  for (const Scenario& base : {docking_scenario(), line}) {
    const RunResult clean = run_scenario(base);
    const RunResult compensated = run_scenario(delayed(base, 0.1, 0.1, 0.2));
    const RunResult uncompensated = run_scenario(delayed(base, 0.1, 0.1, 0.0));
    ASSERT_TRUE(clean.summary.reached_end && compensated.summary.reached_end) << base.name;
    const std::size_t shift = 5;  // the actuation delay in 20 ms periods
    const double gap_m = largest_gap_m(clean, compensated, shift);
    const double uncompensated_gap_m = largest_gap_m(clean, uncompensated, shift);
    std::printf("%s: largest gap to the delay-free run %.1f mm compensated, %.1f mm uncompensated\n",
                base.name.c_str(), 1000.0 * gap_m, 1000.0 * uncompensated_gap_m);
    EXPECT_LT(gap_m, 0.002) << base.name;
    EXPECT_GT(uncompensated_gap_m, 5.0 * gap_m) << base.name;
    // The end is judged on measurements, which arrive a sensing delay late.
    EXPECT_NEAR(compensated.summary.sim_time_s, clean.summary.sim_time_s + 0.2, 0.03) << base.name;
  }
}

TEST(Latency, ZeroCarriesNothing) {
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  PredictiveTrailerController c(sc.vehicle, path, PredictiveParams{});
  KinematicPlant plant(sc.vehicle, {});
  plant.reset(initial_state(sc), 0.0, 0.0);
  c.reset({0.0, plant.state(), 0.0, 0.0});
  for (int k = 0; k < 500; ++k) {
    const Measurement m{k * 0.02, plant.state(), plant.speed_mps(), plant.steer_rad()};
    const Command cmd = c.step(m);
    plant.advance({cmd.steer_rad, cmd.speed_mps}, 0.02);
    // Any measurement, not only the one just stepped on.
    Measurement other = m;
    other.state.x_m += 1.0, other.state.articulation_rad += 0.1, other.steer_rad = 0.2, other.time_s += 0.5;
    const Measurement same = c.across_latency(other);
    ASSERT_EQ(same.state.x_m, other.state.x_m);
    ASSERT_EQ(same.state.y_m, other.state.y_m);
    ASSERT_EQ(same.state.heading_rad, other.state.heading_rad);
    ASSERT_EQ(same.state.articulation_rad, other.state.articulation_rad);
    ASSERT_EQ(same.steer_rad, other.steer_rad);
  }
}

TEST(Latency, StepStaysAllocationFreeAndABackStepHoldsTheLastCommand) {
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  PredictiveParams p;
  p.tracking.latency_compensation_s = 0.3;
  PredictiveTrailerController c(sc.vehicle, path, p);
  KinematicPlant plant(sc.vehicle, {});
  plant.reset(initial_state(sc), 0.0, 0.0);
  c.reset({0.0, plant.state(), 0.0, 0.0});
  Command last;
  const long before = g_allocations.load();
  for (int k = 0; k <= 1500; ++k) {
    last = c.step({k * 0.02, plant.state(), plant.speed_mps(), plant.steer_rad()});
    ASSERT_TRUE(std::isfinite(last.steer_rad) && std::isfinite(last.speed_mps));
    plant.advance({last.steer_rad, last.speed_mps}, 0.02);
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  ASSERT_GT(std::abs(last.speed_mps), 0.5);
  // Back at t = 1 s, the commands sent before it are gone (the ring keeps
  // one latency's worth): the span is carried with the last command sent,
  // as the plant moves when it is held.
  const Measurement back{1.0, plant.state(), plant.speed_mps(), plant.steer_rad()};
  const Command held = c.step(back);
  Measurement later = back;
  later.time_s = 1.0 + 1e-9;  // the command of the back step adds no span
  const Measurement carried = c.across_latency(later);
  KinematicPlant reference(sc.vehicle, {});
  reference.reset(back.state, back.steer_rad, back.speed_mps);
  reference.advance({last.steer_rad, last.speed_mps}, 0.3);
  EXPECT_LT(std::hypot(carried.state.x_m - reference.state().x_m, carried.state.y_m - reference.state().y_m), 2e-3);
  EXPECT_NEAR(carried.state.articulation_rad, reference.state().articulation_rad, 1e-3);
  // Driven on from there, the commands kept are the new ones: the state
  // measured 0.3 s ago, carried, is again the state now.
  plant.advance({held.steer_rad, held.speed_mps}, 0.02);
  std::vector<Measurement> seen;
  seen.reserve(60);
  for (int k = 1; k <= 60; ++k) {
    seen.push_back({1.0 + k * 0.02, plant.state(), plant.speed_mps(), plant.steer_rad()});
    const Command cmd = c.step(seen.back());
    plant.advance({cmd.steer_rad, cmd.speed_mps}, 0.02);
  }
  Measurement old = seen[seen.size() - 15];  // taken 0.3 s before the plant state now
  old.time_s = 1.0 + 61 * 0.02;
  const Measurement now = c.across_latency(old);
  // (1.7 mm when the back step was made to keep the later commands)
  const double miss_m = std::hypot(now.state.x_m - plant.state().x_m, now.state.y_m - plant.state().y_m);
  std::printf("carried after the back step: %.1f um from the plant\n", 1e6 * miss_m);
  EXPECT_LT(miss_m, 2e-4);
}

TEST(Latency, ANonFiniteTimeIsNotKeptAmongTheCommands) {
  // A measurement with a NaN time gets a safe stop and leaves the commands
  // kept as they were: the prediction right after it is the one of a
  // controller that never saw it.
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  PredictiveParams p;
  p.tracking.latency_compensation_s = 0.2;
  PredictiveTrailerController glitched(sc.vehicle, path, p), clean(sc.vehicle, path, p);
  KinematicPlant plant(sc.vehicle, {});
  plant.reset(initial_state(sc), 0.0, 0.0);
  glitched.reset({0.0, plant.state(), 0.0, 0.0});
  clean.reset({0.0, plant.state(), 0.0, 0.0});
  Measurement m;
  for (int k = 0; k < 200; ++k) {
    m = {k * 0.02, plant.state(), plant.speed_mps(), plant.steer_rad()};
    const Command cmd = clean.step(m);
    (void)glitched.step(m);
    plant.advance({cmd.steer_rad, cmd.speed_mps}, 0.02);
  }
  Measurement bad = m;
  bad.time_s = std::nan("");
  EXPECT_EQ(glitched.step(bad).status, ControlStatus::kInvalidMeasurement);
  const Measurement next{m.time_s + 0.02, plant.state(), plant.speed_mps(), plant.steer_rad()};
  const Measurement a = glitched.across_latency(next), b = clean.across_latency(next);
  EXPECT_EQ(a.state.x_m, b.state.x_m);
  EXPECT_EQ(a.state.articulation_rad, b.state.articulation_rad);
  EXPECT_EQ(a.steer_rad, b.steer_rad);
}

TEST(Latency, RefusesALatencyOutsideZeroToOneSecond) {
  const Path path({{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}}}});
  for (double bad : {-0.01, 1.01, std::nan("")}) {
    PredictiveParams p;
    p.tracking.latency_compensation_s = bad;
    try {
      PredictiveTrailerController c(VehicleGeometry{}, path, p);
      ADD_FAILURE() << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("latency_compensation"), std::string::npos) << e.what();
    }
  }
}

TEST(Latency, CompensatedTheStopIsOnTimeWithoutCreepingBack) {
  // The case of EndOfPath.DelaysMakeTheStopLateAndTheVehicleCreepsBack with
  // the latency known: the stop is planned from where the vehicle will be,
  // so it comes where it should, with no creep back needed.
  for (Direction dir : {Direction::kForward, Direction::kBackward}) {
    Scenario sc = delayed_stop_scenario(dir);
    sc.predictive.tracking.latency_compensation_s = 0.2;
    sc.predictive.tracking.overshoot_tolerance_m = 1.0;  // finishes wherever it stands
    const RunResult r = run_scenario(sc);
    ASSERT_TRUE(r.summary.reached_end) << r.summary.end_reason;
    EXPECT_LT(r.summary.end_distance_m, 2.0 * sc.predictive.tracking.speed.stop_tolerance_m);
  }
}

// What an embedder's loop may do that the simulator never does: call before
// reset(), engage on a moving vehicle, read the same sample twice, send an
// articulation on another branch, step the clock back.
namespace {

PredictiveTrailerController line_controller(const VehicleGeometry& g) {
  PredictiveParams p;
  p.tracking.speed.cruise_mps = 1.0;
  return PredictiveTrailerController(g, Path({{Direction::kForward, {{0, 0, 0, 0}, {40, 0, 0, 0}}}}), p);
}

Measurement on_line(const VehicleGeometry& g, double t, double speed) {
  return {t, state_from_trailer(g, {5.0, 0.1, 0.0}, 0.0), speed, 0.0};
}

}  // namespace

TEST(EmbeddingContract, AStepBeforeResetIsASafeStop) {
  const VehicleGeometry g;
  PredictiveTrailerController c = line_controller(g);
  const Measurement m = on_line(g, 0.0, 0.0);
  const Command before = c.step(m);
  EXPECT_EQ(before.status, ControlStatus::kNotReset);
  EXPECT_EQ(before.speed_mps, 0.0);
  EXPECT_STREQ(to_string(before.status), "not-reset");
  c.reset(m);
  EXPECT_EQ(c.step(m).status, ControlStatus::kOk);
}

// A controller whose own part of reset() throws (an allocation, a plan):
// the reset did not happen, so step() safe-stops rather than driving on
// the old run's state with the new run's progress; a later reset() that
// completes drives again.
TEST(EmbeddingContract, AResetThatThrowsLeavesTheControllerNotReset) {
  class ThrowingReset final : public TrackingController {
   public:
    using TrackingController::TrackingController;
    std::string_view name() const override { return "throwing-reset"; }
    bool fail = false;

   protected:
    void on_reset(const Measurement&, const PathProgress&) override {
      if (fail) throw std::bad_alloc();
    }
    SteeringDecision steer(const Measurement&, const PathProgress&, double) noexcept override { return {}; }
  };
  const VehicleGeometry g;
  ThrowingReset c(g, Path({{Direction::kForward, {{0, 0, 0, 0}, {40, 0, 0, 0}}}}), TrackingParams{});
  const Measurement m = on_line(g, 0.0, 0.0);
  c.reset(m);
  ASSERT_EQ(c.step(m).status, ControlStatus::kOk);
  c.fail = true;
  EXPECT_THROW(c.reset(on_line(g, 0.02, 0.0)), std::bad_alloc);
  const Command after = c.step(on_line(g, 0.04, 0.0));
  EXPECT_EQ(after.status, ControlStatus::kNotReset);
  EXPECT_EQ(after.speed_mps, 0.0);
  c.fail = false;
  c.reset(on_line(g, 0.06, 0.0));
  EXPECT_EQ(c.step(on_line(g, 0.08, 0.0)).status, ControlStatus::kOk);
}

TEST(EmbeddingContract, EngagedOnAMovingVehicleTheSpeedCommandStartsFromItsSpeed) {
  const VehicleGeometry g;
  const double per_period = TrackingParams{}.speed.max_accel_mps2 * 0.02;
  for (double speed : {1.0, 0.5}) {
    PredictiveTrailerController c = line_controller(g);
    c.reset(on_line(g, 0.0, speed));
    const Command cmd = c.step(on_line(g, 0.02, speed));
    EXPECT_EQ(cmd.status, ControlStatus::kOk);
    // Toward the cruise speed by at most one period's acceleration, not a brake to 0.008 m/s.
    EXPECT_NEAR(cmd.speed_mps, speed, per_period + 1e-12) << speed;
  }
  // Standing (below the dither band), it starts from a stop as before.
  PredictiveTrailerController c = line_controller(g);
  c.reset(on_line(g, 0.0, 0.005));
  EXPECT_LE(c.step(on_line(g, 0.02, 0.005)).speed_mps, per_period + 1e-12);
}

TEST(EmbeddingContract, TheSameSampleReadTwiceMovesNothing) {
  const VehicleGeometry g;
  PredictiveTrailerController c = line_controller(g);
  c.reset(on_line(g, 0.0, 0.0));
  const Command first = c.step(on_line(g, 0.0, 0.0));
  const Command second = c.step(on_line(g, 0.02, 0.0));
  ASSERT_GT(second.speed_mps, first.speed_mps);
  // A 10 Hz localisation read by a 50 Hz loop: no time passed, the speed holds.
  const Command again = c.step(on_line(g, 0.02, 0.0));
  EXPECT_EQ(again.speed_mps, second.speed_mps);
  EXPECT_EQ(c.step(on_line(g, 0.04, 0.0)).speed_mps, second.speed_mps + (second.speed_mps - first.speed_mps));

  // The filter keeps its estimate for it rather than restarting from the sample.
  MeasurementFilter f(g, 0.1);
  Measurement a = on_line(g, 0.0, 0.0), b = on_line(g, 0.02, 0.0);
  b.state.y_m += 0.2;
  f.update(a);
  const Measurement filtered = f.update(b);
  ASSERT_LT(filtered.state.y_m, b.state.y_m - 0.1);  // the jump is mostly filtered out
  const Measurement twice = f.update(b);
  EXPECT_EQ(twice.state.y_m, filtered.state.y_m);
  EXPECT_EQ(twice.state.articulation_rad, filtered.state.articulation_rad);
  // Another sample at that time is not the same one: the filter starts from it.
  Measurement other = b;
  other.state.y_m += 0.1;
  EXPECT_EQ(f.update(other).state.y_m, other.state.y_m);
}

TEST(EmbeddingContract, AnArticulationOnAnotherBranchIsTheSameAngle) {
  const VehicleGeometry g;
  PredictiveTrailerController a = line_controller(g), b = line_controller(g);
  Measurement m = on_line(g, 0.0, 0.0);
  m.state.articulation_rad = -0.05;
  Measurement turned = m;
  turned.state.articulation_rad = 2.0 * kPi - 0.05;  // two headings in [0, 2 pi) subtracted
  a.reset(m), b.reset(turned);
  for (int k = 0; k < 5; ++k) {
    m.time_s = turned.time_s = 0.02 * k;
    const Command ca = a.step(m), cb = b.step(turned);
    ASSERT_EQ(cb.status, ControlStatus::kOk) << k;
    EXPECT_NEAR(cb.steer_rad, ca.steer_rad, 1e-9) << k;
    EXPECT_NEAR(cb.speed_mps, ca.speed_mps, 1e-12) << k;
  }
  // Beyond any difference of two headings it is a broken sensor, not a branch.
  for (double broken : {7.0, -7.0, 1e6}) {
    Measurement bad = m;
    bad.state.articulation_rad = broken;
    EXPECT_EQ(b.step(bad).status, ControlStatus::kArticulationUnsafe) << broken;
  }
  Measurement inf = m;
  inf.state.articulation_rad = INFINITY;
  EXPECT_EQ(b.step(inf).status, ControlStatus::kInvalidMeasurement);
}

TEST(EmbeddingContract, ASampleReadTwiceIsJudgedOnceAtTheEnd) {
  // A noisy dock, the sensor read once per period or each sample five times
  // in a row at five times the loop rate (a 10 Hz localisation in a 50 Hz
  // loop): the end is judged on the same samples either way, so the same
  // decision at the same time.
  const VehicleGeometry g;
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  auto dock = [&](int reads, std::uint64_t seed) {
    PredictiveParams p;
    p.tracking.speed.cruise_mps = 1.0;
    PredictiveTrailerController c(g, path, p);
    KinematicPlant vehicle(g, {});
    vehicle.reset(state_from_trailer(g, {0.0, 0.0, 0.0}, 0.0), 0.0, 0.0);
    MeasurementSettings noise;
    // Noise enough that one window of samples cannot always tell within
    // from outside, so the count of samples decides when it can.
    noise.position_noise_m = 0.05;
    noise.seed = seed;
    MeasurementChannel channel(noise, 0.02);
    c.reset({0.0, vehicle.state(), 0.0, 0.0});
    for (int k = 0; k < 10000; ++k) {
      const Measurement m = channel.observe({k * 0.02, vehicle.state(), vehicle.speed_mps(), vehicle.steer_rad()});
      Command cmd;
      for (int r = 0; r < reads; ++r) cmd = c.step(m);
      if (cmd.status != ControlStatus::kOk) return std::make_pair(k, cmd);
      vehicle.advance({cmd.steer_rad, cmd.speed_mps}, 0.02);
    }
    return std::make_pair(-1, Command{});
  };
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    const auto once = dock(1, seed), five = dock(5, seed);
    ASSERT_EQ(once.second.status, ControlStatus::kFinished) << seed;
    EXPECT_EQ(five.second.status, ControlStatus::kFinished) << seed;
    EXPECT_EQ(five.first, once.first) << seed;
    EXPECT_EQ(five.second.end_retries, once.second.end_retries) << seed;
  }
}

TEST(EmbeddingContract, AClockSteppedBackAtTheDockStillFinishes) {
  // Docking on the kinematic model until the vehicle waits at the end to be
  // judged; from then on the clock reads 1000 s earlier (an NTP step).
  const VehicleGeometry g;
  PredictiveParams p;
  p.tracking.speed.cruise_mps = 1.0;
  const Scenario sc = docking_scenario();
  const Path path(sc.path);
  PredictiveTrailerController c(g, path, p);
  KinematicPlant vehicle(g, {});
  vehicle.reset(state_from_trailer(g, {0.0, 0.0, 0.0}, 0.0), 0.0, 0.0);
  const double period_s = 0.02;
  c.reset({0.0, vehicle.state(), 0.0, 0.0});
  double shift_s = 0.0;
  int waiting_since = -1;
  for (int k = 0; k < 10000; ++k) {
    const Measurement m{k * period_s - shift_s, vehicle.state(), vehicle.speed_mps(), vehicle.steer_rad()};
    const Command cmd = c.step(m);
    if (cmd.status == ControlStatus::kFinished) {
      ASSERT_GE(waiting_since, 0) << "finished before the clock was stepped back";
      // The window restarts: it fills again and is judged, within the
      // settle time's limit of four windows.
      EXPECT_LE((k - waiting_since) * period_s, 4.0 * TrackingParams{}.end_settle_s + 0.1);
      return;
    }
    ASSERT_EQ(cmd.status, ControlStatus::kOk) << k;
    const Pose2 axle = trailer_axle_pose(g, vehicle.state());
    if (waiting_since < 0 && cmd.mode == DrivingMode::kStopped && std::hypot(axle.x_m + 19.0, axle.y_m + 25.0) < 0.05 &&
        k * period_s > 20.0) {
      waiting_since = k;
      shift_s = 1000.0;
    }
    vehicle.advance({cmd.steer_rad, cmd.speed_mps}, period_s);
  }
  FAIL() << "never finished after the clock went back";
}

TEST(EmbeddingContract, TheFinishSaysWhetherTheEndWasWithinTolerance) {
  // Standing at the end of a line, beside it by `lateral_m`, with no retry:
  // the finish carries the settle window's miss and whether it is within
  // end_tolerance (0.05 m by default), until reset().
  const VehicleGeometry g;
  PredictiveParams p;
  p.tracking.speed.cruise_mps = 1.0;
  p.tracking.end_retries = 0;
  PredictiveTrailerController c(g, Path({{Direction::kForward, {{0, 0, 0, 0}, {20, 0, 0, 0}}}}), p);
  auto stand_beside_end = [&](double lateral_m) {
    const Measurement start{0.0, state_from_trailer(g, {20.0, lateral_m, 0.0}, 0.0), 0.0, 0.0};
    c.reset(start);
    for (int k = 0; k < 500; ++k) {
      Measurement m = start;
      m.time_s = k * 0.02;
      const Command cmd = c.step(m);
      if (cmd.status == ControlStatus::kFinished) return cmd;
      EXPECT_EQ(cmd.status, ControlStatus::kOk) << lateral_m << " at step " << k;
      EXPECT_FALSE(cmd.end_within_tolerance) << "judged before the finish";
      EXPECT_EQ(cmd.end_miss_m, 0.0);
    }
    ADD_FAILURE() << "never finished at " << lateral_m << " m";
    return Command{};
  };
  for (double lateral_m : {0.0, 0.02, -0.04}) {
    const Command done = stand_beside_end(lateral_m);
    EXPECT_TRUE(done.end_within_tolerance) << lateral_m;
    EXPECT_NEAR(done.end_miss_m, std::abs(lateral_m), 1e-6);
    // Kept beside another status: a broken sample after the finish.
    Measurement broken{20.0, state_from_trailer(g, {20.0, lateral_m, 0.0}, 0.0), 0.0, 0.0};
    broken.state.y_m = std::nan("");
    const Command refused = c.step(broken);
    EXPECT_EQ(refused.status, ControlStatus::kInvalidMeasurement);
    EXPECT_TRUE(refused.end_within_tolerance) << lateral_m;
    EXPECT_EQ(refused.end_miss_m, done.end_miss_m);
  }
  for (double lateral_m : {0.2, -0.06}) {
    const Command missed = stand_beside_end(lateral_m);
    EXPECT_EQ(missed.status, ControlStatus::kFinished);
    EXPECT_FALSE(missed.end_within_tolerance) << lateral_m;
    EXPECT_NEAR(missed.end_miss_m, std::abs(lateral_m), 1e-6);
    // Every later command keeps the judgement; reset() clears it.
    Measurement later{20.0, state_from_trailer(g, {20.0, lateral_m, 0.0}, 0.0), 0.0, 0.0};
    const Command again = c.step(later);
    EXPECT_EQ(again.status, ControlStatus::kFinished);
    EXPECT_EQ(again.end_miss_m, missed.end_miss_m);
    // Also beside another status: a broken sample after the finish.
    Measurement broken = later;
    broken.state.x_m = std::nan("");
    const Command refused = c.step(broken);
    EXPECT_EQ(refused.status, ControlStatus::kInvalidMeasurement);
    EXPECT_EQ(refused.end_miss_m, missed.end_miss_m);
    EXPECT_FALSE(refused.end_within_tolerance);
    later.time_s = 0.0;
    c.reset(later);
    EXPECT_EQ(c.step(later).end_miss_m, 0.0);
  }
}

TEST(EmbeddingContract, TheFinishOfADockAgreesWithTheDockMeasured) {
  // Docking on the kinematic model with the defaults: the controller's own
  // judgement against the trailer axle's distance from the dock point.
  const VehicleGeometry g;
  PredictiveParams p;
  p.tracking.speed.cruise_mps = 1.0;
  const Scenario sc = docking_scenario();
  PredictiveTrailerController c(g, Path(sc.path), p);
  KinematicPlant vehicle(g, {});
  vehicle.reset(state_from_trailer(g, {0.0, 0.0, 0.0}, 0.0), 0.0, 0.0);
  c.reset({0.0, vehicle.state(), 0.0, 0.0});
  for (int k = 0; k < 10000; ++k) {
    const Command cmd = c.step({k * 0.02, vehicle.state(), vehicle.speed_mps(), vehicle.steer_rad()});
    if (cmd.status == ControlStatus::kFinished) {
      const Pose2 axle = trailer_axle_pose(g, vehicle.state());
      const double measured_m = std::hypot(axle.x_m + 19.0, axle.y_m + 25.0);
      EXPECT_TRUE(cmd.end_within_tolerance) << measured_m;
      // Standing still with a clean sensor, the window's mean is where it stands.
      EXPECT_NEAR(cmd.end_miss_m, measured_m, 1e-6);
      EXPECT_LT(cmd.end_miss_m, p.tracking.end_tolerance_m);
      return;
    }
    ASSERT_EQ(cmd.status, ControlStatus::kOk) << k;
    vehicle.advance({cmd.steer_rad, cmd.speed_mps}, 0.02);
  }
  FAIL() << "never finished";
}

TEST(EmbeddingContract, ReengagedMidMissionItPicksUpTheSegmentGiven) {
  // Forward to a cusp at x = 20, then back over the same line and into a
  // 90 deg turn. Standing at x = 14 the vehicle is on both segments: reset()
  // takes the first (forward to the cusp), reset(m, 1) the second (reverse
  // from here), as a stack re-engaging after an operator took over would want.
  const VehicleGeometry g;
  const Path path({{Direction::kForward, {{0, 0, 0, 0}, {20, 0, 0, 0}}},
                   {Direction::kBackward, {{20, 0, 0, 0}, {8, 0, 0, 0}, {1, -7, 0.5 * kPi, 0}, {1, -20, 0.5 * kPi, 0}}}});
  PredictiveParams p;
  p.tracking.speed.cruise_mps = 1.0;
  PredictiveTrailerController c(g, path, p);
  const VehicleState start = state_from_trailer(g, {14.0, 0.0, 0.0}, 0.0);

  c.reset({0.0, start, 0.0, 0.0});
  const Command first = c.step({0.02, start, 0.0, 0.0});
  EXPECT_EQ(first.segment, 0u);
  EXPECT_GT(first.speed_mps, 0.0);

  EXPECT_THROW(c.reset({0.0, start, 0.0, 0.0}, 2), std::out_of_range);
  // Refused before anything changed: the same commands as a twin that was
  // never asked (its speed ramp, filter and progress untouched).
  PredictiveTrailerController twin(g, path, p);
  twin.reset({0.0, start, 0.0, 0.0});
  (void)twin.step({0.02, start, 0.0, 0.0});
  for (int k = 2; k < 6; ++k) {
    const Measurement m{k * 0.02, start, 0.0, 0.0};
    const Command a = c.step(m), b = twin.step(m);
    EXPECT_EQ(a.status, ControlStatus::kOk);
    EXPECT_EQ(a.segment, 0u);
    EXPECT_EQ(a.speed_mps, b.speed_mps) << k;
    EXPECT_EQ(a.steer_rad, b.steer_rad) << k;
  }

  KinematicPlant vehicle(g, {});
  vehicle.reset(start, 0.0, 0.0);
  c.reset({0.0, start, 0.0, 0.0}, 1);
  double max_x_m = -1e9;
  for (int k = 0; k < 5000; ++k) {
    const Command cmd = c.step({k * 0.02, vehicle.state(), vehicle.speed_mps(), vehicle.steer_rad()});
    if (cmd.status == ControlStatus::kFinished) {
      EXPECT_TRUE(cmd.end_within_tolerance) << cmd.end_miss_m;
      const Pose2 axle = trailer_axle_pose(g, vehicle.state());
      EXPECT_LT(std::hypot(axle.x_m - 1.0, axle.y_m + 20.0), p.tracking.end_tolerance_m);
      // Never drove forward toward the cusp it had already passed.
      EXPECT_LT(max_x_m, 14.0 + 0.05);
      return;
    }
    ASSERT_EQ(cmd.status, ControlStatus::kOk) << k;
    EXPECT_EQ(cmd.segment, 1u) << k;
    EXPECT_LE(cmd.speed_mps, 0.0) << k;
    max_x_m = std::max(max_x_m, trailer_axle_pose(g, vehicle.state()).x_m);
    vehicle.advance({cmd.steer_rad, cmd.speed_mps}, 0.02);
  }
  FAIL() << "never finished from segment 1";
}

namespace {
// Forward to a cusp at x = 20, then back over the same line and into a 90 deg
// turn, as in ReengagedMidMissionItPicksUpTheSegmentGiven.
Scenario cusp_and_back() {
  Scenario sc;
  sc.name = "cusp-and-back";
  sc.path = {{Direction::kForward, {{0, 0, 0, 0}, {20, 0, 0, 0}}},
             {Direction::kBackward, {{20, 0, 0, 0}, {8, 0, 0, 0}, {1, -7, 0.5 * kPi, 0}, {1, -20, 0.5 * kPi, 0}}}};
  sc.start.pose = {14.0, 0.0, 0.0};
  sc.duration_s = 120.0;
  return sc;
}
}  // namespace

TEST(EmbeddingContract, EveryControllerReengagesOnTheSegmentGivenThroughTheInterface) {
  // A stack holds make_controller's Controller, not the class behind it.
  const Scenario sc = cusp_and_back();
  const Path path(sc.path);
  const VehicleState start = initial_state(sc);
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    std::unique_ptr<Controller> c = make_controller(sc, path, name);
    EXPECT_THROW(c->reset({0.0, start, 0.0, 0.0}, 2), std::out_of_range);
    for (const std::size_t segment : {std::size_t{1}, std::size_t{0}}) {
      c->reset({0.0, start, 0.0, 0.0}, segment);
      // Standing, for half a second: the speed command ramps up in the
      // segment's gear (the vehicle is not moved; only the gear is judged).
      Command cmd;
      for (int k = 1; k <= 25; ++k) {
        cmd = c->step({k * 0.02, start, 0.0, 0.0});
        ASSERT_EQ(cmd.status, ControlStatus::kOk) << segment << " " << k;
        EXPECT_EQ(cmd.segment, segment) << k;
      }
      if (segment == 1) EXPECT_LT(cmd.speed_mps, 0.0);
      else EXPECT_GT(cmd.speed_mps, 0.0);
    }
  }
}

TEST(EmbeddingContract, AResetOnAPoseNotYetLocalisedIsRefusedAndChangesNothing) {
  // Projected from a NaN, the progress searched from the path's start for
  // good: a vehicle on the way back of a U-turn was lost-path at every step
  // after. Refused, the run in progress goes on as if the call never came.
  const Scenario sc = cusp_and_back();
  const Path path(sc.path);
  const VehicleState start = initial_state(sc);
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    std::unique_ptr<Controller> c = make_controller(sc, path, name);
    std::unique_ptr<Controller> twin = make_controller(sc, path, name);
    for (double VehicleState::*field : {&VehicleState::x_m, &VehicleState::y_m, &VehicleState::heading_rad,
                                        &VehicleState::articulation_rad}) {
      Measurement lost{0.0, start, 0.0, 0.0};
      lost.state.*field = std::numeric_limits<double>::quiet_NaN();
      try {
        c->reset(lost);
        ADD_FAILURE() << "reset on a NaN pose";
      } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()).rfind("measurement.state: ", 0), 0u) << e.what();
      }
    }
    EXPECT_EQ(c->step({0.0, start, 0.0, 0.0}).status, ControlStatus::kNotReset);
    c->reset({0.0, start, 0.0, 0.0});
    twin->reset({0.0, start, 0.0, 0.0});
    for (int k = 1; k <= 25; ++k) {
      const Measurement m{k * 0.02, start, 0.0, 0.0};
      if (k == 10) {
        Measurement lost = m;
        lost.state.x_m = std::numeric_limits<double>::infinity();
        EXPECT_THROW(c->reset(lost), std::invalid_argument);
      }
      const Command a = c->step(m), b = twin->step(m);
      ASSERT_EQ(a.status, ControlStatus::kOk) << k;
      EXPECT_EQ(a.steer_rad, b.steer_rad) << k;
      EXPECT_EQ(a.speed_mps, b.speed_mps) << k;
    }
  }
}

TEST(EmbeddingContract, EveryControllerRefusesAPathLongerThanItTakesBeforeBuildingAnything) {
  // The paper's controller tabulates each segment every 1 to 10 cm: a
  // 1000 km line took a minute and 6 GB to build, 10 000 km ran out of memory.
  Scenario sc;
  const Path path({{Direction::kBackward, {{0, 0, 0, 0}, {-1e7, 0, 0, 0}}}});
  for (const std::string& name : controller_names()) {
    SCOPED_TRACE(name);
    try {
      (void)make_controller(sc, path, name);
      ADD_FAILURE() << "built on a 10 000 km path";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind("path: ", 0), 0u) << e.what();
    }
  }
}

TEST(EmbeddingContract, ACruiseSpeedTheSensorCheckWouldTakeForAFaultIsRefused) {
  // At 150 m/s the command reached 100.1 m/s, step() took the vehicle's own
  // speed for a sensor fault and commanded 0, every 20 s.
  TrackingParams p;
  p.speed.cruise_mps = kMaxCruiseSpeedMps;
  EXPECT_EQ(p.validate(), "");
  p.speed.cruise_mps = 150.0;
  EXPECT_EQ(p.validate().rfind("speed: must be at most 50 m/s", 0), 0u) << p.validate();
  // 60 m/s: at 150 the NMPC refuses its substeps before the cap is reached.
  Scenario sc;
  sc.speed_mps = 60.0;
  const Path path({{Direction::kForward, {{0, 0, 0, 0}, {40, 0, 0, 0}}}});
  for (const std::string& name : controller_names()) {
    try {
      (void)make_controller(sc, path, name);
      ADD_FAILURE() << name << " built at 60 m/s";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("speed: must be at most 50 m/s"), std::string::npos) << name << ": " << e.what();
    }
  }
}

TEST(EmbeddingContract, AControllerThatOnlyStartsAtTheBeginningRefusesOtherSegments) {
  // The interface's default for a controller written outside the library.
  struct FromTheStart : Controller {
    int resets = 0;
    std::string_view name() const override { return "from-the-start"; }
    void reset(const Measurement&) override { ++resets; }
    Command step(const Measurement&) noexcept override { return {}; }
  } c;
  Controller& as_interface = c;
  as_interface.reset(Measurement{}, 0);
  EXPECT_EQ(c.resets, 1);
  try {
    as_interface.reset(Measurement{}, 1);
    FAIL() << "took segment 1";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("segment: from-the-start", 0), 0u) << e.what();
  }
  EXPECT_EQ(c.resets, 1);
}

TEST(EmbeddingContract, AScenarioStartingOnALaterSegmentRunsFromThere) {
  // start.segment: the same start pose as the whole path's run, which first
  // drives forward to the cusp; from segment 1 the run reverses from there.
  Scenario sc = cusp_and_back();
  const RunResult whole = run_scenario(sc);
  // The trailer axle (the control point) starts at x = 14 on both runs.
  double whole_max_x_m = -1e9;
  for (const TraceRow& row : whole.trace) whole_max_x_m = std::max(whole_max_x_m, row.control_point.x_m);
  EXPECT_GT(whole_max_x_m, 19.5);  // it went to the cusp at 20

  sc.start.segment = 1;
  const RunResult r = run_scenario(sc);
  EXPECT_TRUE(r.summary.reached_end) << r.summary.end_reason;
  EXPECT_FALSE(r.summary.jackknifed);
  double max_x_m = -1e9;
  for (const TraceRow& row : r.trace) {
    EXPECT_EQ(row.segment, 1u) << row.t_s;
    max_x_m = std::max(max_x_m, row.control_point.x_m);
  }
  EXPECT_LT(max_x_m, 14.0 + 0.05);  // never toward the cusp

  sc.start.segment = 2;
  try {
    (void)run_scenario(sc);
    FAIL() << "ran from segment 2 of a two-segment path";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("start.segment: ", 0), 0u) << e.what();
  }
}

TEST(SpeedProfile, ARampLandsOnItsTargetWithinTheLimit) {
  // From rest to a speed and back, and across zero, forward and reversing,
  // at control periods down to the scenario reader's shortest: each command
  // moves by at most the limit's step (the acceleration's when speeding up,
  // the deceleration's when slowing or crossing zero), and the last lands on
  // the target itself (the plain clamp left 2e-14 m/s for one more period
  // braking from 2.5 m/s at 5 ms with the default limits, 3e-12 at 0.1 ms).
  // Counted on a clock stamped k dt as a loop stamps it, not summed.
  for (const double decel_mps2 : {0.4, 0.7}) {
    SpeedLimits l;
    l.max_accel_mps2 = 0.4;
    l.max_decel_mps2 = decel_mps2;
    for (double speed : {1.0, -1.0, 0.37, -1.234, 2.5, -2.5, 0.16, 10.0})
      for (double dt : {0.1, 0.033, 0.02, 0.01, 0.005, 5e-4, 2e-4, 1e-4}) {
        for (auto [from, to] : {std::pair{0.0, speed}, std::pair{speed, 0.0}, std::pair{speed, -speed}}) {
          double v = from;
          long n = 0;
          while (v != to && n < 1000000) {
            const bool slowing = std::abs(to) < std::abs(v) || to * v < 0.0;
            const double step = (slowing ? l.max_decel_mps2 : l.max_accel_mps2) * ((n + 1) * dt - n * dt);
            const double next = ramp_speed(l, v, to, (n + 1) * dt - n * dt);
            ASSERT_LE(std::abs(next - v), step + 1e-9) << from << " -> " << to << " at " << dt;
            ASSERT_TRUE(next == to || std::abs(next - to) > 1e-9)
                << from << " -> " << to << " at " << dt << " lingers " << next - to;
            v = next;
            ++n;
          }
          EXPECT_EQ(v, to);
          // Braking to 0, then speeding up in the other gear: one step more
          // than the exact quotient at most (the step that reaches 0 may be
          // short), never fewer than the quotient less one.
          const double braking_mps = to * from < 0.0 ? std::abs(from) : std::max(std::abs(from) - std::abs(to), 0.0);
          const double speeding_mps = to * from < 0.0 ? std::abs(to) : std::max(std::abs(to) - std::abs(from), 0.0);
          const double steps = braking_mps / (l.max_decel_mps2 * dt) + speeding_mps / (l.max_accel_mps2 * dt);
          EXPECT_GE(n, static_cast<long>(std::floor(steps - 1e-6))) << from << " -> " << to << " at " << dt;
          EXPECT_LE(n, static_cast<long>(std::ceil(steps + 1e-6)) + 1) << from << " -> " << to << " at " << dt;
        }
      }
  }
}

TEST(SpeedProfile, TheStopFollowsTheBrakingCurveDownToTheCreepSpeed) {
  const SpeedLimits l;  // 1 m/s, 0.4 m/s2, creep 0.05 m/s, stop within 1 cm
  EXPECT_EQ(speed_to_stop(l, 100.0), l.cruise_mps);
  // v^2 = 2 a d over what is left beyond the stop tolerance.
  EXPECT_NEAR(speed_to_stop(l, 0.5 + l.stop_tolerance_m), std::sqrt(2.0 * 0.4 * 0.5), 1e-12);
  EXPECT_EQ(speed_to_stop(l, l.stop_tolerance_m + 1e-4), l.creep_mps);
  EXPECT_EQ(speed_to_stop(l, l.stop_tolerance_m), 0.0);
  EXPECT_EQ(speed_to_stop(l, -1.0), 0.0);
  // Never faster nearer the stop.
  for (double d = 0.0; d < 3.0; d += 0.001) EXPECT_LE(speed_to_stop(l, d), speed_to_stop(l, d + 0.001));
}
