// Prints docs/controller.md's figures on what lombard2026's construction and
// reset() cost ("What building and resetting cost"): the beyond-reach plans
// made when the controller is built, and the join from the measured start
// that reset() plans, on the starts of a sweep spec as drawn and moved
// farther off. Run: scripts/reset_cost.sh.

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <string>
#include <vector>

#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/io/sweep_io.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "hitchpilot/sweep/sweep.hpp"

using namespace hitchpilot;

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct MsQuantiles {
  double min = 0, median = 0, p99 = 0, max = 0;
};

MsQuantiles spread(std::vector<double> v) {
  if (v.empty()) return {};
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))]; };
  return {v.front(), at(0.5), at(0.99), v.back()};
}

constexpr std::array kOutcomes = {StartPlanOutcome::kPlanned,       StartPlanOutcome::kOnProfile,
                                  StartPlanOutcome::kOutsideModel,  StartPlanOutcome::kBehindSegment,
                                  StartPlanOutcome::kLost,          StartPlanOutcome::kNothingToPlan,
                                  StartPlanOutcome::kSolverFailed};

struct Row {
  std::array<int, kOutcomes.size()> count{};
  int other = 0;  // kNotReset, kDisabled, kNotFinite: none expected from a sweep's files
  std::vector<double> build_ms, reset_ms;
  std::vector<double> iterations;        // of the converged joins
  int beyond_reach_builds = 0;          // builds that tried a beyond-reach plan
  std::vector<double> failed_ms;         // solves that failed, and their iterations
  std::vector<int> failed_iterations;
};

// The controller built on `path` (sc's) and reset on sc's start, with the
// wall clock of each.
struct BuiltAndReset {
  std::unique_ptr<PredictiveTrailerController> controller;
  double build_ms = 0, reset_ms = 0;
};

BuiltAndReset build_and_reset(const Scenario& sc, const Path& path) {
  BuiltAndReset out;
  const auto t0 = Clock::now();
  out.controller = std::make_unique<PredictiveTrailerController>(sc.vehicle, path, predictive_params(sc));
  out.build_ms = ms_since(t0);
  Measurement start;
  start.state = initial_state(sc);
  start.steer_rad = sc.start.steer_rad;
  const auto t1 = Clock::now();
  out.controller->reset(start, sc.start.segment);
  out.reset_ms = ms_since(t1);
  return out;
}

// Builds and resets the controller on sample i's start, moved `across_m`
// to the left of its heading and turned by `turn_rad`.
void measure(const SweepSpec& spec, std::size_t i, double across_m, double turn_rad, Row& row) {
  Scenario sc = make_sample(spec, i).scenario;
  Pose2& p = sc.start.pose;
  p.x_m -= across_m * std::sin(p.heading_rad);
  p.y_m += across_m * std::cos(p.heading_rad);
  p.heading_rad += turn_rad;
  const Path path(sc.path);
  const BuiltAndReset run = build_and_reset(sc, path);
  const PredictiveTrailerController& c = *run.controller;
  row.build_ms.push_back(run.build_ms);
  row.reset_ms.push_back(run.reset_ms);
  bool beyond_reach = false;
  for (std::size_t s = 0; s < path.segment_count(); ++s)
    beyond_reach = beyond_reach || (c.anticipation(s) && c.anticipation(s)->plan_summary().attempted);
  if (beyond_reach) ++row.beyond_reach_builds;
  const StartPlanReport& r = c.start_plan_report();
  const auto k = std::find(kOutcomes.begin(), kOutcomes.end(), r.outcome);
  if (k == kOutcomes.end()) ++row.other;
  else ++row.count[static_cast<std::size_t>(k - kOutcomes.begin())];
  if (r.outcome == StartPlanOutcome::kPlanned) row.iterations.push_back(r.iterations);
  if (r.outcome == StartPlanOutcome::kSolverFailed) {
    row.failed_ms.push_back(r.solve_time_ms);
    row.failed_iterations.push_back(r.iterations);
  }
}

