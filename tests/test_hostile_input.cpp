// Hostile input: files built to break a parser (tests/hostile/ and large ones
// generated here), paths the vehicle cannot follow, and measurements no
// sensor should produce. Each must be refused or answered safely, with a
// message naming the file and the field, in bounded time.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/path/feasibility.hpp"
#include "hitchpilot/sim/simulation.hpp"

#include "test_util.hpp"

namespace fs = std::filesystem;
using hitchpilot::io::ScenarioError;
using hitchpilot::test::TempDir;

namespace {

const fs::path kHostileDir = fs::path(HITCHPILOT_SOURCE_DIR) / "tests" / "hostile";

// Each committed hostile file and the field its refusal must name.
const std::map<std::string, std::string>& expected_fields() {
  static const std::map<std::string, std::string> m = {
      {"articulation-object.json", "start.articulation"},
      {"binary.json", "json"},
      {"byte-order-mark.json", "vehicle"},  // the BOM is skipped; the object is incomplete
      {"comment.json", "json"},
      {"control-point-off-trailer.json", "control_point"},
      {"curvature-beyond-vehicle.json", "path[0]"},
      {"cusp-articulation-jump.json", "path[1].knots[0]"},
      {"direction-as-number.json", "path[0].direction"},
      {"disturbance-after-end.json", "disturbances[0].t"},
      {"disturbance-does-nothing.json", "disturbances[0]"},
      {"disturbance-huge-push.json", "disturbances[0].lateral_push"},
      {"disturbance-nan-string.json", "disturbances[0].heading_kick"},
      {"duplicate-key.json", "speed"},
      {"duplicate-nested-key.json", "start.articulation"},
      {"empty-knot.json", "path[0].knots[0]"},
      {"empty-knots.json", "path[0].knots"},
      {"empty-path.json", "path"},
      {"empty.json", "json"},
      {"huge-coordinate.json", "path[0].knots[1][0]"},
      {"huge-curvature.json", "path[0].knots[0][3]"},
      {"huge-horizon-steps.json", "controller.horizon_steps"},
      {"huge-integer-literal.json", "duration"},
      {"huge-speed.json", "speed"},
      {"huge-wheelbase.json", "vehicle.trailer_wheelbase"},
      {"infinity-as-string.json", "duration"},
      {"knot-value-bool.json", "path[0].knots[1][1]"},
      {"knots-as-object.json", "path[0].knots"},
      {"name-null.json", "name"},
      {"nan-as-string.json", "speed"},
      {"non-utf8.json", "json"},
      {"overflowing-literal.json", "speed"},
      {"segment-as-number.json", "path[0]"},
      {"start-as-string.json", "start"},
      {"top-level-array.json", "json"},
      {"top-level-string.json", "json"},
      {"trailing-garbage.json", "json"},
      {"truncated.json", "json"},
      {"vehicle-as-array.json", "vehicle"},
      {"whitespace-only.json", "json"},
  };
  return m;
}

struct Refusal {
  bool refused = false;
  std::string file, field, what;
};

template <typename F>
Refusal refusal_of(F&& parse) {
  Refusal r;
  try {
    parse();
  } catch (const ScenarioError& e) {
    r.refused = true;
    r.file = e.file();
    r.field = e.field();
    r.what = e.what();
  }
  return r;
}

Refusal load(const fs::path& p) {
  return refusal_of([&] { (void)hitchpilot::io::load_scenario_file(p.string()); });
}
Refusal parse(const std::string& text) {
  return refusal_of([&] { (void)hitchpilot::io::parse_scenario(text, "generated.json"); });
}

// A valid scenario around a path given as JSON text.
std::string scenario_with_path(const std::string& path_json, const std::string& extra = "") {
  return R"({"name": "generated",
    "vehicle": {"tractor_wheelbase": 2.93, "trailer_wheelbase": 6.3, "hitch_offset": 0.14,
                "max_steer": 0.6, "max_steer_rate": 0.698},
    "path": )" + path_json + R"(,
    "start": {"trailer": [0, 0.2, 0], "articulation": 0},
    "speed": 1.0, "duration": 2000)" + extra + "}";
}

// A straight forward path of n knots spaced 0.1 m.
std::string straight_knots(std::size_t n) {
  std::string s;
  s.reserve(n * 24);
  s += R"([{"direction": "forward", "knots": [)";
  for (std::size_t k = 0; k < n; ++k) {
    if (k) s += ",";
    s += "[" + std::to_string(0.1 * static_cast<double>(k)) + ",0,0,0]";
  }
  return s + "]}]";
}

std::vector<fs::path> hostile_files() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kHostileDir))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

hitchpilot::test::CliResult run_cli(const std::vector<std::string>& args, const fs::path& scratch) {
  return hitchpilot::test::run_program(HITCHPILOT_CLI, args, scratch);
}

}  // namespace

