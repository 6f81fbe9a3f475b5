#include "hitchpilot/io/report_html.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "hitchpilot/io/run_output.hpp"
#include "report_assets.hpp"

namespace hitchpilot::io {

namespace {

using ojson = nlohmann::ordered_json;

// Identifies the data layout for the front end (web/src/data.js checks it).
constexpr const char* kDataFormat = "hitchpilot-report/1";

// Path points 0.1 m apart draw every curve of a vehicle path smoothly at any
// zoom a screen allows, and cost ~4 characters each.
constexpr double kPathSpacing_m = 0.1;
constexpr double kPathScale_per_m = 1e3;  // 1 mm

// One resolution per trace column, as 1/scale: far below what a plot or the
// replay can show, and fine enough that the last plotted error matches
// summary.json to its printed precision. Coarser steps would shorten the text
// only a little, since differences between rows are small either way.
struct ColumnSpec {
  const char* name;
  double scale;
  std::function<double(const TraceRow&)> get;
};

const std::vector<ColumnSpec>& column_specs() {
  static const std::vector<ColumnSpec> specs = {
      {"t", 1e4, [](const TraceRow& r) { return r.t_s; }},                                      // 0.1 ms
      {"x", 1e4, [](const TraceRow& r) { return r.state.x_m; }},                                // 0.1 mm
      {"y", 1e4, [](const TraceRow& r) { return r.state.y_m; }},
      {"heading", 1e5, [](const TraceRow& r) { return r.state.heading_rad; }},                  // 0.01 mrad
      {"articulation", 1e5, [](const TraceRow& r) { return r.state.articulation_rad; }},
      {"steer", 1e5, [](const TraceRow& r) { return r.steer_rad; }},
      {"speed", 1e4, [](const TraceRow& r) { return r.speed_mps; }},                            // 0.1 mm/s
      {"lateral_error", 1e6, [](const TraceRow& r) { return r.lateral_error_m; }},              // 1 um
      {"heading_error", 1e6, [](const TraceRow& r) { return r.heading_error_rad; }},            // 1 urad
      {"steer_command", 1e5, [](const TraceRow& r) { return r.steer_command_rad; }},
      {"speed_command", 1e4, [](const TraceRow& r) { return r.speed_command_mps; }},
      {"articulation_target", 1e5, [](const TraceRow& r) { return r.articulation_target_rad; }},
      {"control_x", 1e4, [](const TraceRow& r) { return r.control_point.x_m; }},
      {"control_y", 1e4, [](const TraceRow& r) { return r.control_point.y_m; }},
  };
  return specs;
}

constexpr std::string_view kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
// JavaScript numbers hold integers exactly up to 2^53; staying below 2^50
// leaves room for the sums the decoder forms.
constexpr double kLargestQuantum = 1125899906842624.0;  // 2^50

void append_group_code(std::string& out, std::uint64_t z) {
  do {
    const unsigned group = static_cast<unsigned>(z & 31u);
    z >>= 5;
    out += kAlphabet[group + (z != 0 ? 32u : 0u)];
  } while (z != 0);
}

std::string folder_name(const std::string& dir) {
  std::filesystem::path p(dir);
  if (p.filename().empty()) p = p.parent_path();  // "out/docking/"
  return p.filename().string();
}

bool all_unique(const std::vector<std::string>& v) {
  return std::set<std::string>(v.begin(), v.end()).size() == v.size();
}

// The same object summary.json holds, so the report shows exactly its fields.
ojson summary_object(const RunSummary& s) { return ojson::parse(summary_json(s)); }

ojson run_object(const RunData& run, const std::string& label) {
  ojson j;
  j["label"] = label;
  j["dir"] = run.dir;
  j["summary"] = summary_object(run.summary);

  const VehicleGeometry& g = run.scenario.vehicle;
  const double control_offset_m = run.scenario.predictive.tracking.control_offset_m;
  j["vehicle"] = {{"tractor_wheelbase", g.tractor_wheelbase_m},
                  {"trailer_wheelbase", g.trailer_wheelbase_m},
                  {"hitch_offset", g.hitch_offset_m},
                  {"max_steer", g.max_steer_rad},
                  {"max_articulation", g.max_articulation()},
                  {"control_point", control_offset_m}};
  const VehicleDrawing d = vehicle_drawing(g, control_offset_m);
  j["drawing"] = {{"width", d.width_m},
                  {"tractor_front", d.tractor_front_m},
                  {"tractor_rear", d.tractor_rear_m},
                  {"trailer_front", d.trailer_front_m},
                  {"trailer_rear", d.trailer_rear_m},
                  {"wheel_diameter", d.wheel_diameter_m},
                  {"wheel_width", d.wheel_width_m}};

  // The path as the library evaluates it, so the report draws exactly the
  // curve the errors were measured against.
  const Path path(run.scenario.path);
  const auto samples = sample_path(path, kPathSpacing_m);
  ojson segments = ojson::array();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    std::vector<double> xs, ys;
    for (const Vec2& p : samples[i]) {
      xs.push_back(p.x);
      ys.push_back(p.y);
    }
    std::vector<std::size_t> ignored;
    const PathSegment& seg = path.segment(i);
    // Body headings at both ends: where the dock or the finish line faces.
    segments.push_back({{"direction", to_string(seg.direction())},
                        {"start_heading", seg.at(0.0).heading_rad},
                        {"end_heading", seg.at(seg.length_m()).heading_rad},
                        {"scale", kPathScale_per_m},
                        {"x", encode_column(xs, kPathScale_per_m, ignored)},
                        {"y", encode_column(ys, kPathScale_per_m, ignored)}});
  }
  j["path"] = std::move(segments);

