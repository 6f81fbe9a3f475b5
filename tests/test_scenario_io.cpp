// Scenario files and run outputs: the public formats of scenario-format.md.

#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "hitchpilot/control/nmpc_controller.hpp"
#include "hitchpilot/io/run_output.hpp"
#include "hitchpilot/io/run_reader.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"

#include "file_set.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using hitchpilot::io::ScenarioError;

namespace {

json minimal() {
  return json::parse(R"({
    "name": "line",
    "vehicle": {"tractor_wheelbase": 2.93, "trailer_wheelbase": 6.30, "hitch_offset": 0.14,
                "max_steer": 0.6, "max_steer_rate": 0.698},
    "path": [{"direction": "forward", "knots": [[0.0, 0.0, 0.0], [8.0, 0.0, 0.0, 0.0]]}],
    "start": {"trailer": [0.0, 0.2, 0.0], "articulation": 0.0},
    "speed": 1.0,
    "duration": 10.0
  })");
}

hitchpilot::Scenario parse(const json& j) { return hitchpilot::io::parse_scenario(j.dump(), "test.json"); }

// The field a refused scenario names, or "<accepted>" when it was not refused.
std::string refused_field(const std::string& text) {
  try {
    hitchpilot::io::parse_scenario(text, "test.json");
  } catch (const ScenarioError& e) {
    return e.field();
  }
  return "<accepted>";
}

using hitchpilot::test::read_text;
using hitchpilot::test::TempDir;

}  // namespace

TEST(ScenarioIo, MinimalScenarioParsesWithItsValues) {
  const hitchpilot::Scenario sc = parse(minimal());
  EXPECT_EQ(sc.name, "line");
  EXPECT_DOUBLE_EQ(sc.vehicle.tractor_wheelbase_m, 2.93);
  EXPECT_DOUBLE_EQ(sc.vehicle.trailer_wheelbase_m, 6.30);
  EXPECT_DOUBLE_EQ(sc.vehicle.hitch_offset_m, 0.14);
  EXPECT_DOUBLE_EQ(sc.vehicle.max_steer_rad, 0.6);
  EXPECT_DOUBLE_EQ(sc.vehicle.max_steer_rate_radps, 0.698);
  EXPECT_FALSE(sc.vehicle.max_articulation_rad.has_value());
  ASSERT_EQ(sc.path.size(), 1u);
  EXPECT_EQ(sc.path[0].direction, hitchpilot::Direction::kForward);
  ASSERT_EQ(sc.path[0].knots.size(), 2u);
  EXPECT_DOUBLE_EQ(sc.path[0].knots[1].x_m, 8.0);
  EXPECT_DOUBLE_EQ(sc.path[0].knots[0].curvature_per_m, 0.0);  // omitted: 0
  EXPECT_EQ(sc.start.reference, hitchpilot::StartSpec::Reference::kTrailer);
  EXPECT_DOUBLE_EQ(sc.start.pose.y_m, 0.2);
  EXPECT_DOUBLE_EQ(sc.start.articulation_rad, 0.0);
  EXPECT_DOUBLE_EQ(sc.start.steer_rad, 0.0);
  EXPECT_DOUBLE_EQ(sc.speed_mps, 1.0);
  EXPECT_DOUBLE_EQ(sc.duration_s, 10.0);
  // Defaults of the optional fields.
  const hitchpilot::Scenario defaults;
  EXPECT_EQ(sc.controller, defaults.controller);
  EXPECT_EQ(sc.plant, defaults.plant);
  EXPECT_DOUBLE_EQ(sc.control_period_s, 0.02);
  EXPECT_DOUBLE_EQ(sc.predictive.tracking.control_offset_m, 0.0);
  EXPECT_DOUBLE_EQ(sc.kinematic.step_s, defaults.kinematic.step_s);
}

TEST(ScenarioIo, SpecExampleParses) {
  // The example of scenario-format.md, verbatim.
  const hitchpilot::Scenario sc = hitchpilot::io::parse_scenario(R"({
  "name": "docking",
  "vehicle": {
    "tractor_wheelbase": 2.93,
    "trailer_wheelbase": 6.30,
    "hitch_offset": 0.14,
    "max_steer": 0.6,
    "max_steer_rate": 0.698
  },
  "path": [
    {"direction": "backward",
     "knots": [[0.0, 0.0, 0.0, 0.0], [-20.0, -12.0, 1.5708, 0.0]]}
  ],
  "start": {"trailer": [1.0, 0.5, 0.0], "articulation": 0.0},
  "speed": 1.0,
  "duration": 150.0
})",
                                                                   "docking.json");
  EXPECT_EQ(sc.path[0].direction, hitchpilot::Direction::kBackward);
  EXPECT_DOUBLE_EQ(sc.path[0].knots[1].heading_rad, 1.5708);
}

TEST(ScenarioIo, OptionalFieldsMapOntoTheScenario) {
  json j = minimal();
  j["description"] = "every optional field";
  j["vehicle"]["max_articulation"] = 1.2;
  j["start"] = {{"tractor", {1.0, 2.0, 0.1}}, {"articulation", 0.05}, {"steer", -0.2}};
  j["controller"] = {{"name", "lombard2026"},
                     {"lateral_law", "curvature-based"},
                     {"minimiser", "candidate-search"},
                     {"rate_limited_prediction", true},
                     {"averaging", "terminal-articulation"},
                     {"max_accel", 0.6},
                     {"horizon_steps", 12},
                     {"horizon", 0.9},
                     {"law_distance", 7.0},
                     {"max_desired_articulation", 0.5},
                     {"correction_enter", 0.4},
                     {"correction_exit", 0.1},
                     {"max_decel", 0.3},
                     {"creep_speed", 0.04},
                     {"stop_tolerance", 0.02},
                     {"correction_speed_fraction", 0.5},
                     {"approach_angle", 0.1},
                     {"correction_trigger", "absolute"},
                     {"lookahead", 5.0},
                     {"stanley_gain", 0.7},
                     {"stanley_trailer_gain", 0.09},
                     {"hitch_gain", 0.4},
                     {"max_reference_articulation", 0.45},
                     {"anticipation", 0.5},
                     {"prediction_integrator", "rk4"},
                     {"overshoot_tolerance", 0.04},
                     {"end_settle", 0.2},
                     {"end_retries", 3},
                     {"end_tolerance", 0.08},
                     {"retry_distance", 12.5},
                     {"measurement_filter_gain", 0.4},
                     {"latency_compensation", 0.14},
                     {"reverse_horizon", 1.3},
                     {"hitch_transient", false},
                     {"articulation_plan", false},
                     {"articulation_plan_rate_limit", true},
                     {"articulation_plan_from_start", false},
                     {"feed_forward_lead", false}};
  j["control_point"] = -1.5;
  j["control_period"] = 0.05;
  j["plant"] = {{"name", "kinematic"}, {"step", 0.001}, {"max_accel", 0.8}};
  const hitchpilot::Scenario sc = parse(j);

  EXPECT_DOUBLE_EQ(*sc.vehicle.max_articulation_rad, 1.2);
  EXPECT_EQ(sc.start.reference, hitchpilot::StartSpec::Reference::kTractor);
  EXPECT_DOUBLE_EQ(sc.start.pose.heading_rad, 0.1);
  EXPECT_DOUBLE_EQ(sc.start.steer_rad, -0.2);
  const hitchpilot::PredictiveParams& p = sc.predictive;
  EXPECT_EQ(sc.controller, "lombard2026");
  EXPECT_EQ(p.lateral_law, "curvature-based");
  EXPECT_EQ(p.minimiser, "candidate-search");
  EXPECT_TRUE(p.rate_limited_prediction);
  EXPECT_EQ(p.horizon_steps, 12);
  EXPECT_DOUBLE_EQ(*p.horizon_m, 0.9);
  EXPECT_DOUBLE_EQ(*p.law_distance_m, 7.0);
  EXPECT_DOUBLE_EQ(*p.max_desired_articulation_rad, 0.5);
  EXPECT_DOUBLE_EQ(*p.correction_enter_rad, 0.4);
  EXPECT_DOUBLE_EQ(*p.correction_exit_rad, 0.1);
  EXPECT_EQ(p.averaging, hitchpilot::Averaging::kTerminalArticulation);
  EXPECT_DOUBLE_EQ(p.anticipation, 0.5);
  EXPECT_EQ(p.prediction_integrator, "rk4");
  EXPECT_DOUBLE_EQ(p.tracking.overshoot_tolerance_m, 0.04);
  EXPECT_DOUBLE_EQ(p.tracking.end_settle_s, 0.2);
  EXPECT_EQ(p.tracking.end_retries.value_or(-1), 3);
  EXPECT_DOUBLE_EQ(p.tracking.end_tolerance_m, 0.08);
  EXPECT_DOUBLE_EQ(*p.tracking.retry_distance_m, 12.5);
  EXPECT_DOUBLE_EQ(p.tracking.measurement_filter_gain, 0.4);
  EXPECT_DOUBLE_EQ(p.tracking.latency_compensation_s, 0.14);
  EXPECT_DOUBLE_EQ(*p.reverse_horizon_m, 1.3);
  EXPECT_FALSE(p.hitch_transient);
  EXPECT_FALSE(p.plan_beyond_reach);
  EXPECT_TRUE(p.plan_steer_rate_limit);
  EXPECT_FALSE(p.plan_from_start);
  EXPECT_FALSE(p.feed_forward_lead);
  EXPECT_DOUBLE_EQ(p.tracking.speed.max_accel_mps2, 0.6);
  EXPECT_DOUBLE_EQ(p.tracking.speed.max_decel_mps2, 0.3);
  EXPECT_DOUBLE_EQ(p.tracking.speed.creep_mps, 0.04);
  EXPECT_DOUBLE_EQ(p.tracking.speed.stop_tolerance_m, 0.02);
  EXPECT_DOUBLE_EQ(p.tracking.speed.cruise_mps, 1.0);
  EXPECT_DOUBLE_EQ(p.tracking.correction_speed_fraction, 0.5);
  EXPECT_DOUBLE_EQ(p.tracking.control_offset_m, -1.5);
  EXPECT_DOUBLE_EQ(p.approach_angle_rad, 0.1);
  EXPECT_EQ(p.correction_trigger, hitchpilot::CorrectionTrigger::kAbsolute);
  const hitchpilot::BaselineParams& b = sc.baseline;
  EXPECT_DOUBLE_EQ(*b.lookahead_m, 5.0);
  EXPECT_DOUBLE_EQ(b.stanley_gain_per_s, 0.7);
  EXPECT_DOUBLE_EQ(*b.stanley_trailer_gain_per_s, 0.09);
  EXPECT_DOUBLE_EQ(*b.hitch_gain_per_m, 0.4);
  EXPECT_DOUBLE_EQ(*b.max_reference_articulation_rad, 0.45);
  EXPECT_DOUBLE_EQ(sc.control_period_s, 0.05);
  EXPECT_EQ(sc.plant, "kinematic");
  EXPECT_DOUBLE_EQ(sc.kinematic.step_s, 0.001);
  EXPECT_DOUBLE_EQ(sc.kinematic.max_accel_mps2, 0.8);
}