// --- the committed corpus ------------------------------------------------------

TEST(HostileInput, EveryCommittedFileIsRefusedNamingFileAndField) {
  const auto files = hostile_files();
  ASSERT_GE(files.size(), expected_fields().size());
  for (const fs::path& p : files) {
    SCOPED_TRACE(p.filename().string());
    const auto expected = expected_fields().find(p.filename().string());
    ASSERT_NE(expected, expected_fields().end()) << "a hostile file without an expected field in this test";
    const Refusal r = load(p);
    ASSERT_TRUE(r.refused) << "accepted";
    EXPECT_EQ(r.file, p.string());
    EXPECT_EQ(r.field, expected->second) << r.what;
    EXPECT_EQ(r.what.rfind(p.string() + ": " + expected->second + ": ", 0), 0u) << r.what;
  }
}

TEST(HostileInput, MessagesCarryNoRawControlOrNonAsciiBytes) {
  // A refusal is printed to a terminal: the bytes of a binary file must not be.
  for (const char* name : {"binary.json", "non-utf8.json"}) {
    const Refusal r = load(kHostileDir / name);
    ASSERT_TRUE(r.refused) << name;
    for (const char c : r.what) {
      const auto b = static_cast<unsigned char>(c);
      EXPECT_TRUE(b >= 0x20 && b < 0x7f) << name << ": byte " << int{b} << " in: " << r.what;
    }
  }
}

TEST(HostileInput, KeysWithControlCharactersAreShownEscaped) {
  // A key is the file's text too: unknown, repeated, or nested under an
  // object that is refused, its ESC and BEL must not reach the terminal.
  const std::string esc = "\\u001b[31mX\\u0007";
  for (const std::string& extra : {", \"" + esc + "\": 1", ", \"" + esc + "\": 1, \"" + esc + "\": 2",
                                   ", \"controller\": {\"" + esc + "\": 1}"}) {
    const Refusal r = parse(scenario_with_path("[{\"direction\": \"forward\", \"knots\": [[0,0,0],[20,0,0]]}]", extra));
    ASSERT_TRUE(r.refused) << extra;
    EXPECT_NE(r.what.find("\\x1b[31mX\\x07"), std::string::npos) << r.what;
    for (const char c : r.what) {
      const auto b = static_cast<unsigned char>(c);
      EXPECT_TRUE(b >= 0x20 && b != 0x7f) << "byte " << int{b} << " in: " << r.what;
    }
    EXPECT_NE(r.field.find('\x1b'), std::string::npos) << "field() keeps the key as it is";
  }
}

TEST(HostileInput, TextAfterANulByteIsNotIgnored) {
  // nlohmann stops at a NUL as at the end of input; a valid file followed by
  // NUL and anything must not parse as the valid file.
  const std::string good = scenario_with_path(straight_knots(3));
  ASSERT_NO_THROW(hitchpilot::io::parse_scenario(good, "good.json"));
  const Refusal r = parse(good + std::string(1, '\0') + "{\"speed\": 1e308}");
  ASSERT_TRUE(r.refused);
  EXPECT_EQ(r.field, "json");
  EXPECT_NE(r.what.find("NUL"), std::string::npos) << r.what;
}

// --- large inputs, generated here rather than committed --------------------------

TEST(HostileInput, APathLongerThanTenKilometresIsRefusedQuickly) {
  // Two knots 2000 km apart are within the coordinate bound, and the paper's
  // controller would tabulate every centimetre of them (it ran out of memory).
  Refusal r = parse(scenario_with_path(R"([{"direction": "forward", "knots": [[-1e6, 0, 0], [1e6, 0, 0]]}])"));
  ASSERT_TRUE(r.refused);
  EXPECT_EQ(r.field, "path[0]") << r.what;
  EXPECT_NE(r.what.find("limited to 10 km"), std::string::npos) << r.what;
  // The segment that passes the limit is named.
  r = parse(scenario_with_path(R"([{"direction": "forward", "knots": [[0, 0, 0], [6000, 0, 0]]},
                                   {"direction": "backward", "knots": [[6000, 0, 0], [0, 0, 0]]}])"));
  ASSERT_TRUE(r.refused);
  EXPECT_EQ(r.field, "path[1]") << r.what;
}

TEST(HostileInput, MillionKnotPathIsRefusedQuickly) {
  const std::string text = scenario_with_path(straight_knots(1000000));
  const Refusal r = parse(text);
  ASSERT_TRUE(r.refused);
  EXPECT_EQ(r.field.rfind("path[0].knots", 0), 0u) << r.what;
  EXPECT_NE(r.what.find("knots"), std::string::npos) << r.what;
}

