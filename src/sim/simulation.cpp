#include "hitchpilot/sim/simulation.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "hitchpilot/control/baselines.hpp"
#include "hitchpilot/control/nmpc_controller.hpp"
#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/path/path_progress.hpp"
#include "hitchpilot/plant/dynamic_plant.hpp"
#include "hitchpilot/plant/mujoco_plant.hpp"
#include "hitchpilot/sim/measurement.hpp"

namespace hitchpilot {

std::vector<std::string> controller_names() {
  return {"lombard2026", "pure-pursuit", "stanley", "pure-pursuit-trailer", "stanley-trailer", "nmpc"};
}
std::vector<std::string> plant_names() { return {"kinematic", "dynamic", "mujoco"}; }

PredictiveParams predictive_params(const Scenario& sc) {
  PredictiveParams p = sc.predictive;
  p.tracking.speed.cruise_mps = sc.speed_mps;
  return p;
}

NmpcParams nmpc_params(const Scenario& sc) {
  NmpcParams p = sc.nmpc;
  p.tracking = predictive_params(sc).tracking;
  // The period the run steps at, for the first solve (later ones measure it).
  p.control_period_s = sc.control_period_s;
  return p;
}

std::unique_ptr<Controller> make_controller(const Scenario& sc, const Path& path, const std::string& name) {
  const std::string n = name.empty() ? sc.controller : name;
  if (n == "lombard2026") return std::make_unique<PredictiveTrailerController>(sc.vehicle, path, predictive_params(sc));
  BaselineParams b = sc.baseline;
  b.tracking = predictive_params(sc).tracking;
  if (auto c = make_baseline_controller(n, sc.vehicle, path, b)) return c;
  if (n == "nmpc") return make_nmpc_controller(sc.vehicle, path, nmpc_params(sc));
  throw std::invalid_argument("controller: unknown controller \"" + n + "\"");
}

std::unique_ptr<Plant> make_plant(const Scenario& sc, const std::string& name) {
  const std::string n = name.empty() ? sc.plant : name;
  if (n == "kinematic") return std::make_unique<KinematicPlant>(sc.vehicle, sc.kinematic);
  if (n == "dynamic") return std::make_unique<DynamicPlant>(sc.vehicle, sc.dynamic);
  if (n == "mujoco") {
    // MuJoCo's own timestep: the dynamic plant's 1 ms default is refined
    // more than its contacts need; 2 ms unless the scenario sets plant.step.
    DynamicPlantSettings s = sc.dynamic;
    if (s.step_s == DynamicPlantSettings{}.step_s) s.step_s = 0.002;
    return std::make_unique<MujocoPlant>(sc.vehicle, s);
  }
  throw std::invalid_argument("plant: unknown plant \"" + n + "\"");
}

RunResult run_closed_loop(const Scenario& sc, const Path& path, Controller& controller, Plant& plant,
                          const ProgressCallback& progress) {
  RunResult out;
  RunSummary& sum = out.summary;
  sum.scenario = sc.name;
  sum.controller = std::string(controller.name());
  sum.plant = std::string(plant.name());

  const double offset = sc.predictive.tracking.control_offset_m;
  const double period = sc.control_period_s;
  // The scenario reader refuses these; a Scenario filled in code is checked here.
  if (!(period > 0.0) || !std::isfinite(period)) throw std::invalid_argument("control_period: must be > 0");
  if (!(sc.duration_s >= 0.0) || !std::isfinite(sc.duration_s)) throw std::invalid_argument("duration: must be >= 0");
  if (sc.start.segment >= path.segment_count())
    throw std::invalid_argument("start.segment: " + std::to_string(sc.start.segment) +
                                " is past the path's last segment (" + std::to_string(path.segment_count() - 1) + ")");
  plant.reset(initial_state(sc), sc.start.steer_rad, 0.0);

  auto truth = [&](double t) {
    return Measurement{t, plant.state(), plant.speed_mps(), plant.steer_rad()};
  };
  // Imperfections (docs/plants.md) only when the scenario asks for them; the
  // controller then sees the channel's output while grading uses the truth.
  const bool imperfect = sc.measurement.active();
  MeasurementChannel channel(sc.measurement, period);
  ActuationDelay actuation(sc.measurement.actuation_delay_s, period, {sc.start.steer_rad, 0.0});
  auto measure = [&](double t) { return imperfect ? channel.observe(truth(t)) : truth(t); };
  // The evaluator follows the segment the controller reports, with its own
  // projection, so a controller cannot grade itself.
  PathProgress eval(path);
  {
    const Pose2 cp = trailer_point_pose(sc.vehicle, plant.state(), offset);
    eval.reset(cp.position(), cp.heading_rad, sc.start.segment);
  }
  controller.reset(truth(0.0), sc.start.segment);

  const auto steps = static_cast<long>(std::floor(sc.duration_s / period + 1e-9));
  out.trace.reserve(static_cast<std::size_t>(steps) + 1);
  std::vector<double> step_us;
  step_us.reserve(static_cast<std::size_t>(steps) + 1);
  std::vector<double> ts, lat, head;
  ts.reserve(out.trace.capacity()), lat.reserve(out.trace.capacity()), head.reserve(out.trace.capacity());

  // Stable: two disturbances at one instant apply in the scenario's order.
  std::vector<Disturbance> disturbances = sc.disturbances;
  std::stable_sort(disturbances.begin(), disturbances.end(),
                   [](const Disturbance& a, const Disturbance& b) { return a.t_s < b.t_s; });
  std::size_t next_disturbance = 0;

  const double max_art = sc.vehicle.max_articulation();
  DrivingMode previous_mode = DrivingMode::kStopped;
  sum.end_reason = "duration";
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * period;
    for (; next_disturbance < disturbances.size() && disturbances[next_disturbance].t_s <= t; ++next_disturbance)
      plant.disturb(disturbances[next_disturbance].lateral_push_m, disturbances[next_disturbance].heading_kick_rad);
    const Measurement m = measure(t);
    const Measurement true_m = imperfect ? truth(t) : m;
    const auto t0 = std::chrono::steady_clock::now();
    const Command cmd = controller.step(m);
    const auto t1 = std::chrono::steady_clock::now();
    step_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());