TEST(ScenarioIo, ThePlansIterationLimitMapsOntoTheScenario) {
  EXPECT_EQ(parse(minimal()).predictive.plan_max_iterations, 200);
  for (const int n : {1, 50, 1000}) {
    json j = minimal();
    j["controller"] = {{"articulation_plan_max_iterations", n}};
    EXPECT_EQ(parse(j).predictive.plan_max_iterations, n);
  }
}

TEST(ScenarioIo, ThePlanSteeringFeedForwardMapsOntoTheScenario) {
  // Empty by default (resolved by the control point); given, either way.
  const hitchpilot::Scenario none = parse(minimal());
  EXPECT_FALSE(none.predictive.plan_steering_feed_forward.has_value());
  EXPECT_DOUBLE_EQ(none.predictive.plan_steer_rate_share, 0.5);
  for (bool on : {true, false}) {
    json j = minimal();
    j["controller"] = {{"articulation_plan_feed_forward", on}, {"articulation_plan_rate_share", 0.75}};
    const hitchpilot::Scenario sc = parse(j);
    ASSERT_TRUE(sc.predictive.plan_steering_feed_forward.has_value());
    EXPECT_EQ(*sc.predictive.plan_steering_feed_forward, on);
    EXPECT_DOUBLE_EQ(sc.predictive.plan_steer_rate_share, 0.75);
    EXPECT_FALSE(sc.predictive.plan_steer_rate_limit);
    // Fed forward, the plan is bounded by the steering rate.
    EXPECT_EQ(sc.predictive.resolved(sc.vehicle).plan_steer_rate_limit, on);
  }
}

TEST(ScenarioIo, NmpcFieldsMapOntoTheScenario) {
  json j = minimal();
  j["controller"] = {{"name", "nmpc"},
                     {"nmpc",
                      {{"horizon_steps", 20},
                       {"horizon", 4.0},
                       {"substeps", 2},
                       {"max_articulation", 1.0},
                       {"curvature_corrected_errors", false},
                       {"predict_speed_profile", false},
                       {"steady_state_references", false},
                       {"plan_from_command", false},
                       {"command_anchor", 0.5},
                       {"weights",
                        {{"lateral", 3.0},
                         {"heading", 4.0},
                         {"steer_rate", 0.05},
                         {"terminal_lateral", 11.0},
                         {"terminal_heading", 21.0},
                         {"terminal_articulation", 0.5},
                         {"articulation_excess", 250.0}}},
                       {"solver",
                        {{"max_iter", 50},
                         {"tolerance", 1e-5},
                         {"acceptable_tolerance", 1e-3},
                         {"max_cpu_time", 2.0},
                         {"warm_start", false},
                         {"warm_start_mu", 1e-6},
                         {"exact_hessian", false}}}}}};
  const hitchpilot::Scenario sc = parse(j);
  EXPECT_EQ(sc.controller, "nmpc");
  const hitchpilot::NmpcParams& p = sc.nmpc;
  EXPECT_EQ(p.horizon_steps, 20);
  EXPECT_DOUBLE_EQ(*p.horizon_s, 4.0);
  EXPECT_EQ(p.substeps, 2);
  EXPECT_DOUBLE_EQ(*p.max_articulation_rad, 1.0);
  EXPECT_FALSE(p.curvature_corrected_errors);
  EXPECT_FALSE(p.predict_speed_profile);
  EXPECT_FALSE(p.steady_state_references);
  EXPECT_FALSE(p.plan_from_command);
  EXPECT_DOUBLE_EQ(p.command_anchor_s, 0.5);
  EXPECT_DOUBLE_EQ(p.weights.lateral, 3.0);
  EXPECT_DOUBLE_EQ(p.weights.heading, 4.0);
  EXPECT_DOUBLE_EQ(p.weights.steer_rate, 0.05);
  EXPECT_DOUBLE_EQ(p.weights.terminal_lateral, 11.0);
  EXPECT_DOUBLE_EQ(p.weights.terminal_heading, 21.0);
  EXPECT_DOUBLE_EQ(p.weights.terminal_articulation, 0.5);
  EXPECT_DOUBLE_EQ(p.weights.articulation_excess, 250.0);
  EXPECT_EQ(p.solver.max_iter, 50);
  EXPECT_DOUBLE_EQ(p.solver.tolerance, 1e-5);
  EXPECT_DOUBLE_EQ(p.solver.acceptable_tolerance, 1e-3);
  EXPECT_DOUBLE_EQ(p.solver.max_cpu_time_s, 2.0);
  EXPECT_FALSE(p.solver.warm_start);
  EXPECT_DOUBLE_EQ(p.solver.warm_start_mu, 1e-6);
  EXPECT_FALSE(p.solver.exact_hessian);
  // Left out, every field keeps the library's default.
  json d = minimal();
  d["controller"] = {{"nmpc", json::object()}};
  const hitchpilot::NmpcParams q = parse(d).nmpc, def;
  EXPECT_EQ(q.horizon_steps, def.horizon_steps);
  EXPECT_FALSE(q.horizon_s.has_value());
  EXPECT_DOUBLE_EQ(q.weights.lateral, def.weights.lateral);
  EXPECT_EQ(q.solver.max_iter, def.solver.max_iter);
}

