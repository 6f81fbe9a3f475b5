// Sweeps (docs/sweep.md) and disturbances: what a push or a kick does to each
// plant and to the closed loop, deterministic sampling, random feasible
// paths, rows and their CSV round trip, the aggregate, spec checking, shards
// and merging, and worst-case files that replay.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/io/sweep_io.hpp"
#include "hitchpilot/path/feasibility.hpp"
#include "hitchpilot/plant/dynamic_plant.hpp"
#include "hitchpilot/plant/mujoco_plant.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "hitchpilot/sweep/sweep.hpp"
#include "test_util.hpp"

using namespace hitchpilot;
namespace fs = std::filesystem;
using hitchpilot::test::read_text;
using hitchpilot::test::TempDir;

namespace {

const VehicleGeometry kPaper{};  // L1 2.93, L2 6.30, M 0.14

VehicleState on_a_turn() { return {3.0, -2.0, 0.4, 0.25}; }

// Trailer axle moved by exactly `push` to the left of the trailer heading,
// headings turned by `kick`, articulation kept.
void expect_disturbed(const VehicleGeometry& g, const VehicleState& before, const VehicleState& after, double push,
                      double kick, double tol) {
  const Pose2 a0 = trailer_axle_pose(g, before), a1 = trailer_axle_pose(g, after);
  const Vec2 left{-std::sin(a0.heading_rad), std::cos(a0.heading_rad)};
  const Vec2 moved = a1.position() - a0.position();
  EXPECT_NEAR(dot(moved, left), push, tol);
  EXPECT_NEAR(dot(moved, unit(a0.heading_rad)), 0.0, tol);
  EXPECT_NEAR(after.articulation_rad, before.articulation_rad, tol);
  EXPECT_NEAR(after.heading_rad - before.heading_rad, kick, tol);
  EXPECT_NEAR(after.trailer_heading() - before.trailer_heading(), kick, tol);
}

Scenario straight_line(Direction d, double length_m) {
  Scenario sc;
  sc.name = "line";
  const double s = sign_of(d);
  sc.path = {{d, {{0, 0, 0, 0}, {s * length_m, 0, 0, 0}}}};
  sc.start.pose = {0, 0, 0};
  sc.speed_mps = 1.0;
  sc.duration_s = length_m / sc.speed_mps + 60.0;
  return sc;
}

SweepSpec small_random_spec(std::size_t runs) {
  SweepSpec s;
  s.name = "unit";
  s.seed = 42;
  s.runs = runs;
  s.controllers = {"lombard2026", "stanley-trailer"};
  s.plants = {"kinematic"};
  s.random_paths.segment_length_m = {10.0, 14.0};
  s.random_paths.min_trailer_lengths = 1.5;
  s.tractor_wheelbase_m = Range{2.5, 4.0};
  s.trailer_wheelbase_m = Range{3.0, 6.0};
  s.hitch_offset_m = Range{-0.5, 1.0};
  s.lateral_offset_m = Range{-0.3, 0.3};
  s.heading_offset_rad = Range{-0.05, 0.05};
  s.articulation_rad = Range{-0.05, 0.05};
  s.speed_mps = Range{1.5, 2.0};
  s.position_noise_m = Range{0.0, 0.01};
  s.delay_s = Range{0.0, 0.04};
  s.push_m = Range{0.0, 0.2};
  s.kick_rad = Range{0.0, 0.05};
  s.disturbance_time_fraction = {0.3, 0.6};
  return s;
}

io::SweepInput input_of(const SweepSpec& spec) {
  io::SweepInput in;
  in.spec = spec;
  in.spec_json = "{}\n";
  in.spec_hash = "0123456789abcdef";
  return in;
}

}  // namespace

// ----------------------------------------------------------- disturbances

TEST(Disturbance, PushMovesTheKinematicTrailerAxleByExactlyThePush) {
  KinematicPlant plant(kPaper, {});
  plant.reset(on_a_turn(), 0.1, 1.0);
  const VehicleState before = plant.state();
  plant.disturb(0.3, 0.0);
  expect_disturbed(kPaper, before, plant.state(), 0.3, 0.0, 1e-12);
  EXPECT_EQ(plant.steer_rad(), 0.1);
  EXPECT_EQ(plant.speed_mps(), 1.0);
}

TEST(Disturbance, KickTurnsBothHeadingsAboutTheTrailerAxle) {
  KinematicPlant plant(kPaper, {});
  plant.reset(on_a_turn(), 0.0, 1.0);
  const VehicleState before = plant.state();
  plant.disturb(0.0, -0.1);
  expect_disturbed(kPaper, before, plant.state(), 0.0, -0.1, 1e-12);
  // The tractor swings around the axle: its distance to it is unchanged.
  const Vec2 axle = trailer_axle_pose(kPaper, before).position();
  EXPECT_NEAR(norm(plant.state().tractor().position() - axle), norm(before.tractor().position() - axle), 1e-12);
  EXPECT_GT(norm(plant.state().tractor().position() - before.tractor().position()), 0.5);
}

