// The docking scenario with the plan's steering fed forward
// (articulation_plan_feed_forward), and with a lower measurement filter
// gain, against the default and the NMPC: clean at three speeds on two
// plants, then with sensor noise and delays.
// Prints markdown tables; scripts/plan_feed_forward.sh writes them to
// docs/plan-feed-forward.md.

#include <cstdio>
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
  bool feed_forward;
  double filter_gain;  ///< 0: the default
};

const std::vector<Variant> kVariants = {
    {"lombard2026 (default)", "lombard2026", false, 0.0},
    {"lombard2026, plan steering fed forward", "lombard2026", true, 0.0},
    {"lombard2026, measurement_filter_gain 0.05", "lombard2026", false, 0.05},
    {"nmpc", "nmpc", false, 0.0},
    // The NMPC steers from the same measurement filter.
    {"nmpc, measurement_filter_gain 0.05", "nmpc", false, 0.05},
};

void row(const std::string& label, const Scenario& base) {
  std::printf("| %s |", label.c_str());
  for (const Variant& v : kVariants) {
    Scenario sc = base;
    sc.predictive.plan_steering_feed_forward = v.feed_forward;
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
  return 0;
}
