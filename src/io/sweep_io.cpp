#include "hitchpilot/io/sweep_io.hpp"

#include <algorithm>
#include <cstring>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <system_error>

#include "hitchpilot/io/run_output.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/path/feasibility.hpp"
#include "text_util.hpp"

namespace hitchpilot::io {

SweepSpecError::SweepSpecError(std::string file, std::string field, const std::string& reason)
    : std::runtime_error(detail::file_field_message(file, field, reason)),
      file_(std::move(file)),
      field_(std::move(field)) {}

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

// A typo must not start a week of CPU: far more samples than any sweep
// needs, few enough that the rows fit in memory (about 1 KiB each).
constexpr std::size_t kMaxRuns = 10'000'000;
constexpr std::uintmax_t kMaxSpecBytes = 1u << 20;
constexpr const char* kRunsFile = "runs.csv";
constexpr const char* kAggregateFile = "aggregate.json";
constexpr const char* kSpecFile = "spec.json";
constexpr const char* kShardFile = "shard.json";
constexpr const char* kTimingFile = "timing.json";
constexpr const char* kWorstDir = "worst";

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + p.string());
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw std::runtime_error("cannot read " + p.string() + ": I/O error");
  return s.str();
}

std::string fnv1a64_hex(const std::vector<std::string>& parts) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const std::string& part : parts) {
    // The length first, so ("ab", "c") and ("a", "bc") hash differently.
    const std::string framed = std::to_string(part.size()) + ":" + part;
    for (const char c : framed) {
      h ^= static_cast<unsigned char>(c);
      h *= 0x100000001b3ULL;
    }
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// ---------------------------------------------------------------- the spec

// Parses JSON, refusing repeated keys (nlohmann would keep the last silently).
json parse_json_strict(const std::string& text, const std::string& source) {
  std::vector<std::set<std::string>> keys;
  std::vector<std::string> path;
  std::optional<std::string> duplicate;
  json::parser_callback_t cb = [&](int depth, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    if (event == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
    if (event == json::parse_event_t::key && !keys.empty() && !duplicate) {
      const std::string k = parsed.get<std::string>();
      if (!keys.back().insert(k).second) duplicate = k;
    }
    (void)depth;
    return true;
  };
  json doc;
  try {
    doc = json::parse(text, cb, true, false);
  } catch (const json::exception& e) {
    std::string why = e.what();
    if (const auto close = why.find("] "); why.rfind("[json.exception", 0) == 0 && close != std::string::npos)
      why = why.substr(close + 2);
    throw SweepSpecError(source, "json", "not valid JSON: " + why);
  }
  if (duplicate) throw SweepSpecError(source, *duplicate, "appears twice in the same object");
  return doc;
}

class SpecParser {
 public:
  SpecParser(std::string source, fs::path base_dir) : source_(std::move(source)), base_dir_(std::move(base_dir)) {}

  SweepInput parse(json doc, std::optional<std::size_t> runs_override) {
    if (!doc.is_object()) fail("json", "a sweep spec must be a JSON object");
    allow(doc, "", {"name", "description", "seed", "runs", "controllers", "plants", "paths", "vehicle", "start",
                    "speed", "measurement", "disturbance", "duration", "controller"});
    SweepInput in;
    SweepSpec& s = in.spec;
    s.name = string(required(doc, "", "name"), "name");
    // The name becomes part of the replay files' descriptions and the output.
    if (s.name.empty() || s.name.size() > 100 || s.name.find_first_of("/\\\"") != std::string::npos ||
        detail::has_control_character(s.name))
      fail("name", "must be 1 to 100 characters without / \\ \" or control characters");
    if (doc.contains("description")) string(doc["description"], "description");
    s.seed = unsigned_integer(required(doc, "", "seed"), "seed", std::numeric_limits<std::uint64_t>::max());
    // The spec's own count is checked even when overridden: a file that only
    // runs with --runs is not a spec (a later run without it would fail). The
    // override is what ran, so it is what spec.json records and the hash covers.
    s.runs = static_cast<std::size_t>(unsigned_integer(required(doc, "", "runs"), "runs", kMaxRuns, 1));
    if (runs_override) s.runs = *runs_override, doc["runs"] = *runs_override;
    s.controllers = names(required(doc, "", "controllers"), "controllers");
    s.plants = names(required(doc, "", "plants"), "plants");
    paths(required(doc, "", "paths"), in);

    if (doc.contains("vehicle")) {
      const json& v = doc["vehicle"];
      allow(v, "vehicle", {"tractor_wheelbase", "trailer_wheelbase", "hitch_offset", "max_steer", "max_steer_rate"});
      s.tractor_wheelbase_m = range(v, "vehicle", "tractor_wheelbase");
      s.trailer_wheelbase_m = range(v, "vehicle", "trailer_wheelbase");
      s.hitch_offset_m = range(v, "vehicle", "hitch_offset");
      s.max_steer_rad = range(v, "vehicle", "max_steer");
      s.max_steer_rate_radps = range(v, "vehicle", "max_steer_rate");
    }
    if (doc.contains("start")) {
      const json& v = doc["start"];
      allow(v, "start", {"lateral_offset", "heading_offset", "articulation"});
      s.lateral_offset_m = range(v, "start", "lateral_offset");
      s.heading_offset_rad = range(v, "start", "heading_offset");
      s.articulation_rad = range(v, "start", "articulation");
    }
    s.speed_mps = range(doc, "", "speed");
    if (doc.contains("measurement")) {
      const json& v = doc["measurement"];
      allow(v, "measurement", {"position_noise", "heading_noise", "articulation_noise", "delay", "actuation_delay"});
      s.position_noise_m = range(v, "measurement", "position_noise");
      s.heading_noise_rad = range(v, "measurement", "heading_noise");
      s.articulation_noise_rad = range(v, "measurement", "articulation_noise");
      s.delay_s = range(v, "measurement", "delay");
      s.actuation_delay_s = range(v, "measurement", "actuation_delay");
    }
    if (doc.contains("disturbance")) {
      const json& v = doc["disturbance"];
      allow(v, "disturbance", {"kind", "push", "kick", "time_fraction"});
      if (v.contains("kind")) {
        const std::string k = string(v["kind"], "disturbance.kind");
        if (k == "either") s.disturbance_kind = SweepSpec::DisturbanceKind::kEither;
        else if (k == "both") s.disturbance_kind = SweepSpec::DisturbanceKind::kBoth;
        else fail("disturbance.kind", "must be \"either\" (a push or a kick) or \"both\", got \"" + k + "\"");
      }
      s.push_m = range(v, "disturbance", "push");
      s.kick_rad = range(v, "disturbance", "kick");
      if (auto t = range(v, "disturbance", "time_fraction")) s.disturbance_time_fraction = *t;
      if (!s.push_m && !s.kick_rad) fail("disturbance", "needs \"push\" (m) or \"kick\" (rad)");
    }
    if (doc.contains("controller")) controller(doc["controller"], in);
    if (doc.contains("duration")) {
      const json& v = doc["duration"];
      allow(v, "duration", {"factor", "per_stop"});
      if (v.contains("factor")) s.duration_factor = number(v["factor"], "duration.factor");
      if (v.contains("per_stop")) s.duration_per_stop_s = number(v["per_stop"], "duration.per_stop");
    }
    // Limits of the scenario format, so that every worst case replays.
    check_max(s.push_m, "disturbance.push", 5.0);
    check_max(s.kick_rad, "disturbance.kick", 0.5);
    check_max(s.disturbance_time_fraction, "disturbance.time_fraction", 1.0);
    check_max(s.speed_mps, "speed", 30.0);
    check_max(s.tractor_wheelbase_m, "vehicle.tractor_wheelbase", 100.0);
    check_max(s.trailer_wheelbase_m, "vehicle.trailer_wheelbase", 100.0);
    check_max(s.max_steer_rate_radps, "vehicle.max_steer_rate", 10.0);
    // Bounds that keep a sample within the scenario format's duration and
    // knot limits for any sane speed, and a run's memory bounded.
    if (s.scenarios.empty() && s.random_paths.segment_length_m.max > 1000.0)
      fail("paths.segment_length", "must be at most 1000 m");
    if (s.duration_factor > 100.0) fail("duration.factor", "must be at most 100");
    if (s.duration_per_stop_s > 3600.0) fail("duration.per_stop", "must be at most 3600 s");

    if (const std::string e = s.validate(); !e.empty()) {
      const auto colon = e.find(": ");
      fail(e.substr(0, colon), colon == std::string::npos ? e : e.substr(colon + 2));
    }
    in.spec_json = doc.dump(2) + "\n";
    std::vector<std::string> parts{in.spec_json};
    parts.insert(parts.end(), in.scenario_texts.begin(), in.scenario_texts.end());
    in.spec_hash = fnv1a64_hex(parts);
    return in;
  }

 private:
  [[noreturn]] void fail(const std::string& field, const std::string& reason) const {
    throw SweepSpecError(source_, field, reason);
  }
  static std::string child(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  void allow(const json& j, const std::string& path, std::initializer_list<const char*> keys) const {
    if (!j.is_object()) fail(path.empty() ? "json" : path, "must be an object");
    for (const auto& item : j.items()) {
      if (std::find_if(keys.begin(), keys.end(), [&](const char* k) { return item.key() == k; }) != keys.end())
        continue;
      std::string accepted;
      for (const char* k : keys) accepted += (accepted.empty() ? "" : ", ") + std::string(k);
      fail(child(path, item.key()), "unknown field; accepted here: " + accepted);
    }
  }
  const json& required(const json& j, const std::string& path, const char* key) const {
    if (!j.contains(key)) fail(child(path, key), "is required");
    return j[key];
  }
  std::string string(const json& j, const std::string& field) const {
    if (!j.is_string()) fail(field, "must be a string");
    return j.get<std::string>();
  }
  double number(const json& j, const std::string& field) const {
    if (!j.is_number()) fail(field, "must be a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(field, "must be a finite number");
    return v;
  }
  std::uint64_t unsigned_integer(const json& j, const std::string& field, std::uint64_t max,
                                 std::uint64_t min = 0) const {
    std::string range = "[";  // appended, not "[" + ...: GCC 12 warns falsely (-Wrestrict) on the latter
    range += std::to_string(min);
    range += ", ";
    range += std::to_string(max);
    range += "]";
    if (j.is_number_unsigned()) {
      const auto v = j.get<std::uint64_t>();
      if (v > max) fail(field, "must be at most " + std::to_string(max));
      if (v < min) fail(field, "must be at least " + std::to_string(min));
      return v;
    }
    if (j.is_number_integer()) fail(field, "must be a whole number in " + range);
    if (j.is_number_float()) {
      const double v = j.get<double>();
      // 1000.0 is 1000 (tools write floats); above 2^53 a float is no longer exact.
      if (std::isfinite(v) && v >= static_cast<double>(min) && v == std::floor(v) && v <= 9007199254740992.0 &&
          v <= static_cast<double>(max))
        return static_cast<std::uint64_t>(v);
      fail(field, "must be a whole number in " + range);
    }
    fail(field, "must be a whole number");
  }
  std::vector<std::string> names(const json& j, const std::string& field) const {
    if (!j.is_array() || j.empty()) fail(field, "must be a non-empty array of names");
    std::vector<std::string> out;
    for (std::size_t i = 0; i < j.size(); ++i) out.push_back(string(j[i], field + "[" + std::to_string(i) + "]"));
    return out;
  }
  // A range is a number (a constant) or [min, max].
  std::optional<Range> range(const json& parent, const std::string& path, const char* key) const {
    if (!parent.contains(key)) return std::nullopt;
    const json& j = parent[key];
    const std::string field = child(path, key);
    if (j.is_number()) {
      const double v = number(j, field);
      return Range{v, v};
    }
    if (!j.is_array() || j.size() != 2) fail(field, "must be a number or [min, max]");
    const Range r{number(j[0], field + "[0]"), number(j[1], field + "[1]")};
    if (r.min > r.max) fail(field, "min must not exceed max");
    return r;
  }
  void check_max(const std::optional<Range>& r, const std::string& field, double max) const {
    char limit[32];
    std::snprintf(limit, sizeof limit, "%g", max);
    if (r && r->max > max) fail(field, std::string("must be at most ") + limit + " (the scenario format's limit)");
  }
  void check_max(const Range& r, const std::string& field, double max) const { check_max(std::optional<Range>(r), field, max); }

  // Controller parameters for every sample of a random-path sweep, read by
  // the scenario parser itself so they mean and are checked exactly as in a
  // scenario file's "controller" object.
  void controller(const json& c, SweepInput& in) const {
    if (!in.spec.scenarios.empty())
      fail("controller", "applies to random paths only; base scenarios carry their own controller parameters");
    if (!c.is_object()) fail("controller", "must be an object of controller parameters");
    if (c.contains("name")) fail("controller.name", "the controllers are named in \"controllers\"");
    const Scenario& base = in.spec.random_base;
    const VehicleGeometry& g = base.vehicle;
    const json probe = {{"name", "sweep-controller"},
                        {"vehicle",
                         {{"tractor_wheelbase", g.tractor_wheelbase_m},
                          {"trailer_wheelbase", g.trailer_wheelbase_m},
                          {"hitch_offset", g.hitch_offset_m},
                          {"max_steer", g.max_steer_rad},
                          {"max_steer_rate", g.max_steer_rate_radps}}},
                        {"path", json::array({{{"direction", "forward"},
                                               {"knots", json::array({json::array({0, 0, 0, 0}),
                                                                      json::array({10, 0, 0, 0})})}}})},
                        {"start", {{"trailer", json::array({0, 0, 0})}, {"articulation", 0}}},
                        // The fastest speed drawn: a creep speed is checked
                        // against it; each sample then creeps no faster than
                        // its own speed (sampling.cpp), and its replay says so.
                        {"speed", in.spec.speed_mps ? in.spec.speed_mps->max : base.speed_mps},
                        {"duration", 60},
                        {"controller", c}};
    try {
      const Scenario sc = parse_scenario(probe.dump(), source_);
      in.spec.random_base.predictive = sc.predictive;
      in.spec.random_base.baseline = sc.baseline;
    } catch (const ScenarioError& e) {
      // The field as the scenario parser names it ("controller.horizon").
      fail(e.field(), e.what() + std::min(std::strlen(e.what()), source_.size() + e.field().size() + 4));
    }
    in.controller_json = c.dump();
  }

  void paths(const json& j, SweepInput& in) const {
    if (!j.is_object()) fail("paths", "must be an object with \"source\": \"random\" or \"scenarios\"");
    if (!j.contains("source")) fail("paths.source", "is required: \"random\" or \"scenarios\"");
    const std::string src = string(j["source"], "paths.source");
    SweepSpec& s = in.spec;
    if (src == "random") {
      allow(j, "paths", {"source", "segments", "segment_length", "min_trailer_lengths", "cusp_probability",
                         "backward_probability", "forward_articulation_fraction", "backward_articulation_fraction"});
      RandomPathSpec& r = s.random_paths;
      if (auto seg = range(j, "paths", "segments")) {
        if (seg->min != std::floor(seg->min) || seg->max != std::floor(seg->max) || seg->min < 1 || seg->max > 10)
          fail("paths.segments", "must be whole numbers in [1, 10]");
        r.min_segments = static_cast<int>(seg->min);
        r.max_segments = static_cast<int>(seg->max);
      }
      if (auto len = range(j, "paths", "segment_length")) r.segment_length_m = *len;
      auto fraction = [&](const char* key, double& out) {
        if (j.contains(key)) out = number(j[key], std::string("paths.") + key);
      };
      fraction("min_trailer_lengths", r.min_trailer_lengths);
      fraction("cusp_probability", r.cusp_probability);
      fraction("backward_probability", r.backward_probability);
      fraction("forward_articulation_fraction", r.forward_articulation_fraction);
      fraction("backward_articulation_fraction", r.backward_articulation_fraction);
      return;
    }
    if (src != "scenarios") fail("paths.source", "must be \"random\" or \"scenarios\", got \"" + src + "\"");
    allow(j, "paths", {"source", "scenarios", "choice"});
    const json& list = required(j, "paths", "scenarios");
    if (!list.is_array() || list.empty()) fail("paths.scenarios", "must be a non-empty array of scenario files");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string field = "paths.scenarios[" + std::to_string(i) + "]";
      const fs::path p = base_dir_ / string(list[i], field);
      try {
        s.scenarios.push_back(load_scenario_file(p.string()));
      } catch (const ScenarioError& e) {
        fail(field, e.what());
      }
      in.scenario_texts.push_back(read_file(p));
    }
    if (j.contains("choice")) {
      const std::string c = string(j["choice"], "paths.choice");
      if (c == "round-robin") s.choice = SweepSpec::Choice::kRoundRobin;
      else if (c == "uniform") s.choice = SweepSpec::Choice::kUniform;
      else fail("paths.choice", "must be \"round-robin\" or \"uniform\", got \"" + c + "\"");
    }
  }

  std::string source_;
  fs::path base_dir_;
};

// ---------------------------------------------------------------- runs.csv

void put_number(std::string& out, double v) {
  char buf[64];
  // No precision: the shortest text that reads back as exactly v.
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}

// Column name, then how to write and read it: one table, so the writer and
// the reader cannot disagree on the order.
struct Column {
  const char* name;
  enum Kind { kSize, kInt, kDouble, kBool, kText } kind;
  std::size_t SweepRow::*size = nullptr;
  int SweepRow::*integer = nullptr;
  double SweepRow::*number = nullptr;
  bool SweepRow::*flag = nullptr;
  std::string SweepRow::*text = nullptr;
  double ErrorStats::*stat = nullptr;
  ErrorStats SweepRow::*stats = nullptr;
};

Column size_col(const char* n, std::size_t SweepRow::*m) { return {n, Column::kSize, m}; }
Column int_col(const char* n, int SweepRow::*m) { return {n, Column::kInt, nullptr, m}; }
Column num_col(const char* n, double SweepRow::*m) { return {n, Column::kDouble, nullptr, nullptr, m}; }
Column bool_col(const char* n, bool SweepRow::*m) { return {n, Column::kBool, nullptr, nullptr, nullptr, m}; }
Column text_col(const char* n, std::string SweepRow::*m) {
  return {n, Column::kText, nullptr, nullptr, nullptr, nullptr, m};
}
Column stat_col(const char* n, ErrorStats SweepRow::*s, double ErrorStats::*m) {
  Column c{n, Column::kDouble};
  c.stats = s;
  c.stat = m;
  return c;
}

const std::vector<Column>& columns() {
  static const std::vector<Column> cols = {
      size_col("index", &SweepRow::index),
      text_col("controller", &SweepRow::controller),
      text_col("plant", &SweepRow::plant),
      text_col("source", &SweepRow::source),
      int_col("segments", &SweepRow::segments),
      int_col("cusps", &SweepRow::cusps),
      num_col("path_length", &SweepRow::path_length_m),
      num_col("tractor_wheelbase", &SweepRow::tractor_wheelbase_m),
      num_col("trailer_wheelbase", &SweepRow::trailer_wheelbase_m),
      num_col("hitch_offset", &SweepRow::hitch_offset_m),
      num_col("max_steer", &SweepRow::max_steer_rad),
      num_col("max_steer_rate", &SweepRow::max_steer_rate_radps),
      num_col("lateral_offset", &SweepRow::lateral_offset_m),
      num_col("heading_offset", &SweepRow::heading_offset_rad),
      num_col("articulation", &SweepRow::articulation_rad),
      num_col("speed", &SweepRow::speed_mps),
      num_col("position_noise", &SweepRow::position_noise_m),
      num_col("heading_noise", &SweepRow::heading_noise_rad),
      num_col("articulation_noise", &SweepRow::articulation_noise_rad),
      num_col("delay", &SweepRow::delay_s),
      num_col("actuation_delay", &SweepRow::actuation_delay_s),
      num_col("disturbance_t", &SweepRow::disturbance_t_s),
      num_col("push", &SweepRow::push_m),
      num_col("kick", &SweepRow::kick_rad),
      num_col("duration", &SweepRow::duration_s),
      bool_col("success", &SweepRow::success),
      bool_col("reached_end", &SweepRow::reached_end),
      bool_col("jackknifed", &SweepRow::jackknifed),
      text_col("end_reason", &SweepRow::end_reason),
      int_col("corrections", &SweepRow::corrections),
      int_col("end_retries", &SweepRow::end_retries),
      num_col("sim_time", &SweepRow::sim_time_s),
      num_col("end_distance", &SweepRow::end_distance_m),
      stat_col("lateral_rms", &SweepRow::lateral_error, &ErrorStats::rms),
      stat_col("lateral_max", &SweepRow::lateral_error, &ErrorStats::max_abs),
      stat_col("lateral_final", &SweepRow::lateral_error, &ErrorStats::final_abs),
      stat_col("lateral_steady", &SweepRow::lateral_error, &ErrorStats::steady_state),
      stat_col("heading_rms", &SweepRow::heading_error, &ErrorStats::rms),
      stat_col("heading_max", &SweepRow::heading_error, &ErrorStats::max_abs),
      stat_col("heading_final", &SweepRow::heading_error, &ErrorStats::final_abs),
      stat_col("heading_steady", &SweepRow::heading_error, &ErrorStats::steady_state),
  };
  return cols;
}

std::string header() {
  std::string h;
  for (const Column& c : columns()) h += (h.empty() ? "" : ",") + std::string(c.name);
  return h + "\n";
}

// RFC 4180 fields of every record, quotes and doubled quotes undone.
std::vector<std::vector<std::string>> split_csv(const std::string& text, const std::string& source) {
  std::vector<std::vector<std::string>> records;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false, at_start = true;
  std::size_t line = 1;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') field += '"', ++i;
      else if (c == '"') quoted = false;
      else field += c, line += c == '\n';
      continue;
    }
    if (c == '"' && at_start) {
      quoted = true;
      at_start = false;
    } else if (c == ',') {
      record.push_back(std::move(field));
      field.clear();
      at_start = true;
    } else if (c == '\n') {
      record.push_back(std::move(field));
      field.clear();
      records.push_back(std::move(record));
      record.clear();
      at_start = true;
      ++line;
    } else if (c != '\r') {
      field += c;
      at_start = false;
    }
  }
  if (quoted) throw std::runtime_error(source + ": line " + std::to_string(line) + ": unterminated quoted field");
  if (!field.empty() || !record.empty()) {
    record.push_back(std::move(field));
    records.push_back(std::move(record));
  }
  return records;
}

}  // namespace