TEST(ScenarioIo, AFileWithoutNmpcParametersIsCheckedForTheNmpcOnlyWhenItRunsIt) {
  // Steering this slow at this speed derives an NMPC horizon its shooting
  // intervals cannot integrate: a problem for the NMPC only.
  json j = minimal();
  j["vehicle"]["max_steer_rate"] = 0.1;
  j["speed"] = 20.0;
  j["duration"] = 5.0;
  j["path"][0]["knots"][1] = {200.0, 0.0, 0.0, 0.0};
  EXPECT_EQ(refused_field(j.dump()), "<accepted>");
  j["controller"] = "nmpc";
  EXPECT_EQ(refused_field(j.dump()), "controller.nmpc.horizon");
  try {
    parse(j);
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("derived"), std::string::npos) << e.what();
  }
}

TEST(ScenarioIo, NmpcFieldsReachTheBuiltController) {
  json j = minimal();
  j["controller"] = {{"name", "nmpc"},
                     {"nmpc", {{"horizon_steps", 12}, {"horizon", 3.0}, {"weights", {{"terminal_lateral", 7.5}}}}}};
  j["control_period"] = 0.05;
  const hitchpilot::Scenario sc = parse(j);
  const hitchpilot::Path path(sc.path);
  const auto c = hitchpilot::make_controller(sc, path);
  const auto* n = dynamic_cast<const hitchpilot::NmpcController*>(c.get());
  ASSERT_NE(n, nullptr);
  EXPECT_EQ(n->params().horizon_steps, 12);
  EXPECT_DOUBLE_EQ(*n->params().horizon_s, 3.0);
  EXPECT_DOUBLE_EQ(n->params().weights.terminal_lateral, 7.5);
  // The scenario's speed and tracking settings are the NMPC's too.
  EXPECT_DOUBLE_EQ(n->params().tracking.speed.cruise_mps, sc.speed_mps);
  // And its control period, which the first solve assumes.
  EXPECT_DOUBLE_EQ(n->params().control_period_s, 0.05);
}

TEST(ScenarioIo, DynamicPlantAndMeasurementFieldsMapOntoTheScenario) {
  json j = minimal();
  j["plant"] = {{"name", "dynamic"},         {"step", 0.002},           {"max_accel", 0.7},
                {"preset", "farm-trailer"},  {"trailer_axles", 3},      {"axle_spread", 1.1},
                {"tractor_mass", 5000},      {"tractor_inertia", 9000}, {"tractor_cg", 1.0},
                {"trailer_mass", 2000},      {"trailer_inertia", 8000}, {"trailer_cg", 0.5},
                {"payload_mass", 0},         {"payload_cg", 0.4},       {"friction", 0.6},
                {"cornering_coefficient", 7}, {"steer_lag", 0.08},      {"pedal_limit", 0.25},
                {"rolling_resistance", 0.02}};
  j["measurement"] = {{"position_noise", 0.02}, {"heading_noise", 0.003}, {"articulation_noise", 0.004},
                      {"delay", 0.04},          {"actuation_delay", 0.06}, {"seed", 12345}};
  const hitchpilot::Scenario sc = parse(j);
  const hitchpilot::DynamicPlantSettings& d = sc.dynamic;
  EXPECT_EQ(sc.plant, "dynamic");
  EXPECT_DOUBLE_EQ(d.step_s, 0.002);
  EXPECT_DOUBLE_EQ(sc.kinematic.step_s, 0.002);
  EXPECT_DOUBLE_EQ(d.max_accel_mps2, 0.7);
  EXPECT_EQ(d.preset, "farm-trailer");
  EXPECT_EQ(*d.trailer_axles, 3);
  EXPECT_DOUBLE_EQ(*d.axle_spread_m, 1.1);
  EXPECT_DOUBLE_EQ(*d.tractor_mass_kg, 5000);
  EXPECT_DOUBLE_EQ(*d.tractor_inertia_kgm2, 9000);
  EXPECT_DOUBLE_EQ(*d.tractor_cg_m, 1.0);
  EXPECT_DOUBLE_EQ(*d.trailer_mass_kg, 2000);
  EXPECT_DOUBLE_EQ(*d.trailer_inertia_kgm2, 8000);
  EXPECT_DOUBLE_EQ(*d.trailer_cg_m, 0.5);
  EXPECT_DOUBLE_EQ(*d.payload_mass_kg, 0.0);
  EXPECT_DOUBLE_EQ(*d.payload_cg_m, 0.4);
  EXPECT_DOUBLE_EQ(*d.friction, 0.6);
  EXPECT_DOUBLE_EQ(*d.cornering_coefficient, 7.0);
  EXPECT_DOUBLE_EQ(*d.steer_lag_s, 0.08);
  EXPECT_DOUBLE_EQ(*d.pedal_limit_g, 0.25);
  EXPECT_DOUBLE_EQ(*d.rolling_resistance, 0.02);
  const hitchpilot::MeasurementSettings& m = sc.measurement;
  EXPECT_DOUBLE_EQ(m.position_noise_m, 0.02);
  EXPECT_DOUBLE_EQ(m.heading_noise_rad, 0.003);
  EXPECT_DOUBLE_EQ(m.articulation_noise_rad, 0.004);
  EXPECT_DOUBLE_EQ(m.delay_s, 0.04);
  EXPECT_DOUBLE_EQ(m.actuation_delay_s, 0.06);
  EXPECT_EQ(m.seed, 12345u);
  EXPECT_TRUE(m.active());
  // Leaving them out keeps the defaults: no imperfection, the pickup preset.
  const hitchpilot::Scenario plain = parse(minimal());
  EXPECT_FALSE(plain.measurement.active());
  EXPECT_EQ(plain.dynamic.preset, "pickup");
  EXPECT_FALSE(plain.dynamic.trailer_axles.has_value());
}

TEST(ScenarioIo, EveryPlantNameIsAccepted) {
  for (const char* name : {"kinematic", "dynamic", "mujoco"}) {
    json j = minimal();
    j["plant"] = name;
    EXPECT_EQ(parse(j).plant, name);
  }
}

TEST(ScenarioIo, ControllerAndPlantMayBeGivenByName) {
  json j = minimal();
  j["controller"] = "lombard2026";
  j["plant"] = "kinematic";
  const hitchpilot::Scenario sc = parse(j);
  EXPECT_EQ(sc.controller, "lombard2026");
  EXPECT_EQ(sc.plant, "kinematic");
}

TEST(ScenarioIo, SlowScenarioLowersTheDefaultCreepSpeed) {
  // The stop profile clamps between creep and cruise; creep must not exceed cruise.
  json j = minimal();
  j["speed"] = 0.02;
  const hitchpilot::Scenario sc = parse(j);
  EXPECT_LE(sc.predictive.tracking.speed.creep_mps, 0.02);
}

TEST(ScenarioIo, TheStartSegmentIsAnIndexIntoThePath) {
  json j = minimal();
  EXPECT_EQ(parse(j).start.segment, 0u);  // left out: the first
  j["path"].push_back({{"direction", "backward"}, {"knots", {{8.0, 0.0, 0.0}, {2.0, 0.0, 0.0}}}});
  j["start"]["segment"] = 1;
  EXPECT_EQ(parse(j).start.segment, 1u);
  j["start"]["segment"] = 1.0;  // as tools that write every number as a float write it
  EXPECT_EQ(parse(j).start.segment, 1u);
  j["start"]["segment"] = 2;
  try {
    (void)parse(j);
    FAIL() << "accepted segment 2 of a two-segment path";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.field(), "start.segment");
    EXPECT_NE(std::string(e.what()).find("[0, 1]"), std::string::npos) << e.what();
  }
  j["start"]["segment"] = 1e12;  // whole, so out of range rather than "not an integer"
  try {
    (void)parse(j);
    FAIL() << "accepted segment 1e12";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("must be an index into path"), std::string::npos) << e.what();
  }
}

TEST(ScenarioIo, ErrorMessageNamesFileAndField) {
  json j = minimal();
  j["vehicle"]["trailer_wheelbase"] = -6.3;
  try {
    hitchpilot::io::parse_scenario(j.dump(), "scenarios/docking.json");
    FAIL() << "accepted a negative wheelbase";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.file(), "scenarios/docking.json");
    EXPECT_EQ(e.field(), "vehicle.trailer_wheelbase");
    EXPECT_EQ(std::string(e.what()).rfind("scenarios/docking.json: vehicle.trailer_wheelbase: ", 0), 0u)
        << e.what();
  }
}