TEST(HostileInput, KnotsBeyondTheLimitAreRefusedAtTheirSegment) {
  const Refusal r = parse(scenario_with_path(straight_knots(10001)));
  ASSERT_TRUE(r.refused);
  EXPECT_EQ(r.field, "path[0].knots");
  EXPECT_NE(r.what.find("more than 10000 knots"), std::string::npos) << r.what;
}

// Bounded time is CTest's to judge (this executable's TIMEOUT in
// tests/CMakeLists.txt): a quadratic pass over these sizes would exceed it.
TEST(HostileInput, PathAtTheKnotLimitIsHandledInBoundedTime) {
  const hitchpilot::Scenario sc = hitchpilot::io::parse_scenario(scenario_with_path(straight_knots(10000)), "big.json");
  const auto report = hitchpilot::io::scenario_feasibility(sc);
  EXPECT_EQ(sc.path[0].knots.size(), 10000u);
  EXPECT_FALSE(report.has_errors());
}

TEST(HostileInput, DeepNestingIsRefusedWithoutExhaustingTheStack) {
  constexpr std::size_t kLevels = 100000;
  const std::string arrays = std::string(kLevels, '[') + std::string(kLevels, ']');
  const std::string objects = [&] {
    std::string s;
    for (std::size_t i = 0; i < kLevels; ++i) s += "{\"a\":";
    s += "1";
    return s + std::string(kLevels, '}');
  }();
  for (const std::string& nested : {arrays, objects, scenario_with_path(arrays)}) {
    const Refusal r = parse(nested);
    ASSERT_TRUE(r.refused);
    EXPECT_NE(r.what.find("nested more than"), std::string::npos) << r.what.substr(0, 300);
  }
  // Inside the path the field names where it happened.
  EXPECT_EQ(parse(scenario_with_path(arrays)).field.rfind("path", 0), 0u);
}

TEST(HostileInput, UnterminatedDeepNestingIsRefused) {
  const Refusal r = parse(std::string(100000, '['));
  ASSERT_TRUE(r.refused);
  EXPECT_FALSE(r.field.empty());
}

TEST(HostileInput, HundredMegabyteFileIsRefusedBeforeReading) {
  TempDir tmp;
  const fs::path big = tmp.path() / "big.json";
  std::ofstream(big) << "{";
  fs::resize_file(big, 100u * 1024u * 1024u);  // sparse: the size is what is checked
  const Refusal r = load(big);
  ASSERT_TRUE(r.refused);
  EXPECT_EQ(r.field, "file");
  EXPECT_NE(r.what.find("limited to"), std::string::npos) << r.what;
  // The same text given to parse_scenario directly is refused too.
  const Refusal direct = parse(std::string(100u * 1024u * 1024u, ' '));
  EXPECT_TRUE(direct.refused);
  EXPECT_EQ(direct.field, "file");
}

TEST(HostileInput, NonFiniteAndHugeValuesInEveryKnotFieldAreRefused) {
  for (int i = 0; i < 4; ++i) {
    for (const char* bad : {"\"NaN\"", "\"inf\"", "1e999", "-1e999", "1e308", "null", "true", "[]", "{}"}) {
      std::string knot[4] = {"-30", "0", "0", "0"};
      knot[i] = bad;
      const std::string path = R"([{"direction": "backward", "knots": [[0, 0, 0, 0], [)" + knot[0] + "," + knot[1] +
                               "," + knot[2] + "," + knot[3] + "]]}]";
      const Refusal r = parse(scenario_with_path(path));
      ASSERT_TRUE(r.refused) << path;
      EXPECT_EQ(r.field, "path[0].knots[1][" + std::to_string(i) + "]") << r.what;
    }
  }
}

// --- the command line: refused, exit 2, nothing written ----------------------------

TEST(HostileInput, CliRunRefusesEveryHostileFileAndWritesNothing) {
  TempDir tmp;
  std::vector<fs::path> files = hostile_files();
  // And the generated ones: a million knots, deep nesting, 100 MB.
  const fs::path knots = tmp.path() / "million-knots.json", deep = tmp.path() / "deep.json",
                 big = tmp.path() / "big.json";
  std::ofstream(knots) << scenario_with_path(straight_knots(1000000));
  std::ofstream(deep) << std::string(100000, '[') << std::string(100000, ']');
  std::ofstream(big) << "{";
  fs::resize_file(big, 100u * 1024u * 1024u);
  files.insert(files.end(), {knots, deep, big});
  for (const fs::path& p : files) {
    SCOPED_TRACE(p.filename().string());
    const fs::path out = tmp.path() / ("out-" + p.stem().string());
    const auto r = run_cli({"run", p.string(), "--out", out.string()}, tmp.path());
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_FALSE(fs::exists(out)) << "the output folder was created";
    EXPECT_EQ(r.err.rfind("error: " + p.string() + ": ", 0), 0u) << r.err;
  }
}