SweepInput parse_sweep_spec(const std::string& json_text, const std::string& source, const std::string& base_dir,
                            std::optional<std::size_t> runs_override) {
  if (runs_override && (*runs_override == 0 || *runs_override > kMaxRuns))
    throw SweepSpecError(source, "runs", "the override must be in [1, " + std::to_string(kMaxRuns) + "]");
  return SpecParser(source, base_dir).parse(parse_json_strict(json_text, source), runs_override);
}

SweepInput load_sweep_spec(const std::string& path, std::optional<std::size_t> runs_override) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw SweepSpecError(path, "file", "cannot read: no such file");
  if (fs::is_directory(path, ec)) throw SweepSpecError(path, "file", "cannot read: is a directory");
  if (fs::file_size(path, ec) > kMaxSpecBytes)
    throw SweepSpecError(path, "file", "larger than " + std::to_string(kMaxSpecBytes) + " bytes");
  std::string text;
  try {
    text = read_file(path);
  } catch (const std::runtime_error&) {
    throw SweepSpecError(path, "file", "cannot read: permission denied or unreadable");
  }
  return parse_sweep_spec(text, path, fs::path(path).parent_path().string(), runs_override);
}

ShardInfo shard_info(const SweepInput& in, std::size_t k, std::size_t n) {
  return {k, n, in.spec.name, in.spec_hash, in.spec.runs, in.spec.controllers, in.spec.plants};
}

