// The classical peers against the physics they are known for: tractor-only
// laws follow a line forward but jackknife a trailer in reverse and off-track
// on a curve; their trailer cascades reverse a trailer onto a line. Also the
// comparison writer's table.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "hitchpilot/io/comparison_output.hpp"
#include "hitchpilot/sim/comparison.hpp"

using namespace hitchpilot;

namespace {

Scenario line(Direction d, double offset_m) {
  Scenario s;
  s.name = "line";
  const double end = d == Direction::kForward ? 80.0 : -80.0;
  s.path = {{d, {{0, 0, 0, 0}, {end, 0, 0, 0}}}};
  s.start.pose = {0.0, offset_m, 0.0};
  s.duration_s = 120.0;
  return s;
}

}  // namespace

TEST(Baselines, EveryBaselineFollowsAForwardLine) {
  for (const char* c : {"pure-pursuit", "stanley", "pure-pursuit-trailer", "stanley-trailer"}) {
    const RunSummary s = run_scenario(line(Direction::kForward, 1.0), c).summary;
    EXPECT_TRUE(s.reached_end) << c;
    EXPECT_FALSE(s.jackknifed) << c;
    EXPECT_LT(s.lateral_error.final_abs, 0.01) << c;
  }
}

TEST(Baselines, StanleyWithoutSofteningStartsFromAStandstill) {
  // stanley_soft_speed 0 is the textbook law, k e / |v|: standing, on the
  // path it is 0 / 0, off it a full correction; either way a command, and
  // the run gets under way.
  for (const char* c : {"stanley", "stanley-trailer"}) {
    for (double offset_m : {0.0, 0.5}) {
      Scenario sc = line(Direction::kForward, offset_m);
      sc.baseline.stanley_soft_speed_mps = 0.0;
      const Path path(sc.path);
      auto ctl = make_baseline_controller(c, sc.vehicle, path, sc.baseline);
      const Measurement standing{0.0, initial_state(sc), 0.0, 0.0};
      ctl->reset(standing);
      const Command cmd = ctl->step(standing);
      EXPECT_EQ(cmd.status, ControlStatus::kOk) << c << " " << offset_m;
      EXPECT_TRUE(std::isfinite(cmd.steer_rad)) << c;
      if (offset_m > 0.0) EXPECT_LT(cmd.steer_rad, 0.0) << c << ": toward the path, on its right";
      const RunSummary s = run_scenario(sc, c).summary;
      EXPECT_TRUE(s.reached_end) << c << " " << offset_m << ": " << s.end_reason;
    }
  }
}

TEST(Baselines, TractorOnlyLawsJackknifeInReverse) {
  // Reversing, the trailer's articulation is unstable unless something
  // regulates it; a law that only looks at the tractor does not.
  for (const char* c : {"pure-pursuit", "stanley"}) {
    const RunSummary s = run_scenario(line(Direction::kBackward, 0.5), c).summary;
    EXPECT_TRUE(s.jackknifed) << c;
    EXPECT_FALSE(s.reached_end) << c;
  }
}

TEST(Baselines, TrailerCascadesReverseOntoALine) {
  for (const char* c : {"pure-pursuit-trailer", "stanley-trailer"}) {
    const RunSummary s = run_scenario(line(Direction::kBackward, 0.5), c).summary;
    EXPECT_TRUE(s.reached_end) << c;
    EXPECT_FALSE(s.jackknifed) << c;
    EXPECT_LT(s.lateral_error.final_abs, 0.01) << c;
  }
}

TEST(Baselines, TractorPurePursuitOffTracksTheTrailerOnACircle) {
  // A tractor on a circle of radius R pulls its trailer axle onto a smaller
  // one: sqrt(R^2 + M^2 - L2^2) for the rear axle radius R (model section 1).
  Scenario s;
  s.name = "circle";
  const double R = 20.0;
  for (int i = 0; i <= 10; ++i) {
    const double a = -0.5 * kPi + i * kPi / 4.0;
    s.path.resize(1);
    s.path[0].direction = Direction::kForward;
    s.path[0].knots.push_back({R * std::cos(a), R * std::sin(a) + R, wrap_angle(a + 0.5 * kPi), 1.0 / R});
  }
  s.duration_s = 200.0;
  // One approach: the off-tracking, not what a retry of the end makes of it.
  s.predictive.tracking.end_retries = 0;
  const RunResult r = run_scenario(s, "pure-pursuit");
  const VehicleGeometry& g = s.vehicle;
  // The tractor tracks the trailer's circle, so the trailer runs inside it by about R - R2.
  const double R2 = std::sqrt(R * R + g.hitch_offset_m * g.hitch_offset_m - g.trailer_wheelbase_m * g.trailer_wheelbase_m);
  // Settled on the circle (the 157 m path ends near t = 160 s): the spline
  // is within 3 cm of a true circle, so 5 % of R - R2 tells L2 from 0.9 L2.
  double sum = 0.0;
  int n = 0;
  for (const TraceRow& row : r.trace)
    if (row.t_s >= 40.0 && row.t_s <= 140.0) sum += std::abs(row.lateral_error_m), ++n;
  ASSERT_GT(n, 4000);
  EXPECT_NEAR(sum / n, R - R2, 0.05 * (R - R2));
  EXPECT_LT(run_scenario(s, "lombard2026").summary.lateral_error.steady_state, 0.005);
}

