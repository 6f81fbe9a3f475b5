#include "hitchpilot/io/scenario_json.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <string_view>
#include <system_error>
#include <vector>

#include "hitchpilot/path/feasibility.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "text_util.hpp"

namespace hitchpilot::io {

namespace {

using json = nlohmann::json;

// Limits that keep a typo from turning into hours of CPU or gigabytes of
// trace (documented in docs/scenario-format-extensions.md).
constexpr double kMaxDurationS = kMaxScenarioDurationS;
constexpr double kMinControlPeriodS = 1e-4;
constexpr double kMaxControlPeriodS = 1.0;
constexpr double kMinPlantStepS = 1e-5;
// One trace row per control step is kept in memory (~150 bytes each) and
// written out, so the row count is what must stay bounded. 5e6 admits the
// longest duration at the default period.
constexpr double kMaxControlSteps = 5e6;
constexpr std::uintmax_t kMaxFileBytes = 64u * 1024u * 1024u;

// Hostile-input bounds (docs/scenario-format-extensions.md, "Limits"). Each
// is far beyond any real scenario and small enough that the work it admits is
// bounded: parsing, building the path and checking it stay well under a second.
// A scenario nests 5 levels deep (path[i].knots[j][k]); 64 leaves room for
// any future field and stops [[[[...]]]] long before memory or stack matter.
constexpr std::size_t kMaxJsonDepth = 64;
// Every JSON value (number, string, array, object, key) counts one. The
// largest path (kMaxKnots knots of 5 values) fits several times over, and
// parsing stops here, before building a document for a 10^6-knot file.
constexpr std::size_t kMaxJsonValues = 500000;
// Knots of the whole path: building it and the feasibility check cost about
// 100 spline evaluations per knot. 10^4 knots at 0.1 m spacing is a 1 km path.
constexpr std::size_t kMaxKnots = 10000;
// The paper's controller tabulates every segment's feed-forward every 1 to
// 10 cm (lateral/anticipation.cpp): 10 km is about 0.5 s and 40 MB to check
// (docs/scenario-format-extensions.md, Limits), where 2000 km of two knots
// ran out of memory.
constexpr double kMaxPathLengthM = kMaxScenarioPathLengthM;
// A local frame: coordinates within 1000 km of the origin keep millimetre
// resolution in a double with nine orders of magnitude to spare.
constexpr double kMaxCoordinateM = 1e6;
// Unwrapped headings (a circle driven several times) grow by 2 pi a lap.
constexpr double kMaxHeadingRad = 1e3;
// 1/m: a 1 cm radius. The feasibility check refuses far less; this bound only
// keeps the spline's arithmetic (chord^2 * curvature) finite.
constexpr double kMaxKnotCurvaturePerM = 100.0;
constexpr double kMaxVehicleLengthM = 100.0;    // a road train's trailer is ~15 m
constexpr double kMaxSteerRateRadps = 10.0;     // 573 deg/s; the paper uses 0.7
constexpr double kMaxSpeedMps = 30.0;           // 108 km/h, beyond any maneuver
constexpr double kMaxControllerLengthM = 1e3;   // horizon, law distance, look-ahead
constexpr double kMaxGain = 1e3;                // 1/s or 1/m
constexpr double kMaxAccelMps2 = 100.0;         // 10 g
constexpr std::size_t kMaxNameBytes = 256;
constexpr std::size_t kMaxDescriptionBytes = 65536;
constexpr std::size_t kMaxDisturbances = 1000;
constexpr double kMaxLateralPushM = 5.0;
constexpr double kMaxHeadingKickRad = 0.5;

// The fewest significant digits (6 at least, as %g prints) that read back as
// v: a value just outside a range must not print as the bound itself ("at
// most 1000 m, got 1000"), and a bound keeps the plain form the docs give
// (100000, 0.0001).
std::string fmt(double v) {
  char text[32];
  for (int digits = 6;; ++digits) {
    std::snprintf(text, sizeof text, "%.*g", digits, v);
    if (digits >= 17 || !std::isfinite(v) || std::strtod(text, nullptr) == v) return text;
  }
}

using detail::printable;

std::string in_quotes(std::string_view s) {
  constexpr std::size_t kMaxShown = 40;
  // JSON strings are valid UTF-8 (the parser checks): cut at a character boundary.
  std::size_t cut = s.size() > kMaxShown ? kMaxShown : s.size();
  while (cut < s.size() && cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xc0) == 0x80) --cut;
  const std::string shown = printable(s.substr(0, cut), /*keep_utf8=*/true);
  return "\"" + shown + (cut < s.size() ? "...\"" : "\"");
}

// What a JSON value is, in words, for "must be X, got Y" messages.
std::string describe(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return j.get<bool>() ? "true" : "false";
    case json::value_t::string: return "a string (" + in_quotes(j.get_ref<const std::string&>()) + ")";
    case json::value_t::array:
      return "an array of " + std::to_string(j.size()) + (j.size() == 1 ? " value" : " values");
    case json::value_t::object: return "an object";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float: return "the number " + fmt(j.get<double>());
    case json::value_t::binary:
    case json::value_t::discarded: break;
  }
  return "an unusable value";
}

std::string join(const std::vector<std::string>& items, const char* sep = ", ") {
  std::string out;
  for (const auto& item : items) {
    if (!out.empty()) out += sep;
    out += item;
  }
  return out;
}

std::string in_quotes_list(const std::vector<std::string>& names) {
  std::vector<std::string> q;
  for (const auto& n : names) q.push_back(in_quotes(n));
  return join(q);
}