TEST(ScenarioIo, UnreadableFileIsRefusedAsFile) {
  try {
    hitchpilot::io::load_scenario_file("/nonexistent/hitchpilot/scenario.json");
    FAIL() << "read a missing file";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.field(), "file");
  }
}

TEST(ScenarioIo, LoadsAFile) {
  TempDir tmp;
  const fs::path file = tmp.path() / "line.json";
  std::ofstream(file) << minimal().dump(2);
  EXPECT_EQ(hitchpilot::io::load_scenario_file(file.string()).name, "line");
}

// --- refused scenarios, one mutation of the minimal one each ---------------

struct InvalidCase {
  std::string label;
  std::function<void(json&)> mutate;
  std::string field;
};

// Test names show the label, not the bytes of the std::function.
void PrintTo(const InvalidCase& c, std::ostream* os) { *os << c.label; }

class ScenarioIoInvalid : public testing::TestWithParam<InvalidCase> {};

TEST_P(ScenarioIoInvalid, RefusedNamingTheField) {
  json j = minimal();
  GetParam().mutate(j);
  EXPECT_EQ(refused_field(j.dump()), GetParam().field);
}

TEST(ScenarioIo, AValueJustOutsideItsRangeIsShownAsGivenNotRoundedOntoTheBound) {
  auto message = [](json j) {
    try {
      hitchpilot::io::parse_scenario(j.dump(), "test.json");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("<accepted>");
  };
  json horizon = minimal();
  horizon["controller"] = {{"horizon", 1000.0000001}};
  EXPECT_NE(message(horizon).find("must be at most 1000 m, got 1000.0000001"), std::string::npos) << message(horizon);
  json far = minimal();
  far["start"]["trailer"] = {1000001.0, 0.0, 0.0};
  EXPECT_NE(message(far).find("got 1000001"), std::string::npos) << message(far);
}

std::vector<InvalidCase> invalid_cases() {
  return {
      {"missing_name", [](json& j) { j.erase("name"); }, "name"},
      {"bad_correction_trigger", [](json& j) { j["controller"] = {{"correction_trigger", "often"}}; },
       "controller.correction_trigger"},
      {"approach_angle_too_large", [](json& j) { j["controller"] = {{"approach_angle", 2.0}}; },
       "controller.approach_angle"},
      {"missing_vehicle", [](json& j) { j.erase("vehicle"); }, "vehicle"},
      {"missing_max_steer", [](json& j) { j["vehicle"].erase("max_steer"); }, "vehicle.max_steer"},
      {"missing_path", [](json& j) { j.erase("path"); }, "path"},
      {"missing_start", [](json& j) { j.erase("start"); }, "start"},
      {"missing_articulation", [](json& j) { j["start"].erase("articulation"); }, "start.articulation"},
      // The minimal path has one segment: 0 is its only index.
      {"start_segment_past_the_path", [](json& j) { j["start"]["segment"] = 1; }, "start.segment"},
      {"start_segment_negative", [](json& j) { j["start"]["segment"] = -1; }, "start.segment"},
      {"start_segment_fractional", [](json& j) { j["start"]["segment"] = 0.5; }, "start.segment"},
      {"start_segment_string", [](json& j) { j["start"]["segment"] = "0"; }, "start.segment"},
      {"start_segment_huge", [](json& j) { j["start"]["segment"] = 1e12; }, "start.segment"},
      {"missing_speed", [](json& j) { j.erase("speed"); }, "speed"},
      {"missing_duration", [](json& j) { j.erase("duration"); }, "duration"},
      {"missing_knots", [](json& j) { j["path"][0].erase("knots"); }, "path[0].knots"},
      {"missing_direction", [](json& j) { j["path"][0].erase("direction"); }, "path[0].direction"},
      {"name_not_string", [](json& j) { j["name"] = 3; }, "name"},
      {"string_nan", [](json& j) { j["vehicle"]["max_steer"] = "NaN"; }, "vehicle.max_steer"},
      {"bool_as_number", [](json& j) { j["speed"] = true; }, "speed"},
      {"null_number", [](json& j) { j["duration"] = nullptr; }, "duration"},
      {"vehicle_not_object", [](json& j) { j["vehicle"] = json::array({1, 2}); }, "vehicle"},
      {"path_not_array", [](json& j) { j["path"] = json::object(); }, "path"},
      {"path_empty", [](json& j) { j["path"] = json::array(); }, "path"},
      {"negative_wheelbase", [](json& j) { j["vehicle"]["tractor_wheelbase"] = -2.93; },
       "vehicle.tractor_wheelbase"},
      {"zero_trailer_wheelbase", [](json& j) { j["vehicle"]["trailer_wheelbase"] = 0; },
       "vehicle.trailer_wheelbase"},
      {"zero_steer_rate", [](json& j) { j["vehicle"]["max_steer_rate"] = 0; }, "vehicle.max_steer_rate"},
      {"max_articulation_too_big", [](json& j) { j["vehicle"]["max_articulation"] = 4.0; },
       "vehicle.max_articulation"},
      {"zero_speed", [](json& j) { j["speed"] = 0; }, "speed"},
      {"negative_duration", [](json& j) { j["duration"] = -1; }, "duration"},
      {"absurd_duration", [](json& j) { j["duration"] = 1e6; }, "duration"},
      {"one_knot", [](json& j) { j["path"][0]["knots"] = json::parse("[[0, 0, 0]]"); }, "path[0].knots"},
      {"repeated_knot", [](json& j) { j["path"][0]["knots"] = json::parse("[[0, 0, 0], [0, 0, 0]]"); },
       "path[0].knots[1]"},
      {"knot_too_short", [](json& j) { j["path"][0]["knots"][1] = json::parse("[8, 0]"); },
       "path[0].knots[1]"},
      {"knot_too_long", [](json& j) { j["path"][0]["knots"][1] = json::parse("[8, 0, 0, 0, 0]"); },
       "path[0].knots[1]"},
      {"knot_not_array", [](json& j) { j["path"][0]["knots"][0] = 5; }, "path[0].knots[0]"},
      {"knot_value_string", [](json& j) { j["path"][0]["knots"][1][0] = "8"; }, "path[0].knots[1][0]"},
      {"second_segment_bad_value",
       [](json& j) {
         j["path"].push_back(json::parse(R"({"direction": "backward", "knots": [[8, 0, 0], [0, 0, 0]]})"));
         j["path"][1]["knots"][1][2] = "x";
       },
       "path[1].knots[1][2]"},
      {"segments_not_joined",
       [](json& j) {
         j["path"].push_back(json::parse(R"({"direction": "backward", "knots": [[9, 0, 0], [0, 0, 0]]})"));
       },
       "path[1].knots[0]"},
      {"unknown_top_level", [](json& j) { j["spede"] = 1.0; }, "spede"},
      {"unknown_in_vehicle", [](json& j) { j["vehicle"]["mass"] = 1000; }, "vehicle.mass"},
      {"unknown_in_segment", [](json& j) { j["path"][0]["speed"] = 2.0; }, "path[0].speed"},
      {"unknown_in_start", [](json& j) { j["start"]["yaw"] = 0.0; }, "start.yaw"},
      {"unknown_in_controller", [](json& j) { j["controller"] = {{"gain", 2.0}}; }, "controller.gain"},
      {"unknown_in_plant", [](json& j) { j["plant"] = {{"noise", 0.1}}; }, "plant.noise"},
      {"both_trailer_and_tractor", [](json& j) { j["start"]["tractor"] = {0.0, 0.0, 0.0}; }, "start"},
      {"neither_trailer_nor_tractor", [](json& j) { j["start"].erase("trailer"); }, "start"},
      {"start_pose_too_short", [](json& j) { j["start"]["trailer"] = {0.0, 0.0}; }, "start.trailer"},
      {"start_steer_beyond_max", [](json& j) { j["start"]["steer"] = 0.7; }, "start.steer"},
      {"start_articulation_beyond_pi", [](json& j) { j["start"]["articulation"] = 4.0; }, "start.articulation"},
      {"bad_direction", [](json& j) { j["path"][0]["direction"] = "reverse"; }, "path[0].direction"},
      {"bad_controller_name", [](json& j) { j["controller"] = "pid"; }, "controller"},
      {"bad_controller_name_in_object", [](json& j) { j["controller"] = {{"name", "pid"}}; }, "controller.name"},
      {"controller_wrong_type", [](json& j) { j["controller"] = 3; }, "controller"},
      {"bad_lateral_law", [](json& j) { j["controller"] = {{"lateral_law", "stanley"}}; },
       "controller.lateral_law"},
      {"bad_minimiser", [](json& j) { j["controller"] = {{"minimiser", "newton"}}; }, "controller.minimiser"},
      {"negative_horizon", [](json& j) { j["controller"] = {{"horizon", -1.0}}; }, "controller.horizon"},
      // A peer's gain is refused whichever controller the file names (here
      // the default, which does not use it).
      {"zero_lookahead", [](json& j) { j["controller"] = {{"lookahead", 0.0}}; }, "controller.lookahead"},
      {"negative_stanley_gain", [](json& j) { j["controller"] = {{"stanley_gain", -1.0}}; },
       "controller.stanley_gain"},
      {"zero_stanley_trailer_gain", [](json& j) { j["controller"] = {{"stanley_trailer_gain", 0.0}}; },
       "controller.stanley_trailer_gain"},
      {"negative_hitch_gain", [](json& j) { j["controller"] = {{"hitch_gain", -0.5}}; }, "controller.hitch_gain"},
      // The tolerances above stop_tolerance: the field moved from its default is the one named.
      {"stop_tolerance_above_the_default_overshoot_tolerance",
       [](json& j) { j["controller"] = {{"stop_tolerance", 0.05}}; }, "controller.stop_tolerance"},
      {"end_tolerance_below_the_default_stop_tolerance", [](json& j) { j["controller"] = {{"end_tolerance", 0.005}}; },
       "controller.end_tolerance"},
      {"overshoot_tolerance_below_stop_tolerance",
       [](json& j) { j["controller"] = {{"stop_tolerance", 0.02}, {"overshoot_tolerance", 0.015}}; },
       "controller.overshoot_tolerance"},
      {"fractional_horizon_steps", [](json& j) { j["controller"] = {{"horizon_steps", 2.5}}; },
       "controller.horizon_steps"},
      {"zero_horizon_steps", [](json& j) { j["controller"] = {{"horizon_steps", 0}}; },
       "controller.horizon_steps"},
      {"hysteresis_inverted", [](json& j) { j["controller"] = {{"correction_enter", 0.1}, {"correction_exit", 0.2}}; },
       "controller.correction_exit"},
      {"rate_limited_not_bool", [](json& j) { j["controller"] = {{"rate_limited_prediction", 1}}; },
       "controller.rate_limited_prediction"},
      {"creep_above_speed", [](json& j) { j["controller"] = {{"creep_speed", 2.0}}; }, "controller.creep_speed"},
      {"bad_averaging", [](json& j) { j["controller"] = {{"averaging", "median"}}; }, "controller.averaging"},
      {"bad_anticipation", [](json& j) { j["controller"] = {{"anticipation", 1.5}}; }, "controller.anticipation"},
      {"bad_integrator", [](json& j) { j["controller"] = {{"prediction_integrator", "rk2"}}; },
       "controller.prediction_integrator"},
      {"bad_overshoot", [](json& j) { j["controller"] = {{"overshoot_tolerance", 0.001}}; },
       "controller.overshoot_tolerance"},
      {"negative_retries", [](json& j) { j["controller"] = {{"end_retries", -1}}; }, "controller.end_retries"},
      {"fractional_retries", [](json& j) { j["controller"] = {{"end_retries", 1.5}}; }, "controller.end_retries"},
      {"zero_end_tolerance", [](json& j) { j["controller"] = {{"end_tolerance", 0.0}}; }, "controller.end_tolerance"},
      {"negative_retry_distance", [](json& j) { j["controller"] = {{"retry_distance", -3.0}}; },
       "controller.retry_distance"},
      {"filter_gain_zero", [](json& j) { j["controller"] = {{"measurement_filter_gain", 0.0}}; },
       "controller.measurement_filter_gain"},
      {"filter_gain_above_one", [](json& j) { j["controller"] = {{"measurement_filter_gain", 1.5}}; },
       "controller.measurement_filter_gain"},
      {"latency_negative", [](json& j) { j["controller"] = {{"latency_compensation", -0.1}}; },
       "controller.latency_compensation"},
      {"latency_above_one_second", [](json& j) { j["controller"] = {{"latency_compensation", 2.0}}; },
       "controller.latency_compensation"},
      {"latency_not_a_number", [](json& j) { j["controller"] = {{"latency_compensation", "0.1"}}; },
       "controller.latency_compensation"},
      {"reverse_horizon_string", [](json& j) { j["controller"] = {{"reverse_horizon", "long"}}; },
       "controller.reverse_horizon"},
      {"transient_not_bool", [](json& j) { j["controller"] = {{"hitch_transient", 1}}; },
       "controller.hitch_transient"},
      {"plan_not_bool", [](json& j) { j["controller"] = {{"articulation_plan", "yes"}}; },
       "controller.articulation_plan"},
      {"plan_from_start_not_bool", [](json& j) { j["controller"] = {{"articulation_plan_from_start", 0}}; },
       "controller.articulation_plan_from_start"},
      {"lead_not_bool", [](json& j) { j["controller"] = {{"feed_forward_lead", "yes"}}; },
       "controller.feed_forward_lead"},
      {"plan_feed_forward_not_bool", [](json& j) { j["controller"] = {{"articulation_plan_feed_forward", 1}}; },
       "controller.articulation_plan_feed_forward"},
      {"plan_rate_share_zero", [](json& j) { j["controller"] = {{"articulation_plan_rate_share", 0.0}}; },
       "controller.articulation_plan_rate_share"},
      {"plan_rate_share_above_one", [](json& j) { j["controller"] = {{"articulation_plan_rate_share", 1.5}}; },
       "controller.articulation_plan_rate_share"},
      {"plan_rate_share_not_number", [](json& j) { j["controller"] = {{"articulation_plan_rate_share", "half"}}; },
       "controller.articulation_plan_rate_share"},
      {"plan_iterations_zero", [](json& j) { j["controller"] = {{"articulation_plan_max_iterations", 0}}; },
       "controller.articulation_plan_max_iterations"},
      {"plan_iterations_above_1000", [](json& j) { j["controller"] = {{"articulation_plan_max_iterations", 1001}}; },
       "controller.articulation_plan_max_iterations"},
      {"plan_iterations_fraction", [](json& j) { j["controller"] = {{"articulation_plan_max_iterations", 20.5}}; },
       "controller.articulation_plan_max_iterations"},
      {"plan_iterations_huge", [](json& j) { j["controller"] = {{"articulation_plan_max_iterations", 1e12}}; },
       "controller.articulation_plan_max_iterations"},
      {"plan_iterations_not_number", [](json& j) { j["controller"] = {{"articulation_plan_max_iterations", "50"}}; },
       "controller.articulation_plan_max_iterations"},
      {"plan_feed_forward_off_axle",
       [](json& j) {
         j["controller"] = {{"articulation_plan_feed_forward", true}};
         j["control_point"] = -1.5;
       },
       "controller.articulation_plan_feed_forward"},
      {"nmpc_horizon_beyond_cap", [](json& j) { j["controller"] = {{"nmpc", {{"horizon", 1e6}, {"substeps", 1}}}}; },
       "controller.nmpc.horizon"},
      {"nmpc_not_object", [](json& j) { j["controller"] = {{"nmpc", 3}}; }, "controller.nmpc"},
      {"nmpc_unknown", [](json& j) { j["controller"] = {{"nmpc", {{"horizont", 3.0}}}}; }, "controller.nmpc.horizont"},
      {"nmpc_weight_unknown", [](json& j) { j["controller"] = {{"nmpc", {{"weights", {{"lat", 1.0}}}}}}; },
       "controller.nmpc.weights.lat"},
      {"nmpc_negative_weight", [](json& j) { j["controller"] = {{"nmpc", {{"weights", {{"heading", -1.0}}}}}}; },
       "controller.nmpc.weights.heading"},
      {"nmpc_negative_excess_weight",
       [](json& j) { j["controller"] = {{"nmpc", {{"weights", {{"articulation_excess", -1.0}}}}}}; },
       "controller.nmpc.weights.articulation_excess"},
      {"nmpc_zero_steer_rate_weight",
       [](json& j) { j["controller"] = {{"nmpc", {{"weights", {{"steer_rate", 0.0}}}}}}; },
       "controller.nmpc.weights.steer_rate"},
      {"nmpc_one_step", [](json& j) { j["controller"] = {{"nmpc", {{"horizon_steps", 1}}}}; },
       "controller.nmpc.horizon_steps"},
      {"nmpc_fractional_steps", [](json& j) { j["controller"] = {{"nmpc", {{"horizon_steps", 2.5}}}}; },
       "controller.nmpc.horizon_steps"},
      {"nmpc_zero_horizon", [](json& j) { j["controller"] = {{"nmpc", {{"horizon", 0.0}}}}; },
       "controller.nmpc.horizon"},
      {"nmpc_horizon_needs_too_many_substeps", [](json& j) { j["controller"] = {{"nmpc", {{"horizon", 500.0}}}}; },
       "controller.nmpc.horizon"},
      {"nmpc_negative_substeps", [](json& j) { j["controller"] = {{"nmpc", {{"substeps", -1}}}}; },
       "controller.nmpc.substeps"},
      {"nmpc_articulation_beyond_vehicle", [](json& j) { j["controller"] = {{"nmpc", {{"max_articulation", 3.0}}}}; },
       "controller.nmpc.max_articulation"},
      {"nmpc_not_bool", [](json& j) { j["controller"] = {{"nmpc", {{"plan_from_command", 1}}}}; },
       "controller.nmpc.plan_from_command"},
      {"nmpc_solver_unknown", [](json& j) { j["controller"] = {{"nmpc", {{"solver", {{"linear_solver", "ma27"}}}}}}; },
       "controller.nmpc.solver.linear_solver"},
      {"nmpc_zero_iterations", [](json& j) { j["controller"] = {{"nmpc", {{"solver", {{"max_iter", 0}}}}}}; },
       "controller.nmpc.solver.max_iter"},
      {"nmpc_zero_tolerance", [](json& j) { j["controller"] = {{"nmpc", {{"solver", {{"tolerance", 0.0}}}}}}; },
       "controller.nmpc.solver.tolerance"},
      {"negative_max_accel", [](json& j) { j["controller"] = {{"max_accel", -1.0}}; }, "controller.max_accel"},
      {"zero_max_decel", [](json& j) { j["controller"] = {{"max_decel", 0.0}}; }, "controller.max_decel"},
      {"correction_fraction_above_one", [](json& j) { j["controller"] = {{"correction_speed_fraction", 1.5}}; },
       "controller.correction_speed_fraction"},
      {"control_point_string", [](json& j) { j["control_point"] = "rear"; }, "control_point"},
      {"zero_control_period", [](json& j) { j["control_period"] = 0.0; }, "control_period"},
      {"long_control_period", [](json& j) { j["control_period"] = 2.0; }, "control_period"},
      {"too_many_steps",
       [](json& j) {
         j["duration"] = 1e5;
         j["control_period"] = 1e-4;
       },
       "duration"},
      {"bad_plant_name", [](json& j) { j["plant"] = "gazebo"; }, "plant"},
      {"plant_step_above_period", [](json& j) { j["plant"] = {{"step", 0.5}}; }, "plant.step"},
      {"plant_step_tiny", [](json& j) { j["plant"] = {{"step", 1e-9}}; }, "plant.step"},
      {"plant_mujoco_step_too_long",
       [](json& j) { j["plant"] = {{"name", "mujoco"}, {"step", 0.01}}; }, "plant.step"},
      {"zero_plant_accel", [](json& j) { j["plant"] = {{"max_accel", 0}}; }, "plant.max_accel"},
      {"description_not_string", [](json& j) { j["description"] = json::array(); }, "description"},
      {"dynamic_bad_preset", [](json& j) { j["plant"] = {{"name", "dynamic"}, {"preset", "tank"}}; }, "plant.preset"},
      {"dynamic_four_axles", [](json& j) { j["plant"] = {{"trailer_axles", 4}}; }, "plant.trailer_axles"},
      {"dynamic_fractional_axles", [](json& j) { j["plant"] = {{"trailer_axles", 1.5}}; }, "plant.trailer_axles"},
      {"dynamic_negative_mass", [](json& j) { j["plant"] = {{"tractor_mass", -1}}; }, "plant.tractor_mass"},
      {"dynamic_string_friction", [](json& j) { j["plant"] = {{"friction", "high"}}; }, "plant.friction"},
      {"dynamic_negative_payload", [](json& j) { j["plant"] = {{"payload_mass", -5}}; }, "plant.payload_mass"},
      {"dynamic_cg_beyond_wheelbase", [](json& j) { j["plant"] = {{"trailer_cg", 7.0}}; }, "plant.trailer_cg"},
      {"dynamic_spread_too_wide", [](json& j) { j["plant"] = {{"trailer_axles", 3}, {"axle_spread", 3.5}}; },
       "plant.axle_spread"},
      {"dynamic_front_unloaded", [](json& j) { j["plant"] = {{"tractor_cg", 0.0}}; }, "plant.tractor_cg"},
      {"measurement_not_object", [](json& j) { j["measurement"] = 0.1; }, "measurement"},
      {"measurement_unknown", [](json& j) { j["measurement"] = {{"noise", 0.1}}; }, "measurement.noise"},
      {"measurement_negative_noise", [](json& j) { j["measurement"] = {{"position_noise", -0.1}}; },
       "measurement.position_noise"},
      {"measurement_huge_delay", [](json& j) { j["measurement"] = {{"delay", 100}}; }, "measurement.delay"},
      {"measurement_negative_actuation_delay", [](json& j) { j["measurement"] = {{"actuation_delay", -1}}; },
       "measurement.actuation_delay"},
      {"measurement_fractional_seed", [](json& j) { j["measurement"] = {{"seed", 1.5}}; }, "measurement.seed"},
      {"measurement_negative_seed", [](json& j) { j["measurement"] = {{"seed", -1}}; }, "measurement.seed"},
  };
}

INSTANTIATE_TEST_SUITE_P(ScenarioIo, ScenarioIoInvalid, testing::ValuesIn(invalid_cases()),
                         [](const testing::TestParamInfo<InvalidCase>& info) { return info.param.label; });

// Refusals that a json value cannot express: they need the raw text.
TEST(ScenarioIo, NumberBeyondDoubleIsRefusedAtItsField) {
  std::string text = minimal().dump();
  const std::string from = "\"speed\":1.0";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(), "\"speed\":1e400");
  EXPECT_EQ(refused_field(text), "speed");

  std::string knot = minimal().dump();
  const std::string k = "[8.0,0.0,0.0,0.0]";
  ASSERT_NE(knot.find(k), std::string::npos);
  knot.replace(knot.find(k), k.size(), "[8.0,-1e400,0.0]");
  EXPECT_EQ(refused_field(knot), "path[0].knots[1][1]");
}

