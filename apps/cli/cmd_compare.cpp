// `hitchpilot compare`: every scenario with every controller on one plant.

#include <unistd.h>

#include <algorithm>
#include <exception>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include "cli_common.hpp"
#include "hitchpilot/io/comparison_output.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/comparison.hpp"

namespace hitchpilot::cli {

namespace {

struct CompareOptions {
  std::vector<std::string> scenarios;
  // Empty when not given (all controllers, each scenario's plant); given, even as "", each must name something.
  std::optional<std::string> controllers, plant;
  std::string out_dir;
  bool quiet = false;
};

// Every item, empty ones too: a stray comma in a script ("a,,b", "a,") is
// refused below rather than quietly dropped.
std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::size_t from = 0;
  for (std::size_t comma; (comma = s.find(',', from)) != std::string::npos; from = comma + 1)
    out.push_back(s.substr(from, comma - from));
  out.push_back(s.substr(from));
  return out;
}

// Where a figure was measured: cores and processor model, as the docs require.
std::string machine_line() {
  std::string model = "unknown processor";
  std::ifstream cpu("/proc/cpuinfo");
  for (std::string line; std::getline(cpu, line);)
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  return std::to_string(std::thread::hardware_concurrency()) + " cores, " + model;
}

int compare_command(const CompareOptions& o) {
  if (const int status = check_output_folder("--out", o.out_dir); status != kExitOk) return status;
  const std::vector<std::string> controllers =
      o.controllers ? split_commas(*o.controllers) : hitchpilot::controller_names();
  const auto known = hitchpilot::controller_names();
  if (std::all_of(controllers.begin(), controllers.end(), [](const std::string& c) { return c.empty(); })) {
    print_error("--controllers: \"" + *o.controllers + "\" names no controller; known: " + join(known));
    return kExitInvalidInput;
  }
  if (std::find(controllers.begin(), controllers.end(), "") != controllers.end()) {
    print_error("--controllers: \"" + *o.controllers + "\" has an empty name between its commas; known: " +
                join(known));
    return kExitInvalidInput;
  }
  const std::string plant = o.plant.value_or("");
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    const std::string& c = controllers[i];
    if (!contains(known, c)) {
      print_error("--controllers: unknown controller \"" + c + "\"; known: " + join(known));
      return kExitInvalidInput;
    }
    // Twice would run it twice and give the table two rows of one name.
    if (std::find(controllers.begin(), controllers.begin() + static_cast<std::ptrdiff_t>(i), c) !=
        controllers.begin() + static_cast<std::ptrdiff_t>(i)) {
      print_error("--controllers: \"" + c + "\" is named twice");
      return kExitInvalidInput;
    }
  }
  if (o.plant && !contains(hitchpilot::plant_names(), plant)) {
    print_error("--plant: unknown plant \"" + plant + "\"; known: " + join(hitchpilot::plant_names()));
    return kExitInvalidInput;
  }
  // Every input is checked before anything runs, so a typo in the last file
  // does not cost a long comparison.
  std::vector<hitchpilot::Scenario> scenarios;
  for (const std::string& f : o.scenarios) {
    try {
      scenarios.push_back(hitchpilot::io::load_scenario_file(f));
      // The tables and rows are told apart by the scenario's name alone.
      for (std::size_t j = 0; j + 1 < scenarios.size(); ++j)
        if (scenarios[j].name == scenarios.back().name) {
          print_error(f + ": name: \"" + hitchpilot::io::printable_text(scenarios.back().name) + "\" is also the name of " +
                      o.scenarios[j] + "; the comparison keys its rows and tables on it: give each scenario its own");
          return kExitInvalidInput;
        }
      // Each controller (and the plant) on this file, as `run --controller` checks it.
      for (const std::string& c : controllers) {
        hitchpilot::Scenario sc = scenarios.back();
        sc.controller = c;
        if (o.plant) sc.plant = plant;
        try {
          hitchpilot::io::check_scenario_runs(sc, f);
        } catch (const hitchpilot::io::ScenarioError& e) {
          print_error(std::string(e.what()) + " (with the controller " + c +
                      (o.plant ? ", the plant " + plant : "") + ")");
          return kExitInvalidInput;
        }
      }
    } catch (const hitchpilot::io::ScenarioError& e) {
      print_error(e.what());
      return kExitInvalidInput;
    }
  }