TEST(HostileInput, CliValidatePrintsWarningsWithoutFailingAndErrorsWithFileAndField) {
  TempDir tmp;
  const fs::path docking = fs::path(HITCHPILOT_SOURCE_DIR) / "scenarios" / "docking.json";
  const auto ok = run_cli({"validate", docking.string()}, tmp.path());
  EXPECT_EQ(ok.status, 0) << ok.err;
  // Docking's turn is sharper than the controller's articulation limit allows.
  EXPECT_NE(ok.out.find("warning: " + docking.string() + ": path[0]: curvature"), std::string::npos) << ok.out;

  const fs::path bad = kHostileDir / "curvature-beyond-vehicle.json";
  const auto err = run_cli({"validate", bad.string()}, tmp.path());
  EXPECT_EQ(err.status, 2);
  EXPECT_NE(err.err.find("error: " + bad.string() + ": path[0]: curvature"), std::string::npos) << err.err;
  EXPECT_NE(err.err.find("the vehicle can hold"), std::string::npos) << err.err;
}

// --- path feasibility -----------------------------------------------------------------

namespace {

hitchpilot::VehicleGeometry paper_vehicle() { return {}; }  // the defaults are the paper's rig

// A constant-curvature arc of `turn_rad` (the sign of the curvature) as one segment, split into pieces of
// at most 20 deg: a quintic through them stays within a percent of the circle.
hitchpilot::SegmentSpec arc(hitchpilot::Direction dir, double curvature_per_m, double turn_rad, double x0 = 0,
                            double y0 = 0, double heading0 = 0) {
  hitchpilot::SegmentSpec spec{dir, {}};
  const int pieces = static_cast<int>(std::ceil(std::abs(turn_rad) / 0.35));
  const double travel = hitchpilot::sign_of(dir);
  for (int k = 0; k <= pieces; ++k) {
    const double dh = turn_rad * k / pieces;  // body heading change
    // Travel direction is the body heading turned around in reverse.
    const double th0 = heading0 + (travel > 0 ? 0.0 : hitchpilot::kPi);
    const double r = 1.0 / curvature_per_m;
    // The travel tangent turns by dh: centre at r along the left normal of the start.
    const double cx = x0 - r * std::sin(th0), cy = y0 + r * std::cos(th0);
    spec.knots.push_back({cx + r * std::sin(th0 + dh), cy - r * std::cos(th0 + dh), heading0 + dh, curvature_per_m});
  }
  return spec;
}

}  // namespace

TEST(Feasibility, GentleCircleHasNoFindings) {
  const hitchpilot::Path path({arc(hitchpilot::Direction::kBackward, 0.05, 1.5)});
  const auto report = hitchpilot::check_feasibility(path, paper_vehicle());
  EXPECT_TRUE(report.findings.empty()) << report.findings.front().message;
}

TEST(Feasibility, CurvatureLimitsFollowTheGeometry) {
  const auto g = paper_vehicle();
  const double hold = hitchpilot::holdable_trailer_curvature(g);
  // At the holdable curvature the articulation is the safe limit, and the
  // tractor's equilibrium curvature does not exceed its steering.
  const double phi = hitchpilot::steady_state_articulation(g, hold);
  EXPECT_NEAR(phi, std::min(g.max_articulation(), hitchpilot::reverse_recoverable_articulation(g)), 1e-9);
  EXPECT_LE(hitchpilot::equilibrium_tractor_curvature(g, phi), g.max_curvature_per_m() + 1e-12);

  hitchpilot::FeasibilityOptions o;
  o.controller_articulation_limit_rad = 0.5;
  const double controller = hitchpilot::steady_state_trailer_curvature(g, 0.5);
  ASSERT_LT(controller, hold);
  // The curvature findings only: the tightest arcs are also short legs.
  auto findings_at_turn = [&](double kappa, double turn_rad, hitchpilot::Direction dir) {
    std::vector<hitchpilot::FeasibilityFinding> out;
    for (const auto& f : hitchpilot::check_feasibility(hitchpilot::Path({arc(dir, kappa, turn_rad)}), g, o).findings)
      if (f.kind != hitchpilot::FindingKind::kShortLeg) out.push_back(f);
    return out;
  };
  auto findings_at = [&](double kappa, hitchpilot::Direction dir) { return findings_at_turn(kappa, 1.2, dir); };
  for (const auto dir : {hitchpilot::Direction::kForward, hitchpilot::Direction::kBackward}) {
    SCOPED_TRACE(hitchpilot::to_string(dir));
    EXPECT_TRUE(findings_at(0.97 * controller, dir).empty());
    const auto warn = findings_at(1.05 * controller, dir);
    ASSERT_EQ(warn.size(), 1u);
    EXPECT_EQ(warn[0].severity, hitchpilot::FindingSeverity::kWarning);
    EXPECT_EQ(warn[0].kind, hitchpilot::FindingKind::kCurvatureBeyondController);
    EXPECT_NEAR(warn[0].limit, controller, 1e-12);
    EXPECT_NEAR(warn[0].value, 1.05 * controller, 0.01 * controller);
    const auto err = findings_at(1.05 * hold, dir);
    ASSERT_EQ(err.size(), 1u);
    EXPECT_EQ(err[0].severity, hitchpilot::FindingSeverity::kError);
    EXPECT_EQ(err[0].kind, hitchpilot::FindingKind::kCurvatureBeyondVehicle);
    EXPECT_EQ(err[0].field, "path[0]");
    EXPECT_NEAR(err[0].limit, hold, 1e-12);
    // Negative curvature (a right turn) is the same magnitude.
    EXPECT_EQ(findings_at_turn(-1.05 * hold, -1.2, dir).size(), 1u);
  }
}