    while (eval.segment_index() < cmd.segment) {
      const Pose2 cp = trailer_point_pose(sc.vehicle, true_m.state, offset);
      eval.advance(cp.position(), cp.heading_rad);
    }
    const Pose2 cp = trailer_point_pose(sc.vehicle, true_m.state, offset);
    const Projection& pr = eval.update(cp.position(), cp.heading_rad);

    TraceRow row;
    row.t_s = t;
    row.state = true_m.state;
    row.steer_rad = true_m.steer_rad;
    row.speed_mps = true_m.speed_mps;
    row.mode = cmd.mode;
    row.lateral_error_m = pr.lateral_error_m;
    row.heading_error_rad = pr.heading_error_rad;
    row.steer_command_rad = cmd.steer_rad;
    row.speed_command_mps = cmd.speed_mps;
    row.articulation_target_rad = cmd.articulation_target_rad;
    row.segment = cmd.segment;
    row.control_point = cp;
    out.trace.push_back(row);
    ts.push_back(t), lat.push_back(pr.lateral_error_m), head.push_back(pr.heading_error_rad);

    if (cmd.mode == DrivingMode::kCorrection && previous_mode != DrivingMode::kCorrection) ++sum.corrections;
    previous_mode = cmd.mode == DrivingMode::kStopped && previous_mode == DrivingMode::kCorrection
                        ? previous_mode
                        : cmd.mode;
    sum.sim_time_s = t;
    sum.end_retries = cmd.end_retries;

    if (std::abs(true_m.state.articulation_rad) > max_art) {
      sum.jackknifed = true;
      sum.end_reason = "jackknife";
      break;
    }
    if (cmd.status == ControlStatus::kFinished) {
      // Judged by the evaluator, not the controller: the control point must
      // stand near the end point itself, not anywhere abeam of it or past it.
      const Knot& end = sc.path.back().knots.back();
      const double miss = norm(cp.position() - Vec2{end.x_m, end.y_m});
      sum.reached_end = eval.on_last_segment() && miss <= kReachedEndToleranceM;
      sum.end_reason = sum.reached_end ? "reached_end" : "finished_off_end";
      break;
    }
    if (cmd.status != ControlStatus::kOk) {
      sum.end_reason = to_string(cmd.status);
      break;
    }
    if (k == steps) break;
    if (progress && k % 500 == 0) progress(t, sc.duration_s);
    const PlantCommand pc{cmd.steer_rad, cmd.speed_mps};
    plant.advance(imperfect ? actuation.push(pc) : pc, period);
  }
  if (!out.trace.empty()) {
    const Knot& end = sc.path.back().knots.back();
    sum.end_distance_m = norm(out.trace.back().control_point.position() - Vec2{end.x_m, end.y_m});
  }
  sum.lateral_error = error_stats(ts, lat);
  sum.heading_error = error_stats(ts, head);
  sum.step_time_us = percentiles(std::move(step_us));
  if (const auto* nmpc = dynamic_cast<const NmpcController*>(&controller)) {
    const NmpcStats& st = nmpc->stats();
    sum.solver = SolverCounts{st.solves, st.failures, st.not_converged, st.cold_starts, st.iterations};
  }
  return out;
}

RunResult run_scenario(const Scenario& sc, const std::string& controller_name, const std::string& plant_name,
                       const ProgressCallback& progress) {
  const Path path(sc.path);
  auto controller = make_controller(sc, path, controller_name);
  auto plant = make_plant(sc, plant_name);
  return run_closed_loop(sc, path, *controller, *plant, progress);
}

}  // namespace hitchpilot
