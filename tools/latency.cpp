// Sensing and actuation delays with and without the controller's latency
// compensation (TrackingParams::latency_compensation_s), for the paper's
// controller and its peers, on the shipped scenarios and both model plants;
// then a compensation set to the wrong latency, and delays with sensor noise.
// Prints markdown tables; scripts/latency.sh writes them to docs/latency.md.
// Usage: latency [SCENARIO_DIR]

#include <cstdint>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "job_pool.hpp"

using namespace hitchpilot;

namespace {

const std::vector<std::string> kControllers = {"lombard2026", "pure-pursuit-trailer", "stanley-trailer", "nmpc"};
// Every shipped scenario, those that reverse first.
const std::vector<std::string> kScenarios = {
    "docking",           "line-backward",      "circle-backward",      "semi-trailer-dock", "short-trailer-lane-change",
    "cusps-farm-trailer", "docking-trailer-rear", "line-forward",        "circle-forward"};

std::string cell(const RunSummary& s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "%.1f / %.1f%s%s%s", 1000.0 * s.lateral_error.rms, 1000.0 * s.lateral_error.max_abs,
                s.corrections > 0 ? (", " + std::to_string(s.corrections) + " corr.").c_str() : "",
                s.jackknifed ? ", JACKKNIFE" : "", !s.jackknifed && !s.reached_end ? ", no end" : "");
  return buf;
}

// Each job writes its own result slot.
void run_all(const std::vector<std::function<void()>>& jobs) {
  tools::for_each_job(jobs.size(), [&](std::size_t j) { jobs[j](); });
}