TEST(ScenarioIo, InvalidJsonIsRefusedWithItsPosition) {
  try {
    hitchpilot::io::parse_scenario("{\"name\": NaN}", "t.json");
    FAIL() << "accepted a NaN literal";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.field(), "json");
    EXPECT_NE(std::string(e.what()).find("byte"), std::string::npos) << e.what();
  }
  EXPECT_EQ(refused_field(""), "json");
  EXPECT_EQ(refused_field("[1, 2]"), "json");
  EXPECT_EQ(refused_field("{\"name\": \"a\",}"), "json");
}

TEST(ScenarioIo, DuplicateKeyIsRefused) {
  std::string text = minimal().dump();
  text.insert(1, "\"speed\": 5.0, ");
  EXPECT_EQ(refused_field(text), "speed");
  std::string nested = minimal().dump();
  const std::string v = "\"vehicle\":{";
  nested.insert(nested.find(v) + v.size(), "\"max_steer\": 0.1, ");
  EXPECT_EQ(refused_field(nested), "vehicle.max_steer");
}

TEST(ScenarioIo, ShippedScenariosAreValid) {
  // scenarios/ and the measurement scenarios under examples/ (the scripts
  // that run them would fail late on a broken one).
  int count = 0;
  for (const char* sub : {"scenarios", "examples"}) {
    const fs::path dir = fs::path(HITCHPILOT_SOURCE_DIR) / sub;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      if (entry.path().extension() != ".json") continue;
      ++count;
      EXPECT_NO_THROW(hitchpilot::io::load_scenario_file(entry.path().string())) << entry.path();
    }
  }
  EXPECT_GE(count, 11);  // nine shipped, two S-bends
}