std::string shard_json(const ShardInfo& s) {
  json j;
  j["shard"] = s.k;
  j["of"] = s.n;
  j["name"] = s.name;
  j["spec_hash"] = s.spec_hash;
  j["runs"] = s.runs;
  j["controllers"] = s.controllers;
  j["plants"] = s.plants;
  return j.dump(2) + "\n";
}

ShardInfo parse_shard_json(const std::string& text, const std::string& source) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw std::runtime_error(source + ": json: not valid JSON");
  }
  auto need = [&](const char* key) -> const json& {
    if (!j.is_object() || !j.contains(key)) throw std::runtime_error(source + ": " + key + ": is required");
    return j[key];
  };
  auto count = [&](const char* key) {
    const json& v = need(key);
    if (!v.is_number_unsigned()) throw std::runtime_error(source + ": " + key + ": must be a whole number");
    return v.get<std::size_t>();
  };
  auto strings = [&](const char* key) {
    const json& v = need(key);
    if (!v.is_array()) throw std::runtime_error(source + ": " + key + ": must be an array of names");
    std::vector<std::string> out;
    for (const json& e : v) {
      if (!e.is_string()) throw std::runtime_error(source + ": " + key + ": must be an array of names");
      out.push_back(e.get<std::string>());
    }
    return out;
  };
  ShardInfo s;
  s.k = count("shard");
  s.n = count("of");
  if (s.k < 1 || s.k > s.n) throw std::runtime_error(source + ": shard: must be in [1, of]");
  if (!need("name").is_string() || !need("spec_hash").is_string())
    throw std::runtime_error(source + ": name, spec_hash: must be strings");
  s.name = j["name"].get<std::string>();
  s.spec_hash = j["spec_hash"].get<std::string>();
  s.runs = count("runs");
  s.controllers = strings("controllers");
  s.plants = strings("plants");
  if (s.controllers.empty() || s.plants.empty())
    throw std::runtime_error(source + ": controllers, plants: must not be empty");
  return s;
}

