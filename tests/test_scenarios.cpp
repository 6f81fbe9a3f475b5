// Every shipped scenario, run with the default controller on the kinematic
// plant, against the limits of the core issue: it reaches its end without a
// jackknife or chattering, lines and circles settle to millimetres, and
// maneuvers that end at a dock end on it.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

enum class Kind { kSteadyState, kEndPose };

// Each shipped scenario and what it is judged on.
const std::map<std::string, Kind>& expectations() {
  static const std::map<std::string, Kind> m = {
      {"line-backward", Kind::kSteadyState},     {"line-forward", Kind::kSteadyState},
      {"circle-forward", Kind::kSteadyState},    {"circle-backward", Kind::kSteadyState},
      {"docking", Kind::kEndPose},               {"semi-trailer-dock", Kind::kEndPose},
      {"short-trailer-lane-change", Kind::kEndPose}, {"cusps-farm-trailer", Kind::kEndPose},
      {"docking-trailer-rear", Kind::kEndPose},
  };
  return m;
}

std::string scenario_dir() { return std::string(HITCHPILOT_SOURCE_DIR) + "/scenarios"; }

class ShippedScenario : public ::testing::TestWithParam<std::string> {};

// How often the driving mode changes over a run.
int mode_switches(const RunResult& r) {
  int n = 0;
  for (std::size_t i = 1; i < r.trace.size(); ++i)
    if (r.trace[i].mode != r.trace[i - 1].mode) ++n;
  return n;
}

}  // namespace

TEST(ShippedScenarios, EveryFileHasAnExpectation) {
  std::set<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(scenario_dir()))
    if (e.path().extension() == ".json") files.insert(e.path().stem().string());
  std::set<std::string> expected;
  for (const auto& [name, kind] : expectations()) expected.insert(name);
  EXPECT_EQ(files, expected);
}

TEST_P(ShippedScenario, MeetsTheCoreLimitsWithDefaults) {
  const std::string name = GetParam();
  const Scenario sc = io::load_scenario_file(scenario_dir() + "/" + name + ".json");
  const RunResult r = run_scenario(sc);
  const RunSummary& s = r.summary;
  EXPECT_TRUE(s.reached_end) << s.end_reason;
  EXPECT_FALSE(s.jackknifed);
  // No chattering: a correction is a whole maneuver, not a flicker. A
  // maneuver switches modes at most six times (into the correction while
  // braking, its stop, driving forward, back to reversing while braking, its
  // stop, reversing), a segment's end twice (its stop, the next gear), and
  // so does each end retry's pull-away and approach.
  EXPECT_LE(s.corrections, 2);
  EXPECT_LE(mode_switches(r),
            6 * s.corrections + 2 * (static_cast<int>(sc.path.size()) + 2 * s.end_retries));
  // The speed commands keep to the ramp (speed_profile.hpp): up by at most
  // the acceleration, down by at most the deceleration per period, changing
  // gear at a standstill, never above the cruise speed. The last row may
  // be the run's end, which stops at once.
  const TrackingParams tracking = predictive_params(sc).tracking;
  const SpeedLimits& limits = tracking.speed;
  double previous = 0.0;
  for (std::size_t k = 0; k < r.trace.size(); ++k) {
    const TraceRow& row = r.trace[k];
    ASSERT_TRUE(std::isfinite(row.steer_command_rad));
    ASSERT_LE(std::abs(row.state.articulation_rad), sc.vehicle.max_articulation());
    const double v = row.speed_command_mps;
    ASSERT_LE(std::abs(v), limits.cruise_mps + 1e-12) << "t=" << row.t_s;
    if (k + 1 < r.trace.size()) {
      // The command changes gear only once the vehicle stands (its last
      // ramp step may still cross zero).
      ASSERT_TRUE(v * previous >= 0.0 || std::abs(row.speed_mps) < tracking.stopped_speed_mps)
          << "t=" << row.t_s << ": the gear changed from " << previous << " to " << v << " at " << row.speed_mps
          << " m/s";
      const bool faster = std::abs(v) > std::abs(previous);
      const double allowed = (faster ? limits.max_accel_mps2 : limits.max_decel_mps2) * sc.control_period_s;
      ASSERT_LE(std::abs(v - previous), allowed + 1e-12) << "t=" << row.t_s << ": " << previous << " to " << v;
    }
    previous = v;
  }
  if (expectations().at(name) == Kind::kSteadyState) {
    EXPECT_LE(s.lateral_error.steady_state, 0.005);
    EXPECT_LE(s.heading_error.steady_state, 0.002);
  } else {
    EXPECT_LE(s.lateral_error.final_abs, 0.02);
    EXPECT_LE(s.heading_error.final_abs, 0.005);
  }
}

INSTANTIATE_TEST_SUITE_P(All, ShippedScenario,
                         ::testing::Values("line-backward", "line-forward", "circle-forward", "circle-backward",
                                           "docking", "semi-trailer-dock", "short-trailer-lane-change",
                                           "cusps-farm-trailer", "docking-trailer-rear"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n) if (c == '-') c = '_';
                           return n;
                         });
