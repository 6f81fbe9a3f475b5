// One controller call on representative states, and whole scenario runs.
// Run: scripts/bench.sh (prints the machine it ran on).

#include <benchmark/benchmark.h>

#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

constexpr double kHalfPi = 0.5 * kPi;

// Forward out, a cusp at (20, 0), then backward into a turn.
Path cusp_path() {
  return Path({{Direction::kForward, {{0, 0, 0, 0}, {20, 0, 0, 0}}},
               {Direction::kBackward, {{20, 0, 0, 0}, {8, 0, 0, 0}, {1, -7, kHalfPi, 0}, {1, -20, kHalfPi, 0}}}});
}

// state: tractor pose from a trailer pose a little off the path.
void controller_call(benchmark::State& st, const char* minimiser, Measurement m, bool advance_to_reverse) {
  const VehicleGeometry g;
  const Path path = cusp_path();
  PredictiveParams p;
  p.minimiser = minimiser;
  PredictiveTrailerController c(g, path, p);
  c.reset(m);
  if (advance_to_reverse) {
    // Stand at the cusp so the next call moves on to the backward segment.
    (void)c.step(m);
  }
  for (auto _ : st) {
    Command cmd = c.step(m);
    benchmark::DoNotOptimize(cmd);
  }
}

Measurement at_trailer(double x, double y, double heading, double phi, double speed) {
  const VehicleGeometry g;
  return {0.0, state_from_trailer(g, {x, y, heading}, phi), speed, 0.05};
}

void BM_Call_Forward(benchmark::State& st) { controller_call(st, "closed-form", at_trailer(5, 0.3, 0.05, 0.02, 1.0), false); }
void BM_Call_NearCusp(benchmark::State& st) { controller_call(st, "closed-form", at_trailer(19.5, 0.1, 0.0, 0.01, 0.2), false); }
void BM_Call_Reverse(benchmark::State& st) { controller_call(st, "closed-form", at_trailer(20.0, 0.0, 0.0, 0.0, 0.0), true); }
void BM_Call_Reverse_CandidateSearch(benchmark::State& st) {
  controller_call(st, "candidate-search", at_trailer(20.0, 0.0, 0.0, 0.0, 0.0), true);
}

void BM_Run_Docking(benchmark::State& st) {
  Scenario sc;
  sc.name = "docking";
  sc.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, kHalfPi, 0}, {-19, -25, kHalfPi, 0}}}};
  sc.duration_s = 300.0;
  for (auto _ : st) {
    RunResult r = run_scenario(sc);
    benchmark::DoNotOptimize(r);
    st.counters["sim_time_s"] = r.summary.sim_time_s;
  }
}

}  // namespace

BENCHMARK(BM_Call_Forward);
BENCHMARK(BM_Call_NearCusp);
BENCHMARK(BM_Call_Reverse);
BENCHMARK(BM_Call_Reverse_CandidateSearch);
BENCHMARK(BM_Run_Docking)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
