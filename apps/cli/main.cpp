// hitchpilot: the command-line front end. Deliberately thin: it reads a
// scenario, runs the library's closed loop and writes the results; every
// decision about validity or physics belongs to the library and src/io.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "hitchpilot/io/run_output.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"

// CMake may inject the project version; the fallback must follow project(VERSION).
#ifndef HITCHPILOT_VERSION
#define HITCHPILOT_VERSION "0.1.0"
#endif

namespace {

// Exit statuses, part of the documented interface (see --help).
constexpr int kExitOk = 0;            // the command did its job (a run completed, whatever its result)
constexpr int kExitFailure = 1;       // anything else: output could not be written, internal error
constexpr int kExitInvalidInput = 2;  // bad scenario or command line; nothing was written

const char* const kExitCodesText =
    "\nExit status:\n"
    "  0  success; for `run`: the simulation completed, whatever its result\n"
    "     (a jackknife or a missed end is a result, reported in summary.json)\n"
    "  2  invalid input: a bad scenario file or command line; nothing is written\n"
    "  1  any other failure, e.g. the output folder cannot be written\n";

const char* const kUnitsText =
    "\nUnits everywhere: metres, seconds, radians; angles counter-clockwise from +x\n"
    "(x east, y north).\n";

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

bool contains(const std::vector<std::string>& names, const std::string& n) {
  return std::find(names.begin(), names.end(), n) != names.end();
}

void print_error(const std::string& message) { std::cerr << "error: " << message << "\n"; }

struct RunOptions {
  std::string scenario_path;
  std::string out_dir;
  std::string controller;
  std::string plant;
  bool quiet = false;
};

int run_command(const RunOptions& o) {
  hitchpilot::Scenario sc;
  try {
    sc = hitchpilot::io::load_scenario_file(o.scenario_path);
  } catch (const hitchpilot::io::ScenarioError& e) {
    print_error(e.what());
    return kExitInvalidInput;
  }

  // Overrides are checked as strictly as the file: a typo must not run the
  // default instead.
  if (!o.controller.empty()) {
    const auto names = hitchpilot::controller_names();
    if (!contains(names, o.controller)) {
      print_error("--controller: unknown controller \"" + o.controller + "\"; known: " + join(names));
      return kExitInvalidInput;
    }
    sc.controller = o.controller;
  }
  if (!o.plant.empty()) {
    const auto names = hitchpilot::plant_names();
    if (!contains(names, o.plant)) {
      print_error("--plant: unknown plant \"" + o.plant + "\"; known: " + join(names));
      return kExitInvalidInput;
    }
    sc.plant = o.plant;
  }
  if (!o.controller.empty() || !o.plant.empty()) {
    // The scenario's parameters were checked against its own controller and
    // plant; an override may need different ones.
    try {
      const hitchpilot::Path path(sc.path);
      (void)hitchpilot::make_controller(sc, path);
      (void)hitchpilot::make_plant(sc);
    } catch (const std::exception& e) {
      print_error(o.scenario_path + ": " + (o.controller.empty() ? "--plant" : "--controller") + ": " + e.what());
      return kExitInvalidInput;
    }
  }

  // Refuse an unusable --out before spending time on the simulation.
  std::error_code ec;
  if (std::filesystem::exists(o.out_dir, ec) && !std::filesystem::is_directory(o.out_dir, ec)) {
    print_error("--out " + o.out_dir + ": exists and is not a folder");
    return kExitFailure;
  }

  hitchpilot::RunResult result;
  try {
    result = hitchpilot::run_scenario(sc);
  } catch (const std::exception& e) {
    print_error(o.scenario_path + ": simulation failed: " + e.what());
    return kExitFailure;
  }
  try {
    hitchpilot::io::write_run_output(result, o.out_dir);
  } catch (const std::exception& e) {
    print_error(std::string("cannot write the output: ") + e.what());
    return kExitFailure;
  }

  if (!o.quiet) {
    const std::filesystem::path dir(o.out_dir);
    std::cout << hitchpilot::io::human_summary(result.summary) << "wrote " << (dir / "trace.csv").string()
              << " (" << result.trace.size() << " rows)\n"
              << "wrote " << (dir / "summary.json").string() << "\n";
  }
  return kExitOk;
}

int validate_command(const std::vector<std::string>& files) {
  int status = kExitOk;
  for (const std::string& f : files) {
    try {
      const hitchpilot::Scenario sc = hitchpilot::io::load_scenario_file(f);
      std::cout << "OK " << f << " (\"" << sc.name << "\": " << sc.path.size() << " segment"
                << (sc.path.size() == 1 ? "" : "s") << ", controller " << sc.controller << ", plant " << sc.plant
                << ")\n";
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

int main(int argc, char** argv) {
  CLI::App app{
      "hitchpilot " HITCHPILOT_VERSION
      ": path tracking for a tractor with one trailer, forward and in\n"
      "reverse, in closed-loop simulation. A scenario file (JSON) gives the vehicle, the path,\n"
      "the start pose, the speed and the duration; `run` simulates it and writes a trace and a\n"
      "summary.",
      "hitchpilot"};
  app.set_version_flag("--version", std::string("hitchpilot ") + HITCHPILOT_VERSION);
  app.require_subcommand(1);
  app.get_formatter()->column_width(28);
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return std::string("error: ") + e.what() + "\nRun with --help for more information.\n";
  });

  RunOptions run_opts;
  CLI::App* run = app.add_subcommand(
      "run", "Simulate a scenario; write DIR/trace.csv and DIR/summary.json");
  run->add_option("scenario", run_opts.scenario_path, "Scenario file (JSON)")
      ->required()
      ->type_name("SCENARIO.json");
  run->add_option("--out,-o", run_opts.out_dir,
                  "Output folder, created if missing; trace.csv and summary.json in it are replaced")
      ->required()
      ->type_name("DIR");
  run->add_option("--controller", run_opts.controller,
                  "Use this controller instead of the scenario's (names: `hitchpilot list`)")
      ->type_name("NAME");
  run->add_option("--plant", run_opts.plant, "Use this plant instead of the scenario's (names: `hitchpilot list`)")
      ->type_name("NAME");
  run->add_flag("--quiet,-q", run_opts.quiet, "Print nothing on success (errors still go to stderr)");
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
                  "Both files appear together or not at all. A summary is printed to stdout\n"
                  "(errors in mm and mrad) followed by the paths written.\n") +
              kUnitsText + kExitCodesText +
              "\nExample:\n  hitchpilot run scenarios/docking.json --out out/docking\n");