// Levenshtein distance, to suggest the intended name for a misspelt field.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// Parses JSON text, refusing duplicate keys: nlohmann keeps the last one
// silently, which would let a second "speed" override the first unnoticed.
json parse_json(const std::string& text, const std::string& source) {
  if (text.size() > kMaxFileBytes)
    throw ScenarioError(source, "file", "is " + std::to_string(text.size()) + " bytes; scenario files are limited to " +
                                            std::to_string(kMaxFileBytes) + " bytes");
  if (text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw ScenarioError(source, "json", "the file is empty; a scenario is a JSON object {...}");
  // nlohmann's lexer takes a NUL byte for the end of the input: whatever
  // follows one would be ignored without a word.
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw ScenarioError(source, "json",
                        "not valid JSON: a NUL byte at byte " + std::to_string(nul + 1) + "; a scenario is UTF-8 text");
  struct Frame {
    bool array = false;
    long index = -1;         // current element, arrays
    std::string key;         // current key, objects
    std::set<std::string> keys;
  };
  std::vector<Frame> stack;
  std::optional<std::string> duplicate;

  // JSON path of the current element of stack[0 .. frames); `pending`: the
  // innermost array's next element has begun but not yet been counted.
  auto path_of = [&stack](std::size_t frames, bool pending) {
    std::string p;
    for (std::size_t i = 0; i < frames; ++i) {
      const Frame& f = stack[i];
      if (f.array) p += "[" + std::to_string(f.index + (pending && i + 1 == frames ? 1 : 0)) + "]";
      else p += (p.empty() ? "" : ".") + f.key;
    }
    return p;
  };
  std::size_t values = 0;
  auto element_starts = [&]() {
    if (!stack.empty() && stack.back().array) ++stack.back().index;
    // Thrown from inside the parser: it stops at once, the partial document is freed.
    if (++values > kMaxJsonValues) {
      const std::string field = path_of(stack.size(), false);
      throw ScenarioError(source, field.empty() ? std::string("json") : field,
                          "the file has more than " + std::to_string(kMaxJsonValues) +
                              " JSON values; scenarios are limited to that (and a path to " +
                              std::to_string(kMaxKnots) + " knots)");
    }
  };
  auto nest = [&](bool array) {
    element_starts();
    if (stack.size() >= kMaxJsonDepth) {
      const std::string field = path_of(stack.size(), false);
      throw ScenarioError(source, field.empty() ? std::string("json") : field,
                          "nested more than " + std::to_string(kMaxJsonDepth) +
                              " arrays or objects deep; a scenario needs 5");
    }
    stack.push_back(Frame{array, -1, {}, {}});
  };

  json::parser_callback_t callback = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
        nest(false);
        break;
      case json::parse_event_t::array_start:
        nest(true);
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!stack.empty()) stack.pop_back();
        break;
      case json::parse_event_t::key:
        ++values;
        if (!stack.empty() && parsed.is_string()) {
          Frame& f = stack.back();
          f.key = parsed.get<std::string>();
          if (!f.keys.insert(f.key).second && !duplicate) {
            const std::string parent = path_of(stack.size() - 1, false);
            duplicate = parent.empty() ? f.key : parent + "." + f.key;
          }
        }
        break;
      case json::parse_event_t::value:
        element_starts();
        break;
    }
    return true;
  };

  json doc;
  try {
    doc = json::parse(text, callback, /*allow_exceptions=*/true, /*ignore_comments=*/false);
  } catch (const json::parse_error& e) {
    throw ScenarioError(source, "json",
                        "not valid JSON at byte " + std::to_string(e.byte) + ": " + detail::parse_error_reason(e));
  } catch (const json::out_of_range&) {
    // The only range error of parsing: a number literal beyond a double
    // (e.g. 1e400). JSON has no infinity, and neither do scenarios.
    const std::string field = path_of(stack.size(), true);
    throw ScenarioError(source, field.empty() ? std::string("json") : field,
                        "must be a finite number (the value is out of range)");
  } catch (const json::exception& e) {
    throw ScenarioError(source, "json", "not valid JSON: " + printable(e.what(), false));
  }
  if (duplicate) throw ScenarioError(source, *duplicate, "appears twice in the same object");
  return doc;
}

// Reads one JSON object: every key must be one it declares, and required
// keys must be present. Field names in errors are JSON paths from the root.
class ObjectReader {
 public:
  ObjectReader(const json& j, std::string path, const std::string& source,
               std::initializer_list<const char*> allowed)
      : j_(j), path_(std::move(path)), source_(source), allowed_(allowed.begin(), allowed.end()) {
    if (!j_.is_object()) fail(path_, "must be an object, got " + describe(j_));
    // Unknown keys are checked first: a misspelt required field is better
    // reported as the typo (with a suggestion) than as a missing field.
    for (const auto& [key, value] : j_.items()) {
      if (std::find(allowed_.begin(), allowed_.end(), key) != allowed_.end()) continue;
      std::string reason = "unknown field";
      std::string best;
      std::size_t best_distance = 3;  // beyond 2 edits a suggestion is more noise than help
      for (const auto& a : allowed_) {
        const std::size_t d = edit_distance(key, a);
        if (d < best_distance) best_distance = d, best = a;
      }
      if (!best.empty()) reason += " (did you mean \"" + best + "\"?)";
      reason += "; accepted here: " + join(allowed_);
      fail(child(key), reason);
    }
  }