void print_row(const std::string& label, std::size_t samples, const Row& r) {
  const MsQuantiles t = spread(r.reset_ms), it = spread(r.iterations);
  std::printf("| %s | %zu |", label.c_str(), samples);
  for (int n : r.count) std::printf(" %d |", n);
  if (r.iterations.empty()) std::printf(" - |");
  else std::printf(" %.0f / %.0f / %.0f |", it.min, it.median, it.max);
  std::printf(" %.0f / %.0f / %.0f |\n", t.median, t.p99, t.max);
  if (r.other > 0) std::printf("(%d resets not reset, with the join disabled or a non-finite start)\n", r.other);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: reset_cost SWEEP_SPEC.json SAMPLES_PER_MOVED_START [SCENARIO.json...]\n");
    return 2;
  }
  try {
    const io::SweepInput in = io::load_sweep_spec(argv[1]);
    const SweepSpec& spec = in.spec;
    const std::size_t moved = std::stoul(argv[2]);
    const std::size_t all = static_cast<std::size_t>(spec.runs);
    if (moved == 0 || moved > all) throw std::invalid_argument("SAMPLES_PER_MOVED_START must be in [1, runs]");

    std::printf("lombard2026 at its defaults, reset() on each sample's start (`%s`, seed %llu); "
                "outcomes as `PredictiveTrailerController::start_plan_report()` gives them; "
                "IPOPT iterations of the converged joins; reset() wall clock in ms.\n\n",
                spec.name.c_str(), static_cast<unsigned long long>(spec.seed));
    std::printf("| start | samples | planned | on profile | outside model | behind | lost | nothing to plan "
                "| solver failed | iterations min / median / max | reset() median / p99 / max |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    Row drawn;
    for (std::size_t i = 0; i < all; ++i) measure(spec, i, 0.0, 0.0, drawn);
    print_row("as drawn", all, drawn);
    std::vector<std::string> failures;
    for (const double across_m : {3.0, 6.0, 9.5})
      for (const double turn_rad : {0.0, 0.6, 1.0}) {
        Row r;
        for (std::size_t i = 0; i < moved; ++i) measure(spec, i, across_m, turn_rad, r);
        char label[64];
        std::snprintf(label, sizeof label, "+%.1f m, %+.1f rad", across_m, turn_rad);
        print_row(label, moved, r);
        for (std::size_t k = 0; k < r.failed_ms.size(); ++k) {
          char f[96];
          std::snprintf(f, sizeof f, "%s: %d iterations, %.0f ms", label, r.failed_iterations[k], r.failed_ms[k]);
          failures.push_back(f);
        }
      }
    std::printf("\nSolves that failed:%s", failures.empty() ? " none" : "");
    for (std::size_t k = 0; k < failures.size(); ++k)
      std::printf("%s %s", k ? ";" : "", failures[k].c_str());
    std::printf(".\n");
    const MsQuantiles b = spread(drawn.build_ms);
    std::printf("\nBuilding the controller, on the %zu samples: median %.1f ms, p99 %.1f ms, max %.1f ms; "
                "%d of their paths have a segment beyond reach (planned when built).\n",
                all, b.median, b.p99, b.max, drawn.beyond_reach_builds);
    if (argc > 3) {
      std::printf("\nThe scenario files, built and reset once each:\n\n"
                  "| scenario | build | plans beyond reach (iterations) | reset() | start plan (iterations) |\n"
                  "|---|---|---|---|---|\n");
      for (int a = 3; a < argc; ++a) {
        const Scenario sc = io::load_scenario_file(argv[a]);
        const Path path(sc.path);
        const BuiltAndReset run = build_and_reset(sc, path);
        const PredictiveTrailerController& c = *run.controller;
        std::string plans;
        for (std::size_t s = 0; s < path.segment_count(); ++s)
          if (const AnticipatedCurvature* p = c.anticipation(s); p && p->plan_summary().attempted)
            plans += (plans.empty() ? "" : ", ") + std::string("path[") + std::to_string(s) + "] (" +
                     std::to_string(p->plan_summary().iterations) + (p->planned() ? "" : ", failed") + ")";
        const StartPlanReport& r = c.start_plan_report();
        std::string outcome(to_string(r.outcome));
        if (r.iterations > 0) outcome += " (" + std::to_string(r.iterations) + ")";
        std::printf("| %s | %.0f ms | %s | %.0f ms | %s |\n", sc.name.c_str(), run.build_ms,
                    plans.empty() ? "none" : plans.c_str(), run.reset_ms, outcome.c_str());
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