// --- run outputs -------------------------------------------------------------

namespace {

hitchpilot::RunResult small_result() {
  hitchpilot::RunResult r;
  for (int i = 0; i < 3; ++i) {
    hitchpilot::TraceRow row;
    row.t_s = 0.02 * i;
    row.state = {1.0 + i, 2.0, 0.1, -0.05};
    row.steer_rad = 0.01;
    row.speed_mps = -1.0;
    row.mode = i == 2 ? hitchpilot::DrivingMode::kStopped : hitchpilot::DrivingMode::kBackward;
    row.lateral_error_m = 0.123456789012;
    row.heading_error_rad = -0.001;
    row.segment = 1;
    row.control_point = {5.0, 6.0, 0.2};
    r.trace.push_back(row);
  }
  r.summary.scenario = "docking";
  r.summary.controller = "lombard2026";
  r.summary.plant = "kinematic";
  r.summary.reached_end = true;
  r.summary.sim_time_s = 0.04;
  r.summary.corrections = 2;
  r.summary.lateral_error = {0.01, 0.02, 0.003, 0.004};
  r.summary.step_time_us = {5.0, 9.0};
  r.summary.end_reason = "reached_end";
  return r;
}

const char* const kSpecColumns = "t,x,y,heading,articulation,steer,speed,mode,lateral_error,heading_error";

}  // namespace