  std::string child(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  bool has(const char* key) const { return j_.contains(key); }
  const json* optional(const char* key) const {
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  const json& required(const char* key) const {
    const json* v = optional(key);
    if (!v) fail(child(key), "is required");
    return *v;
  }
  [[noreturn]] void fail(const std::string& field, const std::string& reason) const {
    throw ScenarioError(source_, field.empty() ? std::string("json") : field, reason);
  }

 private:
  const json& j_;
  std::string path_;
  const std::string& source_;
  std::vector<std::string> allowed_;
};

class ScenarioParser {
 public:
  explicit ScenarioParser(const std::string& source) : source_(source) {}

  Scenario parse(const json& doc) {
    if (!doc.is_object()) fail("json", "a scenario must be a JSON object, got " + describe(doc));
    const ObjectReader top(doc, "", source_,
                           {"name", "description", "vehicle", "path", "start", "speed", "duration",
                            "controller", "control_point", "control_period", "plant", "measurement",
                            "disturbances"});
    Scenario sc;

    // Required fields, in the order the spec lists them.
    sc.name = string(top.required("name"), "name");
    if (sc.name.size() > kMaxNameBytes)
      fail("name", "is " + std::to_string(sc.name.size()) + " bytes long; at most " + std::to_string(kMaxNameBytes));
    sc.vehicle = vehicle(top.required("vehicle"));
    sc.path = path(top.required("path"));
    const json& start_json = top.required("start");
    sc.speed_mps = positive(top.required("speed"), "speed", "m/s");
    if (sc.speed_mps > kMaxSpeedMps)
      fail("speed", "must be at most " + fmt(kMaxSpeedMps) + " m/s, got " + fmt(sc.speed_mps));
    sc.duration_s = positive(top.required("duration"), "duration", "s");
    if (sc.duration_s > kMaxDurationS)
      fail("duration", "must be at most " + fmt(kMaxDurationS) + " s, got " + fmt(sc.duration_s));
    sc.start = start(start_json, sc.vehicle, sc.path.size());

    if (const json* d = top.optional("description"); d && string(*d, "description").size() > kMaxDescriptionBytes)
      fail("description", "is longer than " + std::to_string(kMaxDescriptionBytes) + " bytes");

    if (const json* cp = top.optional("control_period")) {
      sc.control_period_s = number(*cp, "control_period");
      if (!(sc.control_period_s >= kMinControlPeriodS && sc.control_period_s <= kMaxControlPeriodS))
        fail("control_period", "must be in [" + fmt(kMinControlPeriodS) + ", " + fmt(kMaxControlPeriodS) +
                                   "] s, got " + fmt(sc.control_period_s));
    }
    if (sc.duration_s / sc.control_period_s > kMaxControlSteps)
      fail("duration", "needs " + fmt(sc.duration_s / sc.control_period_s) + " control steps of " +
                           fmt(sc.control_period_s) + " s; at most " + fmt(kMaxControlSteps) +
                           " are allowed (shorten duration or lengthen control_period)");

    sc.predictive.tracking.speed.cruise_mps = sc.speed_mps;
    bool creep_given = false;
    if (const json* c = top.optional("controller")) controller(*c, sc, creep_given);
    // speed_to_stop() clamps between creep and cruise, so creep must not
    // exceed cruise; a slow scenario lowers the default creep with it.
    SpeedLimits& limits = sc.predictive.tracking.speed;
    if (limits.creep_mps > sc.speed_mps) {
      if (creep_given)
        fail("controller.creep_speed", "must not exceed speed (" + fmt(sc.speed_mps) + " m/s), got " +
                                           fmt(limits.creep_mps));
      limits.creep_mps = sc.speed_mps;
    }

    if (const json* cp = top.optional("control_point")) {
      // On the trailer: from one trailer wheelbase behind the axle to the hitch.
      const double L2 = sc.vehicle.trailer_wheelbase_m;
      sc.predictive.tracking.control_offset_m = number(*cp, "control_point");
      if (std::abs(sc.predictive.tracking.control_offset_m) > L2)
        fail("control_point", "must be within +-vehicle.trailer_wheelbase (" + fmt(L2) + " m) of the trailer axle, got " +
                                  fmt(sc.predictive.tracking.control_offset_m));
    }

    if (const json* p = top.optional("plant")) plant(*p, sc);
    if (const json* m = top.optional("measurement")) measurement(*m, sc);
    if (const json* d = top.optional("disturbances")) sc.disturbances = disturbances(*d, sc.duration_s);

    const json* ctl = top.optional("controller");
    check_buildable(sc, ctl && ctl->is_object() && ctl->contains("nmpc"));
    return sc;
  }

  // A parsed scenario whose controller or plant was then replaced.
  void check_runs(const Scenario& sc) const { check_buildable(sc, false); }

 private:
  [[noreturn]] void fail(const std::string& field, const std::string& reason) const {
    throw ScenarioError(source_, field, reason);
  }

  std::string string(const json& j, const std::string& field) const {
    if (!j.is_string()) fail(field, "must be a string, got " + describe(j));
    return j.get<std::string>();
  }

  double number(const json& j, const std::string& field) const {
    // Booleans are not numbers here, although C++ would convert them.
    if (!j.is_number()) fail(field, "must be a number, got " + describe(j));
    const double v = j.get<double>();
    // JSON has no NaN or infinity, but a literal like 1e400 overflows to inf.
    if (!std::isfinite(v)) fail(field, "must be a finite number (the value is out of range)");
    return v;
  }

  double positive(const json& j, const std::string& field, const char* unit) const {
    const double v = number(j, field);
    if (!(v > 0.0)) fail(field, std::string("must be a number > 0 (") + unit + "), got " + fmt(v));
    return v;
  }

  // A number in [lo, hi] (both finite): the message states the range and the unit.
  double number_in(const json& j, const std::string& field, double lo, double hi, const char* unit) const {
    const double v = number(j, field);
    if (!(v >= lo && v <= hi))
      fail(field, "must be in [" + fmt(lo) + ", " + fmt(hi) + "] " + unit + ", got " + fmt(v));
    return v;
  }

  // A number > 0 and at most hi.
  double positive_max(const json& j, const std::string& field, double hi, const char* unit) const {
    const double v = positive(j, field, unit);
    if (v > hi) fail(field, "must be at most " + fmt(hi) + " " + unit + ", got " + fmt(v));
    return v;
  }

  bool boolean(const json& j, const std::string& field) const {
    if (!j.is_boolean()) fail(field, "must be true or false, got " + describe(j));
    return j.get<bool>();
  }

  int integer(const json& j, const std::string& field) const {
    const double v = number(j, field);
    // 10.0 is accepted: many tools write every number as a float.
    if (v != std::floor(v) || std::abs(v) > std::numeric_limits<int>::max())
      fail(field, "must be an integer, got " + fmt(v));
    return static_cast<int>(v);
  }

  VehicleGeometry vehicle(const json& j) const {
    const ObjectReader r(j, "vehicle", source_,
                         {"tractor_wheelbase", "trailer_wheelbase", "hitch_offset", "max_steer",
                          "max_steer_rate", "max_articulation"});
    VehicleGeometry g;
    g.tractor_wheelbase_m = number(r.required("tractor_wheelbase"), "vehicle.tractor_wheelbase");
    g.trailer_wheelbase_m = number(r.required("trailer_wheelbase"), "vehicle.trailer_wheelbase");
    // Sign checks are the geometry's (validate() below); only the upper bounds are the file's.
    for (const auto& [key, v] : {std::pair{"tractor_wheelbase", g.tractor_wheelbase_m},
                                 std::pair{"trailer_wheelbase", g.trailer_wheelbase_m}})
      if (v > kMaxVehicleLengthM)
        fail(std::string("vehicle.") + key, "must be at most " + fmt(kMaxVehicleLengthM) + " m, got " + fmt(v));
    g.hitch_offset_m = number(r.required("hitch_offset"), "vehicle.hitch_offset");
    g.max_steer_rad = number(r.required("max_steer"), "vehicle.max_steer");
    g.max_steer_rate_radps = number(r.required("max_steer_rate"), "vehicle.max_steer_rate");
    if (g.max_steer_rate_radps > kMaxSteerRateRadps)
      fail("vehicle.max_steer_rate",
           "must be at most " + fmt(kMaxSteerRateRadps) + " rad/s, got " + fmt(g.max_steer_rate_radps));
    if (const json* a = r.optional("max_articulation"))
      g.max_articulation_rad = number(*a, "vehicle.max_articulation");
    // The geometry owns its invariants; only the field name needs a prefix.
    if (const std::string why = g.validate(); !why.empty()) {
      const auto colon = why.find(": ");
      if (colon == std::string::npos) fail("vehicle", why);
      fail("vehicle." + why.substr(0, colon), why.substr(colon + 2));
    }
    return g;
  }

  std::vector<SegmentSpec> path(const json& j) const {
    if (!j.is_array()) fail("path", "must be an array of segments, got " + describe(j));
    if (j.empty()) fail("path", "needs at least one segment");
    std::vector<SegmentSpec> specs;
    std::size_t total_knots = 0;
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::string field = "path[" + std::to_string(i) + "]";
      const ObjectReader r(j[i], field, source_, {"direction", "knots"});
      SegmentSpec spec;
      const std::string dir = string(r.required("direction"), field + ".direction");
      if (dir == "forward") spec.direction = Direction::kForward;
      else if (dir == "backward") spec.direction = Direction::kBackward;
      else fail(field + ".direction", "must be \"forward\" or \"backward\", got " + in_quotes(dir));

      const json& knots = r.required("knots");
      const std::string kfield = field + ".knots";
      if (!knots.is_array()) fail(kfield, "must be an array of knots, got " + describe(knots));
      if (knots.size() < 2)
        fail(kfield, "a segment needs at least two knots, got " + std::to_string(knots.size()));
      total_knots += knots.size();
      if (total_knots > kMaxKnots)
        fail(kfield, "the path has more than " + std::to_string(kMaxKnots) +
                         " knots in all (up to this segment: " + std::to_string(total_knots) +
                         "); thin it out or split the maneuver into several scenarios");
      spec.knots.reserve(knots.size());
      for (std::size_t k = 0; k < knots.size(); ++k) spec.knots.push_back(knot(knots[k], kfield, k));
      specs.push_back(std::move(spec));
    }
    return specs;
  }

  Knot knot(const json& j, const std::string& kfield, std::size_t k) const {
    const std::string field = kfield + "[" + std::to_string(k) + "]";
    if (!j.is_array() || (j.size() != 3 && j.size() != 4))
      fail(field, "must be [x, y, heading] or [x, y, heading, curvature], got " + describe(j));
    auto at = [&](std::size_t i, double bound, const char* unit) {
      return number_in(j[i], field + "[" + std::to_string(i) + "]", -bound, bound, unit);
    };
    Knot knot;
    knot.x_m = at(0, kMaxCoordinateM, "m");
    knot.y_m = at(1, kMaxCoordinateM, "m");
    knot.heading_rad = at(2, kMaxHeadingRad, "rad");
    knot.curvature_per_m = j.size() == 4 ? at(3, kMaxKnotCurvaturePerM, "1/m") : 0.0;
    return knot;
  }

  StartSpec start(const json& j, const VehicleGeometry& g, std::size_t segments) const {
    const ObjectReader r(j, "start", source_, {"trailer", "tractor", "articulation", "steer", "segment"});
    const bool trailer = r.has("trailer"), tractor = r.has("tractor");
    if (trailer && tractor)
      fail("start", "give exactly one of \"trailer\" or \"tractor\", not both");
    if (!trailer && !tractor)
      fail("start", "needs \"trailer\": [x, y, heading] (trailer axle centre) or \"tractor\": [x, y, heading]"
                    " (tractor rear-axle centre)");
    StartSpec s;
    s.reference = trailer ? StartSpec::Reference::kTrailer : StartSpec::Reference::kTractor;
    const std::string pfield = trailer ? "start.trailer" : "start.tractor";
    const json& pose = r.required(trailer ? "trailer" : "tractor");
    if (!pose.is_array() || pose.size() != 3) fail(pfield, "must be [x, y, heading], got " + describe(pose));
    s.pose.x_m = number_in(pose[0], pfield + "[0]", -kMaxCoordinateM, kMaxCoordinateM, "m");
    s.pose.y_m = number_in(pose[1], pfield + "[1]", -kMaxCoordinateM, kMaxCoordinateM, "m");
    s.pose.heading_rad = number_in(pose[2], pfield + "[2]", -kMaxHeadingRad, kMaxHeadingRad, "rad");

    s.articulation_rad = number(r.required("articulation"), "start.articulation");
    // Beyond pi the same configuration has two names; refuse rather than guess.
    if (std::abs(s.articulation_rad) > kPi)
      fail("start.articulation", "must be in [-pi, pi] rad, got " + fmt(s.articulation_rad));
    if (const json* st = r.optional("steer")) {
      s.steer_rad = number(*st, "start.steer");
      if (std::abs(s.steer_rad) > g.max_steer_rad)
        fail("start.steer", "must be within +-vehicle.max_steer (" + fmt(g.max_steer_rad) + " rad), got " +
                                fmt(s.steer_rad));
    }
    if (const json* seg = r.optional("segment")) {
      // Read as a number first: 1e12 is a whole number, past the path.
      const double k = number(*seg, "start.segment");
      if (k != std::floor(k)) fail("start.segment", "must be an integer, got " + fmt(k));
      if (k < 0.0 || k >= static_cast<double>(segments))
        fail("start.segment", "must be an index into path, in [0, " + std::to_string(segments - 1) + "], got " + fmt(k));
      s.segment = static_cast<std::size_t>(k);
    }
    return s;
  }

  void controller(const json& j, Scenario& sc, bool& creep_given) const {
    const auto names = controller_names();
    auto set_name = [&](const std::string& name, const std::string& field) {
      if (std::find(names.begin(), names.end(), name) == names.end())
        fail(field, "unknown controller " + in_quotes(name) + "; known: " + in_quotes_list(names));
      sc.controller = name;
    };
    if (j.is_string()) {
      set_name(j.get<std::string>(), "controller");
      return;
    }
    if (!j.is_object()) fail("controller", "must be a controller name or an object, got " + describe(j));
    const ObjectReader r(j, "controller", source_,
                         {"name", "lateral_law", "minimiser", "rate_limited_prediction", "averaging",
                          "horizon_steps", "horizon", "reverse_horizon", "law_distance", "approach_angle",
                          "max_desired_articulation", "correction_enter", "correction_exit",
                          "correction_trigger", "max_accel", "max_decel", "creep_speed", "stop_tolerance",
                          "correction_speed_fraction", "lookahead", "stanley_gain", "stanley_trailer_gain",
                          "hitch_gain", "max_reference_articulation", "anticipation", "hitch_transient", "articulation_plan", "articulation_plan_rate_limit",
                          "articulation_plan_from_start", "feed_forward_lead",
                          "articulation_plan_feed_forward", "articulation_plan_rate_share",
                          "articulation_plan_max_iterations", "prediction_integrator",
                          "overshoot_tolerance", "end_settle", "end_retries", "end_tolerance",
                          "retry_distance", "measurement_filter_gain", "latency_compensation", "nmpc"});
    if (const json* n = r.optional("name")) set_name(string(*n, "controller.name"), "controller.name");
    if (const json* v = r.optional("nmpc")) nmpc(*v, sc.nmpc);

    PredictiveParams& p = sc.predictive;
    // Ranges of the method's parameters are checked by PredictiveParams::resolved()
    // in check_buildable(), so they are defined in one place.
    if (const json* v = r.optional("lateral_law")) p.lateral_law = string(*v, "controller.lateral_law");
    if (const json* v = r.optional("minimiser")) p.minimiser = string(*v, "controller.minimiser");
    if (const json* v = r.optional("rate_limited_prediction"))
      p.rate_limited_prediction = boolean(*v, "controller.rate_limited_prediction");
    if (const json* v = r.optional("averaging")) {
      const std::string a = string(*v, "controller.averaging");
      if (a == "mean") p.averaging = Averaging::kMean;
      else if (a == "terminal-articulation") p.averaging = Averaging::kTerminalArticulation;
      else if (a == "by-gear") p.averaging.reset();
      else
        fail("controller.averaging",
             "must be \"by-gear\", \"mean\" or \"terminal-articulation\", got " + in_quotes(a));
    }
    if (const json* v = r.optional("anticipation")) p.anticipation = number(*v, "controller.anticipation");
    if (const json* v = r.optional("hitch_transient"))
      p.hitch_transient = boolean(*v, "controller.hitch_transient");
    if (const json* v = r.optional("articulation_plan"))
      p.plan_beyond_reach = boolean(*v, "controller.articulation_plan");
    if (const json* v = r.optional("articulation_plan_rate_limit"))
      p.plan_steer_rate_limit = boolean(*v, "controller.articulation_plan_rate_limit");
    if (const json* v = r.optional("articulation_plan_rate_share"))
      p.plan_steer_rate_share = number(*v, "controller.articulation_plan_rate_share");
    if (const json* v = r.optional("articulation_plan_max_iterations"))
      p.plan_max_iterations = integer(*v, "controller.articulation_plan_max_iterations");
    if (const json* v = r.optional("articulation_plan_from_start"))
      p.plan_from_start = boolean(*v, "controller.articulation_plan_from_start");
    if (const json* v = r.optional("feed_forward_lead"))
      p.feed_forward_lead = boolean(*v, "controller.feed_forward_lead");
    if (const json* v = r.optional("articulation_plan_feed_forward"))
      p.plan_steering_feed_forward = boolean(*v, "controller.articulation_plan_feed_forward");
    if (const json* v = r.optional("prediction_integrator"))
      p.prediction_integrator = string(*v, "controller.prediction_integrator");
    if (const json* v = r.optional("horizon_steps")) p.horizon_steps = integer(*v, "controller.horizon_steps");
    // Lower bounds and signs are resolved()'s; the file only caps the sizes.
    auto capped = [&](const json& v, const std::string& field, double hi, const char* unit) {
      const double x = number(v, field);
      if (x > hi) fail(field, "must be at most " + fmt(hi) + " " + unit + ", got " + fmt(x));
      return x;
    };
    if (const json* v = r.optional("horizon"))
      p.horizon_m = capped(*v, "controller.horizon", kMaxControllerLengthM, "m");
    if (const json* v = r.optional("reverse_horizon"))
      p.reverse_horizon_m = capped(*v, "controller.reverse_horizon", kMaxControllerLengthM, "m");
    if (const json* v = r.optional("law_distance"))
      p.law_distance_m = capped(*v, "controller.law_distance", kMaxControllerLengthM, "m");
    if (const json* v = r.optional("approach_angle"))
      p.approach_angle_rad = number(*v, "controller.approach_angle");
    if (const json* v = r.optional("correction_trigger")) {
      const std::string t = string(*v, "controller.correction_trigger");
      if (t == "shrink") p.correction_trigger = CorrectionTrigger::kShrink;
      else if (t == "absolute") p.correction_trigger = CorrectionTrigger::kAbsolute;
      else fail("controller.correction_trigger", "must be \"shrink\" or \"absolute\", got " + in_quotes(t));
    }
    if (const json* v = r.optional("max_desired_articulation"))
      p.max_desired_articulation_rad = number(*v, "controller.max_desired_articulation");
    if (const json* v = r.optional("correction_enter"))
      p.correction_enter_rad = number(*v, "controller.correction_enter");
    if (const json* v = r.optional("correction_exit"))
      p.correction_exit_rad = number(*v, "controller.correction_exit");

    // The tracking and speed-profile fields are not checked by resolved().
    SpeedLimits& limits = p.tracking.speed;
    if (const json* v = r.optional("max_accel"))
      limits.max_accel_mps2 = positive_max(*v, "controller.max_accel", kMaxAccelMps2, "m/s^2");
    if (const json* v = r.optional("max_decel"))
      limits.max_decel_mps2 = positive_max(*v, "controller.max_decel", kMaxAccelMps2, "m/s^2");
    if (const json* v = r.optional("creep_speed")) {
      limits.creep_mps = positive(*v, "controller.creep_speed", "m/s");
      creep_given = true;
    }
    if (const json* v = r.optional("stop_tolerance"))
      limits.stop_tolerance_m = positive_max(*v, "controller.stop_tolerance", kMaxControllerLengthM, "m");
    if (const json* v = r.optional("overshoot_tolerance"))
      p.tracking.overshoot_tolerance_m =
          positive_max(*v, "controller.overshoot_tolerance", kMaxControllerLengthM, "m");
    if (const json* v = r.optional("end_settle")) {
      const double x = number(*v, "controller.end_settle");
      if (!(x >= 0.0 && x <= 10.0)) fail("controller.end_settle", "must be in [0, 10] s, got " + fmt(x));
      p.tracking.end_settle_s = x;
    }
    if (const json* v = r.optional("end_retries")) {
      const int n = integer(*v, "controller.end_retries");
      if (n < 0 || n > 10) fail("controller.end_retries", "must be an integer in [0, 10], got " + std::to_string(n));
      p.tracking.end_retries = n;
    }
    if (const json* v = r.optional("end_tolerance")) {
      const double x = number(*v, "controller.end_tolerance");
      if (!(x > 0.0 && x <= 1.0)) fail("controller.end_tolerance", "must be in (0, 1] m, got " + fmt(x));
      p.tracking.end_tolerance_m = x;
    }
    if (const json* v = r.optional("measurement_filter_gain")) {
      const double x = number(*v, "controller.measurement_filter_gain");
      if (!(x > 0.0 && x <= 1.0)) fail("controller.measurement_filter_gain", "must be in (0, 1], got " + fmt(x));
      p.tracking.measurement_filter_gain = x;
    }
    if (const json* v = r.optional("latency_compensation")) {
      const double x = number(*v, "controller.latency_compensation");
      if (!(x >= 0.0 && x <= 1.0)) fail("controller.latency_compensation", "must be in [0, 1] s, got " + fmt(x));
      p.tracking.latency_compensation_s = x;
    }
    if (const json* v = r.optional("retry_distance"))
      p.tracking.retry_distance_m = positive_max(*v, "controller.retry_distance", kMaxControllerLengthM, "m");
    if (const json* v = r.optional("correction_speed_fraction")) {
      const double f = number(*v, "controller.correction_speed_fraction");
      if (!(f > 0.0 && f <= 1.0))
        fail("controller.correction_speed_fraction", "must be in (0, 1], got " + fmt(f));
      p.tracking.correction_speed_fraction = f;
    }

    // The peers' parameters (docs/scenario-format-extensions.md). Their signs
    // are checked here, whichever controller the file names: a file that
    // `validate` passes must not be refused by `run --controller stanley`
    // for a sign. The cross-field range of max_reference_articulation needs
    // the geometry: make_baseline_controller() checks it in check_buildable().
    BaselineParams& b = sc.baseline;
    if (const json* v = r.optional("lookahead"))
      b.lookahead_m = positive_max(*v, "controller.lookahead", kMaxControllerLengthM, "m");
    if (const json* v = r.optional("stanley_gain"))
      b.stanley_gain_per_s = positive_max(*v, "controller.stanley_gain", kMaxGain, "1/s");
    if (const json* v = r.optional("stanley_trailer_gain"))
      b.stanley_trailer_gain_per_s = positive_max(*v, "controller.stanley_trailer_gain", kMaxGain, "1/s");
    if (const json* v = r.optional("hitch_gain"))
      b.hitch_gain_per_m = positive_max(*v, "controller.hitch_gain", kMaxGain, "1/m");
    if (const json* v = r.optional("max_reference_articulation"))
      b.max_reference_articulation_rad = number(*v, "controller.max_reference_articulation");
  }

  // The NMPC peer's own parameters, in their own object: several share a
  // name with the paper's method (horizon, horizon_steps) but not its units.
  // Ranges are checked by NmpcParams::resolved() in check_buildable().
  void nmpc(const json& j, NmpcParams& p) const {
    const ObjectReader r(j, "controller.nmpc", source_,
                         {"horizon_steps", "horizon", "substeps", "max_articulation", "curvature_corrected_errors",
                          "predict_speed_profile", "steady_state_references", "plan_from_command",
                          "command_anchor", "weights", "solver"});
    const std::string f = "controller.nmpc.";
    if (const json* v = r.optional("horizon_steps")) p.horizon_steps = integer(*v, f + "horizon_steps");
    if (const json* v = r.optional("horizon")) p.horizon_s = number(*v, f + "horizon");
    if (const json* v = r.optional("substeps")) p.substeps = integer(*v, f + "substeps");
    if (const json* v = r.optional("max_articulation")) p.max_articulation_rad = number(*v, f + "max_articulation");
    if (const json* v = r.optional("curvature_corrected_errors"))
      p.curvature_corrected_errors = boolean(*v, f + "curvature_corrected_errors");
    if (const json* v = r.optional("predict_speed_profile"))
      p.predict_speed_profile = boolean(*v, f + "predict_speed_profile");
    if (const json* v = r.optional("steady_state_references"))
      p.steady_state_references = boolean(*v, f + "steady_state_references");
    if (const json* v = r.optional("plan_from_command")) p.plan_from_command = boolean(*v, f + "plan_from_command");
    if (const json* v = r.optional("command_anchor")) p.command_anchor_s = number(*v, f + "command_anchor");
    if (const json* w = r.optional("weights")) {
      const ObjectReader wr(*w, f + "weights", source_,
                            {"lateral", "heading", "steer_rate", "terminal_lateral", "terminal_heading",
                             "terminal_articulation", "articulation_excess"});
      const std::string fw = f + "weights.";
      NmpcWeights& x = p.weights;
      if (const json* v = wr.optional("lateral")) x.lateral = number(*v, fw + "lateral");
      if (const json* v = wr.optional("heading")) x.heading = number(*v, fw + "heading");
      if (const json* v = wr.optional("steer_rate")) x.steer_rate = number(*v, fw + "steer_rate");
      if (const json* v = wr.optional("terminal_lateral")) x.terminal_lateral = number(*v, fw + "terminal_lateral");
      if (const json* v = wr.optional("terminal_heading")) x.terminal_heading = number(*v, fw + "terminal_heading");
      if (const json* v = wr.optional("terminal_articulation"))
        x.terminal_articulation = number(*v, fw + "terminal_articulation");
      if (const json* v = wr.optional("articulation_excess"))
        x.articulation_excess = number(*v, fw + "articulation_excess");
    }
    if (const json* s = r.optional("solver")) {
      const ObjectReader sr(*s, f + "solver", source_,
                            {"max_iter", "tolerance", "acceptable_tolerance", "max_cpu_time", "warm_start",
                             "warm_start_mu", "exact_hessian"});
      const std::string fs = f + "solver.";
      NmpcSolverOptions& x = p.solver;
      if (const json* v = sr.optional("max_iter")) x.max_iter = integer(*v, fs + "max_iter");
      if (const json* v = sr.optional("tolerance")) x.tolerance = number(*v, fs + "tolerance");
      if (const json* v = sr.optional("acceptable_tolerance"))
        x.acceptable_tolerance = number(*v, fs + "acceptable_tolerance");
      if (const json* v = sr.optional("max_cpu_time")) x.max_cpu_time_s = number(*v, fs + "max_cpu_time");
      if (const json* v = sr.optional("warm_start")) x.warm_start = boolean(*v, fs + "warm_start");
      if (const json* v = sr.optional("warm_start_mu")) x.warm_start_mu = number(*v, fs + "warm_start_mu");
      if (const json* v = sr.optional("exact_hessian")) x.exact_hessian = boolean(*v, fs + "exact_hessian");
    }
  }

  void plant(const json& j, Scenario& sc) const {
    const auto names = plant_names();
    auto set_name = [&](const std::string& name, const std::string& field) {
      if (std::find(names.begin(), names.end(), name) == names.end())
        fail(field, "unknown plant " + in_quotes(name) + "; known: " + in_quotes_list(names));
      sc.plant = name;
    };
    if (j.is_string()) {
      set_name(j.get<std::string>(), "plant");
      return;
    }
    if (!j.is_object()) fail("plant", "must be a plant name or an object, got " + describe(j));
    const ObjectReader r(j, "plant", source_,
                         {"name", "step", "max_accel", "preset", "trailer_axles", "axle_spread", "tractor_mass",
                          "tractor_inertia", "tractor_cg", "trailer_mass", "trailer_inertia", "trailer_cg",
                          "payload_mass", "payload_cg", "friction", "cornering_coefficient", "steer_lag",
                          "pedal_limit", "rolling_resistance"});
    if (const json* n = r.optional("name")) set_name(string(*n, "plant.name"), "plant.name");
    // step and max_accel serve whichever plant runs.
    if (const json* v = r.optional("step")) {
      const double step = number(*v, "plant.step");
      if (!(step >= kMinPlantStepS && step <= sc.control_period_s))
        fail("plant.step", "must be in [" + fmt(kMinPlantStepS) + " s, control_period = " +
                               fmt(sc.control_period_s) + " s], got " + fmt(step));
      sc.kinematic.step_s = step;
      sc.dynamic.step_s = step;
    }
    if (const json* v = r.optional("max_accel")) {
      sc.kinematic.max_accel_mps2 = positive_max(*v, "plant.max_accel", kMaxAccelMps2, "m/s^2");
      sc.dynamic.max_accel_mps2 = sc.kinematic.max_accel_mps2;
    }
    // The dynamic plant's parameters (docs/plants.md); ranges that depend on
    // the geometry or on each other are checked by resolve_dynamic_params().
    DynamicPlantSettings& d = sc.dynamic;
    if (const json* v = r.optional("preset")) {
      const std::string name = string(*v, "plant.preset");
      if (name != "pickup" && name != "semi-trailer" && name != "farm-trailer")
        fail("plant.preset", "must be \"pickup\", \"semi-trailer\" or \"farm-trailer\", got " + in_quotes(name));
      d.preset = name;
    }
    if (const json* v = r.optional("trailer_axles")) {
      const int n = integer(*v, "plant.trailer_axles");
      if (n < 1 || n > 3) fail("plant.trailer_axles", "must be 1, 2 or 3, got " + std::to_string(n));
      d.trailer_axles = n;
    }
    // Upper bounds: far beyond any road vehicle, so the dynamic plant's
    // arithmetic stays in a sane range (its stiff tyres set its step).
    auto nonneg = [&](const char* key, const char* unit, double max, std::optional<double>& out) {
      if (const json* v = r.optional(key)) {
        const std::string field = std::string("plant.") + key;
        const double x = number(*v, field);
        if (!(x >= 0.0)) fail(field, std::string("must be a number >= 0 (") + unit + "), got " + fmt(x));
        if (x > max) fail(field, "must be at most " + fmt(max) + " " + unit + ", got " + fmt(x));
        out = x;
      }
    };
    auto pos = [&](const char* key, const char* unit, double max, std::optional<double>& out) {
      if (const json* v = r.optional(key)) out = positive_max(*v, std::string("plant.") + key, max, unit);
    };
    constexpr double kMaxMassKg = 1e6, kMaxInertiaKgm2 = 1e9;
    nonneg("axle_spread", "m", kMaxVehicleLengthM, d.axle_spread_m);
    pos("tractor_mass", "kg", kMaxMassKg, d.tractor_mass_kg);
    pos("tractor_inertia", "kg m^2", kMaxInertiaKgm2, d.tractor_inertia_kgm2);
    nonneg("tractor_cg", "m", kMaxVehicleLengthM, d.tractor_cg_m);
    pos("trailer_mass", "kg", kMaxMassKg, d.trailer_mass_kg);
    pos("trailer_inertia", "kg m^2", kMaxInertiaKgm2, d.trailer_inertia_kgm2);
    nonneg("trailer_cg", "m", kMaxVehicleLengthM, d.trailer_cg_m);
    nonneg("payload_mass", "kg", kMaxMassKg, d.payload_mass_kg);
    nonneg("payload_cg", "m", kMaxVehicleLengthM, d.payload_cg_m);
    pos("friction", "1", 10.0, d.friction);
    pos("cornering_coefficient", "1/rad", 100.0, d.cornering_coefficient);
    nonneg("steer_lag", "s", 10.0, d.steer_lag_s);
    pos("pedal_limit", "g", 10.0, d.pedal_limit_g);
    nonneg("rolling_resistance", "1", 1.0, d.rolling_resistance);
    try {
      (void)resolve_dynamic_params(sc.vehicle, d);
    } catch (const std::invalid_argument& e) {
      const auto [member, reason] = split_reason(e.what());
      fail(member.empty() ? std::string("plant") : "plant." + member, reason);
    }
  }

  // Optional measurement imperfections (docs/plants.md): noise and delays.
  void measurement(const json& j, Scenario& sc) const {
    const ObjectReader r(j, "measurement", source_,
                         {"position_noise", "heading_noise", "articulation_noise", "delay", "actuation_delay",
                          "seed"});
    MeasurementSettings& m = sc.measurement;
    auto nonneg = [&](const char* key, const char* unit, double max, double& out) {
      if (const json* v = r.optional(key)) {
        const std::string field = std::string("measurement.") + key;
        const double x = number(*v, field);
        if (!(x >= 0.0 && x <= max))
          fail(field, "must be in [0, " + fmt(max) + "] " + unit + ", got " + fmt(x));
        out = x;
      }
    };
    nonneg("position_noise", "m", 10.0, m.position_noise_m);
    nonneg("heading_noise", "rad", 1.0, m.heading_noise_rad);
    nonneg("articulation_noise", "rad", 1.0, m.articulation_noise_rad);
    nonneg("delay", "s", 10.0, m.delay_s);
    nonneg("actuation_delay", "s", 10.0, m.actuation_delay_s);
    if (const json* v = r.optional("seed")) {
      const double x = number(*v, "measurement.seed");
      if (!(x >= 0.0 && x == std::floor(x) && x <= 9007199254740992.0))
        fail("measurement.seed", "must be an integer in [0, 2^53], got " + fmt(x));
      m.seed = static_cast<std::uint64_t>(x);
    }
  }

  // Sudden pushes of the true vehicle (scenario.hpp Disturbance): applied in
  // time order, so they are sorted by t; the file may list them in any order.
  std::vector<Disturbance> disturbances(const json& j, double duration_s) const {
    if (!j.is_array()) fail("disturbances", "must be an array of {\"t\", \"lateral_push\", \"heading_kick\"}, got " + describe(j));
    if (j.size() > kMaxDisturbances)
      fail("disturbances", "has " + std::to_string(j.size()) + " entries; at most " + std::to_string(kMaxDisturbances));
    std::vector<Disturbance> out;
    out.reserve(j.size());
    for (std::size_t i = 0; i < j.size(); ++i) {
      const std::string field = "disturbances[" + std::to_string(i) + "]";
      const ObjectReader r(j[i], field, source_, {"t", "lateral_push", "heading_kick"});
      Disturbance d;
      d.t_s = number_in(r.required("t"), field + ".t", 0.0, duration_s, "s (0 to duration)");
      if (const json* v = r.optional("lateral_push"))
        d.lateral_push_m = number_in(*v, field + ".lateral_push", -kMaxLateralPushM, kMaxLateralPushM, "m");
      if (const json* v = r.optional("heading_kick"))
        d.heading_kick_rad = number_in(*v, field + ".heading_kick", -kMaxHeadingKickRad, kMaxHeadingKickRad, "rad");
      if (d.lateral_push_m == 0.0 && d.heading_kick_rad == 0.0)
        fail(field, "does nothing: give a non-zero \"lateral_push\" (m) or \"heading_kick\" (rad)");
      out.push_back(d);
    }
    std::stable_sort(out.begin(), out.end(), [](const Disturbance& a, const Disturbance& b) { return a.t_s < b.t_s; });
    return out;
  }

  // The scenario's name for a PredictiveParams member that resolved() reports.
  static std::string controller_field(const std::string& member) {
    if (member == "speed") return "speed";
    std::string name = member;
    for (const char* suffix : {"_m", "_rad"}) {
      const std::string s = suffix;
      if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) {
        name.erase(name.size() - s.size());
        break;
      }
    }
    return "controller." + name;
  }

