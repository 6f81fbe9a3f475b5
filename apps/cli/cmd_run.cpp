// `hitchpilot run`, `validate` and `list`.

#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <optional>

#include "cli_common.hpp"
#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/io/report_html.hpp"
#include "hitchpilot/io/run_output.hpp"
#include "hitchpilot/io/run_reader.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "progress.hpp"

namespace hitchpilot::cli {

namespace {
struct RunOptions {
  std::string scenario_path;
  std::string out_dir;
  // Empty when not given; given, even as "", each must name what it asks for.
  std::optional<std::string> controller, plant, report_file;
  bool quiet = false;
};

// --out and --report, before the simulation: 0, or the status to stop with.
int check_outputs(const RunOptions& o) {
  if (const int status = check_output_folder("--out", o.out_dir); status != kExitOk) return status;
  if (!o.report_file) return kExitOk;
  if (const int status = check_output_file("--report", *o.report_file); status != kExitOk) return status;
  if (within(o.out_dir, *o.report_file)) {
    print_error("--report " + *o.report_file + ": is the run folder or holds it; give a file beside or inside it");
    return kExitInvalidInput;
  }
  if (same_file(*o.report_file, o.scenario_path)) {
    print_error("--report " + *o.report_file + ": is the scenario file read; give another file");
    return kExitInvalidInput;
  }
  if (const char* own = run_file_at(*o.report_file, o.out_dir)) {
    print_error("--report " + *o.report_file + ": is the run's own " + own + "; give another file");
    return kExitInvalidInput;
  }
  return kExitOk;
}

int run_command(const RunOptions& o) {
  // Read once: the copy in the run folder is the text parsed, even from a pipe.
  std::string text;
  hitchpilot::Scenario sc;
  try {
    text = hitchpilot::io::read_scenario_text(o.scenario_path);
    sc = hitchpilot::io::parse_scenario(text, o.scenario_path);
  } catch (const hitchpilot::io::ScenarioError& e) {
    print_error(e.what());
    return kExitInvalidInput;
  }

  // Overrides are checked as strictly as the file: a typo must not run the
  // default instead.
  if (o.controller) {
    const auto names = hitchpilot::controller_names();
    if (!contains(names, *o.controller)) {
      print_error("--controller: unknown controller \"" + *o.controller + "\"; known: " + join(names));
      return kExitInvalidInput;
    }
    sc.controller = *o.controller;
  }
  if (o.plant) {
    const auto names = hitchpilot::plant_names();
    if (!contains(names, *o.plant)) {
      print_error("--plant: unknown plant \"" + *o.plant + "\"; known: " + join(names));
      return kExitInvalidInput;
    }
    sc.plant = *o.plant;
  }
  if (o.controller || o.plant) {
    // The scenario's parameters were checked against its own controller and
    // plant; an override may need different ones.
    try {
      hitchpilot::io::check_scenario_runs(sc, o.scenario_path);
    } catch (const hitchpilot::io::ScenarioError& e) {
      print_error(std::string(e.what()) + " (with " + (o.controller ? "--controller " + *o.controller : "") +
                  (o.controller && o.plant ? ", " : "") + (o.plant ? "--plant " + *o.plant : "") + ")");
      return kExitInvalidInput;
    }
  }

  if (const int status = check_outputs(o); status != kExitOk) return status;

  hitchpilot::RunResult result;
  try {
    Progress progress(hitchpilot::io::printable_text(sc.name), "s simulated", !o.quiet && stderr_is_interactive());
    result = hitchpilot::run_scenario(sc, "", "", [&progress](double sim_time_s, double duration_s) {
      progress.update(sim_time_s, duration_s);
    });
  } catch (const std::exception& e) {
    print_error(o.scenario_path + ": simulation failed: " + e.what());
    return kExitFailure;
  }
  try {
    // The report and the figures draw the path and the vehicle from the copy.
    hitchpilot::io::write_run_output(result, o.out_dir, text);
  } catch (const std::exception& e) {
    print_error(std::string("cannot write the output: ") + e.what());
    return kExitFailure;
  }
  if (o.report_file) {
    try {
      // Read back from the folder, so the report shows exactly what was written.
      const std::vector<hitchpilot::io::RunData> runs = {hitchpilot::io::read_run_dir(o.out_dir)};
      hitchpilot::io::ReportOptions options;
      options.generator = "hitchpilot " HITCHPILOT_VERSION;
      hitchpilot::io::write_file_atomically(*o.report_file, hitchpilot::io::report_html(runs, options));
    } catch (const std::exception& e) {
      print_error("--report " + *o.report_file + ": " + e.what());
      return kExitFailure;
    }
  }

  if (!o.quiet) {
    const std::filesystem::path dir(o.out_dir);
    std::cout << hitchpilot::io::human_summary(result.summary) << "wrote " << (dir / "trace.csv").string()
              << " (" << result.trace.size() << " rows)\n"
              << "wrote " << (dir / "summary.json").string() << "\n"
              << "wrote " << (dir / hitchpilot::io::kRunScenarioFile).string() << "\n";
    if (o.report_file) std::cout << "wrote " << *o.report_file << "\n";
    // The run's own folder is where a report is usually kept: one left from
    // an earlier run would now describe another trace than the one beside it.
    std::error_code ec;
    const bool remade = o.report_file && std::filesystem::equivalent(*o.report_file, dir / "report.html", ec);
    if (!remade && std::filesystem::exists(dir / "report.html", ec))
      std::cerr << "note: " << (dir / "report.html").string()
                << " is an earlier run's; remake it with --report, or `hitchpilot report " << o.out_dir << " --out "
                << (dir / "report.html").string() << "`\n";
  }
  return kExitOk;
}

// A segment whose curvature is within reach can still change it faster, per
// metre of travel, than the share of full steering the anticipation plans
// with can change the articulation; the paper's controller then plans there
// too (docs/controller.md), which only building it tells (an IPOPT solve per
// such segment, tens to hundreds of milliseconds).
void warn_rate_plans(const std::string& file, const hitchpilot::Scenario& sc,
                     const std::vector<hitchpilot::FeasibilityFinding>& findings) {
  const hitchpilot::Path path(sc.path);
  const hitchpilot::PredictiveTrailerController c(sc.vehicle, path, hitchpilot::predictive_params(sc));
  for (std::size_t i = 0; i < path.segment_count(); ++i) {
    const hitchpilot::AnticipatedCurvature* a = c.anticipation(i);
    if (a && !a->planned() && a->plan_summary().attempted) {
      const int limit = c.params().plan_max_iterations, used = a->plan_summary().iterations;
      std::cout << "warning: " << file << ": path[" << i << "]: beyond the controller's reach, and its articulation "
                << "plan failed ("
                << (used >= limit ? "IPOPT stopped at controller.articulation_plan_max_iterations, " +
                                        std::to_string(limit)
                                  : "IPOPT failed after " + std::to_string(used) + " iterations")
                << "): the trailer follows the rate-bounded profile and runs off the path there\n";
      continue;
    }
    if (!a || !a->planned()) continue;
    const bool warned = std::any_of(findings.begin(), findings.end(), [i](const hitchpilot::FeasibilityFinding& w) {
      return w.segment == i && w.kind == hitchpilot::FindingKind::kCurvatureBeyondController;
    });
    if (warned) continue;
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "its curvature changes faster per metre than the trailer's articulation can follow "
                  "(controller.anticipation: the share of full steering planned with): the trailer cannot stay on "
                  "the path there (the paper's controller plans the smallest deviation, %.1f mm at most at "
                  "%.2f m/s; hitchpilot params shows the plan)",
                  1000.0 * a->plan_summary().offset_max_m, sc.speed_mps);
    std::cout << "warning: " << file << ": path[" << i << "]: " << buf << "\n";
  }
}

int validate_command(const std::vector<std::string>& files) {
  int status = kExitOk;
  for (const std::string& f : files) {
    try {
      const hitchpilot::Scenario sc = hitchpilot::io::load_scenario_file(f);
      std::cout << "OK " << f << " (\"" << hitchpilot::io::printable_text(sc.name) << "\": " << sc.path.size() << " segment"
                << (sc.path.size() == 1 ? "" : "s") << ", controller " << sc.controller << ", plant " << sc.plant
                << ")\n";
      // load_scenario_file refused the errors; what is left are warnings,
      // which do not fail validation.
      const auto findings = hitchpilot::io::scenario_feasibility(sc).findings;
      for (const auto& w : findings)
        std::cout << to_string(w.severity) << ": " << f << ": " << w.field << ": " << w.message << "\n";
      if (sc.controller == "lombard2026") warn_rate_plans(f, sc, findings);
    } catch (const hitchpilot::io::ScenarioError& e) {
      print_error(e.what());
      status = kExitInvalidInput;
    }
  }
  return status;
}

int list_command() {
  const hitchpilot::Scenario defaults;
  std::cout << "controllers:\n";
  for (const auto& n : hitchpilot::controller_names())
    std::cout << "  " << n << (n == defaults.controller ? " (default)" : "") << "\n";
  std::cout << "plants:\n";
  for (const auto& n : hitchpilot::plant_names())
    std::cout << "  " << n << (n == defaults.plant ? " (default)" : "") << "\n";
  return kExitOk;
}

}  // namespace