TEST(Feasibility, OffAxleControlPointNeedsMoreAxleCurvature) {
  const auto g = paper_vehicle();
  const double hold = hitchpilot::holdable_trailer_curvature(g);
  // kappa_p = kappa_a / sqrt(1 + (d kappa_a)^2): the point at d follows a
  // wider circle than the axle, so the same path curvature asks more of it.
  const double d = -1.5, kappa_axle = 1.02 * hold;
  const double kappa_point = kappa_axle / std::sqrt(1.0 + d * d * kappa_axle * kappa_axle);
  ASSERT_LT(kappa_point, hold);
  const hitchpilot::Path path({arc(hitchpilot::Direction::kBackward, kappa_point, 1.2)});
  hitchpilot::FeasibilityOptions o;
  EXPECT_FALSE(hitchpilot::check_feasibility(path, g, o).has_errors()) << "at the axle it is within reach";
  o.control_offset_m = d;
  const auto report = hitchpilot::check_feasibility(path, g, o);
  ASSERT_TRUE(report.has_errors());
  EXPECT_NE(report.first_error()->message.find("behind the trailer axle"), std::string::npos);
  // A point 2 m off the axle cannot run on a circle of radius below 2 m at all.
  o.control_offset_m = 2.0;
  const auto tight = hitchpilot::check_feasibility(hitchpilot::Path({arc(hitchpilot::Direction::kForward, 0.55, 1.2)}), g, o);
  ASSERT_TRUE(tight.has_errors());
  EXPECT_NE(tight.first_error()->message.find("cannot run on a circle"), std::string::npos);
}

TEST(Feasibility, CuspRetracingACurveIsFineReversingTheTurnIsNot) {
  const auto g = paper_vehicle();
  using hitchpilot::Direction;
  const auto fwd = arc(Direction::kForward, 0.1, 0.7);
  const hitchpilot::Knot end = fwd.knots.back();
  // Backward along the same circle: heading decreases with travel, curvature -0.1.
  auto back = arc(Direction::kBackward, -0.1, -0.7, end.x_m, end.y_m, end.heading_rad);
  EXPECT_FALSE(hitchpilot::check_feasibility(hitchpilot::Path({fwd, back}), g).has_errors());
  // Backward with +0.1: the trailer would need the opposite articulation at once.
  auto other = arc(Direction::kBackward, 0.1, 0.7, end.x_m, end.y_m, end.heading_rad);
  const auto report = hitchpilot::check_feasibility(hitchpilot::Path({fwd, other}), g);
  ASSERT_TRUE(report.has_errors());
  EXPECT_EQ(report.first_error()->kind, hitchpilot::FindingKind::kCuspArticulationJump);
  EXPECT_EQ(report.first_error()->field, "path[1].knots[0]");
  const double phi = hitchpilot::steady_state_articulation(g, 0.1);
  EXPECT_NEAR(report.first_error()->value, 2.0 * phi, 1e-9);
}

TEST(Feasibility, ShortLegBetweenStopsWarns) {
  const auto g = paper_vehicle();
  using hitchpilot::Direction;
  const hitchpilot::SegmentSpec a{Direction::kForward, {{0, 0, 0, 0}, {20, 0, 0, 0}}};
  const hitchpilot::SegmentSpec b{Direction::kBackward, {{20, 0, 0, 0}, {17, 0, 0, 0}}};  // 3 m < L2
  const hitchpilot::SegmentSpec c{Direction::kForward, {{17, 0, 0, 0}, {40, 0, 0, 0}}};
  const auto report = hitchpilot::check_feasibility(hitchpilot::Path({a, b, c}), g);
  ASSERT_EQ(report.findings.size(), 1u);
  EXPECT_EQ(report.findings[0].kind, hitchpilot::FindingKind::kShortLeg);
  EXPECT_EQ(report.findings[0].field, "path[1]");
  EXPECT_NEAR(report.findings[0].value, 3.0, 1e-6);
  EXPECT_FALSE(report.has_errors());
  // Two short segments in one gear make one leg long enough.
  const hitchpilot::SegmentSpec b1{Direction::kBackward, {{20, 0, 0, 0}, {16, 0, 0, 0}}};
  const hitchpilot::SegmentSpec b2{Direction::kBackward, {{16, 0, 0, 0}, {12, 0, 0, 0}}};
  const hitchpilot::SegmentSpec c2{Direction::kForward, {{12, 0, 0, 0}, {40, 0, 0, 0}}};
  EXPECT_TRUE(hitchpilot::check_feasibility(hitchpilot::Path({a, b1, b2, c2}), g).findings.empty());
}