  const bool show_progress = !o.quiet && ::isatty(STDERR_FILENO);
  std::vector<hitchpilot::ComparisonRow> rows;
  const std::size_t total = scenarios.size() * controllers.size();
  for (std::size_t i = 0; i < scenarios.size(); ++i) {
    const hitchpilot::Scenario& sc = scenarios[i];
    for (const std::string& c : controllers) {
      const std::string label = "[" + std::to_string(rows.size() + 1) + "/" + std::to_string(total) + "] " +
                                hitchpilot::io::printable_text(sc.name) + " with " + c;
      auto progress = [&](double t, double duration) {
        if (show_progress)
          std::fprintf(stderr, "\r%s: %3.0f%%", label.c_str(), 100.0 * std::min(1.0, t / duration));
      };
      try {
        rows.push_back(hitchpilot::compare_one(sc, c, plant, progress));
      } catch (const std::invalid_argument& e) {
        if (show_progress) std::fprintf(stderr, "\n");
        print_error(o.scenarios[i] + ": " + c + ": " + e.what());
        return kExitInvalidInput;
      }
      if (show_progress) std::fprintf(stderr, "\r%s: done\033[K\n", label.c_str());
    }
  }
  try {
    hitchpilot::io::write_comparison(rows, machine_line(), o.out_dir);
  } catch (const std::exception& e) {
    print_error(std::string("cannot write the comparison: ") + e.what());
    return kExitFailure;
  }
  if (!o.quiet) {
    std::cout << hitchpilot::io::comparison_markdown(rows, machine_line());
    const std::filesystem::path dir(o.out_dir);
    std::cout << "wrote " << (dir / "comparison.csv").string() << "\nwrote " << (dir / "comparison.md").string()
              << "\n";
  }
  return kExitOk;
}

}  // namespace

void add_compare_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<CompareOptions>();
  CLI::App* cmd = app.add_subcommand("compare", "Run scenarios with several controllers; write a comparison table");
  cmd->add_option("scenarios", o->scenarios, "Scenario files (JSON)")->required()->type_name("SCENARIO.json");
  cmd->add_option("--controllers,-c", o->controllers,
                  "Comma-separated controller names (default: all; names: `hitchpilot list`)")
      ->type_name("A,B,...");
  cmd->add_option("--plant", o->plant, "Plant for every run (default: each scenario's own)")->type_name("NAME");
  cmd->add_option("--out,-o", o->out_dir, "Output folder for comparison.csv and comparison.md")
      ->required()
      ->type_name("DIR");
  cmd->add_flag("--quiet,-q", o->quiet, "Print nothing on success");
  cmd->footer(std::string("Writes DIR/comparison.csv (one row per scenario and controller: outcome, lateral and\n"
                          "heading error rms/max/steady/final, corrections, rms steering rate, controller call\n"
                          "time median/p99 in us, and for a controller with a solver (nmpc) its solves, failed\n"
                          "solves and solves stopped at the iteration limit) and DIR/comparison.md (the same as\n"
                          "one Markdown table per scenario, the solver's counts under it), and prints the Markdown. Runs are sequential so call times are not\n"
                          "disturbed by each other. Progress is shown on a terminal. Rows and tables are keyed on each\n"
                          "scenario's name, so two files of one name are refused; the CSV is RFC 4180 (a name with a comma,\n"
                          "quote or line break is quoted).\n") +
              kUnitsText + kExitCodesText +
              "\nExample:\n  hitchpilot compare scenarios/*.json --controllers lombard2026,pure-pursuit-trailer "
              "--out out/compare\n");
  cmd->callback([&action, o] { action = [o] { return compare_command(*o); }; });
}

}  // namespace hitchpilot::cli