  // Splits a core-library "field: reason" message.
  static std::pair<std::string, std::string> split_reason(const std::string& what) {
    const auto colon = what.find(": ");
    if (colon == std::string::npos) return {"", what};
    return {what.substr(0, colon), what.substr(colon + 2)};
  }

  // Everything the run will build must build now, so that an invalid
  // scenario is refused before any output is written.
  void check_buildable(const Scenario& sc, bool nmpc_given) const {
    std::optional<Path> built;
    try {
      built.emplace(sc.path);
    } catch (const PathError& e) {
      fail(e.field(), split_reason(e.what()).second);
    }
    double length_m = 0.0;
    for (std::size_t i = 0; i < built->segment_count(); ++i) {
      length_m += built->segment(i).length_m();
      if (length_m > kMaxPathLengthM)
        fail("path[" + std::to_string(i) + "]",
             "the path is " + fmt(length_m) + " m long up to this segment; scenarios are limited to " +
                 fmt(kMaxPathLengthM / 1000.0) + " km (the controller's tables grow with the length)");
    }
    try {
      (void)sc.predictive.resolved(sc.vehicle);
    } catch (const std::invalid_argument& e) {
      const auto [member, reason] = split_reason(e.what());
      fail(member.empty() ? std::string("controller") : controller_field(member), reason);
    }
    // Given NMPC parameters are checked whichever controller the file names
    // (`hitchpilot compare --controllers` may run the NMPC on it); a file
    // that gives none is checked for the NMPC only when it runs it, so that
    // a scenario valid for the paper's controller stays valid.
    if (sc.controller == "nmpc" || nmpc_given) {
      try {
        (void)nmpc_params(sc).resolved(sc.vehicle);
      } catch (const std::invalid_argument& e) {
        const auto [member, reason] = split_reason(e.what());
        fail(member.empty() ? std::string("controller.nmpc")
                            : member == "speed" ? member : "controller.nmpc." + member,
             reason);
      }
    }
    // A controller or plant may check more than the shared parameters. The
    // articulation plan checks nothing (a failed plan falls back) and costs
    // tens to hundreds of ms per segment: the probe is built without it.
    try {
      Scenario probe = sc;
      probe.predictive.plan_beyond_reach = false;
      (void)make_controller(probe, *built);
    } catch (const std::exception& e) {
      const auto [member, reason] = split_reason(e.what());
      fail(member.empty() || member == "controller" ? std::string("controller") : controller_field(member),
           reason);
    }
    try {
      (void)make_plant(sc);
    } catch (const std::exception& e) {
      const auto [member, reason] = split_reason(e.what());
      // A plant names its own field ("plant.step") where it can.
      const bool names_field = member == "plant" || member.rfind("plant.", 0) == 0;
      fail(names_field ? member : std::string("plant"), names_field ? reason : std::string(e.what()));
    }
    // A path the vehicle cannot follow is refused like any invalid field, so
    // every embedder that parses gets the check; warnings are left to
    // scenario_feasibility() (hitchpilot validate prints them).
    const FeasibilityReport report =
        check_feasibility(*built, sc.vehicle, feasibility_options(sc.vehicle, sc.predictive));
    if (const FeasibilityFinding* e = report.first_error()) fail(e->field, e->message);
  }

