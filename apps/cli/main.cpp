// hitchpilot: the command-line front end. Deliberately thin: each command
// file reads its inputs, calls the library and writes the results; every
// decision about validity or physics belongs to the library and src/io.

#include <exception>
#include <iostream>
#include <string>

#include "cli_common.hpp"
#include "hitchpilot/io/run_output.hpp"
#include "hitchpilot/io/scenario_json.hpp"

using namespace hitchpilot::cli;

int main(int argc, char** argv) {
  hitchpilot::io::install_interrupt_cleanup();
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

  Action action;
  add_run_commands(app, action);
  add_report_commands(app, action);
  add_compare_command(app, action);
  add_params_command(app, action);
  add_sweep_commands(app, action);

  app.footer(std::string("Scenario format: the project's scenario-format specification plus the optional\n"
                         "fields of docs/scenario-format-extensions.md (controller, plant, control_point,\n"
                         "control_period, measurement, disturbances, start.steer, start.segment,\n"
                         "vehicle.max_articulation, description).\n"
                         "Help on one command: hitchpilot COMMAND --help\n") +
             kUnitsText + kExitCodesText +
             "\nExamples:\n"
             "  hitchpilot validate scenarios/*.json\n"
             "  hitchpilot run scenarios/docking.json --out out/docking\n"
             "  hitchpilot list\n");

  // CLI11 says only "A subcommand is required" for a mistyped command: name
  // the word and list the commands instead.
  if (argc >= 2 && argv[1][0] != '-') {
    std::string names;
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
      known = known || sub->get_name() == argv[1];
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    if (!known) {
      print_error("unknown command \"" + hitchpilot::io::printable_text(argv[1]) + "\"; the commands are: " + names);
      std::cerr << "Run with --help for more information.\n";
      return kExitInvalidInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive here too, with exit code 0.
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitInvalidInput;
  }

  int status = kExitFailure;
  try {
    status = action ? action() : kExitInvalidInput;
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
