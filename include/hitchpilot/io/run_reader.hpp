#pragma once
// Reading a run folder back (DIR/trace.csv, DIR/summary.json and, when
// present, DIR/scenario.json), for `hitchpilot report` and `plot`. The reader
// goes by column names, not positions, so traces with extra columns or
// another order still load; errors name the file and the line or field.

#include <stdexcept>
#include <string>
#include <vector>

#include "hitchpilot/scenario/scenario.hpp"
#include "hitchpilot/sim/simulation.hpp"

namespace hitchpilot::io {

/// A run folder that cannot be read. what() reads "FILE:LINE: reason" for the
/// trace and "FILE: FIELD: reason" for the JSON files.
class RunReadError : public std::runtime_error {
 public:
  explicit RunReadError(const std::string& what) : std::runtime_error(what) {}
};

/// One run as read back from its folder.
struct RunData {
  std::string dir;               ///< The folder as given.
  std::vector<TraceRow> trace;   ///< At least one row.
  RunSummary summary;
  Scenario scenario;             ///< From DIR/scenario.json or the override file.
  std::string scenario_file;     ///< Where `scenario` was read from.
  /// Whether the trace had the control_x/control_y columns; without them the
  /// control point was computed from the state, the geometry and the scenario.
  bool control_point_from_trace = true;
};

/// The summary.json fields of scenario-format.md (plus end_reason when there).
/// `source` names the file in errors.
RunSummary parse_summary_json(const std::string& text, const std::string& source);

/// trace.csv rows. Needs the spec's ten columns; steer_command, speed_command,
/// articulation_target and segment default to 0 when absent, control_x and
/// control_y to NaN (read_run_dir then computes them).
std::vector<TraceRow> parse_trace_csv(const std::string& text, const std::string& source);

/// Reads DIR. The scenario comes from `scenario_override` when not empty,
/// else from DIR/scenario.json (written by `hitchpilot run`); without either
/// the folder is refused, since the path and the vehicle cannot be drawn.
RunData read_run_dir(const std::string& dir, const std::string& scenario_override = "");

}  // namespace hitchpilot::io
