#pragma once
// What every subcommand of the CLI shares: exit statuses, help texts, error
// printing, and the registration hook each command file provides.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

// CMake injects the project version; the fallback must follow project(VERSION).
#ifndef HITCHPILOT_VERSION
#define HITCHPILOT_VERSION "0.1.0"
#endif

namespace hitchpilot::cli {


// Exit statuses, part of the documented interface (see --help).
inline constexpr int kExitOk = 0;            // the command did its job (a run completed, whatever its result)
inline constexpr int kExitFailure = 1;       // anything else: output could not be written, internal error
inline constexpr int kExitInvalidInput = 2;  // bad scenario or command line; nothing was written

inline const char* const kExitCodesText =
    "\nExit status:\n"
    "  0  success; for `run`: the simulation completed, whatever its result\n"
    "     (a jackknife or a missed end is a result, reported in summary.json)\n"
    "  2  invalid input: a bad scenario file or command line; nothing is written\n"
    "  1  any other failure, e.g. the output folder cannot be written\n";

inline const char* const kUnitsText =
    "\nUnits everywhere: metres, seconds, radians; angles counter-clockwise from +x\n"
    "(x east, y north).\n";

inline std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

inline bool contains(const std::vector<std::string>& names, const std::string& n) {
  return std::find(names.begin(), names.end(), n) != names.end();
}

inline void print_error(const std::string& message) { std::cerr << "error: " << message << "\n"; }


/// A command file adds its subcommands to `app`; when one of them is chosen,
/// `action` is set to what runs it and returns the exit status.
using Action = std::function<int()>;

void add_run_commands(CLI::App& app, Action& action);  // run, validate, list
void add_report_commands(CLI::App& app, Action& action);  // report, plot
void add_compare_command(CLI::App& app, Action& action);
void add_params_command(CLI::App& app, Action& action);
void add_sweep_commands(CLI::App& app, Action& action);  // sweep, merge

}  // namespace hitchpilot::cli
