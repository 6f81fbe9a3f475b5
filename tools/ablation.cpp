// What each choice of docs/controller.md is worth: every shipped scenario run
// with the defaults and with one choice changed at a time (kinematic plant).
// Prints Markdown. Run: scripts/ablation.sh SCENARIO.json...

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

struct Variant {
  const char* label;
  std::function<void(Scenario&)> apply;
};

// Resolved defaults of a scenario, to change one relative to its own value.
PredictiveParams defaults_of(const Scenario& sc) {
  PredictiveParams p = sc.predictive;
  p.tracking.speed.cruise_mps = sc.speed_mps;
  return p.resolved(sc.vehicle);
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<Variant> variants = {
      {"defaults", [](Scenario&) {}},
      {"no anticipation (transient kept)", [](Scenario& s) { s.predictive.anticipation = 0.0; }},
      {"anticipation at half rate", [](Scenario& s) { s.predictive.anticipation = 0.5; }},
      {"no hitch transient (steady state)", [](Scenario& s) { s.predictive.hitch_transient = false; }},
      {"paper's feed-forward (neither)", [](Scenario& s) {
         s.predictive.anticipation = 0.0;
         s.predictive.hitch_transient = false;
       }},
      {"no plan steering feed-forward", [](Scenario& s) { s.predictive.plan_steering_feed_forward = false; }},
      {"plan at the full steering rate", [](Scenario& s) { s.predictive.plan_steer_rate_share = 1.0; }},
      {"no measurement filter", [](Scenario& s) { s.predictive.tracking.measurement_filter_gain = 1.0; }},
      {"filter gain 0.15 (before 2026-12-18)",
       [](Scenario& s) { s.predictive.tracking.measurement_filter_gain = 0.15; }},
      {"no end retries", [](Scenario& s) { s.predictive.tracking.end_retries = 0; }},
      {"paper's gap (absolute)", [](Scenario& s) { s.predictive.correction_trigger = CorrectionTrigger::kAbsolute; }},
      {"no approach angle (Samson)", [](Scenario& s) { s.predictive.approach_angle_rad = 0.0; }},
      {"T_u = 0.8 limit", [](Scenario& s) {
         s.predictive.correction_enter_rad = 0.8 * *defaults_of(s).max_desired_articulation_rad;
       }},
      {"law curvature-based", [](Scenario& s) { s.predictive.lateral_law = "curvature-based"; }},
      {"minimiser candidate-search", [](Scenario& s) { s.predictive.minimiser = "candidate-search"; }},
      {"rate-limited prediction", [](Scenario& s) { s.predictive.rate_limited_prediction = true; }},
      {"terminal-articulation averaging", [](Scenario& s) { s.predictive.averaging = Averaging::kTerminalArticulation; }},
  };
  std::vector<Scenario> scenarios;
  for (int i = 1; i < argc; ++i) {
    try {
      scenarios.push_back(io::load_scenario_file(argv[i]));
    } catch (const io::ScenarioError& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      return 2;
    }
  }
  std::printf("Each cell: lateral rms / final (mm), corrections; J = jackknife, N = end not reached.\n\n| variant |");
  for (const Scenario& s : scenarios) std::printf(" %s |", s.name.c_str());
  std::printf(" median call (us) |\n|---|");
  for (std::size_t i = 0; i <= scenarios.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const Variant& v : variants) {
    std::printf("| %s |", v.label);
    std::vector<double> medians;
    for (Scenario s : scenarios) {
      v.apply(s);
      const RunSummary r = run_scenario(s).summary;
      medians.push_back(r.step_time_us.median);
      std::printf(" %s%.0f / %.1f, %d |", r.jackknifed ? "J " : (r.reached_end ? "" : "N "),
                  1e3 * r.lateral_error.rms, 1e3 * r.lateral_error.final_abs, r.corrections);
    }
    std::printf(" %.1f |\n", percentiles(medians).median);
  }
  return 0;
}
