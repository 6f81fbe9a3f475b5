// The horizon sweep of algorithm.md section 3, redone on this implementation:
// for each case and each horizon (N x dt_p, in seconds at the case's speed)
// the closed loop runs on the kinematic plant and the result is classified.
// Prints a Markdown table on stdout. Run: scripts/horizon_sweep.sh

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

constexpr double kHalfPi = 0.5 * kPi;

struct Case {
  std::string label;
  Scenario scenario;
};

Scenario reverse_line() {
  Scenario s;
  s.name = "reverse line, L2 6.3, 1 m/s, 0.3 m offset";
  s.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-120, 0, 0, 0}}}};
  s.start.pose = {0.0, 0.3, 0.0};
  s.duration_s = 130.0;
  return s;
}

Scenario forward_curves() {
  Scenario s;
  s.name = "forward S-curves, L2 6.3, 3 m/s";
  s.speed_mps = 3.0;
  s.path = {{Direction::kForward,
             {{0, 0, 0, 0}, {30, 0, 0, 0}, {55, 12, 0.9, 0.0}, {80, 20, 0, -0.04}, {105, 12, -0.9, 0}, {130, 0, 0, 0},
              {200, 0, 0, 0}}}};
  s.start.pose = {0.0, 0.0, 0.0};
  s.duration_s = 90.0;
  return s;
}

Scenario short_trailer_reverse() {
  Scenario s;
  s.name = "reverse lane change, L2 2.4, M 1.2, 1 m/s";
  s.vehicle = {2.6, 2.4, 1.2, 0.6, 0.7, {}};
  s.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-10, 0, 0, 0}, {-20, -4, 0, 0}, {-60, -4, 0, 0}}}};
  s.start.pose = {0.0, 0.3, 0.0};
  s.duration_s = 90.0;
  return s;
}

Scenario docking() {
  Scenario s;
  s.name = "docking (scenarios/docking.json path)";
  s.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, kHalfPi, 0}, {-19, -25, kHalfPi, 0}}}};
  s.duration_s = 150.0;
  return s;
}

std::string verdict(const RunSummary& s, bool final_pose) {
  char buf[160];
  if (s.jackknifed) return "jackknife";
  const double e = final_pose ? s.lateral_error.final_abs : s.lateral_error.steady_state;
  // A run that stopped more than kReachedEndToleranceM from the end still
  // shows its error: that is the finding.
  const char* where = s.reached_end ? "" : (s.end_reason == "finished_off_end" ? "stopped off the end, " : "no end, ");
  std::snprintf(buf, sizeof buf, "%s%s %.1f mm, %d corr.", where, final_pose ? "final" : "steady", 1000.0 * e,
                s.corrections);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  const bool terminal = argc > 1 && std::string(argv[1]) == "terminal";  // else the paper's mean
  const std::vector<double> horizons_s = {0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0};
  const std::vector<std::pair<Scenario, bool>> cases = {
      {reverse_line(), false}, {forward_curves(), false}, {short_trailer_reverse(), true}, {docking(), true}};

  std::printf("| case | default horizon |");
  for (double h : horizons_s) std::printf(" %.2g s |", h);
  std::printf("\n|---|---|");
  for (std::size_t i = 0; i < horizons_s.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const auto& [base, final_pose] : cases) {
    PredictiveParams defaults;
    defaults.tracking.speed.cruise_mps = base.speed_mps;
    const PredictiveParams resolved = defaults.resolved(base.vehicle);
    std::printf("| %s | %.2f s |", base.name.c_str(), *resolved.horizon_m / base.speed_mps);
    for (double h : horizons_s) {
      Scenario sc = base;
      sc.predictive.horizon_m = h * sc.speed_mps;
      sc.predictive.averaging = terminal ? Averaging::kTerminalArticulation : Averaging::kMean;
      const RunResult r = run_scenario(sc);
      std::printf(" %s |", verdict(r.summary, final_pose).c_str());
    }
    std::printf("\n");
  }
  // The same sweep, with the horizon step count changed and the horizon at the default.
  std::printf("\n| case | N = 1 | N = 3 | N = 5 | N = 10 | N = 20 | N = 40 |\n|---|---|---|---|---|---|---|\n");
  for (const auto& [base, final_pose] : cases) {
    std::printf("| %s |", base.name.c_str());
    for (int n : {1, 3, 5, 10, 20, 40}) {
      Scenario sc = base;
      sc.predictive.horizon_steps = n;
      sc.predictive.averaging = terminal ? Averaging::kTerminalArticulation : Averaging::kMean;
      std::printf(" %s |", verdict(run_scenario(sc).summary, final_pose).c_str());
    }
    std::printf("\n");
  }
  return 0;
}