TEST(Disturbance, DynamicPlantMovesTheBodiesAndKeepsBodyFrameVelocities) {
  DynamicPlant plant(kPaper, {});
  plant.reset(on_a_turn(), 0.1, 1.0);
  plant.advance({0.1, 1.0}, 0.5);  // a slip state, not only the reset's
  const VehicleState before = plant.state();
  const double speed = plant.speed_mps();
  plant.disturb(-0.25, 0.08);
  expect_disturbed(kPaper, before, plant.state(), -0.25, 0.08, 1e-9);
  EXPECT_NEAR(plant.speed_mps(), speed, 1e-12);
  // The rig keeps driving as before the kick, only turned.
  DynamicPlant reference(kPaper, {});
  reference.reset(on_a_turn(), 0.1, 1.0);
  reference.advance({0.1, 1.0}, 0.5);
  reference.advance({0.1, 1.0}, 0.2);
  plant.advance({0.1, 1.0}, 0.2);
  EXPECT_NEAR(plant.state().articulation_rad, reference.state().articulation_rad, 1e-9);
  EXPECT_NEAR(plant.state().heading_rad - reference.state().heading_rad, 0.08, 1e-9);
}

TEST(Disturbance, MujocoPlantMovesTheFreeJointAndKeepsTheHitchAngle) {
  MujocoPlant plant(kPaper, {});
  plant.reset(on_a_turn(), 0.0, 1.0);
  plant.advance({0.0, 1.0}, 0.2);
  const VehicleState before = plant.state();
  const double speed = plant.speed_mps();
  plant.disturb(0.3, 0.05);
  // MuJoCo's bodies sit on suspensions: the pose read back is the planar
  // projection of a slightly pitched rigid body, true to well under a mm.
  expect_disturbed(kPaper, before, plant.state(), 0.3, 0.05, 1e-3);
  EXPECT_NEAR(plant.speed_mps(), speed, 1e-6);
  // Physically sane: it keeps driving on from there without a jolt.
  plant.advance({0.0, 1.0}, 0.5);
  EXPECT_NEAR(plant.speed_mps(), speed, 0.1);
  EXPECT_NEAR(plant.state().articulation_rad, before.articulation_rad, 0.1);
}

TEST(Disturbance, AppliedAtTheFirstControlStepAtOrAfterItsTimeInTimeOrder) {
  Scenario sc = straight_line(Direction::kForward, 30.0);
  // Out of order in the list; the later one must still come second.
  sc.disturbances = {{6.01, -0.1, 0.0}, {3.0, 0.2, 0.0}};
  const RunResult r = run_scenario(sc);
  auto row_at = [&](double t) {
    const auto k = static_cast<std::size_t>(std::lround(t / sc.control_period_s));
    return r.trace.at(k);
  };
  // Within one control step the lateral error moves by far less than 1 cm on its own.
  EXPECT_NEAR(row_at(3.0).lateral_error_m - row_at(2.98).lateral_error_m, 0.2, 0.01);
  EXPECT_NEAR(row_at(6.0).lateral_error_m - row_at(5.98).lateral_error_m, 0.0, 0.01);
  EXPECT_NEAR(row_at(6.02).lateral_error_m - row_at(6.0).lateral_error_m, -0.1, 0.01);
}

TEST(Disturbance, Lombard2026RecoversFromAPushMidLine) {
  for (const Direction d : {Direction::kForward, Direction::kBackward}) {
    Scenario sc = straight_line(d, 60.0);
    sc.disturbances = {{25.0, 0.3, 0.0}};
    const RunResult r = run_scenario(sc);
    const RunSummary& s = r.summary;
    EXPECT_TRUE(s.reached_end) << to_string(d) << ": " << s.end_reason;
    EXPECT_FALSE(s.jackknifed);
    // The push happened (the error jumped) and was taken back.
    EXPECT_GT(s.lateral_error.max_abs, 0.25) << to_string(d);
    EXPECT_LT(s.lateral_error.final_abs, 0.01) << to_string(d);
    EXPECT_LT(s.end_distance_m, kSweepSuccessDistanceM) << to_string(d);
    EXPECT_TRUE(sweep_success(s)) << to_string(d);
  }
}

TEST(RunSummary, EndDistanceIsFromTheLastControlPointToThePathEnd) {
  Scenario sc = straight_line(Direction::kForward, 20.0);
  sc.duration_s = 8.0;  // stops short, about 12 m from the end
  const RunResult r = run_scenario(sc);
  EXPECT_EQ(r.summary.end_reason, "duration");
  const Vec2 last = r.trace.back().control_point.position();
  EXPECT_DOUBLE_EQ(r.summary.end_distance_m, norm(last - Vec2{20.0, 0.0}));
  EXPECT_GT(r.summary.end_distance_m, 5.0);
  EXPECT_FALSE(sweep_success(r.summary));
}

// ----------------------------------------------------------- sampling