void add_run_commands(CLI::App& app, Action& action) {
  auto run_opts = std::make_shared<RunOptions>();
  CLI::App* run = app.add_subcommand(
      "run", "Simulate a scenario; write DIR/trace.csv, DIR/summary.json and DIR/scenario.json");
  run->add_option("scenario", run_opts->scenario_path, "Scenario file (JSON)")
      ->required()
      ->type_name("SCENARIO.json");
  run->add_option("--out,-o", run_opts->out_dir,
                  "Output folder, created if missing; trace.csv, summary.json and scenario.json in it are "
                  "replaced, other files left as they are")
      ->required()
      ->type_name("DIR");
  run->add_option("--controller", run_opts->controller,
                  "Use this controller instead of the scenario's (names: `hitchpilot list`)")
      ->type_name("NAME");
  run->add_option("--plant", run_opts->plant, "Use this plant instead of the scenario's (names: `hitchpilot list`)")
      ->type_name("NAME");
  run->add_option("--report", run_opts->report_file,
                  "Also write the run's HTML report (replay and plots, one self-contained file; see "
                  "`hitchpilot report --help`)")
      ->type_name("FILE.html");
  run->add_flag("--quiet,-q", run_opts->quiet,
                "Print nothing on success, not even progress (errors still go to stderr)");
  run->footer(std::string(
                  "Writes, only when the scenario is valid and the run completes:\n"
                  "  DIR/trace.csv     one row per control step (scenario `control_period`, default 0.02 s):\n"
                  "                    t, x, y, heading (tractor rear-axle pose), articulation\n"
                  "                    (tractor - trailer heading), steer (road-wheel angle), speed (signed,\n"
                  "                    < 0 reversing), mode (forward|backward|correction|stopped),\n"
                  "                    lateral_error (control point vs path, > 0 left of it facing travel),\n"
                  "                    heading_error, then steer_command, speed_command,\n"
                  "                    articulation_target, segment (0-based), control_x, control_y\n"
                  "                    (control point: trailer axle centre unless `control_point`)\n"
                  "  DIR/summary.json  reached_end, jackknifed, sim_time, corrections, lateral_error and\n"
                  "                    heading_error {rms, max_abs, final, steady_state (last 20 s)},\n"
                  "                    step_time_us {median, p99}, end_reason\n"
                  "  DIR/scenario.json the scenario file as given (for `hitchpilot report` and `plot`;\n"
                  "                    --controller/--plant overrides are in summary.json, not here)\n"
                  "The three files appear together or not at all, also when the command is\n"
                  "interrupted (SIGINT, SIGTERM, SIGHUP). A summary is printed\n"
                  "to stdout (errors in mm and mrad) followed by the paths written. A run that lasts\n"
                  "more than a second shows its progress on stderr when that is a terminal.\n") +
              kUnitsText + kExitCodesText +
              "\nExamples:\n  hitchpilot run scenarios/docking.json --out out/docking\n"
              "  hitchpilot run scenarios/docking.json --out out/docking --report out/docking/report.html\n");

  auto validate_files = std::make_shared<std::vector<std::string>>();
  CLI::App* validate = app.add_subcommand(
      "validate", "Check scenario files without simulating; print OK or the error of each");
  validate->add_option("scenarios", *validate_files, "Scenario files (JSON)")
      ->required()
      ->type_name("SCENARIO.json");
  validate->footer(std::string("Errors read \"error: FILE: FIELD: reason\", FIELD a JSON path such as\n"
                               "path[1].knots[2][0]. The path is checked against the vehicle: curvature it\n"
                               "cannot hold or a cusp needing an articulation jump is an error; curvature\n"
                               "beyond the controller's articulation limit, for lombard2026 a curvature that\n"
                               "changes faster per metre than the articulation follows (where it plans), or a\n"
                               "leg shorter than the trailer wheelbase is a warning (\"warning: FILE: FIELD:\n"
                               "reason\" on stdout), which does not fail. Exit status 0 when every file is\n"
                               "valid, 2 otherwise.\n"));

  CLI::App* list = app.add_subcommand("list", "Print the available controller and plant names");


  run->callback([&action, run_opts] {
    action = [run_opts] { return run_command(*run_opts); };
  });
  validate->callback([&action, validate_files] { action = [validate_files] { return validate_command(*validate_files); }; });
  list->callback([&action] { action = [] { return list_command(); }; });
}

}  // namespace hitchpilot::cli