  j["rows"] = run.trace.size();
  ojson columns;
  std::vector<double> values(run.trace.size());
  for (const ColumnSpec& c : column_specs()) {
    std::transform(run.trace.begin(), run.trace.end(), values.begin(), c.get);
    std::vector<std::size_t> non_finite;
    ojson col;
    col["scale"] = c.scale;
    col["data"] = encode_column(values, c.scale, non_finite);
    if (!non_finite.empty()) col["non_finite"] = non_finite;
    columns[c.name] = std::move(col);
  }
  j["columns"] = std::move(columns);

  // The driving mode as runs of rows: [first row, mode], in order.
  ojson modes = ojson::array();
  for (std::size_t i = 0; i < run.trace.size(); ++i)
    if (i == 0 || run.trace[i].mode != run.trace[i - 1].mode) modes.push_back({i, to_string(run.trace[i].mode)});
  j["modes"] = std::move(modes);
  return j;
}

// Inline <script> and <style> end at the first "</script" or "</style",
// whatever the context; a backslash before the slash means the same to
// JavaScript and CSS but not to the HTML parser.
std::string escape_end_tags(std::string_view text, std::string_view tag) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text.compare(i, 2, "</") == 0 && i + 2 + tag.size() <= text.size()) {
      bool match = true;
      for (std::size_t k = 0; match && k < tag.size(); ++k)
        match = std::tolower(static_cast<unsigned char>(text[i + 2 + k])) == tag[k];
      if (match) {
        out += "<\\/";
        ++i;
        continue;
      }
    }
    // "<!--" inside a script changes how the HTML parser looks for its end.
    if (text.compare(i, 4, "<!--") == 0) {
      out += "<\\!--";
      i += 3;
      continue;
    }
    out += text[i];
  }
  return out;
}

std::string escape_html(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace

std::vector<std::string> run_labels(const std::vector<RunData>& runs) {
  std::vector<std::string> by_controller, by_controller_plant, by_folder, by_dir;
  for (const RunData& r : runs) {
    by_controller.push_back(r.summary.controller);
    by_controller_plant.push_back(r.summary.controller + " / " + r.summary.plant);
    by_folder.push_back(folder_name(r.dir));
    by_dir.push_back(r.dir);
  }
  for (const auto* candidate : {&by_controller, &by_controller_plant, &by_folder, &by_dir})
    if (all_unique(*candidate)) return *candidate;
  // The same folder given twice: number the repeats.
  for (std::size_t i = 0; i < by_dir.size(); ++i) by_dir[i] += " #" + std::to_string(i + 1);
  return by_dir;
}

std::string default_title(const std::vector<RunData>& runs) {
  std::vector<std::string> names;
  for (const RunData& r : runs)
    if (std::find(names.begin(), names.end(), r.summary.scenario) == names.end()) names.push_back(r.summary.scenario);
  std::string title;
  for (const std::string& n : names) title += (title.empty() ? "" : ", ") + n;
  return title.empty() ? "hitchpilot run" : title;
}

VehicleDrawing vehicle_drawing(const VehicleGeometry& g, double control_offset_m) {
  const double l1 = g.tractor_wheelbase_m, l2 = g.trailer_wheelbase_m;
  VehicleDrawing d;
  // 2.55 m is the road-legal width in the EU; small tractors are narrower.
  d.width_m = std::clamp(0.75 * l1, 1.6, 2.55);
  d.tractor_front_m = 0.3 * l1;
  d.tractor_rear_m = 0.25 * l1;
  // A rear about a quarter of the wheelbase behind the axle matches both the
  // paper's trailer (1.5 m behind a 6.3 m wheelbase) and a semi-trailer.
  d.trailer_rear_m = control_offset_m < 0.0 ? -control_offset_m : 0.24 * l2;
  if (g.hitch_offset_m >= 0.0) {
    // Drawbar trailer: the box ends a drawbar's length behind the hitch.
    d.trailer_front_m = l2 - std::min(1.5, 0.25 * l2);
  } else {
    // Semi-trailer: the box reaches over the tractor, ahead of the kingpin.
    d.trailer_front_m = l2 + 0.16 * l2;
  }
  d.wheel_diameter_m = std::clamp(0.3 * l1, 0.6, 1.1);
  d.wheel_width_m = 0.35 * d.wheel_diameter_m;
  return d;
}

std::vector<std::vector<Vec2>> sample_path(const Path& path, double spacing_m) {
  if (!(spacing_m > 0.0)) throw std::invalid_argument("sample_path: spacing must be > 0");
  std::vector<std::vector<Vec2>> out;
  for (std::size_t i = 0; i < path.segment_count(); ++i) {
    const PathSegment& seg = path.segment(i);
    const double length_m = seg.length_m();
    const auto n = static_cast<std::size_t>(std::max(1.0, std::ceil(length_m / spacing_m)));
    std::vector<Vec2> pts;
    pts.reserve(n + 1);
    for (std::size_t k = 0; k <= n; ++k) pts.push_back(seg.at(length_m * static_cast<double>(k) / n).point);
    out.push_back(std::move(pts));
  }
  return out;
}

std::string encode_column(const std::vector<double>& values, double scale, std::vector<std::size_t>& non_finite) {
  std::string out;
  out.reserve(values.size() * 2);
  std::int64_t previous = 0;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double q = std::nearbyint(values[i] * scale);
    std::int64_t n = previous;
    if (std::isfinite(q) && std::fabs(q) <= kLargestQuantum)
      n = static_cast<std::int64_t>(q);
    else
      non_finite.push_back(i);
    const std::int64_t delta = n - previous;
    previous = n;
    // Zig-zag: 0, -1, 1, -2, 2 ... -> 0, 1, 2, 3, 4 ..., so small differences
    // of either sign take few groups.
    const std::uint64_t z = (static_cast<std::uint64_t>(delta) << 1) ^ static_cast<std::uint64_t>(delta >> 63);
    append_group_code(out, z);
  }
  return out;
}