TEST(Feasibility, ShippedScenariosHaveNoErrorsAndDockingWarns) {
  std::map<std::string, std::size_t> warnings;
  for (const auto& e : fs::directory_iterator(fs::path(HITCHPILOT_SOURCE_DIR) / "scenarios")) {
    if (e.path().extension() != ".json") continue;
    const hitchpilot::Scenario sc = hitchpilot::io::load_scenario_file(e.path().string());
    const auto report = hitchpilot::io::scenario_feasibility(sc);
    EXPECT_FALSE(report.has_errors()) << e.path() << ": " << report.first_error()->message;
    warnings[e.path().stem().string()] = report.findings.size();
  }
  ASSERT_TRUE(warnings.count("docking"));
  EXPECT_GE(warnings["docking"], 1u) << "docking's turn is beyond the controller's articulation limit";
  EXPECT_EQ(warnings["line-backward"], 0u);
  EXPECT_EQ(warnings["circle-backward"], 0u);
}

// --- the controllers against measurements no sensor should produce ----------------

namespace {

struct HostileMeasurement {
  std::string label;
  std::function<void(hitchpilot::Measurement&)> mutate;
};

std::vector<HostileMeasurement> hostile_measurements() {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  std::vector<HostileMeasurement> cases;
  using M = hitchpilot::Measurement;
  const std::vector<std::pair<std::string, double M::*>> top = {{"time", &M::time_s},
                                                               {"speed", &M::speed_mps},
                                                               {"steer", &M::steer_rad}};
  const std::vector<std::pair<std::string, double hitchpilot::VehicleState::*>> state = {
      {"x", &hitchpilot::VehicleState::x_m},
      {"y", &hitchpilot::VehicleState::y_m},
      {"heading", &hitchpilot::VehicleState::heading_rad},
      {"articulation", &hitchpilot::VehicleState::articulation_rad}};
  for (const auto& [bad_name, bad] : {std::pair{std::string("nan"), nan}, std::pair{std::string("inf"), inf},
                                      std::pair{std::string("-inf"), -inf}}) {
    for (const auto& [name, member] : top)
      cases.push_back({name + "_" + bad_name, [member = member, bad = bad](M& m) { m.*member = bad; }});
    for (const auto& [name, member] : state)
      cases.push_back({name + "_" + bad_name, [member = member, bad = bad](M& m) { m.state.*member = bad; }});
  }
  cases.push_back({"articulation_3_rad", [](M& m) { m.state.articulation_rad = 3.0; }});
  cases.push_back({"speed_1e9", [](M& m) { m.speed_mps = 1e9; }});
  cases.push_back({"steer_beyond_max", [](M& m) { m.steer_rad = 1.5; }});
  cases.push_back({"time_backwards", [](M& m) { m.time_s -= 10.0; }});
  return cases;
}

hitchpilot::Scenario runtime_scenario() {
  hitchpilot::Scenario sc;
  sc.name = "runtime";
  sc.path = {{hitchpilot::Direction::kBackward, {{0, 0, 0, 0}, {-30, 0, 0, 0}}}};
  sc.start.pose = {0.0, 0.2, 0.0};
  sc.speed_mps = 1.0;
  sc.predictive.tracking.speed.cruise_mps = 1.0;
  return sc;
}

// Whether a command is safe: finite, within the steering limit, and either
// stopped with an error status or (for measurements a controller may take
// as plausible) a finite command.
std::string check_command(const hitchpilot::Command& c, const hitchpilot::Scenario& sc, bool must_stop) {
  if (!std::isfinite(c.steer_rad) || !std::isfinite(c.speed_mps) || !std::isfinite(c.articulation_target_rad))
    return "non-finite command";
  if (std::abs(c.steer_rad) > sc.vehicle.max_steer_rad + 1e-12) return "steering beyond max_steer";
  if (!must_stop) return {};
  if (c.speed_mps != 0.0) return "speed " + std::to_string(c.speed_mps) + " instead of a stop";
  if (c.status == hitchpilot::ControlStatus::kOk || c.status == hitchpilot::ControlStatus::kFinished)
    return std::string("status ") + hitchpilot::to_string(c.status) + " instead of an error";
  return {};
}

}  // namespace

class HostileMeasurementTest : public testing::TestWithParam<std::string> {};