std::string runs_csv(const std::vector<SweepRow>& rows) {
  std::string out = header();
  out.reserve(out.size() + rows.size() * 420);
  for (const SweepRow& r : rows) {
    bool first = true;
    for (const Column& c : columns()) {
      if (!first) out += ',';
      first = false;
      switch (c.kind) {
        case Column::kSize: out += std::to_string(r.*c.size); break;
        case Column::kInt: out += std::to_string(r.*c.integer); break;
        case Column::kDouble: put_number(out, c.stats ? (r.*c.stats).*c.stat : r.*c.number); break;
        case Column::kBool: out += r.*c.flag ? "true" : "false"; break;
        case Column::kText: detail::append_csv_field(out, r.*c.text); break;
      }
    }
    out += '\n';
  }
  return out;
}

std::vector<SweepRow> parse_runs_csv(const std::string& text, const std::string& source) {
  const auto records = split_csv(text, source);
  const auto& cols = columns();
  if (records.empty()) throw std::runtime_error(source + ": line 1: empty file, expected the header");
  std::vector<std::string> expected;
  for (const Column& c : cols) expected.push_back(c.name);
  if (records[0] != expected)
    throw std::runtime_error(source + ": line 1: the header is not that of a hitchpilot sweep's runs.csv");
  std::vector<SweepRow> rows;
  for (std::size_t n = 1; n < records.size(); ++n) {
    const auto& rec = records[n];
    const std::string where = source + ": line " + std::to_string(n + 1) + ": ";
    if (rec.size() != cols.size())
      throw std::runtime_error(where + std::to_string(rec.size()) + " fields, expected " + std::to_string(cols.size()));
    SweepRow r;
    for (std::size_t i = 0; i < cols.size(); ++i) {
      const Column& c = cols[i];
      const std::string& f = rec[i];
      const char* b = f.data();
      const char* e = f.data() + f.size();
      auto bad = [&](const char* what) {
        throw std::runtime_error(where + c.name + ": expected " + what + ", got \"" + f + "\"");
      };
      switch (c.kind) {
        case Column::kSize: {
          std::size_t v = 0;
          const auto res = std::from_chars(b, e, v);
          if (res.ec != std::errc() || res.ptr != e || f.empty()) bad("a whole number");
          r.*c.size = v;
          break;
        }
        case Column::kInt: {
          int v = 0;
          const auto res = std::from_chars(b, e, v);
          if (res.ec != std::errc() || res.ptr != e || f.empty()) bad("an integer");
          r.*c.integer = v;
          break;
        }
        case Column::kDouble: {
          double v = 0;
          const auto res = std::from_chars(b, e, v);
          if (res.ec != std::errc() || res.ptr != e || f.empty()) bad("a number");
          (c.stats ? (r.*c.stats).*c.stat : r.*c.number) = v;
          break;
        }
        case Column::kBool:
          if (f != "true" && f != "false") bad("true or false");
          r.*c.flag = f == "true";
          break;
        case Column::kText: r.*c.text = f; break;
      }
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

std::string worst_case_file(const WorstCase& w) { return std::string(kWorstDir) + "/" + w.name() + ".json"; }

namespace {

// A worst-case file as a sweep names it: "<index>-<controller>-<plant>.json".
bool is_case_file_name(const std::string& name) {
  constexpr std::string_view kExt = ".json";
  if (name.size() <= kExt.size() || name.compare(name.size() - kExt.size(), kExt.size(), kExt) != 0) return false;
  std::size_t digits = 0;
  while (digits < name.size() && name[digits] >= '0' && name[digits] <= '9') ++digits;
  if (digits == 0 || digits >= name.size() || name[digits] != '-') return false;
  const std::string rest = name.substr(digits + 1, name.size() - kExt.size() - digits - 1);
  for (const std::string& c : controller_names())
    for (const std::string& p : plant_names())
      if (rest == c + "-" + p) return true;
  return false;
}

// The case files of an earlier sweep into the same folder would pass for this
// one's; any other file there is the user's and stays.
void remove_earlier_cases(const std::string& dir, const std::set<std::string>& keep) {
  std::error_code ec;
  const fs::path worst_dir = fs::path(dir) / kWorstDir;
  if (!fs::is_directory(worst_dir, ec)) return;
  for (const auto& entry : fs::directory_iterator(worst_dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (is_case_file_name(name) && !keep.count(name)) fs::remove(entry.path(), ec);
  }
}

}  // namespace

std::string replay_command(const WorstCase& w) {
  return "hitchpilot run " + worst_case_file(w) + " --controller " + w.controller + " --plant " + w.plant +
         " --out replay/" + w.name();
}

namespace {

json quantiles_json(const Quantiles& q) {
  json j;
  j["p50"] = q.p50;
  j["p90"] = q.p90;
  j["p99"] = q.p99;
  j["max"] = q.max;
  return j;
}

json worst_json(const std::vector<WorstCase>& list) {
  json a = json::array();
  for (const WorstCase& w : list) {
    json j;
    j["index"] = w.index;
    j["controller"] = w.controller;
    j["plant"] = w.plant;
    j["reason"] = w.reason;
    j["lateral_max"] = w.lateral_max_m;
    j["end_distance"] = w.end_distance_m;
    j["file"] = worst_case_file(w);
    j["replay"] = replay_command(w);
    a.push_back(j);
  }
  return a;
}

void group_fields(json& j, const GroupAggregate& g) {
  j["runs"] = g.runs;
  j["successes"] = g.successes;
  j["success_rate"] = g.success_rate;
  j["jackknifes"] = g.jackknifes;
  j["reached_end"] = g.reached_end;
  json reasons = json::object();
  for (const auto& [reason, n] : g.end_reasons) reasons[reason] = n;
  j["end_reasons"] = reasons;
  j["lateral_rms"] = quantiles_json(g.lateral_rms_m);
  j["lateral_max"] = quantiles_json(g.lateral_max_m);
  j["lateral_final"] = quantiles_json(g.lateral_final_m);
  j["end_distance"] = quantiles_json(g.end_distance_m);
  j["heading_rms"] = quantiles_json(g.heading_rms_rad);
  j["heading_final"] = quantiles_json(g.heading_final_rad);
}

}  // namespace

std::string aggregate_json(const SweepAggregate& agg, const ShardInfo& shard) {
  json j;
  j["sweep"] = shard.name;
  j["spec_hash"] = shard.spec_hash;
  j["shard"] = std::to_string(shard.k) + "/" + std::to_string(shard.n);
  j["success_definition"] = "reached_end and not jackknifed and end_distance <= 0.05 m";
  group_fields(j, agg.overall);
  json groups = json::array();
  for (const GroupAggregate& g : agg.groups) {
    json gj;
    gj["controller"] = g.controller;
    gj["plant"] = g.plant;
    group_fields(gj, g);
    groups.push_back(gj);
  }
  j["groups"] = groups;
  j["worst"] = worst_json(agg.overall.worst);
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

std::string sample_scenario_json(const SweepInput& in, const SweepSample& sample, const std::string& controller,
                                 const std::string& plant) {
  const Scenario& sc = sample.scenario;
  const bool random = in.spec.scenarios.empty();
  json doc = json::object();
  if (random && !in.controller_json.empty()) {
    doc["controller"] = json::parse(in.controller_json);
    // A creep speed above this sample's speed was lowered to it for the run;
    // as given, the reader would refuse the replay.
    if (doc["controller"].contains("creep_speed"))
      doc["controller"]["creep_speed"] = sc.predictive.tracking.speed.creep_mps;
  }
  if (!random) {
    // The base file keeps what the sweep does not sample (controller and plant
    // parameters, control point, control period) exactly as it was written.
    doc = json::parse(in.scenario_texts.at(sample.base_index));
  }
  doc["name"] = sc.name;
  doc["description"] = "hitchpilot sweep \"" + in.spec.name + "\" (spec " + in.spec_hash + "), sample " +
                       std::to_string(sample.index) + ", " + controller + " on " + plant + "; source: " +
                       sample.source;
  json v;
  v["tractor_wheelbase"] = sc.vehicle.tractor_wheelbase_m;
  v["trailer_wheelbase"] = sc.vehicle.trailer_wheelbase_m;
  v["hitch_offset"] = sc.vehicle.hitch_offset_m;
  v["max_steer"] = sc.vehicle.max_steer_rad;
  v["max_steer_rate"] = sc.vehicle.max_steer_rate_radps;
  if (sc.vehicle.max_articulation_rad) v["max_articulation"] = *sc.vehicle.max_articulation_rad;
  doc["vehicle"] = v;
  json path = json::array();
  for (const SegmentSpec& seg : sc.path) {
    json knots = json::array();
    for (const Knot& k : seg.knots) knots.push_back({k.x_m, k.y_m, k.heading_rad, k.curvature_per_m});
    json s;
    s["direction"] = to_string(seg.direction);
    s["knots"] = knots;
    path.push_back(s);
  }
  doc["path"] = path;
  json start;
  const bool trailer = sc.start.reference == StartSpec::Reference::kTrailer;
  start[trailer ? "trailer" : "tractor"] = {sc.start.pose.x_m, sc.start.pose.y_m, sc.start.pose.heading_rad};
  start["articulation"] = sc.start.articulation_rad;
  if (sc.start.steer_rad != 0.0) start["steer"] = sc.start.steer_rad;
  if (sc.start.segment != 0) start["segment"] = sc.start.segment;
  doc["start"] = start;
  doc["speed"] = sc.speed_mps;
  doc["duration"] = sc.duration_s;
  auto set_name = [&](const char* key, const std::string& name) {
    if (doc.contains(key) && doc[key].is_object()) doc[key]["name"] = name;
    else doc[key] = name;
  };
  set_name("controller", controller);
  set_name("plant", plant);
  const MeasurementSettings& m = sc.measurement;
  if (m.active() || doc.contains("measurement")) {
    json mj;
    mj["position_noise"] = m.position_noise_m;
    mj["heading_noise"] = m.heading_noise_rad;
    mj["articulation_noise"] = m.articulation_noise_rad;
    mj["delay"] = m.delay_s;
    mj["actuation_delay"] = m.actuation_delay_s;
    mj["seed"] = m.seed;
    doc["measurement"] = mj;
  }
  if (!sc.disturbances.empty()) {
    json d = json::array();
    for (const Disturbance& x : sc.disturbances) {
      json e;
      e["t"] = x.t_s;
      if (x.lateral_push_m != 0.0) e["lateral_push"] = x.lateral_push_m;
      if (x.heading_kick_rad != 0.0) e["heading_kick"] = x.heading_kick_rad;
      d.push_back(e);
    }
    doc["disturbances"] = d;
  }
  return doc.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

void write_sweep_output(const SweepInput& in, const ShardInfo& shard, const std::vector<SweepRow>& rows,
                        const std::string& timing_json, const std::string& dir) {
  const SweepAggregate agg = aggregate(rows);
  std::vector<std::pair<std::string, std::string>> files = {
      {kSpecFile, in.spec_json},
      {kShardFile, shard_json(shard)},
      {kRunsFile, runs_csv(rows)},
      {kAggregateFile, aggregate_json(agg, shard)},
  };
  if (!timing_json.empty()) files.emplace_back(kTimingFile, timing_json);
  std::set<std::string> worst_names;
  for (const WorstCase& w : agg.overall.worst) {
    files.emplace_back(worst_case_file(w), sample_scenario_json(in, make_sample(in.spec, w.index), w.controller, w.plant));
    worst_names.insert(w.name() + ".json");
  }
  write_files_atomically(dir, files);
  remove_earlier_cases(dir, worst_names);
}

MergeSummary merge_sweep_dirs(const std::vector<std::string>& dirs, const std::string& out_dir) {
  if (dirs.empty()) throw SweepMergeError("merge: no shard folders given");
  struct Part {
    std::string dir;
    ShardInfo info;
    std::string spec_json, timing;
    std::vector<SweepRow> rows;
  };
  std::vector<Part> parts;
  for (const std::string& d : dirs) {
    const fs::path root(d);
    std::error_code ec;
    if (fs::weakly_canonical(root, ec) == fs::weakly_canonical(fs::path(out_dir), ec))
      throw SweepMergeError(d + ": is also the output folder; merge into a new folder");
    if (!fs::is_regular_file(root / kShardFile, ec))
      throw SweepMergeError(d + ": no " + std::string(kShardFile) + ": not the output folder of `hitchpilot sweep`");
    Part p;
    p.dir = d;
    try {
      p.info = parse_shard_json(read_file(root / kShardFile), (root / kShardFile).string());
      p.spec_json = read_file(root / kSpecFile);
      p.rows = parse_runs_csv(read_file(root / kRunsFile), (root / kRunsFile).string());
    } catch (const SweepMergeError&) {
      throw;
    } catch (const std::runtime_error& e) {
      throw SweepMergeError(e.what());
    }
    if (fs::is_regular_file(root / kTimingFile, ec)) p.timing = read_file(root / kTimingFile);
    parts.push_back(std::move(p));
  }
  const Part& first = parts.front();
  const std::size_t n = first.info.n;
  std::vector<const Part*> by_shard(n, nullptr);
  for (const Part& p : parts) {
    if (p.info.spec_hash != first.info.spec_hash || p.spec_json != first.spec_json)
      throw SweepMergeError(p.dir + ": spec hash " + p.info.spec_hash + " differs from " + first.dir + "'s " +
                            first.info.spec_hash + ": the folders come from different sweep specs");
    if (p.info.n != n)
      throw SweepMergeError(p.dir + ": shard " + std::to_string(p.info.k) + "/" + std::to_string(p.info.n) +
                            ", but " + first.dir + " is a shard of " + std::to_string(n));
    const Part*& slot = by_shard[p.info.k - 1];
    if (slot)
      throw SweepMergeError("shard " + std::to_string(p.info.k) + "/" + std::to_string(n) + " given twice: " +
                            slot->dir + " and " + p.dir);
    slot = &p;
  }
  for (std::size_t k = 0; k < n; ++k)
    if (!by_shard[k]) {
      std::string some;
      const auto idx = shard_indices(first.info.runs, k + 1, n);
      for (std::size_t i = 0; i < idx.size() && i < 3; ++i) some += (i ? ", " : "") + std::to_string(idx[i]);
      throw SweepMergeError("shard " + std::to_string(k + 1) + "/" + std::to_string(n) +
                            " is missing (its samples: " + (some.empty() ? "none" : some) +
                            (idx.size() > 3 ? ", ..." : "") + ")");
    }

  // Each shard's rows must be exactly its indices x controllers x plants, in order.
  const ShardInfo& info = first.info;
  const std::size_t per_sample = info.controllers.size() * info.plants.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Part& p = *by_shard[k];
    const auto idx = shard_indices(info.runs, k + 1, n);
    if (p.rows.size() != idx.size() * per_sample)
      throw SweepMergeError(p.dir + "/runs.csv: " + std::to_string(p.rows.size()) + " rows, but shard " +
                            std::to_string(k + 1) + "/" + std::to_string(n) + " of " + std::to_string(info.runs) +
                            " samples has " + std::to_string(idx.size() * per_sample));
    for (std::size_t r = 0; r < p.rows.size(); ++r) {
      const SweepRow& row = p.rows[r];
      const std::size_t want = idx[r / per_sample];
      const std::string& c = info.controllers[(r / info.plants.size()) % info.controllers.size()];
      const std::string& pl = info.plants[r % info.plants.size()];
      if (row.index != want || row.controller != c || row.plant != pl)
        throw SweepMergeError(p.dir + "/runs.csv: line " + std::to_string(r + 2) + ": expected sample " +
                              std::to_string(want) + " with " + c + " on " + pl + ", found sample " +
                              std::to_string(row.index) + " with " + row.controller + " on " + row.plant);
    }
  }
  std::vector<SweepRow> rows;
  rows.reserve(info.runs * per_sample);
  std::vector<std::size_t> taken(n, 0);
  for (std::size_t i = 0; i < info.runs; ++i) {
    const std::size_t k = i % n;
    const auto& src = by_shard[k]->rows;
    for (std::size_t j = 0; j < per_sample; ++j) rows.push_back(src[taken[k]++]);
  }

  MergeSummary out;
  out.whole = info;
  out.whole.k = 1;
  out.whole.n = 1;
  out.aggregate = aggregate(rows);
  out.rows = rows.size();
  std::vector<std::pair<std::string, std::string>> files = {
      {kSpecFile, first.spec_json},
      {kShardFile, shard_json(out.whole)},
      {kRunsFile, runs_csv(rows)},
      {kAggregateFile, aggregate_json(out.aggregate, out.whole)},
  };
  json timing;
  json shards = json::array();
  for (std::size_t k = 0; k < n; ++k) {
    json t = json::object();
    if (!by_shard[k]->timing.empty()) {
      try {
        t = json::parse(by_shard[k]->timing);
      } catch (const json::exception&) {
        t = json::object();
      }
    }
    t["dir"] = by_shard[k]->dir;
    shards.push_back(t);
  }
  timing["merged_from"] = shards;
  files.emplace_back(kTimingFile, timing.dump(2) + "\n");
  // A worst case of the whole sweep is a worst case of its own shard too
  // (docs/sweep.md): the shard wrote its file, byte for byte the one a
  // single machine writes, since it is a function of the spec and the index.
  std::set<std::string> worst_names;
  for (const WorstCase& w : out.aggregate.overall.worst) {
    const Part& owner = *by_shard[w.index % n];
    const fs::path f = fs::path(owner.dir) / worst_case_file(w);
    std::error_code ec;
    if (!fs::is_regular_file(f, ec))
      throw SweepMergeError(f.string() + ": missing; the shard folder is incomplete");
    files.emplace_back(worst_case_file(w), read_file(f));
    worst_names.insert(w.name() + ".json");
  }
  write_files_atomically(out_dir, files);
  remove_earlier_cases(out_dir, worst_names);
  return out;
}

}  // namespace hitchpilot::io
