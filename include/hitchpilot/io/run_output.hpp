#pragma once
// Writing a run's results: DIR/trace.csv and DIR/summary.json as
// scenario-format.md fixes them, plus a human summary for terminals.

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "hitchpilot/sim/simulation.hpp"

namespace hitchpilot::io {

std::string trace_csv(const RunResult& run);
std::string summary_json(const RunSummary& summary);
std::string human_summary(const RunSummary& summary);

/// Creates `dir` if needed and writes both files so that either both appear
/// complete or none is left behind (temporary files, then rename). Throws
/// std::runtime_error naming the path on failure.
void write_run_output(const RunResult& run, const std::string& dir);

/// The same with the scenario file's text as DIR/scenario.json
/// (kRunScenarioFile), in the same all-or-nothing set.
void write_run_output(const RunResult& run, const std::string& dir, std::string_view scenario_json_text);

/// Creates `dir` if needed and writes every (name, content) into it so that
/// the set appears complete or not at all (temporary files, synced, then
/// renamed; folders this call created are removed on failure). A name may
/// include sub-folders ("worst/a.json"); missing ones are created, and
/// removed again on failure. Throws std::runtime_error naming the path.
void write_files_atomically(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files);

/// Writes `data` to `path` under a temporary name, then renames it into place,
/// so a reader never sees a half-written file. Missing parent folders are
/// made, and removed again on failure. Throws std::runtime_error naming the
/// path on failure.
void write_file_atomically(const std::string& path, std::string_view data);

/// Throws std::runtime_error ("cannot create a file there: REASON") when the
/// writers above could not create `path`: tried by creating the temporary
/// they would, in the nearest folder that exists (the file's own, or where
/// the missing ones would be made), and removing it at once. For checking an
/// output before the work whose result it holds; leaves nothing behind.
void check_can_create(const std::string& path);

/// Removes the temporaries of the writes above that are in progress, for a
/// SIGINT or SIGTERM handler (async-signal-safe: unlink() only), so that an
/// interrupted command leaves neither a half-written file nor a temporary.
void remove_pending_temporaries() noexcept;

/// Installs, for each of SIGINT, SIGTERM and SIGHUP the process does not
/// ignore, a handler that removes the temporaries above and then lets the
/// signal take its default course (the exit status still names it). The
/// renames that put a set of files in place are made whole first, whichever
/// thread the signal reaches: one taken by a thread of the program's own or
/// of a library (a BLAS's workers, say) is raised again when they are done.
void install_interrupt_cleanup() noexcept;

/// For a program with a handler of its own that ends the process: call this
/// first in the handler and return at once when it is true. Then a set of
/// renames is being made whole, and the signal is sent to the process again
/// when it is. When it is false the handler must end the process (after
/// remove_pending_temporaries(), with SIG_DFL and raise(), or _exit()): a
/// write that would start meanwhile waits for that end, so a handler that
/// returns instead (setting a flag for main, say) leaves every later write
/// waiting. Async-signal-safe.
bool defer_interrupt(int sig) noexcept;

/// Name of the optional copy of the scenario in a run folder (the spec allows
/// extra files): `hitchpilot report` and `plot` read the path and the vehicle
/// from it.
inline constexpr const char* kRunScenarioFile = "scenario.json";

/// Writes `scenario_json_text` (the scenario file as read and validated) to
/// DIR/scenario.json, atomically. `dir` must exist (write_run_output first).
void write_run_scenario(const std::string& scenario_json_text, const std::string& dir);

}  // namespace hitchpilot::io