TEST(ScenarioIo, TraceCsvStartsWithTheSpecColumns) {
  const std::string csv = hitchpilot::io::trace_csv(small_result());
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind(kSpecColumns, 0), 0u) << header;
  EXPECT_EQ(header, std::string(kSpecColumns) +
                        ",steer_command,speed_command,articulation_target,segment,control_x,control_y");
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], "0,1,2,0.1,-0.05,0.01,-1,backward,0.123456789,-0.001,0,0,0,1,5,6");
  EXPECT_NE(rows[2].find(",stopped,"), std::string::npos);
  // Same input, same bytes.
  EXPECT_EQ(csv, hitchpilot::io::trace_csv(small_result()));
  // Every mode under the spec's own name.
  using hitchpilot::DrivingMode;
  hitchpilot::RunResult modes = small_result();
  const DrivingMode all[] = {DrivingMode::kForward, DrivingMode::kBackward, DrivingMode::kCorrection,
                             DrivingMode::kStopped};
  modes.trace.resize(4, modes.trace.front());
  for (int i = 0; i < 4; ++i) modes.trace[i].mode = all[i];
  std::istringstream mode_rows(hitchpilot::io::trace_csv(modes));
  std::getline(mode_rows, line);
  std::vector<std::string> names;
  while (std::getline(mode_rows, line)) {
    std::istringstream cells(line);
    std::string cell;
    for (int c = 0; c < 8; ++c) std::getline(cells, cell, ',');  // the 8th column, mode
    names.push_back(cell);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"forward", "backward", "correction", "stopped"}));
}

TEST(ScenarioIo, SummaryJsonHasTheSpecFields) {
  const json j = json::parse(hitchpilot::io::summary_json(small_result().summary));
  for (const char* key : {"scenario", "controller", "plant", "reached_end", "jackknifed", "sim_time", "corrections",
                          "lateral_error", "heading_error", "step_time_us", "end_reason"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* group : {"lateral_error", "heading_error"})
    for (const char* key : {"rms", "max_abs", "final", "steady_state"})
      EXPECT_TRUE(j[group].contains(key)) << group << "." << key;
  EXPECT_EQ(j["scenario"], "docking");
  EXPECT_EQ(j["reached_end"], true);
  EXPECT_EQ(j["jackknifed"], false);
  EXPECT_EQ(j["corrections"], 2);
  EXPECT_DOUBLE_EQ(j["sim_time"].get<double>(), 0.04);
  EXPECT_DOUBLE_EQ(j["lateral_error"]["final"].get<double>(), 0.003);
  EXPECT_DOUBLE_EQ(j["step_time_us"]["p99"].get<double>(), 9.0);
  EXPECT_EQ(j["end_reason"], "reached_end");
}

TEST(ScenarioIo, SolverCountsGoThroughSummaryJsonAndBack) {
  hitchpilot::RunSummary s = small_result().summary;
  EXPECT_FALSE(json::parse(hitchpilot::io::summary_json(s)).contains("solver"));  // none without a solver
  EXPECT_FALSE(hitchpilot::io::parse_summary_json(hitchpilot::io::summary_json(s), "summary.json").solver);
  s.solver = hitchpilot::SolverCounts{120, 2, 3, 1, 250};
  const std::string text = hitchpilot::io::summary_json(s);
  const hitchpilot::RunSummary back = hitchpilot::io::parse_summary_json(text, "summary.json");
  ASSERT_TRUE(back.solver.has_value());
  EXPECT_EQ(back.solver->solves, 120);
  EXPECT_EQ(back.solver->failures, 2);
  EXPECT_EQ(back.solver->not_converged, 3);
  EXPECT_EQ(back.solver->cold_starts, 1);
  EXPECT_EQ(back.solver->iterations, 250);
  EXPECT_NE(hitchpilot::io::human_summary(s).find("120 solves, 2 failed"), std::string::npos);
  json bad = json::parse(text);
  bad["solver"]["failures"] = -1;
  try {
    (void)hitchpilot::io::parse_summary_json(bad.dump(), "runs/a/summary.json");
    ADD_FAILURE() << "a negative count was accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("runs/a/summary.json: solver.failures"), std::string::npos) << e.what();
  }
}

TEST(ScenarioIo, HumanSummaryStatesTheResult) {
  const std::string text = hitchpilot::io::human_summary(small_result().summary);
  EXPECT_NE(text.find("reached the end"), std::string::npos) << text;
  EXPECT_NE(text.find("mm"), std::string::npos) << text;
  EXPECT_NE(text.find("mrad"), std::string::npos) << text;
  hitchpilot::RunSummary jk = small_result().summary;
  jk.jackknifed = true;
  jk.reached_end = false;
  EXPECT_NE(hitchpilot::io::human_summary(jk).find("JACKKNIFE"), std::string::npos);
}

TEST(ScenarioIo, WriteRunOutputCreatesBothFilesAndNoTemporaries) {
  TempDir tmp;
  const fs::path out = tmp.path() / "a" / "b";
  hitchpilot::io::write_run_output(small_result(), out.string());
  EXPECT_TRUE(fs::is_regular_file(out / "trace.csv"));
  EXPECT_TRUE(fs::is_regular_file(out / "summary.json"));
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(out)) ++files;
  EXPECT_EQ(files, 2);
  EXPECT_EQ(read_text(out / "trace.csv"), hitchpilot::io::trace_csv(small_result()));
  EXPECT_EQ(json::parse(read_text(out / "summary.json"))["scenario"], "docking");
}

TEST(ScenarioIo, WriteRunOutputFailureLeavesNothing) {
  TempDir tmp;
  const fs::path blocker = tmp.path() / "file";
  std::ofstream(blocker) << "not a folder";
  EXPECT_THROW(hitchpilot::io::write_run_output(small_result(), (blocker / "out").string()), std::runtime_error);
  EXPECT_THROW(hitchpilot::io::write_run_output(small_result(), blocker.string()), std::runtime_error);
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.path())) ++entries;
  EXPECT_EQ(entries, 1);  // only the blocker
}

