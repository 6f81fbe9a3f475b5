#pragma once
// `hitchpilot report`: one self-contained HTML file that replays one or more
// runs top-down and plots their errors, with the front end (web/, bundled at
// build time) and the runs' data inside it. Also the drawing helpers that
// the static figures (figures.hpp) share with it.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hitchpilot/io/run_reader.hpp"
#include "hitchpilot/path/path.hpp"
#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot::io {

struct ReportOptions {
  std::string title;                ///< Empty: made from the scenario names.
  std::vector<std::string> labels;  ///< One per run, or empty: run_labels().
  std::string generator = "hitchpilot";  ///< Named in the footer; keep it free of dates.
};

/// Names the runs in legends: the controller when that tells them apart (the
/// peers on one scenario), else the folder name, else the folder as given.
std::vector<std::string> run_labels(const std::vector<RunData>& runs);

/// Title made from the runs' scenario names.
std::string default_title(const std::vector<RunData>& runs);

/// Outline sizes for drawing the vehicle. The scenario gives only the
/// wheelbases and the hitch offset, so overhangs, width and wheels are
/// plausible proportions of them, for pictures only; the trailer's rear is
/// put at the control point when that lies behind the axle (docking).
struct VehicleDrawing {
  double width_m = 0.0;            ///< Both bodies.
  double tractor_front_m = 0.0;    ///< Body front ahead of the front axle.
  double tractor_rear_m = 0.0;     ///< Body rear behind the rear axle.
  double trailer_front_m = 0.0;    ///< Body front ahead of the trailer axle.
  double trailer_rear_m = 0.0;     ///< Body rear behind the trailer axle.
  double wheel_diameter_m = 0.0;
  double wheel_width_m = 0.0;
};
VehicleDrawing vehicle_drawing(const VehicleGeometry& g, double control_offset_m);

/// Points along each segment of the path, about spacing_m apart, both ends included.
std::vector<std::vector<Vec2>> sample_path(const Path& path, double spacing_m);

/// The compact text form the report stores each trace column in: values
/// rounded to multiples of 1/scale, first value then successive differences,
/// each zig-zag mapped to >= 0 and written in 5-bit groups, least significant
/// first, one character of the URL-safe base64 alphabet per group, with
/// index + 32 when another group follows. Non-finite values are written as a
/// repeat of the previous value; their row indices go to `non_finite`.
std::string encode_column(const std::vector<double>& values, double scale, std::vector<std::size_t>& non_finite);
/// The inverse (for tests and tools); non-finite entries are not restored.
std::vector<double> decode_column(std::string_view text, double scale);

/// The data the front end reads (JSON), deterministic for the same runs.
std::string report_data_json(const std::vector<RunData>& runs, const ReportOptions& options);

/// The whole HTML file. Throws std::invalid_argument when runs is empty or
/// labels does not match it.
std::string report_html(const std::vector<RunData>& runs, const ReportOptions& options);

}  // namespace hitchpilot::io