TEST_P(HostileMeasurementTest, EveryCaseGivesASafeCommand) {
  const hitchpilot::Scenario sc = runtime_scenario();
  const hitchpilot::Path path(sc.path);
  std::vector<std::string> failures;
  for (const HostileMeasurement& h : hostile_measurements()) {
    auto controller = hitchpilot::make_controller(sc, path, GetParam());
    hitchpilot::Measurement m;
    m.time_s = 10.0;
    m.state = hitchpilot::initial_state(sc);
    controller->reset(m);
    // A few good steps first, so the controller has a state to lose.
    for (int i = 0; i < 5; ++i) {
      m.time_s += sc.control_period_s;
      (void)controller->step(m);
    }
    hitchpilot::Measurement bad = m;
    bad.time_s += sc.control_period_s;
    h.mutate(bad);
    const hitchpilot::Command c = controller->step(bad);
    // Time going backwards and a measured steering beyond the limit are
    // things a controller may tolerate (it commands, it does not measure
    // time); everything else, a speed of 1e9 m/s included, is a measurement
    // no vehicle can be in.
    const bool tolerated = h.label == "time_backwards" || h.label == "steer_beyond_max";
    const bool must_stop = !tolerated;
    if (const std::string why = check_command(c, sc, must_stop); !why.empty())
      failures.push_back(h.label + ": " + why + " (status " + hitchpilot::to_string(c.status) + ")");
  }
  std::string all;
  for (const auto& f : failures) all += "\n  " + f;
  EXPECT_TRUE(failures.empty()) << GetParam() << ":" << all;
}

INSTANTIATE_TEST_SUITE_P(HostileInput, HostileMeasurementTest, testing::ValuesIn(hitchpilot::controller_names()),
                         [](const testing::TestParamInfo<std::string>& info) {
                           std::string n = info.param;
                           std::replace(n.begin(), n.end(), '-', '_');
                           return n;
                         });

// --- disturbances: the optional field's valid form ------------------------------------

TEST(ScenarioDisturbances, ParseIntoTheScenarioInTimeOrder) {
  const hitchpilot::Scenario sc = hitchpilot::io::parse_scenario(
      scenario_with_path(straight_knots(3), R"(, "disturbances": [{"t": 30.0, "lateral_push": 0.3, "heading_kick": 0.05},
                                                                  {"t": 12.5, "heading_kick": -0.1}])"),
      "d.json");
  ASSERT_EQ(sc.disturbances.size(), 2u);
  EXPECT_DOUBLE_EQ(sc.disturbances[0].t_s, 12.5);
  EXPECT_DOUBLE_EQ(sc.disturbances[0].lateral_push_m, 0.0);
  EXPECT_DOUBLE_EQ(sc.disturbances[0].heading_kick_rad, -0.1);
  EXPECT_DOUBLE_EQ(sc.disturbances[1].t_s, 30.0);
  EXPECT_DOUBLE_EQ(sc.disturbances[1].lateral_push_m, 0.3);
  EXPECT_DOUBLE_EQ(sc.disturbances[1].heading_kick_rad, 0.05);
  EXPECT_TRUE(hitchpilot::io::parse_scenario(scenario_with_path(straight_knots(3)), "d.json").disturbances.empty());
}

TEST(ScenarioDisturbances, EachBoundIsRefusedAtItsField) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"("disturbances": {"t": 1})", "disturbances"},
      {R"("disturbances": [{"lateral_push": 0.3}])", "disturbances[0].t"},
      {R"("disturbances": [{"t": -1, "lateral_push": 0.3}])", "disturbances[0].t"},
      {R"("disturbances": [{"t": 1, "lateral_push": 5.01}])", "disturbances[0].lateral_push"},
      {R"("disturbances": [{"t": 1, "heading_kick": -0.51}])", "disturbances[0].heading_kick"},
      {R"("disturbances": [{"t": 1, "lateral_push": 0.1}, {"t": 2, "push": 0.1}])", "disturbances[1].push"},
      {R"("disturbances": [{"t": 1}])", "disturbances[0]"},
  };
  for (const auto& [json_text, field] : cases) {
    const Refusal r = parse(scenario_with_path(straight_knots(3), ", " + json_text));
    ASSERT_TRUE(r.refused) << json_text;
    EXPECT_EQ(r.field, field) << r.what;
  }
  std::string many = R"("disturbances": [)";
  for (int i = 0; i < 1001; ++i) many += std::string(i ? "," : "") + R"({"t": 1, "lateral_push": 0.1})";
  EXPECT_EQ(parse(scenario_with_path(straight_knots(3), ", " + many + "]")).field, "disturbances");
}

// --- API calls: a Scenario filled in code, not read from a file ------------------------