TEST(Sampling, UniformMappingIsFixedAndInRange) {
  SampleRng a(123), b(123);
  for (int i = 0; i < 1000; ++i) {
    const double u = a.uniform01();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    EXPECT_EQ(u, b.uniform01());
  }
  // The mapping is the spec's, not the standard library's: pinned to the
  // published splitmix64 outputs (Vigna's reference generator from states 0
  // and 1234567), the first uniform to its 53 top bits times 2^-53, and a
  // sample's stream to the key docs/sweep.md defines, worked out by hand.
  SampleRng c(0);
  EXPECT_EQ(c.next_u64(), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(c.next_u64(), 0x6e789e6aa1b965f4ULL);
  EXPECT_EQ(c.next_u64(), 0x06c45d188009454fULL);
  SampleRng r(1234567);
  EXPECT_EQ(r.next_u64(), 6457827717110365317ULL);
  EXPECT_EQ(r.next_u64(), 3203168211198807973ULL);
  EXPECT_EQ(r.next_u64(), 9817491932198370423ULL);
  EXPECT_EQ(SampleRng(0).uniform01(), 0x1.c4415072f63b9p-1);
  SampleRng keyed = sample_rng(42, 7, 3);  // splitmix64(splitmix64(splitmix64(42) ^ 7) ^ 3)
  EXPECT_EQ(keyed.next_u64(), 0xbc8f279ec388fb4ULL);
  EXPECT_EQ(keyed.next_u64(), 0xdde85f1b29c0bf8cULL);
  EXPECT_EQ(SampleRng(5).uniform(Range{2.0, 2.0}), 2.0);
  std::set<int> seen;
  SampleRng d(9);
  for (int i = 0; i < 200; ++i) seen.insert(d.uniform_int(1, 3));
  EXPECT_EQ(seen, (std::set<int>{1, 2, 3}));
}

TEST(Sampling, SampleIsAPureFunctionOfSpecAndIndex) {
  const SweepSpec spec = small_random_spec(50);
  const io::SweepInput in = input_of(spec);
  // Drawn in any order, alone or among others, a sample is the same: its
  // scenario file is identical byte for byte.
  const std::string s7 = io::sample_scenario_json(in, make_sample(spec, 7), "lombard2026", "kinematic");
  for (std::size_t i = 0; i < 10; ++i) (void)make_sample(spec, i);
  EXPECT_EQ(io::sample_scenario_json(in, make_sample(spec, 7), "lombard2026", "kinematic"), s7);
  EXPECT_NE(io::sample_scenario_json(in, make_sample(spec, 8), "lombard2026", "kinematic"), s7);
  SweepSpec other = spec;
  other.seed = 43;
  EXPECT_NE(io::sample_scenario_json(in, make_sample(other, 7), "lombard2026", "kinematic"), s7);
  // Adding a range leaves every other drawn quantity as it was.
  SweepSpec more = spec;
  more.heading_noise_rad = Range{0.0, 0.01};
  const SweepSample a = make_sample(spec, 7), b = make_sample(more, 7);
  EXPECT_EQ(a.scenario.vehicle.trailer_wheelbase_m, b.scenario.vehicle.trailer_wheelbase_m);
  EXPECT_EQ(a.scenario.speed_mps, b.scenario.speed_mps);
  EXPECT_EQ(a.lateral_offset_m, b.lateral_offset_m);
  EXPECT_EQ(a.push_m, b.push_m);
}

TEST(Sampling, CoversTheRanges) {
  SweepSpec spec = small_random_spec(300);
  spec.disturbance_kind = SweepSpec::DisturbanceKind::kEither;
  auto check = [&](const char* what, const Range& r, auto get) {
    double lo = r.max, hi = r.min;
    for (std::size_t i = 0; i < spec.runs; ++i) {
      const double v = get(make_sample(spec, i));
      EXPECT_GE(v, r.min) << what;
      EXPECT_LE(v, r.max) << what;
      lo = std::min(lo, v), hi = std::max(hi, v);
    }
    // 300 uniform draws: the extremes lie within 5 % of the ends (p ~ 1e-7 to fail).
    EXPECT_LT(lo, r.min + 0.05 * (r.max - r.min)) << what;
    EXPECT_GT(hi, r.max - 0.05 * (r.max - r.min)) << what;
  };
  check("L1", *spec.tractor_wheelbase_m, [](const SweepSample& s) { return s.scenario.vehicle.tractor_wheelbase_m; });
  check("L2", *spec.trailer_wheelbase_m, [](const SweepSample& s) { return s.scenario.vehicle.trailer_wheelbase_m; });
  check("M", *spec.hitch_offset_m, [](const SweepSample& s) { return s.scenario.vehicle.hitch_offset_m; });
  check("lateral", *spec.lateral_offset_m, [](const SweepSample& s) { return s.lateral_offset_m; });
  check("speed", *spec.speed_mps, [](const SweepSample& s) { return s.scenario.speed_mps; });
  check("delay", *spec.delay_s, [](const SweepSample& s) { return s.scenario.measurement.delay_s; });
  check("|push|", *spec.push_m, [](const SweepSample& s) { return std::abs(s.push_m) + (s.push_m == 0 ? 0.1 : 0); });
  int pushes = 0, kicks = 0, left = 0;
  for (std::size_t i = 0; i < spec.runs; ++i) {
    const SweepSample s = make_sample(spec, i);
    ASSERT_EQ(s.scenario.disturbances.size(), 1u);
    const Disturbance& d = s.scenario.disturbances[0];
    // kEither: one of the two, never both.
    EXPECT_TRUE((d.lateral_push_m == 0.0) != (d.heading_kick_rad == 0.0));
    pushes += d.lateral_push_m != 0.0;
    kicks += d.heading_kick_rad != 0.0;
    left += d.lateral_push_m > 0.0;
    const double nominal = s.path_length_m / s.scenario.speed_mps;
    EXPECT_GE(d.t_s, 0.3 * nominal - 1e-9);
    EXPECT_LE(d.t_s, 0.6 * nominal + 1e-9);
    EXPECT_GE(s.scenario.duration_s, 2.0 * nominal);
    // The start: the sampled offsets from the path's first point.
    const Knot& k0 = s.scenario.path.front().knots.front();
    const Pose2 axle = s.scenario.start.pose;
    EXPECT_NEAR(cross(unit(k0.heading_rad), Vec2{axle.x_m - k0.x_m, axle.y_m - k0.y_m}), s.lateral_offset_m, 1e-9);
    EXPECT_NEAR(axle.heading_rad - k0.heading_rad, s.heading_offset_rad, 1e-12);
  }
  EXPECT_GT(pushes, 100);
  EXPECT_GT(kicks, 100);
  EXPECT_GT(left, 40);
  EXPECT_LT(left, pushes - 40);
}

// ----------------------------------------------------------- random paths

TEST(RandomPath, BuildsAndStaysWithinTheCurvatureBoundSampledDensely) {
  RandomPathSpec spec;
  int cusps = 0, backward = 0, multi = 0;
  for (std::uint64_t n = 0; n < 60; ++n) {
    SampleRng g_rng(1000 + n);
    VehicleGeometry g;
    g.tractor_wheelbase_m = g_rng.uniform(2.5, 6.0);
    g.trailer_wheelbase_m = g_rng.uniform(3.0, 14.0);
    g.hitch_offset_m = g_rng.uniform(-1.0, 1.2);
    g.max_steer_rad = g_rng.uniform(0.45, 0.7);
    SampleRng rng(n);
    const RandomPath rp = random_feasible_path(g, spec, rng);
    const Path path(rp.segments);  // throws if it does not build
    const PathCurvatureBound bound = path_curvature_bound(g, spec);
    ASSERT_GE(rp.segments.size(), 1u);
    ASSERT_LE(rp.segments.size(), 3u);
    multi += rp.segments.size() > 1;
    for (std::size_t j = 0; j < path.segment_count(); ++j) {
      const PathSegment& seg = path.segment(j);
      const double b = seg.direction() == Direction::kForward ? bound.forward_per_m : bound.backward_per_m;
      // Five times denser than the generator's own check.
      EXPECT_LE(max_body_curvature(seg, 0.01), b) << "path " << n << " segment " << j;
      EXPECT_GE(seg.length_m(), 0.95 * std::max(spec.segment_length_m.min, 3.0 * g.trailer_wheelbase_m));
      backward += seg.direction() == Direction::kBackward;
      if (j == 0) continue;
      const PathSegment& prev = path.segment(j - 1);
      // Heading continuous; at a cusp the body curvature, hence the
      // steady-state articulation, is the same on both sides.
      const Projection end = prev.at(prev.length_m()), start = seg.at(0.0);
      EXPECT_NEAR(end.point.x, start.point.x, 1e-9);
      EXPECT_NEAR(wrap_angle(end.heading_rad - start.heading_rad), 0.0, 1e-9);
      EXPECT_NEAR(sign_of(prev.direction()) * end.curvature_per_m, sign_of(seg.direction()) * start.curvature_per_m,
                  1e-9);
      cusps += prev.direction() != seg.direction();
    }
    EXPECT_FALSE(check_feasibility(path, g).has_errors()) << "path " << n;
  }
  EXPECT_GT(cusps, 10);
  EXPECT_GT(backward, 20);
  EXPECT_GT(multi, 25);
}

TEST(RandomPath, ALongTrailerGetsGentlerCurvesAndReverseLessThanForward) {
  VehicleGeometry short_trailer, long_trailer;
  short_trailer.trailer_wheelbase_m = 3.0;
  long_trailer.trailer_wheelbase_m = 14.0;
  const RandomPathSpec spec;
  const PathCurvatureBound s = path_curvature_bound(short_trailer, spec), l = path_curvature_bound(long_trailer, spec);
  EXPECT_LT(l.forward_per_m, s.forward_per_m);
  EXPECT_LT(l.backward_per_m, s.backward_per_m);
  EXPECT_LT(s.backward_per_m, s.forward_per_m);
  // And the paths drawn for it are gentler, not only their bound.
  RandomPathSpec one_segment = spec;
  one_segment.max_segments = 1;
  auto sharpest = [&](const VehicleGeometry& g) {
    double worst = 0.0;
    for (std::uint64_t n = 0; n < 10; ++n) {
      SampleRng rng(n);
      const Path p(random_feasible_path(g, one_segment, rng).segments);
      worst = std::max(worst, max_body_curvature(p.segment(0)));
    }
    return worst;
  };
  EXPECT_LT(sharpest(long_trailer), sharpest(short_trailer));
  // The bound is the steady state of a fraction of the controller's limit.
  EXPECT_NEAR(s.forward_per_m,
              steady_state_trailer_curvature(short_trailer, spec.forward_articulation_fraction * s.articulation_limit_rad),
              1e-15);
}

// ----------------------------------------------------------- running, rows, aggregate

TEST(Sweep, ResultsDoNotDependOnJobsOrShards) {
  const SweepSpec spec = small_random_spec(8);
  std::vector<std::size_t> all(spec.runs);
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  const auto one = run_sweep(spec, all, 1);
  const auto three = run_sweep(spec, all, 3);
  ASSERT_EQ(one.size(), spec.runs * spec.runs_per_sample());
  EXPECT_EQ(io::runs_csv(one), io::runs_csv(three));
  // Shards interleave the indices; put back in index order, they are the whole.
  std::vector<SweepRow> merged(one.size());
  for (std::size_t k = 1; k <= 3; ++k) {
    const auto idx = shard_indices(spec.runs, k, 3);
    const auto part = run_sweep(spec, idx, 2);
    for (std::size_t r = 0; r < part.size(); ++r)
      merged[idx[r / spec.runs_per_sample()] * spec.runs_per_sample() + r % spec.runs_per_sample()] = part[r];
  }
  EXPECT_EQ(io::runs_csv(merged), io::runs_csv(one));
  const io::ShardInfo whole = io::shard_info(input_of(spec), 1, 1);
  EXPECT_EQ(io::aggregate_json(aggregate(merged), whole), io::aggregate_json(aggregate(one), whole));
}

TEST(Sweep, RowsRoundTripThroughCsvExactly) {
  SweepRow r;
  r.index = 12;
  r.controller = "lombard2026";
  r.plant = "kinematic";
  r.source = "a \"quoted\", name";
  r.path_length_m = 0.1 + 0.2;  // not a short decimal
  r.hitch_offset_m = -0.0;
  r.lateral_error.rms = 1.0 / 3.0;
  r.heading_error.final_abs = 5e-324;
  r.end_reason = "lost-path";
  r.corrections = 3;
  r.success = true;
  const std::string csv = io::runs_csv({r, r});
  const auto back = io::parse_runs_csv(csv, "runs.csv");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].source, r.source);
  EXPECT_EQ(back[0].path_length_m, r.path_length_m);
  EXPECT_TRUE(std::signbit(back[0].hitch_offset_m));
  EXPECT_EQ(back[0].lateral_error.rms, r.lateral_error.rms);
  EXPECT_EQ(back[0].heading_error.final_abs, r.heading_error.final_abs);
  EXPECT_EQ(back[0].end_reason, "lost-path");
  EXPECT_EQ(back[0].corrections, 3);
  EXPECT_TRUE(back[0].success);
  EXPECT_EQ(io::runs_csv(back), csv);
  EXPECT_THROW(io::parse_runs_csv("index\n1\n", "x.csv"), std::runtime_error);
}

