// `hitchpilot params`: the controller parameters a scenario runs with, after
// every default has been derived from its geometry and speed.

#include <cstdio>
#include <memory>

#include "cli_common.hpp"
#include "hitchpilot/control/nmpc_controller.hpp"
#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"

namespace hitchpilot::cli {

namespace {

const char* to_string(Averaging a) { return a == Averaging::kMean ? "mean" : "terminal-articulation"; }
const char* to_string(CorrectionTrigger t) { return t == CorrectionTrigger::kShrink ? "shrink" : "absolute"; }

// One line per articulation plan: its own deviation, steering rate and solve.
void print_plan(const char* kind, std::size_t segment, const char* why, const AnticipatedCurvature& a,
                double speed_mps) {
  const auto& plan = a.plan_summary();
  std::printf("  %s, path[%zu] %s: planned offset rms %.1f mm, max %.1f mm; "
              "steering up to %.3f rad/s at cruise (%d IPOPT iterations, %.0f ms)\n",
              kind, segment, why, 1000.0 * plan.offset_rms_m, 1000.0 * plan.offset_max_m,
              plan.max_steer_change_per_m * speed_mps, plan.iterations, plan.solve_time_ms);
}

void print_nmpc(const Scenario& sc) {
  const NmpcParams r = nmpc_params(sc).resolved(sc.vehicle);
  const NmpcWeights& w = r.weights;
  const NmpcSolverOptions& o = r.solver;
  std::printf("  nmpc (peer)\n");
  std::printf("    horizon                             %.3f s = %d intervals of %.3f s, %d RK4 substeps each\n",
              *r.horizon_s, r.horizon_steps, r.step_s(), r.substeps);
  std::printf("    max_articulation                    %.3f rad (at the nodes)\n", *r.max_articulation_rad);
  std::printf("    weights lateral / heading           %g /m^2 s, %g /rad^2 s\n", w.lateral, w.heading);
  std::printf("    weights steer_rate                  %g /(rad/s)^2 s\n", w.steer_rate);
  std::printf("    weights terminal lat / head / art   %g /m^2, %g /rad^2, %g /rad^2\n", w.terminal_lateral,
              w.terminal_heading, w.terminal_articulation);
  std::printf("    weights articulation_excess         %g /rad^2 s (beyond max_articulation)\n", w.articulation_excess);
  std::printf("    solver                              max_iter %d, tol %g, acceptable_tol %g, %s Hessian, %s\n",
              o.max_iter, o.tolerance, o.acceptable_tolerance, o.exact_hessian ? "exact" : "quasi-Newton",
              o.warm_start ? "warm start" : "cold start");
  std::printf("    references                          %s errors, %s, %s speed\n",
              r.curvature_corrected_errors ? "curvature-corrected" : "tangent-line",
              r.steady_state_references ? "steady-state references" : "tractor-speed references",
              r.predict_speed_profile ? "profiled" : "constant");
}

int params_command(const std::vector<std::string>& files, bool nmpc) {
  for (const std::string& f : files) {
    hitchpilot::Scenario sc;
    try {
      sc = hitchpilot::io::load_scenario_file(f);
    } catch (const hitchpilot::io::ScenarioError& e) {
      print_error(e.what());
      return kExitInvalidInput;
    }
    const PredictiveParams p = predictive_params(sc);
    const PredictiveParams r = p.resolved(sc.vehicle);
    const VehicleGeometry& g = sc.vehicle;
    std::printf("%s (%s): L1 %.2f m, L2 %.2f m, M %+.2f m, max steer %.3f rad, %.3f rad/s, speed %.2f m/s\n",
                f.c_str(), hitchpilot::io::printable_text(sc.name).c_str(), g.tractor_wheelbase_m, g.trailer_wheelbase_m, g.hitch_offset_m,
                g.max_steer_rad, g.max_steer_rate_radps, sc.speed_mps);
    std::printf("  safe articulation (jackknife beyond)  %.3f rad\n", g.max_articulation());
    std::printf("  lateral_law                           %s\n", r.lateral_law.c_str());
    std::printf("  law_distance                          %.3f m\n", *r.law_distance_m);
    std::printf("  approach_angle                        %.3f rad\n", r.approach_angle_rad);
    std::printf("  max_desired_articulation              %.3f rad\n", *r.max_desired_articulation_rad);
    std::printf("  horizon                               %.3f m = %d steps of %.3f s at cruise\n", *r.horizon_m,
                r.horizon_steps, *r.horizon_m / (r.horizon_steps * sc.speed_mps));
    std::printf("  minimiser, averaging                  %s, %s%s\n", r.minimiser.c_str(),
                r.averaging ? to_string(*r.averaging) : "by gear (mean forward, terminal-articulation reversing)",
                r.rate_limited_prediction ? ", rate-limited prediction" : "");
    std::printf("  correction_enter / exit (T_u / T_l)   %.3f / %.3f rad (%s)\n", *r.correction_enter_rad,
                *r.correction_exit_rad, to_string(r.correction_trigger));
    std::printf("  control point                         %+.3f m from the trailer axle\n",
                r.tracking.control_offset_m);
    std::printf("  articulation_plan_max_iterations      %d\n", r.plan_max_iterations);
    // Beyond reach, the plan is made when the controller is built (docs/controller.md).
    const hitchpilot::Path path(sc.path);
    hitchpilot::PredictiveTrailerController c(g, path, p);
    bool planned = false;
    for (std::size_t i = 0; i < path.segment_count(); ++i) {
      const hitchpilot::AnticipatedCurvature* a = c.anticipation(i);
      if (a && a->planned()) print_plan("articulation plan", i, "         beyond reach", *a, sc.speed_mps);
      else if (a && a->plan_summary().attempted)
        std::printf("  articulation plan, path[%zu]: beyond reach, none: the solve failed (%d IPOPT iterations, "
                    "%.0f ms); the rate-bounded profile stays\n",
                    i, a->plan_summary().iterations, a->plan_summary().solve_time_ms);
      planned = planned || (a && a->planned());
    }
    if (*r.plan_steering_feed_forward && planned)
      std::printf("  articulation_plan_feed_forward        on: those plans use %.0f %% of the steering rate and their\n"
                  "                                        steering is fed forward (not on a segment a start plan serves)\n",
                  100.0 * r.plan_steer_rate_share);
    // The join from the scenario's start is planned when the controller is reset.
    Measurement start;
    start.state = initial_state(sc);
    start.steer_rad = sc.start.steer_rad;
    c.reset(start, sc.start.segment);
    if (const hitchpilot::AnticipatedCurvature* a = c.start_plan())
      print_plan("start plan", c.start_segment(), "                joining from the start", *a, sc.speed_mps);
    else if (const hitchpilot::StartPlanReport& why = c.start_plan_report();
             why.outcome == hitchpilot::StartPlanOutcome::kSolverFailed)
      std::printf("  start plan, path[%zu]: none, the solve failed (%d IPOPT iterations, %.0f ms); the segment's "
                  "profile stays\n",
                  c.start_segment(), why.iterations, why.solve_time_ms);
    else if (why.outcome != hitchpilot::StartPlanOutcome::kDisabled &&
             why.outcome != hitchpilot::StartPlanOutcome::kOnProfile)
      std::printf("  start plan, path[%zu]: none, the start is %s\n", c.start_segment(),
                  std::string(hitchpilot::to_string(why.outcome)).c_str());
    if (nmpc || sc.controller == "nmpc") {
      // The NMPC's derived parameters are checked only for a file that runs
      // it: check them as `run --controller nmpc` would before printing.
      hitchpilot::Scenario as_nmpc = sc;
      as_nmpc.controller = "nmpc";
      try {
        hitchpilot::io::check_scenario_runs(as_nmpc, f);
      } catch (const hitchpilot::io::ScenarioError& e) {
        print_error(std::string(e.what()) + " (with the controller nmpc)");
        return kExitInvalidInput;
      }
      print_nmpc(sc);
    }
  }
  return kExitOk;
}

}  // namespace

void add_params_command(CLI::App& app, Action& action) {
  auto files = std::make_shared<std::vector<std::string>>();
  auto nmpc = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "params", "Print the paper's controller parameters for scenarios, with the derived defaults filled in");
  cmd->add_option("scenarios", *files, "Scenario files (JSON)")->required()->type_name("SCENARIO.json");
  cmd->add_flag("--nmpc", *nmpc,
                "Also print the NMPC peer's parameters (printed anyway when the scenario's controller is nmpc)");
  cmd->footer(std::string("Every parameter left out of a scenario is derived from its vehicle geometry and\n"
                          "speed (docs/controller.md explains each rule); this shows the values a run uses.\n") +
              kUnitsText + kExitCodesText);
  cmd->callback([&action, files, nmpc] { action = [files, nmpc] { return params_command(*files, *nmpc); }; });
}

}  // namespace hitchpilot::cli