  const std::string& source_;
};

}  // namespace

Scenario parse_scenario(const std::string& json_text, const std::string& source) {
  const json doc = parse_json(json_text, source);
  return ScenarioParser(source).parse(doc);
}

void check_scenario_runs(const Scenario& sc, const std::string& source) { ScenarioParser(source).check_runs(sc); }

FeasibilityReport scenario_feasibility(const Scenario& sc) {
  return check_feasibility(Path(sc.path), sc.vehicle, feasibility_options(sc.vehicle, sc.predictive));
}

std::string read_scenario_text(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw ScenarioError(path, "file", "cannot read: no such file");
  if (fs::is_directory(st)) throw ScenarioError(path, "file", "cannot read: is a directory");
  auto too_large = [&](const std::string& size) {
    return ScenarioError(path, "file", "is " + size + " bytes; scenario files are limited to " +
                                           std::to_string(kMaxFileBytes) + " bytes");
  };
  const std::uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > kMaxFileBytes) throw too_large(std::to_string(size));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError(path, "file", "cannot read: permission denied or unreadable");
  // A pipe has no size to check first: read in chunks, up to one past the limit.
  std::string text;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    text.append(chunk, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxFileBytes) throw too_large("more than " + std::to_string(kMaxFileBytes));
  }
  if (in.bad()) throw ScenarioError(path, "file", "cannot read: I/O error");
  return text;
}

Scenario load_scenario_file(const std::string& path) { return parse_scenario(read_scenario_text(path), path); }

ScenarioError::ScenarioError(std::string file, std::string field, const std::string& reason)
    : std::runtime_error(detail::file_field_message(file, field, reason)),
      file_(std::move(file)),
      field_(std::move(field)) {}

std::string printable_text(std::string_view s) { return detail::printable(s, /*keep_utf8=*/true); }

}  // namespace hitchpilot::io