std::vector<double> decode_column(std::string_view text, double scale) {
  std::vector<double> out;
  std::int64_t value = 0;
  std::uint64_t z = 0;
  int shift = 0;
  for (char c : text) {
    const std::size_t digit = kAlphabet.find(c);
    if (digit == std::string_view::npos) throw std::invalid_argument("decode_column: unexpected character");
    z |= static_cast<std::uint64_t>(digit & 31u) << shift;
    shift += 5;
    if (digit >= 32) continue;
    const auto delta = static_cast<std::int64_t>((z >> 1) ^ (~(z & 1) + 1));
    value += delta;
    out.push_back(static_cast<double>(value) / scale);
    z = 0;
    shift = 0;
  }
  return out;
}

std::string report_data_json(const std::vector<RunData>& runs, const ReportOptions& options) {
  if (runs.empty()) throw std::invalid_argument("report: no runs");
  const std::vector<std::string> labels = options.labels.empty() ? run_labels(runs) : options.labels;
  if (labels.size() != runs.size())
    throw std::invalid_argument("report: " + std::to_string(labels.size()) + " labels for " +
                                std::to_string(runs.size()) + " runs");
  ojson j;
  j["format"] = kDataFormat;
  j["title"] = options.title.empty() ? default_title(runs) : options.title;
  j["generator"] = options.generator;
  ojson list = ojson::array();
  for (std::size_t i = 0; i < runs.size(); ++i) list.push_back(run_object(runs[i], labels[i]));
  j["runs"] = std::move(list);
  std::string text = j.dump(-1, ' ', false, ojson::error_handler_t::replace);
  // '<' only occurs inside JSON strings, where \u003c means the same; without
  // it no text of a label or path can end the <script> element early.
  std::string safe;
  safe.reserve(text.size());
  for (char c : text) {
    if (c == '<')
      safe += "\\u003c";
    else
      safe += c;
  }
  return safe;
}

std::string report_html(const std::vector<RunData>& runs, const ReportOptions& options) {
  const std::string data = report_data_json(runs, options);
  const std::string title = options.title.empty() ? default_title(runs) : options.title;
  std::string html;
  html.reserve(data.size() + report_assets::script().size() + report_assets::stylesheet().size() + 1024);
  html += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  html += "<meta name=\"generator\" content=\"" + escape_html(options.generator) + "\">\n";
  html += "<title>" + escape_html(title) + " - hitchpilot report</title>\n";
  html += "<style>\n" + escape_end_tags(report_assets::stylesheet(), "style") + "\n</style>\n";
  html += "</head>\n<body>\n";
  html += "<noscript>This report needs JavaScript for its replay and plots.</noscript>\n";
  html += "<div id=\"hp-app\"></div>\n";
  html += "<script type=\"application/json\" id=\"hp-data\">" + data + "</script>\n";
  html += "<script>\n" + escape_end_tags(report_assets::script(), "script") + "\n</script>\n";
  html += "</body>\n</html>\n";
  return html;
}

}  // namespace hitchpilot::io
