#include "hitchpilot/io/run_reader.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string_view>

#include "hitchpilot/io/run_output.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/vehicle/kinematic_model.hpp"
#include "text_util.hpp"

namespace hitchpilot::io {

namespace {

std::string in_quotes_printable(const std::string& s) {
  std::string out(1, '"');
  out += detail::printable(s, true);
  out += '"';
  return out;
}

namespace fs = std::filesystem;
using json = nlohmann::json;

// A trace is one row per control step; 2 GiB is far beyond any run the
// scenario limits allow (5 million rows of ~160 bytes) and keeps a wrong file
// from exhausting memory.
constexpr std::uintmax_t kMaxTraceBytes = std::uintmax_t{2} << 30;
constexpr std::uintmax_t kMaxJsonBytes = std::uintmax_t{64} << 20;

std::string read_file(const fs::path& p, std::uintmax_t max_bytes) {
  std::error_code ec;
  const fs::file_status st = fs::status(p, ec);
  if (ec || !fs::exists(st)) throw RunReadError(p.string() + ": cannot read: no such file");
  if (fs::is_directory(st)) throw RunReadError(p.string() + ": cannot read: is a folder");
  const std::uintmax_t size = fs::file_size(p, ec);
  if (!ec && size > max_bytes)
    throw RunReadError(p.string() + ": is " + std::to_string(size) + " bytes, more than the " +
                       std::to_string(max_bytes) + " this reader accepts");
  std::ifstream in(p, std::ios::binary);
  if (!in) throw RunReadError(p.string() + ": cannot read: permission denied or unreadable");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw RunReadError(p.string() + ": cannot read: I/O error");
  return text.str();
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

// The columns the reader uses. The first ten are the spec's and required.
enum Column : int {
  kT, kX, kY, kHeading, kArticulation, kSteer, kSpeed, kMode, kLateral, kHeadingError,
  kSteerCommand, kSpeedCommand, kArticulationTarget, kSegment, kControlX, kControlY, kColumnCount
};
constexpr int kRequiredColumns = kHeadingError + 1;
constexpr std::array<std::string_view, kColumnCount> kColumnNames = {
    "t", "x", "y", "heading", "articulation", "steer", "speed", "mode", "lateral_error", "heading_error",
    "steer_command", "speed_command", "articulation_target", "segment", "control_x", "control_y"};

std::optional<DrivingMode> parse_mode(std::string_view s) {
  if (s == "forward") return DrivingMode::kForward;
  if (s == "backward") return DrivingMode::kBackward;
  if (s == "correction") return DrivingMode::kCorrection;
  if (s == "stopped") return DrivingMode::kStopped;
  return std::nullopt;
}

std::string where(const std::string& source, std::size_t line) { return source + ":" + std::to_string(line); }

// --- summary.json ---------------------------------------------------------

const json& member(const json& obj, const std::string& key, const std::string& field, const std::string& source) {
  const auto it = obj.find(key);
  if (it == obj.end()) throw RunReadError(source + ": " + field + ": missing");
  return *it;
}

double number_field(const json& obj, const std::string& key, const std::string& prefix, const std::string& source) {
  const std::string field = prefix.empty() ? key : prefix + "." + key;
  const json& v = member(obj, key, field, source);
  if (!v.is_number()) throw RunReadError(source + ": " + field + ": must be a number");
  return v.get<double>();
}

bool bool_field(const json& obj, const std::string& key, const std::string& source) {
  const json& v = member(obj, key, key, source);
  if (!v.is_boolean()) throw RunReadError(source + ": " + key + ": must be true or false");
  return v.get<bool>();
}

std::string string_field(const json& obj, const std::string& key, const std::string& source) {
  const json& v = member(obj, key, key, source);
  if (!v.is_string()) throw RunReadError(source + ": " + key + ": must be a string");
  return v.get<std::string>();
}

ErrorStats stats_field(const json& obj, const std::string& key, const std::string& source) {
  const json& v = member(obj, key, key, source);
  if (!v.is_object()) throw RunReadError(source + ": " + key + ": must be an object");
  ErrorStats s;
  s.rms = number_field(v, "rms", key, source);
  s.max_abs = number_field(v, "max_abs", key, source);
  s.final_abs = number_field(v, "final", key, source);
  s.steady_state = number_field(v, "steady_state", key, source);
  return s;
}

}  // namespace

RunSummary parse_summary_json(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw RunReadError(source + ": json: not valid JSON at byte " + std::to_string(e.byte) + ": " +
                       detail::parse_error_reason(e));
  }
  if (!j.is_object()) throw RunReadError(source + ": json: the top level must be an object");
  RunSummary s;
  s.scenario = string_field(j, "scenario", source);
  s.controller = string_field(j, "controller", source);
  s.plant = string_field(j, "plant", source);
  s.reached_end = bool_field(j, "reached_end", source);
  s.jackknifed = bool_field(j, "jackknifed", source);
  s.sim_time_s = number_field(j, "sim_time", "", source);
  const double corrections = number_field(j, "corrections", "", source);
  if (corrections < 0 || corrections != std::floor(corrections) || corrections > 1e9)
    throw RunReadError(source + ": corrections: must be a whole number >= 0");
  s.corrections = static_cast<int>(corrections);
  s.lateral_error = stats_field(j, "lateral_error", source);
  s.heading_error = stats_field(j, "heading_error", source);
  const json& step = member(j, "step_time_us", "step_time_us", source);
  if (!step.is_object()) throw RunReadError(source + ": step_time_us: must be an object");
  s.step_time_us.median = number_field(step, "median", "step_time_us", source);
  s.step_time_us.p99 = number_field(step, "p99", "step_time_us", source);
  // end_reason is the project's extension; a summary from elsewhere may lack it.
  if (const auto it = j.find("end_reason"); it != j.end()) {
    if (!it->is_string()) throw RunReadError(source + ": end_reason: must be a string");
    s.end_reason = it->get<std::string>();
  }
  if (j.contains("end_distance")) s.end_distance_m = number_field(j, "end_distance", "", source);
  if (j.contains("end_retries")) {
    const double retries = number_field(j, "end_retries", "", source);
    if (retries < 0 || retries != std::floor(retries) || retries > 1e9)
      throw RunReadError(source + ": end_retries: must be a whole number >= 0");
    s.end_retries = static_cast<int>(retries);
  }
  if (const auto it = j.find("solver"); it != j.end()) {
    if (!it->is_object()) throw RunReadError(source + ": solver: must be an object");
    auto count = [&](const char* key) {
      const double v = number_field(*it, key, "solver", source);
      if (v < 0 || v != std::floor(v) || v > 1e15)
        throw RunReadError(source + ": solver." + key + ": must be a whole number >= 0");
      return static_cast<long>(v);
    };
    s.solver = SolverCounts{count("solves"), count("failures"), count("not_converged"), count("cold_starts"),
                            count("iterations")};
  }
  return s;
}

std::vector<TraceRow> parse_trace_csv(const std::string& text, const std::string& source) {
  std::string_view rest(text);
  std::size_t line_no = 0;
  auto next_line = [&rest, &line_no]() -> std::optional<std::string_view> {
    if (rest.empty()) return std::nullopt;
    const std::size_t nl = rest.find('\n');
    std::string_view line = rest.substr(0, nl);
    rest = nl == std::string_view::npos ? std::string_view{} : rest.substr(nl + 1);
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  };
  auto split = [](std::string_view line, std::vector<std::string_view>& fields) {
    fields.clear();
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      fields.push_back(trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
  };

  const auto header = next_line();
  if (!header || trim(*header).empty()) throw RunReadError(where(source, 1) + ": no header row");
  std::vector<std::string_view> fields;
  split(*header, fields);
  const std::size_t width = fields.size();
  std::array<int, kColumnCount> index;
  index.fill(-1);
  for (std::size_t i = 0; i < fields.size(); ++i)
    for (int c = 0; c < kColumnCount; ++c)
      if (fields[i] == kColumnNames[c]) {
        if (index[c] >= 0)
          throw RunReadError(where(source, 1) + ": column " + std::string(kColumnNames[c]) + " appears twice");
        index[c] = static_cast<int>(i);
      }
  for (int c = 0; c < kRequiredColumns; ++c)
    if (index[c] < 0)
      throw RunReadError(where(source, 1) + ": missing column " + std::string(kColumnNames[c]) +
                         " (scenario-format.md requires t, x, y, heading, articulation, steer, speed, mode, "
                         "lateral_error, heading_error)");

  std::vector<TraceRow> rows;
  rows.reserve(text.size() / 150 + 1);
  while (const auto line = next_line()) {
    if (line->empty() && rest.empty()) break;  // the newline that ends the last row
    split(*line, fields);
    if (fields.size() != width)
      throw RunReadError(where(source, line_no) + ": " + std::to_string(fields.size()) + " fields, the header has " +
                         std::to_string(width));
    auto number = [&](int c, double fallback) -> double {
      if (index[c] < 0) return fallback;
      const std::string_view f = fields[static_cast<std::size_t>(index[c])];
      double v = 0.0;
      const auto r = std::from_chars(f.data(), f.data() + f.size(), v);
      if (f.empty() || r.ec != std::errc() || r.ptr != f.data() + f.size())
        throw RunReadError(where(source, line_no) + ": column " + std::string(kColumnNames[c]) + ": \"" +
                           std::string(f) + "\" is not a number");
      return v;
    };
    TraceRow r;
    r.t_s = number(kT, 0.0);
    r.state.x_m = number(kX, 0.0);
    r.state.y_m = number(kY, 0.0);
    r.state.heading_rad = number(kHeading, 0.0);
    r.state.articulation_rad = number(kArticulation, 0.0);
    r.steer_rad = number(kSteer, 0.0);
    r.speed_mps = number(kSpeed, 0.0);
    const std::string_view mode = fields[static_cast<std::size_t>(index[kMode])];
    const auto m = parse_mode(mode);
    if (!m)
      throw RunReadError(where(source, line_no) + ": column mode: \"" + std::string(mode) +
                         "\" is not one of forward, backward, correction, stopped");
    r.mode = *m;
    r.lateral_error_m = number(kLateral, 0.0);
    r.heading_error_rad = number(kHeadingError, 0.0);
    r.steer_command_rad = number(kSteerCommand, 0.0);
    r.speed_command_mps = number(kSpeedCommand, 0.0);
    r.articulation_target_rad = number(kArticulationTarget, 0.0);
    const double segment = number(kSegment, 0.0);
    if (!(segment >= 0 && segment < 1e9 && segment == std::floor(segment)))
      throw RunReadError(where(source, line_no) + ": column segment: must be a whole number >= 0");
    r.segment = static_cast<std::size_t>(segment);
    r.control_point.x_m = number(kControlX, std::nan(""));
    r.control_point.y_m = number(kControlY, std::nan(""));
    r.control_point.heading_rad = r.state.trailer_heading();
    if (!rows.empty() && !(r.t_s >= rows.back().t_s))
      throw RunReadError(where(source, line_no) + ": column t: time goes backwards");
    rows.push_back(r);
  }
  if (rows.empty()) throw RunReadError(source + ": no data rows after the header");
  return rows;
}

RunData read_run_dir(const std::string& dir, const std::string& scenario_override) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec))
    throw RunReadError(dir + ": not a run folder (" + (fs::exists(root, ec) ? "not a folder" : "no such folder") +
                       ")");
  RunData run;
  run.dir = dir;

  const fs::path summary_path = root / "summary.json";
  run.summary = parse_summary_json(read_file(summary_path, kMaxJsonBytes), summary_path.string());

  run.scenario_file = scenario_override.empty() ? (root / kRunScenarioFile).string() : scenario_override;
  if (scenario_override.empty() && !fs::exists(run.scenario_file, ec))
    throw RunReadError(run.scenario_file +
                       ": cannot read: no such file (runs written before `hitchpilot run` kept a copy of the "
                       "scenario need --scenario FILE, the scenario they were run from)");
  try {
    run.scenario = load_scenario_file(run.scenario_file);
  } catch (const ScenarioError& e) {
    throw RunReadError(e.what());
  }
  // The path and the vehicle drawn must be the run's: another scenario's
  // would be drawn under this run's errors without a sign of it.
  if (run.scenario.name != run.summary.scenario)
    throw RunReadError(run.scenario_file + ": name: is " + in_quotes_printable(run.scenario.name) + ", but " +
                       summary_path.string() + " is a run of " + in_quotes_printable(run.summary.scenario) +
                       (scenario_override.empty() ? "" : "; give --scenario the file that run was made from"));

  const fs::path trace_path = root / "trace.csv";
  run.trace = parse_trace_csv(read_file(trace_path, kMaxTraceBytes), trace_path.string());
  for (TraceRow& r : run.trace)
    if (std::isnan(r.control_point.x_m) || std::isnan(r.control_point.y_m)) {
      // Another writer's trace without our extra columns: the control point
      // follows from the state, exactly as the simulation computes it.
      r.control_point =
          trailer_point_pose(run.scenario.vehicle, r.state, run.scenario.predictive.tracking.control_offset_m);
      run.control_point_from_trace = false;
    }
  return run;
}

}  // namespace hitchpilot::io