namespace {

// The message of the std::invalid_argument `make` throws, or "" when it does not.
std::string refusal(const std::function<void()>& make) {
  try {
    make();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

hitchpilot::Scenario api_scenario() {
  hitchpilot::Scenario sc;
  sc.path = {{hitchpilot::Direction::kBackward, {{0, 0, 0, 0}, {-15, 0, 0, 0}}}};
  sc.duration_s = 30.0;
  return sc;
}

}  // namespace

TEST(HostileApi, ABadGeometryIsNamedByEveryControllerAndPlant) {
  // Each field is named itself, not a parameter derived from it.
  const std::vector<std::pair<std::function<void(hitchpilot::VehicleGeometry&)>, std::string>> cases = {
      {[](auto& g) { g.tractor_wheelbase_m = 0.0; }, "tractor_wheelbase: "},
      {[](auto& g) { g.max_steer_rate_radps = 0.0; }, "max_steer_rate: "},
      {[](auto& g) { g.max_steer_rad = std::nan(""); }, "max_steer: "},
      {[](auto& g) { g.trailer_wheelbase_m = -6.3; }, "trailer_wheelbase: "}};
  for (const auto& [spoil, field] : cases) {
    hitchpilot::Scenario sc = api_scenario();
    spoil(sc.vehicle);
    const hitchpilot::Path path(sc.path);
    for (const std::string& c : hitchpilot::controller_names())
      EXPECT_EQ(refusal([&] { (void)hitchpilot::make_controller(sc, path, c); }).rfind(field, 0), 0u)
          << c << ": " << refusal([&] { (void)hitchpilot::make_controller(sc, path, c); });
    for (const std::string& p : hitchpilot::plant_names())
      EXPECT_EQ(refusal([&] { (void)hitchpilot::make_plant(sc, p); }).rfind(field, 0), 0u)
          << p << ": " << refusal([&] { (void)hitchpilot::make_plant(sc, p); });
  }
}

TEST(HostileApi, PlantSettingsOutOfRangeAreRefusedByEveryPlant) {
  const double nan = std::nan("");
  for (const std::string& p : hitchpilot::plant_names()) {
    // 1e-9: a 10 s advance would have needed 10^10 substeps, beyond an int.
    for (double step : {0.0, -0.002, nan, 1e-9}) {
      hitchpilot::Scenario sc = api_scenario();
      sc.kinematic.step_s = step;
      sc.dynamic.step_s = step;
      EXPECT_EQ(refusal([&] { (void)hitchpilot::make_plant(sc, p); }), "step: must be at least 1e-06 s")
          << p << " " << step;
    }
    for (double accel : {-1.0, 0.0, nan}) {
      hitchpilot::Scenario sc = api_scenario();
      sc.kinematic.max_accel_mps2 = accel;
      sc.dynamic.max_accel_mps2 = accel;
      EXPECT_EQ(refusal([&] { (void)hitchpilot::make_plant(sc, p); }), "max_accel: must be > 0") << p << " " << accel;
    }
  }
}

TEST(HostileApi, TheCascadesCheckTheirOwnParameters) {
  const hitchpilot::Scenario base = api_scenario();
  const hitchpilot::Path path(base.path);
  for (double gain : {std::nan(""), -5.0, 0.0}) {
    hitchpilot::Scenario sc = base;
    sc.baseline.stanley_trailer_gain_per_s = gain;
    EXPECT_EQ(refusal([&] { (void)hitchpilot::make_controller(sc, path, "stanley-trailer"); }).rfind("stanley_trailer_gain: ", 0), 0u)
        << gain;
  }
  for (double limit : {std::nan(""), -0.5, 0.0}) {
    hitchpilot::Scenario sc = base;
    sc.baseline.max_reference_articulation_rad = limit;
    for (const char* c : {"pure-pursuit-trailer", "stanley-trailer"})
      EXPECT_EQ(refusal([&] { (void)hitchpilot::make_controller(sc, path, c); }).rfind("max_reference_articulation: ", 0), 0u)
          << c << " " << limit;
  }
}

TEST(HostileApi, AnIpoptPrintLevelOutsideItsRangeIsRefused) {
  hitchpilot::Scenario sc = api_scenario();
  const hitchpilot::Path path(sc.path);
  for (int level : {-1, 13, 99}) {
    sc.nmpc.solver.print_level = level;
    EXPECT_EQ(refusal([&] { (void)hitchpilot::make_controller(sc, path, "nmpc"); }).rfind("solver.print_level: ", 0), 0u)
        << level;
  }
}

TEST(HostileApi, ARunNeedsAPositiveControlPeriod) {
  for (double period : {0.0, -0.02, std::nan("")}) {
    hitchpilot::Scenario sc = api_scenario();
    sc.control_period_s = period;
    // The NMPC checks its period when built; the loop checks it for every controller.
    EXPECT_EQ(refusal([&] { (void)hitchpilot::run_scenario(sc, "stanley"); }), "control_period: must be > 0") << period;
  }
}
