// Running a sweep on worker threads (docs/sweep.md, "Running").

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>

#include "hitchpilot/sweep/sweep.hpp"

namespace hitchpilot {

bool sweep_success(const RunSummary& s) {
  return s.reached_end && !s.jackknifed && s.end_distance_m <= kSweepSuccessDistanceM;
}

std::string failure_reason(const SweepRow& row) {
  if (row.success) return "ok";
  if (row.jackknifed) return "jackknife";
  if (!row.reached_end) return row.end_reason;
  return "end_distance";
}

SweepRow make_row(const SweepSample& sample, const std::string& controller, const std::string& plant,
                  const RunSummary& summary) {
  const Scenario& sc = sample.scenario;
  SweepRow r;
  r.index = sample.index;
  r.controller = controller;
  r.plant = plant;
  r.source = sample.source;
  r.segments = sample.segments;
  r.cusps = sample.cusps;
  r.path_length_m = sample.path_length_m;
  r.tractor_wheelbase_m = sc.vehicle.tractor_wheelbase_m;
  r.trailer_wheelbase_m = sc.vehicle.trailer_wheelbase_m;
  r.hitch_offset_m = sc.vehicle.hitch_offset_m;
  r.max_steer_rad = sc.vehicle.max_steer_rad;
  r.max_steer_rate_radps = sc.vehicle.max_steer_rate_radps;
  r.lateral_offset_m = sample.lateral_offset_m;
  r.heading_offset_rad = sample.heading_offset_rad;
  r.articulation_rad = sc.start.articulation_rad;
  r.speed_mps = sc.speed_mps;
  r.position_noise_m = sc.measurement.position_noise_m;
  r.heading_noise_rad = sc.measurement.heading_noise_rad;
  r.articulation_noise_rad = sc.measurement.articulation_noise_rad;
  r.delay_s = sc.measurement.delay_s;
  r.actuation_delay_s = sc.measurement.actuation_delay_s;
  r.disturbance_t_s = sample.disturbance_t_s;
  r.push_m = sample.push_m;
  r.kick_rad = sample.kick_rad;
  r.duration_s = sc.duration_s;

  r.success = sweep_success(summary);
  r.reached_end = summary.reached_end;
  r.jackknifed = summary.jackknifed;
  r.end_reason = summary.end_reason;
  r.corrections = summary.corrections;
  r.end_retries = summary.end_retries;
  r.sim_time_s = summary.sim_time_s;
  r.end_distance_m = summary.end_distance_m;
  r.lateral_error = summary.lateral_error;
  r.heading_error = summary.heading_error;
  return r;
}

std::vector<std::size_t> shard_indices(std::size_t runs, std::size_t k, std::size_t n) {
  std::vector<std::size_t> out;
  if (n == 0 || k < 1 || k > n) return out;
  for (std::size_t i = k - 1; i < runs; i += n) out.push_back(i);
  return out;
}

unsigned sweep_threads(unsigned jobs, std::size_t runs) {
  const std::size_t wanted = jobs == 0 ? 1 : jobs;
  return static_cast<unsigned>(std::max<std::size_t>(1, std::min(wanted, runs)));
}

std::vector<SweepRow> run_sweep(const SweepSpec& spec, const std::vector<std::size_t>& indices, unsigned jobs,
                                const SweepProgress& progress) {
  const std::size_t per_sample = spec.runs_per_sample();
  const std::size_t total = indices.size() * per_sample;
  std::vector<SweepRow> rows(total);
  // Runs, not samples, are the unit of work: a sample's controllers differ
  // a lot in cost (a jackknife ends early), so finer units balance better.
  std::atomic<std::size_t> next{0};
  std::mutex progress_mutex;
  std::size_t done = 0;
  // Every IPOPT call of the library holds one lock (hitchpilot/core/ipopt_lock.hpp);
  // nmpc runs, which are IPOPT calls all through, take turns as whole runs so
  // that their solve times are not spread by waits, while the other
  // controllers keep every thread busy.
  static std::mutex nmpc_mutex;

  auto work = [&] {
    for (std::size_t u = next.fetch_add(1); u < total; u = next.fetch_add(1)) {
      const std::size_t index = indices[u / per_sample];
      const std::string& controller = spec.controllers[(u / spec.plants.size()) % spec.controllers.size()];
      const std::string& plant = spec.plants[u % spec.plants.size()];
      SweepRow row;
      try {
        SweepSample sample = make_sample(spec, index);
        RunSummary summary;
        try {
          sample.scenario.controller = controller;
          sample.scenario.plant = plant;
          std::unique_lock<std::mutex> lock(nmpc_mutex, std::defer_lock);
          if (controller == "nmpc") lock.lock();
          summary = run_scenario(sample.scenario).summary;
        } catch (const std::exception&) {
          // A sampled geometry the controller or plant refuses: a result of
          // the sweep (counted under its own end_reason), not a crash of it.
          summary = RunSummary{};
          summary.end_reason = "setup-error";
        }
        row = make_row(sample, controller, plant, summary);
      } catch (...) {
        row = SweepRow{};
        row.index = index;
        row.controller = controller;
        row.plant = plant;
        row.end_reason = "setup-error";
      }
      rows[u] = std::move(row);
      if (progress) {
        const std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, total);
      }
    }
  };
  const unsigned threads = sweep_threads(jobs, total);
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  return rows;
}

}  // namespace hitchpilot