TEST(Sweep, AggregateCountsPercentilesAndWorstCases) {
  std::vector<SweepRow> rows;
  for (std::size_t i = 0; i < 10; ++i) {
    SweepRow r;
    r.index = i;
    r.controller = "lombard2026";
    r.plant = "kinematic";
    r.lateral_error.max_abs = 0.1 * static_cast<double>(i + 1);  // 0.1 .. 1.0
    r.jackknifed = i == 3;
    r.reached_end = i != 3 && i != 1;
    r.end_reason = i == 3 ? "jackknife" : i == 1 ? "duration" : "reached_end";
    r.end_distance_m = i == 6 ? 0.2 : i == 7 ? 0.3 : 0.01;
    r.success = r.reached_end && !r.jackknifed && r.end_distance_m <= kSweepSuccessDistanceM;
    rows.push_back(r);
  }
  const SweepAggregate a = aggregate(rows, {4, 6});
  ASSERT_EQ(a.groups.size(), 1u);
  const GroupAggregate& g = a.groups[0];
  EXPECT_EQ(g.runs, 10u);
  EXPECT_EQ(g.successes, 6u);
  EXPECT_DOUBLE_EQ(g.success_rate, 0.6);
  EXPECT_EQ(g.jackknifes, 1u);
  EXPECT_EQ(g.reached_end, 8u);
  EXPECT_EQ(g.end_reasons.at("jackknife"), 1u);
  EXPECT_EQ(g.end_reasons.at("duration"), 1u);
  // Nearest rank on 0.1 .. 1.0: p50 the 5th, p90 the 9th, p99 the 10th.
  EXPECT_DOUBLE_EQ(g.lateral_max_m.p50, 0.5);
  EXPECT_DOUBLE_EQ(g.lateral_max_m.p90, 0.9);
  EXPECT_DOUBLE_EQ(g.lateral_max_m.p99, 1.0);
  // Failures worst first (the jackknife, the run that never got there, then
  // the farthest stop), then the largest lateral max among the successes.
  std::vector<std::size_t> order;
  for (const WorstCase& w : g.worst) order.push_back(w.index);
  EXPECT_EQ(order, (std::vector<std::size_t>{3, 1, 7, 6, 9, 8}));
  EXPECT_EQ(g.worst[0].reason, "jackknife");
  EXPECT_EQ(g.worst[1].reason, "duration");
  EXPECT_EQ(g.worst[2].reason, "end_distance");
  // The cap on failures: at most max_failures of them, however many there are.
  const SweepAggregate capped = aggregate(rows, {2, 3});
  ASSERT_EQ(capped.groups[0].worst.size(), 3u);
  EXPECT_EQ(capped.groups[0].worst[1].index, 1u);
  EXPECT_TRUE(capped.groups[0].worst[2].reason == "ok");
  EXPECT_EQ(a.overall.runs, 10u);
  EXPECT_EQ(a.overall.worst.size(), g.worst.size());
  EXPECT_EQ(io::replay_command(g.worst[0]),
            "hitchpilot run worst/3-lombard2026-kinematic.json --controller lombard2026 --plant kinematic "
            "--out replay/3-lombard2026-kinematic");
  // Samples that could not be built count as runs and failures, but their
  // zero errors stay out of the percentiles (they pulled p50 toward 0).
  std::vector<SweepRow> with_setup_errors = rows;
  for (std::size_t i = 10; i < 20; ++i) {
    SweepRow r;
    r.index = i;
    r.controller = "lombard2026";
    r.plant = "kinematic";
    r.end_reason = "setup-error";
    with_setup_errors.push_back(r);
  }
  const SweepAggregate with = aggregate(with_setup_errors, {4, 6});
  const GroupAggregate& s = with.groups[0];
  EXPECT_EQ(s.runs, 20u);
  EXPECT_EQ(s.successes, 6u);
  EXPECT_EQ(s.end_reasons.at("setup-error"), 10u);
  EXPECT_DOUBLE_EQ(s.lateral_max_m.p50, 0.5);
  EXPECT_DOUBLE_EQ(s.end_distance_m.p50, g.end_distance_m.p50);
}

