#pragma once
// What every subcommand of the CLI shares: exit statuses, help texts, error
// printing, and the registration hook each command file provides.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <filesystem>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include "hitchpilot/io/run_output.hpp"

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
    "  0  success: every simulation completed, whatever its result (a jackknife\n"
    "     or a missed end is a result, reported in the output, not a failure)\n"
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

namespace detail {
// The nearest part of `p` that exists (p itself, or a parent), or empty.
inline std::filesystem::path existing_part(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::path at = p;
  // symlink_status: a dangling link is there (and not a folder), not missing.
  while (!at.empty() && !std::filesystem::exists(std::filesystem::symlink_status(at, ec))) {
    const std::filesystem::path up = at.parent_path();
    if (up == at) break;
    at = up;
  }
  return at;
}
}  // namespace detail

/// Whether a file can be created where `probe` is (a read-only or special
/// file system, a name too long): exit 1 naming the option, else kExitOk.
inline int check_can_write(const std::string& option, const std::string& given, const std::string& probe) {
  try {
    hitchpilot::io::check_can_create(probe);
  } catch (const std::exception& e) {
    print_error(option + " " + given + ": " + e.what());
    return kExitFailure;
  }
  return kExitOk;
}

namespace detail {
// check_output_folder without the trial file.
inline int check_folder_shape(const std::string& option, const std::string& dir) {
  if (dir.empty()) {
    print_error(option + ": must not be empty");
    return kExitInvalidInput;
  }
  std::error_code ec;
  const std::filesystem::path at = detail::existing_part(dir);
  if (!at.empty() && !std::filesystem::is_directory(at, ec)) {
    print_error(option + " " + dir + ": " + (at == std::filesystem::path(dir) ? std::string("exists and is not a folder")
                                                                             : at.string() + " is not a folder"));
    return kExitFailure;
  }
  return kExitOk;
}
}  // namespace detail

/// An output folder from the command line, checked before any work is done:
/// not empty (exit 2), neither it nor the nearest parent that exists a file
/// (exit 1, the folder cannot be made), and a file can be created in it or
/// where it would be made (exit 1). kExitOk when usable.
inline int check_output_folder(const std::string& option, const std::string& dir) {
  if (const int status = detail::check_folder_shape(option, dir); status != kExitOk) return status;
  return check_can_write(option, dir, (std::filesystem::path(dir) / "summary.json").string());
}

/// The same for an output file: not empty and not naming a folder (exit 2),
/// its nearest existing parent a folder, and the file one that can be
/// created there (exit 1).
inline int check_output_file(const std::string& option, const std::string& file) {
  if (file.empty()) {
    print_error(option + ": must not be empty");
    return kExitInvalidInput;
  }
  const std::filesystem::path name = std::filesystem::path(file).filename();
  if (name.empty() || name == "." || name == "..") {
    print_error(option + " " + file + ": names a folder; give the file to write");
    return kExitInvalidInput;
  }
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) {
    print_error(option + " " + file + ": is a folder; give the file to write");
    return kExitInvalidInput;
  }
  const std::filesystem::path parent = std::filesystem::path(file).parent_path();
  if (!parent.empty() && detail::check_folder_shape(option, parent.string()) != kExitOk) return kExitFailure;
  return check_can_write(option, file, file);
}

namespace detail {
// p made absolute, with symbolic links and dot segments resolved as far as it
// exists; where that fails, p as written, normalised.
inline std::filesystem::path resolved(const std::filesystem::path& p) {
  std::error_code ec;
  // Absolute first: weakly_canonical leaves a path none of whose parts exist relative.
  const std::filesystem::path abs = std::filesystem::absolute(p, ec);
  if (ec) return p.lexically_normal();
  std::filesystem::path out = std::filesystem::weakly_canonical(abs, ec);
  return ec ? abs.lexically_normal() : out;
}
}  // namespace detail

/// Whether two paths name the same file, existing or not.
inline bool same_file(const std::filesystem::path& a, const std::filesystem::path& b) {
  return detail::resolved(a) == detail::resolved(b);
}

/// Which of a run folder's own files `file` is (trace.csv, summary.json,
/// scenario.json), or null: none a command may write over while it reads them.
inline const char* run_file_at(const std::filesystem::path& file, const std::filesystem::path& run_dir) {
  for (const char* own : {"trace.csv", "summary.json", hitchpilot::io::kRunScenarioFile})
    if (same_file(file, run_dir / own)) return own;
  return nullptr;
}

/// Whether `inner` is `outer` or lies inside it, existing or not.
inline bool within(const std::filesystem::path& inner, const std::filesystem::path& outer) {
  const std::filesystem::path i = detail::resolved(inner), o = detail::resolved(outer);
  auto ii = i.begin();
  for (auto oi = o.begin(); oi != o.end(); ++oi, ++ii) {
    if (oi->empty() && std::next(oi) == o.end()) break;  // a trailing separator
    if (ii == i.end() || *ii != *oi) return false;
  }
  return true;
}


/// A command file adds its subcommands to `app`; when one of them is chosen,
/// `action` is set to what runs it and returns the exit status.
using Action = std::function<int()>;

void add_run_commands(CLI::App& app, Action& action);  // run, validate, list
void add_report_commands(CLI::App& app, Action& action);  // report, plot
void add_compare_command(CLI::App& app, Action& action);
void add_params_command(CLI::App& app, Action& action);
void add_sweep_commands(CLI::App& app, Action& action);  // sweep, merge

}  // namespace hitchpilot::cli