TEST(ScenarioIo, AFailedWriteLeavesTheFolderAsItWas) {
  // A rerun into a folder whose third name cannot be replaced (a folder
  // stands there): the two files renamed before it must not have replaced
  // the previous run's, and nothing of the attempt is left.
  TempDir tmp;
  const fs::path out = tmp.path() / "out";
  hitchpilot::io::write_files_atomically(out.string(), {{"a.csv", "old a"}, {"b.json", "old b"}});
  fs::create_directory(out / "c.json");
  // A second name of a.csv taken already (a killed process of this pid, an
  // earlier file a failed put-back kept): never reused, never removed.
  const fs::path taken = out / ("a.csv.old." + std::to_string(static_cast<long>(::getpid())));
  std::ofstream(taken) << "kept";
  EXPECT_THROW(hitchpilot::io::write_files_atomically(out.string(), {{"a.csv", "new a"}, {"b.json", "new b"},
                                                                     {"c.json", "new c"}}),
               std::runtime_error);
  EXPECT_EQ(read_text(out / "a.csv"), "old a");
  EXPECT_EQ(read_text(out / "b.json"), "old b");
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(out)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"a.csv", taken.filename().string(), "b.json", "c.json"}));
  EXPECT_TRUE(fs::is_empty(out / "c.json"));
  EXPECT_EQ(read_text(taken), "kept");
  // A write that succeeds replaces them and leaves no second name of its own behind.
  fs::remove(out / "c.json");
  hitchpilot::io::write_files_atomically(out.string(), {{"a.csv", "new a"}, {"b.json", "new b"}});
  EXPECT_EQ(read_text(out / "a.csv"), "new a");
  EXPECT_EQ(read_text(out / "b.json"), "new b");
  left.clear();
  for (const auto& e : fs::directory_iterator(out)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"a.csv", taken.filename().string(), "b.json"}));
  EXPECT_EQ(read_text(taken), "kept");
}

namespace {
// A rename that fails on cue: the move_all_or_none call's n-th rename (from
// 0), and every put-back from a second name when told to.
int g_rename_calls = 0, g_fail_at = -1;
bool g_fail_put_back = false;
void rename_failing_on_cue(const fs::path& from, const fs::path& to, std::error_code& ec) {
  const int call = g_rename_calls++;
  const bool put_back = from.filename().string().find("old.") != std::string::npos;  // NAME.old.<pid>, .hitchpilot-old.<pid>
  if (call == g_fail_at || (put_back && g_fail_put_back)) {
    ec = std::make_error_code(std::errc::io_error);
    return;
  }
  fs::rename(from, to, ec);
}

// An earlier set in `out` ("old NAME") and a new one in `work` ("new NAME").
void earlier_and_new(const fs::path& out, const fs::path& work, const std::vector<std::string>& names) {
  fs::create_directories(out), fs::create_directories(work);
  for (const std::string& n : names) {
    std::ofstream(out / n) << "old " << n;
    std::ofstream(work / n) << "new " << n;
  }
}

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}
}  // namespace

TEST(FileSet, AMoveThatFailsHalfwayPutsTheEarlierSetBack) {
  // Three new files over three earlier ones (the second a new name); the
  // third rename fails after two have replaced theirs.
  TempDir tmp;
  const fs::path out = tmp.path() / "out", work = tmp.path() / "work";
  fs::create_directories(out), fs::create_directories(work);
  std::ofstream(out / "a") << "old a";
  std::ofstream(out / "c") << "old c";
  for (const char* n : {"a", "b", "c"}) std::ofstream(work / n) << "new " << n;
  const std::vector<hitchpilot::io::detail::FileMove> moves{
      {work / "a", out / "a"}, {work / "b", out / "b"}, {work / "c", out / "c"}};
  g_rename_calls = 0, g_fail_at = 2, g_fail_put_back = false;
  try {
    hitchpilot::io::detail::move_all_or_none(moves, {rename_failing_on_cue});
    ADD_FAILURE() << "the failed rename was not reported";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((out / "c").string()), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("kept as"), std::string::npos) << e.what();
  }
  EXPECT_EQ(g_rename_calls, 3 + 1);  // the three moves tried, one put-back (b replaced nothing)
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"a", "c"}));
  EXPECT_EQ(read_text(out / "a"), "old a");
  EXPECT_EQ(read_text(out / "c"), "old c");
  // The move that never happened leaves its file with its owner.
  EXPECT_EQ(names_in(work), (std::vector<std::string>{"c"}));

  // The same set, renames working: all three replaced, no second name left.
  for (const char* n : {"a", "b"}) std::ofstream(work / n) << "new " << n;
  hitchpilot::io::detail::move_all_or_none(moves);
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"a", "b", "c"}));
  for (const char* n : {"a", "b", "c"}) EXPECT_EQ(read_text(out / n), std::string("new ") + n);
}

TEST(FileSet, AFailedPutBackKeepsTheEarlierFileAndSaysWhere) {
  TempDir tmp;
  const fs::path out = tmp.path() / "out", work = tmp.path() / "work";
  earlier_and_new(out, work, {"a", "b"});
  g_rename_calls = 0, g_fail_at = 1, g_fail_put_back = true;
  std::string message;
  try {
    hitchpilot::io::detail::move_all_or_none({{work / "a", out / "a"}, {work / "b", out / "b"}},
                                             {rename_failing_on_cue});
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  const fs::path kept = out / ("a.old." + std::to_string(static_cast<long>(::getpid())));
  EXPECT_NE(message.find("the earlier " + (out / "a").string() + " is kept as " + kept.string()),
            std::string::npos)
      << message;
  // a's new file is gone (no set mixes two runs), its earlier one kept under
  // the second name the message gives; b was never replaced.
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"a.old." + std::to_string(static_cast<long>(::getpid())), "b"}));
  EXPECT_EQ(read_text(kept), "old a");
  EXPECT_EQ(read_text(out / "b"), "old b");
}

namespace {
int link_refused(const char*, const char*) {
  errno = EPERM;  // a file system without hard links
  return -1;
}
}  // namespace

TEST(FileSet, WithoutHardLinksTheEarlierFilesAreCopiedAndPutBack) {
  TempDir tmp;
  const fs::path out = tmp.path() / "out", work = tmp.path() / "work";
  earlier_and_new(out, work, {"a", "b"});
  const std::vector<hitchpilot::io::detail::FileMove> moves{{work / "a", out / "a"}, {work / "b", out / "b"}};
  g_rename_calls = 0, g_fail_at = 1, g_fail_put_back = false;
  EXPECT_THROW(hitchpilot::io::detail::move_all_or_none(moves, {rename_failing_on_cue, link_refused}),
               std::runtime_error);
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(read_text(out / "a"), "old a");
  EXPECT_EQ(read_text(out / "b"), "old b");
  std::ofstream(work / "a") << "new a";
  hitchpilot::io::detail::move_all_or_none(moves, {nullptr, link_refused});
  EXPECT_EQ(names_in(out), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(read_text(out / "a"), "new a");
  EXPECT_EQ(read_text(out / "b"), "new b");
}

TEST(FileSet, ANameTooLongForASecondNameIsKeptUnderAShortOne) {
  // 250 characters fit a name (255 on most file systems); with ".old.<pid>"
  // they do not. A plot prefix makes such names.
  TempDir tmp;
  const fs::path out = tmp.path() / "out", work = tmp.path() / "work";
  const std::string a(250, 'a');
  earlier_and_new(out, work, {a, "b"});
  const std::vector<hitchpilot::io::detail::FileMove> moves{{work / a, out / a}, {work / "b", out / "b"}};
  g_rename_calls = 0, g_fail_at = 1, g_fail_put_back = false;
  EXPECT_THROW(hitchpilot::io::detail::move_all_or_none(moves, {rename_failing_on_cue}), std::runtime_error);
  EXPECT_EQ(g_rename_calls, 3);  // a moved, b failed, a put back from its short second name
  EXPECT_EQ(names_in(out), (std::vector<std::string>{a, "b"}));
  EXPECT_EQ(read_text(out / a), "old " + a);
  std::ofstream(work / a) << "new " << a;
  hitchpilot::io::detail::move_all_or_none(moves);
  EXPECT_EQ(names_in(out), (std::vector<std::string>{a, "b"}));
  EXPECT_EQ(read_text(out / a), "new " + a);
  EXPECT_EQ(read_text(out / "b"), "new b");
}

TEST(ScenarioIo, RealRunWritesOneRowPerStep) {
  const hitchpilot::Scenario sc = parse(minimal());
  const hitchpilot::RunResult r = hitchpilot::run_scenario(sc);
  const std::string csv = hitchpilot::io::trace_csv(r);
  const auto lines = std::count(csv.begin(), csv.end(), '\n');
  EXPECT_EQ(static_cast<std::size_t>(lines), r.trace.size() + 1);
  EXPECT_EQ(json::parse(hitchpilot::io::summary_json(r.summary))["scenario"], "line");
}