// ----------------------------------------------------------- spec files

namespace {

struct SpecFile {
  TempDir dir;
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path p = dir.path() / name;
    std::ofstream(p) << text;
    return p;
  }
};

const char* const kSpec = R"({
  "name": "t", "seed": 3, "runs": 4,
  "controllers": ["lombard2026"], "plants": ["kinematic"],
  "paths": {"source": "random", "segment_length": [10, 12], "min_trailer_lengths": 1},
  "speed": [1.5, 2.0]
})";

std::string with(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("no " + from);
  return text.replace(at, from.size(), to);
}

void expect_spec_error(const std::string& text, const std::string& field, const std::string& reason_part) {
  SpecFile f;
  const fs::path p = f.write("spec.json", text);
  try {
    (void)io::load_sweep_spec(p.string());
    ADD_FAILURE() << "accepted: " << text;
  } catch (const io::SweepSpecError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_EQ(e.file(), p.string());
    EXPECT_NE(std::string(e.what()).find(reason_part), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(SweepSpecFile, ReadsAGoodSpec) {
  SpecFile f;
  const io::SweepInput in = io::load_sweep_spec(f.write("spec.json", kSpec).string());
  EXPECT_EQ(in.spec.runs, 4u);
  EXPECT_EQ(in.spec.seed, 3u);
  ASSERT_TRUE(in.spec.speed_mps);
  EXPECT_EQ(in.spec.speed_mps->min, 1.5);
  EXPECT_EQ(in.spec_hash.size(), 16u);
  // The override is part of what the hash identifies.
  const io::SweepInput two = io::load_sweep_spec(f.write("spec.json", kSpec).string(), 2);
  EXPECT_EQ(two.spec.runs, 2u);
  EXPECT_NE(two.spec_hash, in.spec_hash);
  EXPECT_EQ(io::load_sweep_spec(f.write("spec.json", kSpec).string()).spec_hash, in.spec_hash);
}

TEST(SweepSpecFile, RefusesBadFieldsNamingThem) {
  expect_spec_error(with(kSpec, "\"speed\"", "\"sped\""), "sped", "unknown field");
  // Any control character in the name, not only line breaks and tabs.
  expect_spec_error(with(kSpec, "\"name\": \"t\"", "\"name\": \"t\\u0001\""), "name", "control characters");
  expect_spec_error(with(kSpec, "[1.5, 2.0]", "[2.0, 1.5]"), "speed", "min must not exceed max");
  expect_spec_error(with(kSpec, "[1.5, 2.0]", "\"fast\""), "speed", "a number or [min, max]");
  expect_spec_error(with(kSpec, "[1.5, 2.0]", "[1.5, 2.0], \"measurement\": {\"position_noise\": [-0.1, 0.1]}"),
                    "measurement.position_noise", ">= 0");
  expect_spec_error(with(kSpec, "\"runs\": 4", "\"runs\": 0"), "runs", "at least 1");
  expect_spec_error(with(kSpec, "\"runs\": 4", "\"runs\": 4.5"), "runs", "whole number");
  expect_spec_error(with(kSpec, "[\"lombard2026\"]", "[\"lombard2027\"]"), "controllers[0]", "unknown controller");
  expect_spec_error(with(kSpec, "\"random\"", "\"randm\""), "paths.source", "\"random\" or \"scenarios\"");
  expect_spec_error(with(kSpec, "\"seed\": 3,", "\"seed\": 3, \"seed\": 4,"), "seed", "twice");
  expect_spec_error(with(kSpec, "\"seed\": 3,", ""), "seed", "is required");
  expect_spec_error(with(kSpec, "[1.5, 2.0]", "[1.5, 2.0], \"disturbance\": {\"kick\": [0, 0.9]}"), "disturbance.kick",
                    "at most");
  expect_spec_error(with(kSpec, "[1.5, 2.0]", "[1.5, 2.0], \"vehicle\": {\"hitch_offset\": [-7, 1]}"),
                    "vehicle.hitch_offset", "trailer_wheelbase");
  expect_spec_error("[1, 2]", "json", "object");
}

TEST(SweepSpecFile, EverySampleStaysAScenarioTheReaderAccepts) {
  // Specs whose every field was in range but whose samples were not
  // scenarios: the runs went ahead (or were setup errors) and their replay
  // files were refused. Refused at the spec now, naming the field.
  expect_spec_error(with(kSpec, "\"speed\"", R"("vehicle": {"trailer_wheelbase": [0.05, 0.1]}, "speed")"),
                    "vehicle.trailer_wheelbase", "hitch_offset");
  expect_spec_error(with(kSpec, "\"speed\"", R"("start": {"lateral_offset": [0, 2e6]}, "speed")"),
                    "start.lateral_offset", "<= 1000");
  expect_spec_error(with(with(kSpec, "\"min_trailer_lengths\": 1", "\"min_trailer_lengths\": 100"), "\"speed\"",
                         R"("vehicle": {"trailer_wheelbase": [10, 20]}, "speed")"),
                    "paths.min_trailer_lengths", "1000 m");
  // A duration the format would refuse is capped at its limit.
  SpecFile f;
  const io::SweepInput slow = io::load_sweep_spec(
      f.write("spec.json", with(with(kSpec, "\"speed\": [1.5, 2.0]", R"("speed": [0.001, 0.001], "duration": {"factor": 100})"),
                                "\"segment_length\": [10, 12]", "\"segment_length\": [900, 1000]"))
          .string());
  const SweepSample s = make_sample(slow.spec, 0);
  EXPECT_EQ(s.scenario.duration_s, kMaxScenarioDurationS);
  EXPECT_EQ(io::parse_scenario(io::sample_scenario_json(slow, s, "lombard2026", "kinematic"), "w.json").duration_s,
            kMaxScenarioDurationS);
}

TEST(SweepSpecFile, AKeyWithControlCharactersIsShownEscaped) {
  SpecFile f;
  const fs::path p = f.write("spec.json", with(kSpec, "\"speed\"", "\"\\u001b[2J\""));
  try {
    (void)io::load_sweep_spec(p.string());
    ADD_FAILURE() << "accepted";
  } catch (const io::SweepSpecError& e) {
    EXPECT_EQ(e.field(), "\x1b[2J");
    const std::string what = e.what();
    EXPECT_EQ(what.find('\x1b'), std::string::npos) << what;
    EXPECT_NE(what.find(": \\x1b[2J: unknown field"), std::string::npos) << what;
  }
}

TEST(SweepSpecFile, ScenarioPathsAreRelativeToTheSpecAndErrorsNameTheSpecField) {
  SpecFile f;
  fs::create_directories(f.dir.path() / "sub");
  std::ofstream(f.dir.path() / "sub" / "base.json") << read_text(fs::path(HITCHPILOT_SOURCE_DIR) / "scenarios" /
                                                                 "line-backward.json");
  const std::string spec = with(kSpec, R"({"source": "random", "segment_length": [10, 12], "min_trailer_lengths": 1})",
                                R"({"source": "scenarios", "scenarios": ["sub/base.json"]})");
  const io::SweepInput in = io::load_sweep_spec(f.write("spec.json", spec).string());
  ASSERT_EQ(in.spec.scenarios.size(), 1u);
  EXPECT_EQ(in.spec.scenarios[0].name, "line-backward");
  expect_spec_error(with(spec, "sub/base.json", "sub/none.json"), "paths.scenarios[0]", "none.json");
}

// ----------------------------------------------------------- worst-case files

TEST(SweepFiles, SampleScenarioFileParsesBackToTheSampleAndReplaysItsRun) {
  SweepSpec spec = small_random_spec(6);
  spec.articulation_noise_rad = Range{0.0, 0.01};
  const io::SweepInput in = input_of(spec);
  for (std::size_t i = 0; i < spec.runs; ++i) {
    const SweepSample s = make_sample(spec, i);
    const std::string text = io::sample_scenario_json(in, s, "stanley-trailer", "kinematic");
    const Scenario back = io::parse_scenario(text, "worst.json");
    EXPECT_EQ(back.controller, "stanley-trailer");
    EXPECT_EQ(back.vehicle.trailer_wheelbase_m, s.scenario.vehicle.trailer_wheelbase_m);
    ASSERT_EQ(back.path.size(), s.scenario.path.size());
    EXPECT_EQ(back.path.back().knots.back().x_m, s.scenario.path.back().knots.back().x_m);
    EXPECT_EQ(back.start.pose.x_m, s.scenario.start.pose.x_m);
    EXPECT_EQ(back.start.articulation_rad, s.scenario.start.articulation_rad);
    EXPECT_EQ(back.measurement.seed, s.scenario.measurement.seed);
    ASSERT_EQ(back.disturbances.size(), s.scenario.disturbances.size());
    if (!back.disturbances.empty()) EXPECT_EQ(back.disturbances[0].t_s, s.scenario.disturbances[0].t_s);
    // The same run: every number of the summary, to the last bit.
    Scenario run = s.scenario;
    run.controller = "stanley-trailer";
    const RunSummary a = run_scenario(run).summary, b = run_scenario(back).summary;
    EXPECT_EQ(a.sim_time_s, b.sim_time_s) << i;
    EXPECT_EQ(a.lateral_error.rms, b.lateral_error.rms) << i;
    EXPECT_EQ(a.heading_error.max_abs, b.heading_error.max_abs) << i;
    EXPECT_EQ(a.end_distance_m, b.end_distance_m) << i;
    EXPECT_EQ(a.end_reason, b.end_reason) << i;
  }
}

TEST(SweepFiles, BaseScenarioSampleKeepsTheBaseParameters) {
  SweepSpec spec;
  spec.name = "base";
  spec.runs = 2;
  spec.controllers = {"lombard2026"};
  spec.plants = {"kinematic"};
  const fs::path file = fs::path(HITCHPILOT_SOURCE_DIR) / "scenarios" / "docking-trailer-rear.json";
  spec.scenarios = {io::load_scenario_file(file.string())};
  spec.lateral_offset_m = Range{-0.5, 0.5};
  spec.speed_mps = Range{0.8, 1.2};
  io::SweepInput in = input_of(spec);
  in.scenario_texts = {read_text(file)};
  const SweepSample s = make_sample(spec, 1);
  const Scenario back = io::parse_scenario(io::sample_scenario_json(in, s, "lombard2026", "kinematic"), "w.json");
  // The control point is the base's (the trailer's rear), and the start's
  // offset is of that point.
  EXPECT_EQ(back.predictive.tracking.control_offset_m, spec.scenarios[0].predictive.tracking.control_offset_m);
  const Knot& k0 = back.path.front().knots.front();
  const Pose2 cp = trailer_point_pose(back.vehicle, initial_state(back), back.predictive.tracking.control_offset_m);
  EXPECT_NEAR(cross(unit(k0.heading_rad), cp.position() - Vec2{k0.x_m, k0.y_m}), s.lateral_offset_m, 1e-9);
  EXPECT_EQ(back.speed_mps, s.scenario.speed_mps);
}

TEST(SweepFiles, ABaseStartingOnALaterSegmentKeepsItUnlessTheStartIsMoved) {
  // cusps-farm-trailer (forward, backward, forward) started on its second
  // segment. Sampling the speed alone keeps the base's start, segment
  // included, in the sample and in its replay file; an offset start is
  // placed on the first segment's first point, so on segment 0.
  const fs::path file = fs::path(HITCHPILOT_SOURCE_DIR) / "scenarios" / "cusps-farm-trailer.json";
  nlohmann::json base = nlohmann::json::parse(read_text(file));
  base["start"]["segment"] = 1;
  const std::string text = base.dump(2);
  SweepSpec spec;
  spec.name = "later-segment";
  spec.runs = 2;
  spec.controllers = {"lombard2026"};
  spec.plants = {"kinematic"};
  spec.scenarios = {io::parse_scenario(text, file.string())};
  ASSERT_EQ(spec.scenarios[0].start.segment, 1u);
  spec.speed_mps = Range{0.8, 1.2};
  io::SweepInput in = input_of(spec);
  in.scenario_texts = {text};
  const SweepSample kept = make_sample(spec, 1);
  EXPECT_EQ(kept.scenario.start.segment, 1u);
  // The row describes what the run drives: the last two segments, their one
  // cusp and their length (the time limit scales with it).
  const Path path(spec.scenarios[0].path);
  EXPECT_EQ(kept.segments, 2);
  EXPECT_EQ(kept.cusps, 1);
  EXPECT_DOUBLE_EQ(kept.path_length_m, path.segment(1).length_m() + path.segment(2).length_m());
  EXPECT_EQ(io::parse_scenario(io::sample_scenario_json(in, kept, "lombard2026", "kinematic"), "w.json").start.segment,
            1u);

  spec.lateral_offset_m = Range{-0.5, 0.5};
  in = input_of(spec);
  in.scenario_texts = {text};
  const SweepSample moved = make_sample(spec, 1);
  EXPECT_EQ(moved.scenario.start.segment, 0u);
  EXPECT_EQ(moved.segments, 3);
  EXPECT_EQ(moved.cusps, 2);
  EXPECT_DOUBLE_EQ(moved.path_length_m, path.total_length_m());

  // A base filled in code past its path is refused before any sample.
  spec.scenarios[0].start.segment = 3;
  EXPECT_EQ(spec.validate(), "scenarios[0].start.segment: past the path's last segment");
  EXPECT_EQ(io::parse_scenario(io::sample_scenario_json(in, moved, "lombard2026", "kinematic"), "w.json").start.segment,
            0u);
}

TEST(SweepSpecFile, ControllerParametersApplyToEverySampleAndItsReplay) {
  SpecFile f;
  const std::string spec = with(kSpec, "\"speed\": [1.5, 2.0]",
                                R"("speed": [1.5, 2.0], "controller": {"end_retries": 0, "horizon": 1.1})");
  const io::SweepInput in = io::load_sweep_spec(f.write("spec.json", spec).string());
  EXPECT_EQ(in.spec.random_base.predictive.tracking.end_retries.value_or(-1), 0);
  ASSERT_TRUE(in.spec.random_base.predictive.horizon_m);
  EXPECT_EQ(*in.spec.random_base.predictive.horizon_m, 1.1);
  EXPECT_NE(in.spec_hash, io::load_sweep_spec(f.write("spec.json", kSpec).string()).spec_hash);
  const SweepSample s = make_sample(in.spec, 1);
  EXPECT_EQ(s.scenario.predictive.tracking.end_retries.value_or(-1), 0);
  // The replay file carries them, so it reruns the same controller.
  const Scenario back = io::parse_scenario(io::sample_scenario_json(in, s, "lombard2026", "kinematic"), "w.json");
  EXPECT_EQ(back.predictive.tracking.end_retries.value_or(-1), 0);
  EXPECT_EQ(*back.predictive.horizon_m, 1.1);
  // A creep speed is checked against the fastest speed drawn; a slower
  // sample creeps at its own speed, and its replay file says so.
  const io::SweepInput creep = io::load_sweep_spec(
      f.write("spec.json", with(kSpec, "\"speed\": [1.5, 2.0]", R"("speed": [1.0, 2.0], "controller": {"creep_speed": 1.2})"))
          .string());
  int slower = 0;
  for (std::size_t i = 0; i < 8; ++i) {
    const SweepSample c = make_sample(creep.spec, i);
    const double want = std::min(1.2, c.scenario.speed_mps);
    EXPECT_DOUBLE_EQ(c.scenario.predictive.tracking.speed.creep_mps, want) << i;
    const Scenario replay = io::parse_scenario(io::sample_scenario_json(creep, c, "lombard2026", "kinematic"), "w.json");
    EXPECT_DOUBLE_EQ(replay.predictive.tracking.speed.creep_mps, want) << i;
    slower += c.scenario.speed_mps < 1.2;
  }
  EXPECT_GT(slower, 0);
  // Checked as a scenario's, named as the spec's field.
  expect_spec_error(with(kSpec, "\"speed\"", R"("controller": {"horizon": -1}, "speed")"), "controller.horizon", "> 0");
  expect_spec_error(with(kSpec, "\"speed\"", R"("controller": {"name": "nmpc"}, "speed")"), "controller.name",
                    "\"controllers\"");
  expect_spec_error(with(kSpec, "\"speed\"", R"("controller": 3, "speed")"), "controller", "object");
}