TEST(Comparison, RowsAndTablesCarryEveryRun) {
  std::vector<ComparisonRow> rows;
  for (const char* c : {"lombard2026", "pure-pursuit"}) rows.push_back(compare_one(line(Direction::kBackward, 0.3), c, ""));
  EXPECT_GT(rows[0].steer_rate_rms_radps, 0.0);
  const std::string csv = io::comparison_csv(rows);
  EXPECT_EQ(csv.rfind("scenario,controller,plant,reached_end,jackknifed", 0), 0u);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 3);
  EXPECT_NE(csv.find("line,pure-pursuit,kinematic,false,true,jackknife"), std::string::npos);
  const std::string md = io::comparison_markdown(rows, "test machine");
  EXPECT_NE(md.find("| lombard2026 | end |"), std::string::npos);
  EXPECT_NE(md.find("| pure-pursuit | JACKKNIFE |"), std::string::npos);
  EXPECT_NE(md.find("Machine: test machine"), std::string::npos);
  // Neither has a solver: empty solver columns, no solver line.
  EXPECT_NE(csv.find(",,,\n"), std::string::npos);
  EXPECT_EQ(md.find("solver:"), std::string::npos);
}

TEST(Comparison, ASolversCountsAreInBothFiles) {
  std::vector<ComparisonRow> rows;
  for (const char* c : {"lombard2026", "pure-pursuit"}) rows.push_back(compare_one(line(Direction::kBackward, 0.3), c, ""));
  rows[1].summary.controller = "nmpc";
  rows[1].summary.solver = SolverCounts{400, 3, 7, 2, 600};
  const std::string csv = io::comparison_csv(rows);
  EXPECT_NE(csv.find(",solver_solves,solver_failures,solver_not_converged\n"), std::string::npos);
  // The row with a solver ends in its counts, the other in empty cells.
  const std::size_t nmpc_row = csv.find("\nline,nmpc,");
  ASSERT_NE(nmpc_row, std::string::npos);
  EXPECT_EQ(csv.substr(csv.find('\n', nmpc_row + 1) - 8, 8), ",400,3,7");
  const std::size_t lombard_row = csv.find("\nline,lombard2026,");
  ASSERT_NE(lombard_row, std::string::npos);
  EXPECT_EQ(csv.substr(csv.find('\n', lombard_row + 1) - 3, 3), ",,,");
  const std::string md = io::comparison_markdown(rows, "test machine");
  EXPECT_NE(md.find("nmpc solver: 400 solves, 3 failed (result not used), 7 at the iteration limit (used), "
                    "2 cold starts, 1.50 iterations per solve."),
            std::string::npos)
      << md;
}

TEST(Comparison, ANameWithCommasQuotesAndLineBreaksStaysOneCsvField) {
  std::vector<ComparisonRow> rows{compare_one(line(Direction::kForward, 0.3), "stanley", "")};
  rows[0].summary.scenario = "dock, \"rear\"\nline2";
  const std::string csv = io::comparison_csv(rows);
  // RFC 4180: the field quoted, its quotes doubled, the line break inside.
  const std::string row = csv.substr(csv.find('\n') + 1);
  EXPECT_EQ(row.rfind("\"dock, \"\"rear\"\"\nline2\",stanley,kinematic,", 0), 0u) << row;
  // The record has the header's fields, counted outside quotes.
  const std::string header = csv.substr(0, csv.find('\n'));
  const auto header_fields = std::count(header.begin(), header.end(), ',') + 1;
  long fields = 1;
  bool quoted = false;
  for (const char c : row.substr(0, row.size() - 1)) {
    if (c == '"') quoted = !quoted;
    if (c == ',' && !quoted) ++fields;
    EXPECT_FALSE(c == '\n' && !quoted) << "a line break outside quotes ends the record early";
  }
  EXPECT_EQ(fields, header_fields);
  // Any other control character is quoted too (RFC 4180 text has none).
  rows[0].summary.scenario = "tab\there";
  EXPECT_NE(io::comparison_csv(rows).find("\n\"tab\there\",stanley,"), std::string::npos);
  // A plain name stays as it is.
  rows[0].summary.scenario = "line";
  EXPECT_NE(io::comparison_csv(rows).find("\nline,stanley,"), std::string::npos);
}

TEST(Comparison, RmsRateOfARamp) {
  EXPECT_DOUBLE_EQ(rms_rate({0.0, 1.0, 2.0}, {0.0, 0.5, 1.0}), 0.5);
  EXPECT_DOUBLE_EQ(rms_rate({0.0}, {1.0}), 0.0);
}
