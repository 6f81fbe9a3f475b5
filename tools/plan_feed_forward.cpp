// The docking scenario with the defaults (the plan's steering fed forward,
// half the steering rate left to the feedback, measurement filter gain
// 0.05), with one of those changed, and the NMPC at both filter gains:
// clean at three speeds on two plants, then with sensor noise and delays,
// then the plan's share of the steering rate over the same cases.
// Prints markdown tables; scripts/plan_feed_forward.sh writes them to
// docs/plan-feed-forward.md.

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

std::string cell(const RunSummary& s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.1f / %.1f%s%s", 1000.0 * s.lateral_error.rms, 1000.0 * s.lateral_error.max_abs,
                s.corrections > 0 ? (", " + std::to_string(s.corrections) + " corr.").c_str() : "",
                s.reached_end ? "" : ", no end");
  return buf;
}

struct Variant {
  const char* name;
  const char* controller;
  std::optional<bool> feed_forward;  ///< empty: the default
  double rate_share;                 ///< 0: the default
  double filter_gain;                ///< 0: the default
};

const std::vector<Variant> kVariants = {
    {"lombard2026 (defaults)", "lombard2026", std::nullopt, 0.0, 0.0},
    {"lombard2026, plan at the full steering rate", "lombard2026", std::nullopt, 1.0, 0.0},
    {"lombard2026, no feed-forward", "lombard2026", false, 0.0, 0.0},
    {"lombard2026, no feed-forward, gain 0.15", "lombard2026", false, 0.0, 0.15},
    {"nmpc", "nmpc", std::nullopt, 0.0, 0.0},
    // The NMPC steers from the same measurement filter.
    {"nmpc, gain 0.15", "nmpc", std::nullopt, 0.0, 0.15},
};

void row(const std::string& label, const Scenario& base) {
  std::printf("| %s |", label.c_str());
  for (const Variant& v : kVariants) {
    Scenario sc = base;
    if (v.feed_forward) sc.predictive.plan_steering_feed_forward = *v.feed_forward;
    if (v.rate_share > 0.0) sc.predictive.plan_steer_rate_share = v.rate_share;
    if (v.filter_gain > 0.0) sc.predictive.tracking.measurement_filter_gain = v.filter_gain;
    std::printf(" %s |", cell(run_scenario(sc, v.controller).summary).c_str());
  }
  std::printf("\n");
}

void header(const char* first) {
  std::printf("| %s |", first);
  for (const Variant& v : kVariants) std::printf(" %s |", v.name);
  std::printf("\n|---|");
  for (std::size_t i = 0; i < kVariants.size(); ++i) std::printf("---|");
  std::printf("\n");
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "scenarios";
  const Scenario docking = io::load_scenario_file(dir + "/docking.json");

  std::printf("Lateral error at the control point, rms / max in mm (corrections and a missed end are named).\n\n");
  std::printf("### Clean measurements\n\n");
  header("speed, plant");
  for (double speed : {0.5, 1.0, 2.0})
    for (const char* plant : {"kinematic", "dynamic"}) {
      Scenario sc = docking;
      sc.speed_mps = speed;
      sc.duration_s = 300.0;
      sc.plant = plant;
      char label[64];
      std::snprintf(label, sizeof label, "%.1f m/s, %s", speed, plant);
      row(label, sc);
    }

  std::printf("\n### Sensor noise and delays (1 m/s, kinematic plant)\n\n");
  header("measurement");
  MeasurementSettings noise;
  noise.position_noise_m = 0.02;
  noise.heading_noise_rad = 0.0087;
  noise.articulation_noise_rad = 0.0087;
  MeasurementSettings delays;
  delays.delay_s = 0.1;
  delays.actuation_delay_s = 0.1;
  MeasurementSettings both = noise;
  both.delay_s = delays.delay_s;
  both.actuation_delay_s = delays.actuation_delay_s;
  {
    Scenario sc = docking;
    sc.measurement = delays;
    row("delays 0.1 s sensing + 0.1 s actuation", sc);
  }
  for (std::uint64_t seed : {1, 2, 3}) {
    Scenario sc = docking;
    sc.measurement = noise;
    sc.measurement.seed = seed;
    row("noise 2 cm, 0.5 deg, 0.5 deg; seed " + std::to_string(seed), sc);
  }
  for (std::uint64_t seed : {1, 2, 3}) {
    Scenario sc = docking;
    sc.measurement = both;
    sc.measurement.seed = seed;
    row("noise and delays; seed " + std::to_string(seed), sc);
  }

  // The share of the steering rate the plan may use, over the same cases:
  // the table docs/controller.md chose the default from.
  std::printf("\n### The plan's share of the steering rate (lombard2026, lateral rms in mm)\n\n");
  std::printf("| rate share | clean | delays | noise, seeds 1 / 2 / 3 | noise and delays, seeds 1 / 2 / 3 |"
              " 2 m/s clean, kinematic / dynamic |\n|---|---|---|---|---|---|\n");
  for (double share : {1.0, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3}) {
    const auto rms_mm = [share](Scenario sc) {
      sc.predictive.plan_steer_rate_share = share;
      const RunSummary s = run_scenario(sc, "lombard2026").summary;
      char buf[48];
      std::snprintf(buf, sizeof buf, "%.1f%s%s", 1000.0 * s.lateral_error.rms,
                    s.corrections > 0 ? (" (" + std::to_string(s.corrections) + " corr.)").c_str() : "",
                    s.reached_end ? "" : " (no end)");
      return std::string(buf);
    };
    std::string noisy, noisy_delayed;
    for (std::uint64_t seed : {1, 2, 3}) {
      Scenario sc = docking;
      sc.measurement = noise;
      sc.measurement.seed = seed;
      noisy += (seed > 1 ? " / " : "") + rms_mm(sc);
      sc.measurement = both;
      sc.measurement.seed = seed;
      noisy_delayed += (seed > 1 ? " / " : "") + rms_mm(sc);
    }
    Scenario delayed = docking;
    delayed.measurement = delays;
    Scenario fast = docking;
    fast.speed_mps = 2.0;
    fast.duration_s = 300.0;
    Scenario fast_dynamic = fast;
    fast_dynamic.plant = "dynamic";
    std::printf("| %.1f%s | %s | %s | %s | %s | %s / %s |\n", share, share == PredictiveParams{}.plan_steer_rate_share ? " (default)" : "",
                rms_mm(docking).c_str(), rms_mm(delayed).c_str(), noisy.c_str(), noisy_delayed.c_str(),
                rms_mm(fast).c_str(), rms_mm(fast_dynamic).c_str());
  }
  return 0;
}
