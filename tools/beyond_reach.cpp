// Random 90 deg turns at and past the reach of random rigs, driven with the
// plan's steering fed forward and without it: the paths the committed sweeps
// never draw (their generator keeps every path within reach), where the
// articulation plan (docs/controller.md, "Planning beyond reach") is what is
// followed. Prints markdown tables; scripts/beyond_reach.sh writes them to
// docs/beyond-reach.md.
// Usage: beyond_reach RUNS SEED PLANT [SHARE...]
//   with shares: the defaults with each articulation_plan_rate_share instead
//   of the variants below.
//        beyond_reach RUNS SEED PLANT --case I
//   prints case I's scenario file (the listing's index), to rerun it with
//   `hitchpilot run`.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "hitchpilot/sweep/sweep.hpp"
#include "job_pool.hpp"

using namespace hitchpilot;
using nlohmann::json;

namespace {

struct Variant {
  const char* name;
  std::optional<bool> feed_forward;  ///< empty: the default
  double rate_share;                 ///< 0: the default
  double filter_gain;                ///< 0: the default
  bool compensate_latency = false;   ///< latency_compensation set to the case's delays
};

const std::vector<Variant> kDefaultVariants = {
    {"defaults", std::nullopt, 0.0, 0.0},
    {"plan at the full steering rate (`articulation_plan_rate_share` 1)", std::nullopt, 1.0, 0.0},
    {"no feed-forward (`articulation_plan_feed_forward` false)", false, 0.0, 0.0},
    {"no feed-forward, `measurement_filter_gain` 0.15 (the defaults before 2026-12-18)", false, 0.0, 0.15},
    {"defaults, `latency_compensation` set to the case's two delays (docs/latency.md)", std::nullopt, 0.0, 0.0, true},
};

// One drawn case: the scenario file's text, so that the reader's checks
// (the vehicle's validity, a curvature beyond what it can hold) apply as
// they would to a user's file.
struct Case {
  json file;
  bool noisy = false;
  bool backward = false;
};

Case draw(std::mt19937_64& rng, int index, const std::string& plant) {
  auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  // The kinematic-1000 sweep's vehicle ranges (docs/sweep.md).
  const double L1 = uniform(2.5, 6.0), L2 = uniform(3.0, 14.0);
  double M = uniform(-1.0, 1.2);
  if (std::abs(M) > 0.9 * L2) M *= 0.5;
  const double max_steer = uniform(0.45, 0.7), rate = uniform(0.5, 0.8);
  Case c;
  c.backward = uniform(0.0, 1.0) < 0.75;
  // A quarter circle of radius 0.8 to 1.5 trailer wheelbases between two
  // straights: from well beyond reach to about at it, for most rigs.
  const double R = L2 * uniform(0.8, 1.5), A = L2 * uniform(1.5, 3.0), B = L2 * uniform(2.0, 3.0);
  const double speed = uniform(0.5, 2.0);
  c.noisy = uniform(0.0, 1.0) < 0.6;
  json measurement;
  if (c.noisy) {
    const double delays[] = {0.0, 0.04, 0.1};
    measurement = {{"position_noise", uniform(0.0, 0.02)},
                   {"heading_noise", uniform(0.0, 0.0087)},
                   {"articulation_noise", uniform(0.0, 0.0087)},
                   {"delay", delays[std::uniform_int_distribution<int>(0, 2)(rng)]},
                   {"actuation_delay", delays[std::uniform_int_distribution<int>(0, 2)(rng)]},
                   {"seed", std::uniform_int_distribution<int>(0, (1 << 30) - 1)(rng)}};
  }
  const double half_pi = 0.5 * kPi, sgn = c.backward ? -1.0 : 1.0;
  c.file = {{"name", "beyond-reach-" + std::to_string(index)},
            {"vehicle",
             {{"tractor_wheelbase", L1},
              {"trailer_wheelbase", L2},
              {"hitch_offset", M},
              {"max_steer", max_steer},
              {"max_steer_rate", rate}}},
            {"path",
             {{{"direction", c.backward ? "backward" : "forward"},
               {"knots",
                {{0.0, 0.0, 0.0, 0.0},
                 {sgn * A, 0.0, 0.0, 0.0},
                 {sgn * (A + R), sgn * R, half_pi, 0.0},
                 {sgn * (A + R), sgn * (R + B), half_pi, 0.0}}}}}},
            {"start", {{"trailer", {0.0, 0.0, 0.0}}, {"articulation", 0.0}}},
            {"speed", speed},
            {"duration", 3.0 * (A + B + 2.0 * R) / speed + 60.0},
            {"plant", plant}};
  if (c.noisy) c.file["measurement"] = measurement;
  return c;
}

struct Outcome {
  bool reached = false, jackknifed = false;
  int corrections = 0, retries = 0;
  double rms_m = 0.0, end_distance_m = 0.0;
  std::string end_reason;
};

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: beyond_reach RUNS SEED PLANT [SHARE...]\n");
    return 2;
  }
  std::vector<Variant> variants = kDefaultVariants;
  std::vector<std::string> share_names;
  std::optional<int> print_case;
  if (argc == 6 && std::string(argv[4]) == "--case") {
    char* end = nullptr;
    const long index = std::strtol(argv[5], &end, 10);
    if (*argv[5] == '\0' || *end != '\0' || index < 0 || index >= std::atoi(argv[1])) {
      std::fprintf(stderr, "beyond_reach: --case must be an index below RUNS, got %s\n", argv[5]);
      return 2;
    }
    print_case = static_cast<int>(index);
  } else if (argc > 4) {
    variants.clear();
    for (int a = 4; a < argc; ++a) share_names.push_back(std::string("`articulation_plan_rate_share` ") + argv[a]);
    for (int a = 4; a < argc; ++a) {
      const double share = std::atof(argv[a]);
      if (!(share > 0.0 && share <= 1.0)) {
        std::fprintf(stderr, "beyond_reach: a share must be in (0, 1], got %s\n", argv[a]);
        return 2;
      }
      variants.push_back({share_names[a - 4].c_str(), std::nullopt, share, 0.0});
    }
  }
  const int runs = std::atoi(argv[1]);
  const auto seed = static_cast<std::uint64_t>(std::strtoull(argv[2], nullptr, 10));
  const std::string plant = argv[3];
  std::mt19937_64 rng(seed);
  std::vector<Case> cases;
  for (int i = 0; i < runs; ++i) cases.push_back(draw(rng, i, plant));
  if (print_case) {
    std::printf("%s\n", cases[*print_case].file.dump(2).c_str());
    return 0;
  }
  // Read once per case; empty where the reader refuses the file (a curvature
  // beyond what the vehicle can hold), which it does for every variant.
  std::vector<std::optional<Scenario>> scenarios(cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    try {
      scenarios[i] = io::parse_scenario(cases[i].file.dump(), "case " + std::to_string(i));
    } catch (const std::exception&) {
    }
  }

  std::vector<std::vector<Outcome>> out(variants.size(), std::vector<Outcome>(cases.size()));
  tools::for_each_job(cases.size() * variants.size(), [&](std::size_t job) {
    const std::size_t i = job / variants.size(), v = job % variants.size();
    if (!scenarios[i]) return;
    Scenario sc = *scenarios[i];
    const Variant& var = variants[v];
    if (var.feed_forward) sc.predictive.plan_steering_feed_forward = *var.feed_forward;
    if (var.rate_share > 0.0) sc.predictive.plan_steer_rate_share = var.rate_share;
    if (var.filter_gain > 0.0) sc.predictive.tracking.measurement_filter_gain = var.filter_gain;
    if (var.compensate_latency)
      sc.predictive.tracking.latency_compensation_s = sc.measurement.delay_s + sc.measurement.actuation_delay_s;
    const RunSummary s = run_scenario(sc).summary;
    out[v][i] = {s.reached_end, s.jackknifed, s.corrections, s.end_retries, s.lateral_error.rms, s.end_distance_m,
                 s.end_reason};
  });

  const auto refused = static_cast<std::size_t>(std::count(scenarios.begin(), scenarios.end(), std::nullopt));
  std::printf("%d turns drawn with seed %llu on the %s plant; %zu refused by the scenario reader (a curvature the "
              "rig cannot hold at all), %zu driven.\n\n",
              runs, static_cast<unsigned long long>(seed), plant.c_str(), refused, cases.size() - refused);
  std::printf("| measurements | variant | runs | reached the end | jackknifes | runs with a correction | lateral rms "
              "p50 / p90 / p99 (mm) | mean (mm) |\n|---|---|---|---|---|---|---|---|\n");
  for (const char* which : {"all", "clean", "noise and delays"}) {
    for (std::size_t v = 0; v < variants.size(); ++v) {
      std::vector<double> rms;
      int reached = 0, jackknifes = 0, corrected = 0;
      for (std::size_t i = 0; i < cases.size(); ++i) {
        if (!scenarios[i]) continue;
        const Outcome& o = out[v][i];
        if (which[0] == 'c' && cases[i].noisy) continue;
        if (which[0] == 'n' && !cases[i].noisy) continue;
        rms.push_back(1000.0 * o.rms_m);
        reached += o.reached;
        jackknifes += o.jackknifed;
        corrected += o.corrections > 0;
      }
      double mean = 0.0;
      for (double r : rms) mean += r;
      mean /= std::max<std::size_t>(rms.size(), 1);
      const std::size_t driven = rms.size();
      const Quantiles q = quantiles(std::move(rms));  // nearest rank, as the sweeps' aggregate.json
      std::printf("| %s | %s | %zu | %d | %d | %d | %.1f / %.1f / %.1f | %.1f |\n", which, variants[v].name, driven,
                  reached, jackknifes, corrected, q.p50, q.p90, q.p99, mean);
    }
  }

  // The turns behind the "reached the end" column, so each can be rerun
  // from its description.
  std::printf("\nTurns that missed the end under some variant (case: its index in the draw; each variant in the "
              "order of the table above: `end`, or why the run ended, the distance from the end point and the end "
              "retries):\n\n| case | L1 / L2 / hitch (m) | gear, speed (m/s) | delays sensing + actuation (s) |");
  for (std::size_t v = 0; v < variants.size(); ++v) std::printf(" %zu |", v + 1);
  std::printf("\n|---|---|---|---|");
  for (std::size_t v = 0; v < variants.size(); ++v) std::printf("---|");
  std::printf("\n");
  for (std::size_t i = 0; i < cases.size(); ++i) {
    if (!scenarios[i]) continue;
    bool missed = false;
    for (std::size_t v = 0; v < variants.size(); ++v) missed |= !out[v][i].reached;
    if (!missed) continue;
    const Scenario& sc = *scenarios[i];
    std::printf("| %zu | %.2f / %.2f / %.2f | %s, %.2f | %.2f + %.2f |", i, sc.vehicle.tractor_wheelbase_m,
                sc.vehicle.trailer_wheelbase_m, sc.vehicle.hitch_offset_m, cases[i].backward ? "backward" : "forward",
                sc.speed_mps, sc.measurement.delay_s, sc.measurement.actuation_delay_s);
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const Outcome& o = out[v][i];
      if (o.reached) std::printf(" end |");
      else std::printf(" %s, %.2f m, %d retries |", o.end_reason.c_str(), o.end_distance_m, o.retries);
    }
    std::printf("\n");
  }
  return 0;
}
