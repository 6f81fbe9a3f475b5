#pragma once
// Reading scenario files (JSON, ../shared/spec/scenario-format.md plus the
// optional fields of docs/scenario-format-extensions.md). This is the I/O
// layer: the core library never reads files.

#include <stdexcept>
#include <string>
#include <string_view>

#include "hitchpilot/path/feasibility.hpp"
#include "hitchpilot/scenario/scenario.hpp"

namespace hitchpilot::io {

/// A scenario that cannot be used. what() reads "FILE: FIELD: reason", e.g.
/// "scenarios/docking.json: vehicle.trailer_wheelbase: must be a number > 0".
class ScenarioError : public std::runtime_error {
 public:
  /// In what(), control characters of the file and field (a key is the
  /// file's text) are shown as \xNN, so no message can drive a terminal;
  /// file() and field() keep them.
  ScenarioError(std::string file, std::string field, const std::string& reason);
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }

 private:
  std::string file_, field_;
};

/// Parses and fully validates a scenario (including that its path can be
/// built, its controller parameters resolve and the vehicle can follow the
/// path: an error of check_feasibility() is refused here, naming the
/// segment). Bounded in time and memory for any input (limits in
/// docs/scenario-format-extensions.md). `source` names it in errors.
Scenario parse_scenario(const std::string& json_text, const std::string& source);

/// Checks a parsed scenario whose controller or plant was replaced since
/// (`--controller`, `--plant`): everything parse_scenario checks that the
/// new controller or plant adds (the NMPC's derived parameters, a plant's
/// own limits). Throws ScenarioError naming `source` and the field.
void check_scenario_runs(const Scenario& sc, const std::string& source);

/// The feasibility findings of a valid scenario's path (check_feasibility
/// with its vehicle, control point and controller limit). After
/// parse_scenario only warnings remain. Throws PathError if the path cannot
/// be built (never, for a parsed scenario).
FeasibilityReport scenario_feasibility(const Scenario& sc);

/// The text of a scenario file, read once (a pipe or /dev/stdin too), at most
/// the format's size limit. Throws ScenarioError (field "file").
std::string read_scenario_text(const std::string& path);

/// read_scenario_text, then parse_scenario. Throws ScenarioError (field
/// "file" when unreadable).
Scenario load_scenario_file(const std::string& path);

/// `s` safe to print to a terminal: control characters as \xNN (a scenario
/// name may hold any JSON string).
std::string printable_text(std::string_view s);

}  // namespace hitchpilot::io
