#pragma once
// `hitchpilot plot`: the paper-style static figures of one or more runs
// (lateral error and heading error over time with the driving modes shaded,
// and the top-down path), as SVG and PNG. Drawn by gnuplot (Debian's
// gnuplot-nox: its svg and pngcairo terminals), which this writes a script
// and data files for, so axes, ticks and fonts come from a well-kept tool.

#include <stdexcept>
#include <string>
#include <vector>

#include "hitchpilot/io/run_reader.hpp"
#include "hitchpilot/vehicle/kinematic_model.hpp"

namespace hitchpilot::io {

class FigureError : public std::runtime_error {
 public:
  explicit FigureError(const std::string& what) : std::runtime_error(what) {}
};

struct FigureOptions {
  std::string prefix;               ///< Put before each file name, e.g. "docking-"; no '/'.
  std::string title;                ///< Empty: made from the scenario names.
  bool titles = true;               ///< Whether figures carry a title (papers usually want none).
  std::vector<std::string> labels;  ///< One per run, or empty: run_labels().
  std::string gnuplot = "gnuplot";  ///< Program to run, found on PATH.
};

/// The figures' file names without folder and prefix, in the order written.
std::vector<std::string> figure_names();  // lateral-error, heading-error, path

/// Closed outlines of the bodies and wheels, plus the drawbar, for one state:
/// each polyline is a list of points (closed ones repeat their first point).
std::vector<std::vector<Vec2>> vehicle_outline(const VehicleGeometry& g, double control_offset_m,
                                               const VehicleState& s, double steer_rad);

/// Writes PREFIX{lateral-error,heading-error,path}.{svg,png} into out_dir
/// (created if missing; files of those names are replaced) and returns the
/// paths written, all six or none replaced. Titles and labels are drawn with
/// control characters as spaces. Throws std::invalid_argument for a prefix
/// with '/' or an out_dir or prefix with a control character, FigureError
/// when gnuplot is missing or fails, and std::runtime_error when out_dir
/// cannot be written.
std::vector<std::string> write_figures(const std::vector<RunData>& runs, const std::string& out_dir,
                                       const FigureOptions& options);

}  // namespace hitchpilot::io
