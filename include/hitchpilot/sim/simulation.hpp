#pragma once
// The closed loop: a controller drives a plant at a fixed control period, the
// plant integrates at its own finer step, and the control point's errors are
// measured against the path by an evaluator independent of the controller.

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hitchpilot/control/controller.hpp"
#include "hitchpilot/metrics/metrics.hpp"
#include "hitchpilot/path/path.hpp"
#include "hitchpilot/plant/plant.hpp"
#include "hitchpilot/scenario/scenario.hpp"

namespace hitchpilot {

/// One row per control step.
struct TraceRow {
  double t_s = 0.0;
  VehicleState state;           ///< Tractor rear-axle pose and articulation (measured).
  double steer_rad = 0.0;       ///< Road-wheel angle (measured).
  double speed_mps = 0.0;       ///< Signed rear-axle speed (measured).
  DrivingMode mode = DrivingMode::kStopped;
  double lateral_error_m = 0.0;
  double heading_error_rad = 0.0;
  double steer_command_rad = 0.0;
  double speed_command_mps = 0.0;
  double articulation_target_rad = 0.0;
  std::size_t segment = 0;
  Pose2 control_point;
};

/// A run reached its end when the controller finished on the last segment
/// with the control point standing within this distance of the path's end
/// point. How close it came is lateral_error.final (and the trace).
inline constexpr double kReachedEndToleranceM = 0.5;

/// What a controller that solves an optimisation at each step reports of its
/// solver over a run (the NMPC's NmpcStats counters).
struct SolverCounts {
  long solves = 0;         ///< IPOPT calls.
  long failures = 0;       ///< Solves whose result was not used (the previous plan or a hold instead).
  long not_converged = 0;  ///< Stopped at the iteration limit, feasible, used.
  long cold_starts = 0;    ///< Started from a simulated guess rather than the shifted plan.
  long iterations = 0;     ///< Sum of IPOPT iterations.
};

struct RunSummary {
  std::string scenario, controller, plant;
  bool reached_end = false;
  bool jackknifed = false;
  double sim_time_s = 0.0;
  int corrections = 0;
  /// Approaches of the end retried (TrackingParams::end_retries).
  int end_retries = 0;
  ErrorStats lateral_error, heading_error;
  Percentiles step_time_us;
  std::string end_reason;  ///< "reached_end", "duration", "jackknife", or a controller status.
  /// Distance from the control point to the path's end point (the last knot
  /// of the last segment) when the run ended, whatever the reason, in m.
  double end_distance_m = 0.0;
  /// The solver's counts, for a controller that has one (nmpc); empty otherwise.
  std::optional<SolverCounts> solver;
};

struct RunResult {
  std::vector<TraceRow> trace;
  RunSummary summary;
};

/// The parameters make_controller() gives the paper's controller and the
/// NMPC for a scenario: their own, with the scenario's tracking settings and
/// its speed as the cruise speed, and for the NMPC the scenario's control
/// period (unresolved: derived fields stay empty).
PredictiveParams predictive_params(const Scenario& sc);
NmpcParams nmpc_params(const Scenario& sc);

/// Builds the controller named in the scenario (or `controller_name` when not
/// empty). Throws std::invalid_argument for an unknown name or bad parameters.
std::unique_ptr<Controller> make_controller(const Scenario& sc, const Path& path,
                                            const std::string& controller_name = "");
/// Builds the plant named in the scenario (or `plant_name` when not empty).
std::unique_ptr<Plant> make_plant(const Scenario& sc, const std::string& plant_name = "");

/// Names accepted by make_controller / make_plant, for help texts.
std::vector<std::string> controller_names();
std::vector<std::string> plant_names();

/// Called now and then during a run with the simulated time reached and the
/// scenario's duration, for progress displays. May be empty.
using ProgressCallback = std::function<void(double sim_time_s, double duration_s)>;

/// Runs the closed loop until the end of the path, a jackknife, a safe stop
/// or the duration. Deterministic except for step_time_us. The scenario's
/// disturbances are applied to the plant in time order, each at the first
/// control step with t >= its t_s, before that step's measurement (so the
/// controller sees it at once, through any measurement delay); one with t_s
/// beyond the end of the run is never applied. Throws std::invalid_argument
/// for a control_period that is not > 0 or a duration that is not >= 0.
RunResult run_closed_loop(const Scenario& sc, const Path& path, Controller& controller, Plant& plant,
                          const ProgressCallback& progress = {});

/// Convenience: builds path, controller and plant, then runs.
RunResult run_scenario(const Scenario& sc, const std::string& controller_name = "",
                       const std::string& plant_name = "", const ProgressCallback& progress = {});

}  // namespace hitchpilot
