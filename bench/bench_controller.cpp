// One controller call on representative states, for every controller, and a
// whole scenario run. Run: scripts/bench.sh (prints the machine it ran on).

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

constexpr double kHalfPi = 0.5 * kPi;

// Forward to a cusp at (20, 0), then reversing into a 90 deg turn: the paper's
// geometry, 1 m/s, every controller with its defaults.
Scenario cusp_scenario() {
  Scenario sc;
  sc.name = "bench";
  sc.path = {{Direction::kForward, {{0, 0, 0, 0}, {20, 0, 0, 0}}},
             {Direction::kBackward, {{20, 0, 0, 0}, {8, 0, 0, 0}, {1, -7, kHalfPi, 0}, {1, -20, kHalfPi, 0}}}};
  sc.duration_s = 100.0;
  return sc;
}

Measurement at_trailer(const VehicleGeometry& g, double x, double y, double heading, double phi, double speed) {
  return {0.0, state_from_trailer(g, {x, y, heading}, phi), speed, 0.05};
}

enum class Where { kForward, kNearCusp, kReverse };

// Times controller.step() on one state. The controller is advanced to the
// wanted segment first; every iteration then sees the same measurement, so a
// warm-started solver (nmpc) is timed at its steady re-solve cost.
void BM_Call(benchmark::State& st, const std::string& controller, Where where, double latency_s) {
  Scenario sc = cusp_scenario();
  sc.predictive.tracking.latency_compensation_s = latency_s;
  const Path path(sc.path);
  auto c = make_controller(sc, path, controller);
  const VehicleGeometry& g = sc.vehicle;
  Measurement m;
  switch (where) {
    case Where::kForward: m = at_trailer(g, 5.0, 0.3, 0.05, 0.02, 1.0); break;
    case Where::kNearCusp: m = at_trailer(g, 19.5, 0.1, 0.0, 0.01, 0.2); break;
    case Where::kReverse: m = at_trailer(g, 20.0, 0.0, 0.0, 0.0, 0.0); break;
  }
  c->reset(m);
  if (where == Where::kReverse) {
    (void)c->step(m);  // standing at the cusp: moves on to the backward segment
    m = at_trailer(g, 14.0, 0.2, 0.02, 0.05, -1.0);
    m.time_s = 0.02;
  }
  for (auto _ : st) {
    Command cmd = c->step(m);
    benchmark::DoNotOptimize(cmd);
    m.time_s += 0.02;
  }
}

// A docking run of about 300 s simulated: the docking path at 0.16 m/s.
void BM_Run_Docking300s(benchmark::State& st) {
  Scenario sc;
  sc.name = "docking-slow";
  sc.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, kHalfPi, 0}, {-19, -25, kHalfPi, 0}}}};
  sc.speed_mps = 0.16;
  sc.duration_s = 400.0;
  for (auto _ : st) {
    RunResult r = run_scenario(sc);
    benchmark::DoNotOptimize(r);
    st.counters["sim_time_s"] = r.summary.sim_time_s;
    st.counters["reached_end"] = r.summary.reached_end ? 1 : 0;
  }
}

// A plant stepped through 300 s of simulated time at the 20 ms control period
// with a slow steering sweep, forward then back: the plant's own cost. The
// preset (empty: the pickup default) sets the wheel count: 6 for the
// pickup, 10 for the tridem semi-trailer (semi-trailer-dock's rig).
void BM_Plant_300s(benchmark::State& st, const std::string& plant_name, const std::string& preset) {
  Scenario sc;
  if (!preset.empty()) {
    sc.dynamic.preset = preset;
    if (preset == "semi-trailer") {
      sc.vehicle.tractor_wheelbase_m = 3.8, sc.vehicle.trailer_wheelbase_m = 10.0, sc.vehicle.hitch_offset_m = -0.5;
      sc.vehicle.max_steer_rate_radps = 0.5;
      sc.dynamic.trailer_axles = 3;
      sc.dynamic.axle_spread_m = 1.31;
    }
  }
  for (auto _ : st) {
    auto plant = make_plant(sc, plant_name);
    plant->reset({}, 0.0, 0.0);
    for (int k = 0; k < 15000; ++k) plant->advance({0.2 * std::sin(k * 0.001), k < 7500 ? 1.0 : -1.0}, 0.02);
    benchmark::DoNotOptimize(plant->state());
  }
}

void register_all() {
  for (const std::string& p : plant_names())
    benchmark::RegisterBenchmark(("Plant/" + p + "/300s").c_str(), BM_Plant_300s, p, "")->Unit(benchmark::kMillisecond);
  for (const std::string& p : {"dynamic", "mujoco"})
    benchmark::RegisterBenchmark(("Plant/" + p + "/tridem_semi_300s").c_str(), BM_Plant_300s, std::string(p),
                                 "semi-trailer")
        ->Unit(benchmark::kMillisecond);
  for (const std::string& c : controller_names()) {
    benchmark::RegisterBenchmark(("Call/" + c + "/forward").c_str(), BM_Call, c, Where::kForward, 0.0);
    benchmark::RegisterBenchmark(("Call/" + c + "/near_cusp").c_str(), BM_Call, c, Where::kNearCusp, 0.0);
    benchmark::RegisterBenchmark(("Call/" + c + "/reverse").c_str(), BM_Call, c, Where::kReverse, 0.0);
  }
  // The latency compensation's own cost: 0.2 s carried across ten 20 ms commands.
  benchmark::RegisterBenchmark("Call/lombard2026/reverse_latency_0.2s", BM_Call, "lombard2026", Where::kReverse, 0.2);
  benchmark::RegisterBenchmark("Run/docking_300s", BM_Run_Docking300s)->Unit(benchmark::kMillisecond);
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