Scenario with(Scenario sc, const std::string& plant, double sensing_s, double actuation_s, double compensated_s) {
  sc.plant = plant;
  sc.measurement.delay_s = sensing_s;
  sc.measurement.actuation_delay_s = actuation_s;
  sc.predictive.tracking.latency_compensation_s = compensated_s;
  return sc;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : "scenarios";
  std::vector<Scenario> scenarios;
  for (const std::string& name : kScenarios) scenarios.push_back(io::load_scenario_file(dir + "/" + name + ".json"));

  struct Delay {
    double sensing_s, actuation_s;
  };
  const std::vector<Delay> delays = {{0.0, 0.0}, {0.04, 0.04}, {0.1, 0.1}, {0.2, 0.1}};
  const std::vector<std::string> plants = {"kinematic", "dynamic"};

  // [plant][delay][scenario][controller][compensated]
  std::vector<std::string> cells(plants.size() * delays.size() * scenarios.size() * kControllers.size() * 2);
  auto index = [&](std::size_t p, std::size_t d, std::size_t s, std::size_t c, std::size_t on) {
    return (((p * delays.size() + d) * scenarios.size() + s) * kControllers.size() + c) * 2 + on;
  };
  std::vector<std::function<void()>> jobs;
  for (std::size_t p = 0; p < plants.size(); ++p)
    for (std::size_t d = 0; d < delays.size(); ++d)
      for (std::size_t s = 0; s < scenarios.size(); ++s)
        for (std::size_t c = 0; c < kControllers.size(); ++c)
          for (std::size_t on = 0; on < (d == 0 ? 1u : 2u); ++on)
            jobs.push_back([&, p, d, s, c, on] {
              const Delay& dl = delays[d];
              const Scenario sc = with(scenarios[s], plants[p], dl.sensing_s, dl.actuation_s,
                                       on ? dl.sensing_s + dl.actuation_s : 0.0);
              cells[index(p, d, s, c, on)] = cell(run_scenario(sc, kControllers[c]).summary);
            });
  run_all(jobs);

  std::printf("Lateral error at the control point, rms / max in mm; corrections, a jackknife and a missed end are "
              "named. \"off\": the measurements used as they come; \"on\": `latency_compensation` set to the sum of "
              "the two delays.\n");
  for (std::size_t p = 0; p < plants.size(); ++p)
    for (std::size_t d = 0; d < delays.size(); ++d) {
      const Delay& dl = delays[d];
      if (d == 0)
        std::printf("\n### %s plant, no delay (the reference)\n\n| scenario |", plants[p].c_str());
      else
        std::printf("\n### %s plant, %.2f s sensing + %.2f s actuation delay\n\n| scenario |", plants[p].c_str(),
                    dl.sensing_s, dl.actuation_s);
      for (const std::string& c : kControllers) {
        if (d == 0) std::printf(" %s |", c.c_str());
        else std::printf(" %s off | %s on |", c.c_str(), c.c_str());
      }
      std::printf("\n|---|");
      for (std::size_t c = 0; c < kControllers.size() * (d == 0 ? 1 : 2); ++c) std::printf("---|");
      std::printf("\n");
      for (std::size_t s = 0; s < scenarios.size(); ++s) {
        std::printf("| %s |", kScenarios[s].c_str());
        for (std::size_t c = 0; c < kControllers.size(); ++c)
          for (std::size_t on = 0; on < (d == 0 ? 1u : 2u); ++on) std::printf(" %s |", cells[index(p, d, s, c, on)].c_str());
        std::printf("\n");
      }
    }

  // The latency a user states may be wrong: docking with 0.1 s + 0.1 s,
  // compensated for none of it up to twice it.
  const std::vector<double> stated = {0.0, 0.1, 0.16, 0.2, 0.24, 0.3, 0.4};
  const std::vector<std::string> wrong_controllers = {"lombard2026", "nmpc"};
  std::vector<std::string> wrong(plants.size() * wrong_controllers.size() * stated.size());
  std::vector<double> call_us(wrong.size());
  jobs.clear();
  for (std::size_t p = 0; p < plants.size(); ++p)
    for (std::size_t c = 0; c < wrong_controllers.size(); ++c)
      for (std::size_t k = 0; k < stated.size(); ++k)
        jobs.push_back([&, p, c, k] {
          const std::size_t i = (p * wrong_controllers.size() + c) * stated.size() + k;
          const RunSummary s = run_scenario(with(scenarios[0], plants[p], 0.1, 0.1, stated[k]), wrong_controllers[c]).summary;
          wrong[i] = cell(s);
          call_us[i] = s.step_time_us.median;
        });
  run_all(jobs);
  std::printf("\n### The stated latency against the true 0.2 s (docking, 0.1 s + 0.1 s)\n\n"
              "Lateral rms / max in mm, and the median time of one control step in us (from the same runs, two "
              "runs sharing the machine's two cores).\n\n| stated latency (s) |");
  for (const std::string& p : plants)
    for (const std::string& c : wrong_controllers) std::printf(" %s, %s |", c.c_str(), p.c_str());
  std::printf("\n|---|");
  for (std::size_t i = 0; i < plants.size() * wrong_controllers.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (std::size_t k = 0; k < stated.size(); ++k) {
    std::printf("| %.2f |", stated[k]);
    for (std::size_t p = 0; p < plants.size(); ++p)
      for (std::size_t c = 0; c < wrong_controllers.size(); ++c) {
        const std::size_t i = (p * wrong_controllers.size() + c) * stated.size() + k;
        std::printf(" %s (%.1f us) |", wrong[i].c_str(), call_us[i]);
      }
    std::printf("\n");
  }

  // Delays with a noisy sensor: the prediction carries the noise forward
  // with the state.
  std::vector<std::string> noisy(plants.size() * 3 * wrong_controllers.size() * 2);
  jobs.clear();
  for (std::size_t p = 0; p < plants.size(); ++p)
    for (std::uint64_t seed = 1; seed <= 3; ++seed)
      for (std::size_t c = 0; c < wrong_controllers.size(); ++c)
        for (std::size_t on = 0; on < 2; ++on)
          jobs.push_back([&, p, seed, c, on] {
            Scenario sc = with(scenarios[0], plants[p], 0.1, 0.1, on ? 0.2 : 0.0);
            sc.measurement.position_noise_m = 0.02;
            sc.measurement.heading_noise_rad = 0.0087;
            sc.measurement.articulation_noise_rad = 0.0087;
            sc.measurement.seed = seed;
            noisy[((p * 3 + (seed - 1)) * wrong_controllers.size() + c) * 2 + on] =
                cell(run_scenario(sc, wrong_controllers[c]).summary);
          });
  run_all(jobs);
  std::printf("\n### Delays and sensor noise (docking, 0.1 s + 0.1 s; noise 2 cm, 0.5 deg, 0.5 deg)\n\n"
              "| plant, seed |");
  for (const std::string& c : wrong_controllers) std::printf(" %s off | %s on |", c.c_str(), c.c_str());
  std::printf("\n|---|---|---|---|---|\n");
  for (std::size_t p = 0; p < plants.size(); ++p)
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
      std::printf("| %s, %llu |", plants[p].c_str(), static_cast<unsigned long long>(seed));
      for (std::size_t c = 0; c < wrong_controllers.size(); ++c)
        for (std::size_t on = 0; on < 2; ++on)
          std::printf(" %s |", noisy[((p * 3 + (seed - 1)) * wrong_controllers.size() + c) * 2 + on].c_str());
      std::printf("\n");
    }
  return 0;
}