  std::vector<std::string> validate_files;
  CLI::App* validate = app.add_subcommand(
      "validate", "Check scenario files without simulating; print OK or the error of each");
  validate->add_option("scenarios", validate_files, "Scenario files (JSON)")
      ->required()
      ->type_name("SCENARIO.json");
  validate->footer(std::string("Errors read \"error: FILE: FIELD: reason\", FIELD a JSON path such as\n"
                               "path[1].knots[2][0]. Exit status 0 when every file is valid, 2 otherwise.\n"));

  CLI::App* list = app.add_subcommand("list", "Print the available controller and plant names");

  app.footer(std::string("Scenario format: the project's scenario-format specification plus the optional\n"
                         "fields of docs/scenario-format-extensions.md (controller, plant, control_point,\n"
                         "control_period, start.steer, vehicle.max_articulation, description).\n"
                         "Help on one command: hitchpilot COMMAND --help\n") +
             kUnitsText + kExitCodesText +
             "\nExamples:\n"
             "  hitchpilot validate scenarios/*.json\n"
             "  hitchpilot run scenarios/docking.json --out out/docking\n"
             "  hitchpilot list\n");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive here too, with exit code 0.
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitInvalidInput;
  }

  int status = kExitFailure;
  try {
    if (*run) {
      if (run_opts.out_dir.empty()) {
        print_error("--out: must not be empty");
        return kExitInvalidInput;
      }
      status = run_command(run_opts);
    } else if (*validate) {
      status = validate_command(validate_files);
    } else if (*list) {
      status = list_command();
    }
  } catch (const std::exception& e) {
    print_error(std::string("unexpected failure: ") + e.what());
    return kExitFailure;
  }
  // A script reading our stdout must not mistake a truncated report for a whole one.
  if (!std::cout.flush()) {
    std::cerr << "error: cannot write to standard output\n";
    return status == kExitOk ? kExitFailure : status;
  }
  return status;
}
