#include "hitchpilot/io/figures.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "hitchpilot/io/report_html.hpp"
#include "hitchpilot/io/run_output.hpp"

extern char** environ;

#include "file_set.hpp"
#include "interrupt_cleanup.hpp"
#include "text_util.hpp"

namespace hitchpilot::io {

namespace {

namespace fs = std::filesystem;

// Colour-blind-safe (Okabe and Ito), the same order as the HTML report's.
constexpr const char* kRunColours[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7",
                                       "#E69F00", "#56B4E9", "#000000", "#F0E442"};
constexpr std::size_t kRunColourCount = sizeof kRunColours / sizeof kRunColours[0];

struct ModeStyle {
  DrivingMode mode;
  const char* name;
  const char* colour;
  double opacity;
};
// Stopped rows stay unshaded: they are the instants around cusps and the end.
constexpr ModeStyle kModeStyles[] = {{DrivingMode::kForward, "forward", "#009E73", 0.13},
                                     {DrivingMode::kBackward, "backward", "#0072B2", 0.11},
                                     {DrivingMode::kCorrection, "correction", "#E69F00", 0.28}};

// A time plot keeps the smallest and the largest value of each of this many
// buckets: every peak survives, and a vector file stays a few hundred kB even
// for hours of simulated driving.
constexpr std::size_t kTimeBuckets = 1500;
constexpr std::size_t kMaxPathPoints = 4000;

std::string number(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.7g", v);
  return buf;
}

// gnuplot single-quoted strings take everything literally but '' for ', up
// to the end of the line: a newline in a title or a scenario name would end
// the string and start a command, so control characters become spaces.
// (Paths are refused instead, by write_figures: a changed path is another file.)
std::string quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "''";
    else if (detail::is_control(c)) out += ' ';
    else out += c;
  }
  return out + "'";
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + p.string());
}

// Rows to draw of a time series: all of them when few, else each bucket's
// extremes in time order.
std::vector<std::size_t> decimate_min_max(const std::vector<double>& v) {
  std::vector<std::size_t> keep;
  const std::size_t n = v.size();
  if (n <= 2 * kTimeBuckets) {
    for (std::size_t i = 0; i < n; ++i) keep.push_back(i);
    return keep;
  }
  for (std::size_t b = 0; b < kTimeBuckets; ++b) {
    const std::size_t lo = b * n / kTimeBuckets, hi = (b + 1) * n / kTimeBuckets;
    std::size_t imin = lo, imax = lo;
    for (std::size_t i = lo; i < hi; ++i) {
      if (std::isnan(v[i])) {
        keep.push_back(i);  // keeps the gap visible
        continue;
      }
      if (std::isnan(v[imin]) || v[i] < v[imin]) imin = i;
      if (std::isnan(v[imax]) || v[i] > v[imax]) imax = i;
    }
    keep.push_back(std::min(imin, imax));
    if (imax != imin) keep.push_back(std::max(imin, imax));
  }
  keep.push_back(n - 1);
  std::sort(keep.begin(), keep.end());
  keep.erase(std::unique(keep.begin(), keep.end()), keep.end());
  return keep;
}

std::string time_series_file(const RunData& run, double scale, bool lateral) {
  std::vector<double> v;
  v.reserve(run.trace.size());
  for (const TraceRow& r : run.trace) v.push_back(scale * (lateral ? r.lateral_error_m : r.heading_error_rad));
  std::string out = lateral ? "# t [s]  lateral error [cm]\n" : "# t [s]  heading error [deg]\n";
  for (std::size_t i : decimate_min_max(v)) out += number(run.trace[i].t_s) + " " + number(v[i]) + "\n";
  return out;
}

// The extent of everything the path plot draws, to choose its ranges and shape.
struct Bounds {
  double min_x = 1e300, max_x = -1e300, min_y = 1e300, max_y = -1e300;
  void add(Vec2 p) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return;
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
    min_y = std::min(min_y, p.y);
    max_y = std::max(max_y, p.y);
  }
  bool empty() const { return !(max_x >= min_x && max_y >= min_y); }
};

std::string polyline_block(const std::vector<Vec2>& pts, Bounds& bounds) {
  std::string out;
  for (const Vec2& p : pts) {
    out += number(p.x) + " " + number(p.y) + "\n";
    bounds.add(p);
  }
  return out + "\n";  // a blank line ends one polyline
}

// Appends `text` to `into` unless an equal text was appended before; true
// when appended. What several runs share (a path, a start) is drawn once.
bool append_once(std::string& into, std::vector<std::string>& seen, std::string text) {
  if (std::find(seen.begin(), seen.end(), text) != seen.end()) return false;
  into += text;
  seen.push_back(std::move(text));
  return true;
}

std::string trail_file(const RunData& run, Bounds& bounds) {
  const std::size_t n = run.trace.size();
  const std::size_t stride = std::max<std::size_t>(1, (n + kMaxPathPoints - 1) / kMaxPathPoints);
  std::vector<Vec2> pts;
  for (std::size_t i = 0; i < n; i += stride) pts.push_back(run.trace[i].control_point.position());
  if ((n - 1) % stride != 0) pts.push_back(run.trace[n - 1].control_point.position());
  return "# control point x [m]  y [m]\n" + polyline_block(pts, bounds);
}

std::string outline_file(const RunData& run, const TraceRow& row, Bounds& bounds) {
  std::string out;
  for (const auto& poly : vehicle_outline(run.scenario.vehicle, run.scenario.predictive.tracking.control_offset_m,
                                          row.state, row.steer_rad))
    out += polyline_block(poly, bounds);
  return out;
}

struct Interval {
  double t0_s, t1_s;
  DrivingMode mode;
};

std::vector<Interval> mode_intervals(const RunData& run) {
  std::vector<Interval> out;
  const auto& tr = run.trace;
  std::size_t start = 0;
  for (std::size_t i = 1; i <= tr.size(); ++i)
    if (i == tr.size() || tr[i].mode != tr[start].mode) {
      out.push_back({tr[start].t_s, i == tr.size() ? tr.back().t_s : tr[i].t_s, tr[start].mode});
      start = i;
    }
  return out;
}

// The dock behind the end of a path driven backward (a wall where the
// trailer's rear stops), or a finish line across the end of one driven forward.
std::vector<Vec2> goal_polygon(const RunData& run) {
  const Path path(run.scenario.path);
  const PathSegment& last = path.segment(path.segment_count() - 1);
  const Projection end = last.at(last.length_m());
  const Vec2 u = unit(end.heading_rad), n = unit(end.heading_rad + kPi / 2);
  const VehicleDrawing d = vehicle_drawing(run.scenario.vehicle, run.scenario.predictive.tracking.control_offset_m);
  const double half_m = d.width_m / 2 + 0.6;
  if (last.direction() == Direction::kBackward) {
    const double c = run.scenario.predictive.tracking.control_offset_m;
    const Vec2 rear = end.point - (c + d.trailer_rear_m) * u;
    const Vec2 a = rear - 0.2 * u, b = rear - 1.4 * u;
    return {a + half_m * n, b + half_m * n, b - half_m * n, a - half_m * n, a + half_m * n};
  }
  const Vec2 a = end.point + 0.15 * u, b = end.point - 0.15 * u;
  return {a + half_m * n, b + half_m * n, b - half_m * n, a - half_m * n, a + half_m * n};
}

void run_gnuplot(const std::string& program, const fs::path& script, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::string arg0 = program, arg1 = script.string();
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  pid_t pid = 0;
  int rc = 0;
  std::optional<detail::PendingChild> child;  // an interrupt stops it before emptying its folder
  {
    // gnuplot starts with the signal mask of before the hold, not the hold's.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t mask;
    pthread_sigmask(SIG_SETMASK, nullptr, &mask);
    posix_spawnattr_setsigmask(&attr, &mask);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
    const detail::SignalsHeld held;  // no interrupt between the start and the registration
    rc = ::posix_spawnp(&pid, program.c_str(), &actions, &attr, argv, environ);
    if (rc == 0) child.emplace(pid);
    posix_spawnattr_destroy(&attr);
  }
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    throw FigureError("cannot start " + program + ": " + std::strerror(rc) +
                      (rc == ENOENT ? " (install Debian's gnuplot-nox, e.g. with scripts/setup-deps.sh)" : ""));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) {
      child.reset();
      throw FigureError("waiting for " + program + ": " + std::strerror(errno));
    }
  child.reset();  // reaped: its pid may be another process's from now on
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream in(log);
    std::ostringstream text;
    text << in.rdbuf();
    throw FigureError(program + " failed" +
                      (WIFEXITED(status) ? " with exit status " + std::to_string(WEXITSTATUS(status)) : "") + ":\n" +
                      text.str());
  }
}

// The working folder, and every file made in it, are removed by an interrupt
// too (remove_pending_temporaries): at() names each file before it is made.
class TempFolder {
 public:
  explicit TempFolder(const fs::path& parent) {
    std::string templ = (parent / ".hitchpilot-plot-XXXXXX").string();
    // Made and registered with no interrupt between the two (mkdtemp picks
    // the name, so it cannot be registered before).
    const detail::SignalsHeld held;
    if (!::mkdtemp(templ.data()))
      throw std::runtime_error("cannot create a temporary folder in " + parent.string() + ": " +
                               std::strerror(errno));
    path_ = templ;
    pending_.emplace_back(path_, detail::PendingKind::kFolder);
  }
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;
  const fs::path& path() const { return path_; }
  fs::path at(const std::string& name) {
    fs::path p = path_ / name;
    pending_.emplace_back(p, detail::PendingKind::kFile);
    return p;
  }

 private:
  fs::path path_;
  std::vector<detail::PendingPath> pending_;
};

// The terminals each figure is drawn with: a vector file for papers, a
// bitmap at slide resolution.
struct Terminal {
  const char* extension;
  int width_px, height_px;  ///< Of the time plots; the path plot follows its data's shape.
  const char* setup;        ///< Without the size.
};
constexpr Terminal kTerminals[] = {
    {"svg", 800, 450, "set terminal svg font 'Helvetica,13' linewidth 1.2 background rgb 'white'"},
    {"png", 1200, 675, "set terminal pngcairo font 'DejaVu Sans,15' linewidth 1.8 background rgb 'white'"},
};

}  // namespace

std::vector<std::string> figure_names() { return {"lateral-error", "heading-error", "path"}; }

std::vector<std::vector<Vec2>> vehicle_outline(const VehicleGeometry& g, double control_offset_m,
                                               const VehicleState& s, double steer_rad) {
  const VehicleDrawing d = vehicle_drawing(g, control_offset_m);
  // A rectangle along a body axis: from `back` behind to `front` ahead of
  // `origin`, `half` to each side, turned by `heading`.
  auto box = [](Vec2 origin, double heading, double back, double front, double half) {
    const Vec2 u = unit(heading), n = unit(heading + kPi / 2);
    const Vec2 b = origin - back * u, f = origin + front * u;
    return std::vector<Vec2>{b + half * n, f + half * n, f - half * n, b - half * n, b + half * n};
  };
  std::vector<std::vector<Vec2>> out;
  const Pose2 rear = s.tractor();
  const Pose2 front = tractor_front_axle_pose(g, s);
  const Pose2 hitch = hitch_pose(g, s);
  const Pose2 axle = trailer_axle_pose(g, s);
  const double th1 = s.heading_rad, th2 = s.trailer_heading();
  out.push_back(box(axle.position(), th2, d.trailer_rear_m, d.trailer_front_m, d.width_m / 2));
  out.push_back(box(rear.position(), th1, d.tractor_rear_m, g.tractor_wheelbase_m + d.tractor_front_m, d.width_m / 2));
  const double track_half_m = (d.width_m - d.wheel_width_m) / 2;
  const double r = d.wheel_diameter_m / 2, w = d.wheel_width_m / 2;
  for (double side : {-1.0, 1.0}) {
    out.push_back(box(axle.position() + side * track_half_m * unit(th2 + kPi / 2), th2, r, r, w));
    out.push_back(box(rear.position() + side * track_half_m * unit(th1 + kPi / 2), th1, r, r, w));
    out.push_back(box(front.position() + side * track_half_m * unit(th1 + kPi / 2), th1 + steer_rad, r, r, w));
  }
  // Drawbar from the trailer's front to the hitch (a semi-trailer's box
  // covers its kingpin, so it has none).
  if (d.trailer_front_m < g.trailer_wheelbase_m)
    out.push_back({axle.position() + d.trailer_front_m * unit(th2), hitch.position()});
  return out;
}

std::vector<std::string> write_figures(const std::vector<RunData>& runs, const std::string& out_dir,
                                       const FigureOptions& options) {
  if (runs.empty()) throw std::invalid_argument("plot: no runs");
  const std::vector<std::string> labels = options.labels.empty() ? run_labels(runs) : options.labels;
  if (labels.size() != runs.size())
    throw std::invalid_argument("plot: " + std::to_string(labels.size()) + " labels for " +
                                std::to_string(runs.size()) + " runs");
  if (out_dir.empty()) throw std::runtime_error("output folder: empty path");
  if (detail::has_control_character(out_dir))
    throw std::invalid_argument("output folder " + detail::printable(out_dir, true) + ": contains a control character");
  if (options.prefix.find('/') != std::string::npos || detail::has_control_character(options.prefix))
    throw std::invalid_argument("prefix \"" + detail::printable(options.prefix, true) +
                                "\": must be part of a file name (no '/' or control character)");
  // Removed again, while empty, if no figure gets there.
  detail::MadeFolders made(out_dir);

  // Everything is drawn in a private folder inside out_dir and renamed into
  // place at the end: a failure leaves no half-drawn figure behind.
  TempFolder tmp(out_dir);
  const fs::path& work = tmp.path();
  const std::string title = options.title.empty() ? default_title(runs) : options.title;
  constexpr double kCentimetresPerMetre = 100.0, kDegreesPerRadian = 180.0 / kPi;

  Bounds bounds;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string k = std::to_string(i);
    write_text(tmp.at("run" + k + "-lateral.dat"), time_series_file(runs[i], kCentimetresPerMetre, true));
    write_text(tmp.at("run" + k + "-heading.dat"), time_series_file(runs[i], kDegreesPerRadian, false));
    write_text(tmp.at("run" + k + "-trail.dat"), trail_file(runs[i], bounds));
  }
  std::string path_text, goal_text;
  // Paths of different scenarios are all drawn; the same one only once (its
  // points, added to the bounds again, change nothing there).
  std::vector<std::string> paths_seen;
  for (const RunData& run : runs) {
    std::string text;
    for (const auto& seg : sample_path(Path(run.scenario.path), 0.1)) text += polyline_block(seg, bounds);
    if (append_once(path_text, paths_seen, std::move(text))) goal_text += polyline_block(goal_polygon(run), bounds);
  }
  write_text(tmp.at("path.dat"), path_text);
  write_text(tmp.at("goal.dat"), goal_text);

  // Equal axes show the maneuver as it is, bodies included; a path much
  // longer than wide (a long straight) would shrink to a line, so there the
  // axes get their own scales and the bodies, which would be distorted, are
  // left out.
  Bounds with_bodies = bounds;
  // Every run's start, each different one once: runs of one scenario share
  // theirs, an overlay of several scenarios does not.
  std::string start_outline;
  std::vector<std::string> starts_seen;
  for (const RunData& run : runs) append_once(start_outline, starts_seen, outline_file(run, run.trace.front(), with_bodies));
  std::vector<std::string> end_outlines;
  for (const RunData& run : runs) end_outlines.push_back(outline_file(run, run.trace.back(), with_bodies));
  const double span_x = with_bodies.max_x - with_bodies.min_x, span_y = with_bodies.max_y - with_bodies.min_y;
  const double aspect = span_x > 0 && span_y > 0 ? span_y / span_x : 1.0;
  const bool equal_axes = aspect > 0.12 && aspect < 8.0;
  const Bounds& shown = equal_axes ? with_bodies : bounds;
  write_text(tmp.at("start.dat"), start_outline);
  for (std::size_t i = 0; i < runs.size(); ++i)
    write_text(tmp.at("run" + std::to_string(i) + "-end.dat"), end_outlines[i]);
  // With equal axes 4 % of the larger span around everything, the same on
  // all sides; else a margin of each axis's own span.
  const double pad_x_m = 0.04 * std::max(equal_axes ? std::max(span_x, span_y) : shown.max_x - shown.min_x, 1.0);
  const double pad_y_m =
      equal_axes ? pad_x_m : std::max(0.5, 0.15 * (shown.max_y - shown.min_y));

  const std::vector<Interval> intervals = mode_intervals(runs[0]);
  std::size_t key_entries = runs.size() + 3;  // path plot: dock, path, start, one per run
  std::size_t mode_entries = 0;
  for (const ModeStyle& m : kModeStyles)
    if (std::any_of(intervals.begin(), intervals.end(), [&](const Interval& iv) { return iv.mode == m.mode; }))
      ++mode_entries;
  key_entries = std::max(key_entries, runs.size() + mode_entries);
  // The key sits in the bottom margin, about four entries a line.
  const double bottom_margin = 4.0 + 1.4 * static_cast<double>((key_entries + 3) / 4);

  std::ostringstream gp;
  gp << "# Generated by hitchpilot plot; run from any folder (paths are absolute).\n"
     << "set encoding utf8\n"
     << "set termoption noenhanced\n"  // labels are plain text: no sub/superscripts from '_' or '^'
     << "set datafile missing 'NaN'\n"
     << "set border linewidth 1 linecolor rgb '#333333'\n"
     << "set grid linecolor rgb '#d8d8d8' linewidth 1 dashtype 1\n"
     << "set tics nomirror out\n"
     << "set key opaque box linecolor rgb '#cccccc' samplen 2.5 spacing 1.1\n"
     // Below the plot, where the key can hide no part of a line.
     << "set key at screen 0.5, screen 0.012 center bottom horizontal\n"
     << "set bmargin " << number(bottom_margin) << "\n";
  auto data = [&work](const std::string& name) { return quoted((work / name).string()); };
  std::vector<std::string> written;
  for (const Terminal& term : kTerminals) {
    for (const std::string& figure : figure_names()) {
      const std::string file = options.prefix + figure + "." + term.extension;
      int width_px = term.width_px, height_px = term.height_px;
      if (figure == "path" && equal_axes) {
        // About the data's shape: the plot area is roughly 85 % of the
        // width, and title, labels and key take roughly a third of the
        // time plots' height.
        height_px = static_cast<int>(std::clamp(0.85 * width_px * aspect + 0.33 * term.height_px,
                                                0.55 * term.height_px, 2.2 * term.height_px));
      }
      gp << "\n# --- " << file << "\n" << term.setup << " size " << width_px << "," << height_px << "\n"
         << "set output " << quoted(tmp.at(file).string()) << "\n"
         << "unset object\nunset title\n";
      if (figure == "path") {
        if (options.titles) gp << "set title " << quoted(title + ": path of the control point") << "\n";
        gp << (equal_axes ? "set size ratio -1\n" : "set size noratio\n") << "unset xzeroaxis\n"
           << "set xrange [" << number(shown.min_x - pad_x_m) << ":" << number(shown.max_x + pad_x_m) << "]\n"
           << "set yrange [" << number(shown.min_y - pad_y_m) << ":" << number(shown.max_y + pad_y_m) << "]\n"
           << "set xlabel 'x [m]'\n"
           << "set ylabel " << quoted(equal_axes ? "y [m]" : "y [m] (scale differs from x)") << "\n"
           << "plot " << data("goal.dat") << " with filledcurves closed fillcolor rgb '#9a9a9a' "
           << "fillstyle solid 0.55 noborder title 'dock / end'";
        if (equal_axes)
          gp << ", \\\n  " << data("start.dat") << " with lines linewidth 0.8 linecolor rgb '#8c8c8c' title 'start'";
        for (std::size_t i = 0; i < runs.size(); ++i) {
          const std::string k = std::to_string(i), colour = kRunColours[i % kRunColourCount];
          gp << ", \\\n  " << data("run" + k + "-trail.dat") << " with lines linewidth 2 linecolor rgb '" << colour
             << "' title " << quoted(labels[i]);
          if (equal_axes)
            gp << ", \\\n  " << data("run" + k + "-end.dat") << " with lines linewidth 0.9 linecolor rgb '"
               << colour << "' notitle";
        }
        // The path last, thin and dashed, so a trail that follows it well hides none of it.
        gp << ", \\\n  " << data("path.dat") << " with lines linewidth 1.2 dashtype 2 linecolor rgb '#000000' "
           << "title 'path'";
        gp << "\nset size noratio\nset autoscale x\nset autoscale y\n";
      } else {
        const bool lateral = figure == "lateral-error";
        if (options.titles)
          gp << "set title " << quoted(title + (lateral ? ": lateral error" : ": heading error")) << "\n";
        gp << "set xzeroaxis linetype 1 linecolor rgb '#777777' linewidth 1\n"
           << "set autoscale xfix\nset offsets 0, 0, graph 0.05, graph 0.05\n"
           << "set xlabel 'time [s]'\n"
           << "set ylabel " << quoted(lateral ? "lateral error [cm]" : "heading error [deg]") << "\n";
        int object = 1;
        for (const Interval& iv : intervals)
          for (const ModeStyle& m : kModeStyles)
            if (m.mode == iv.mode && iv.t1_s > iv.t0_s)
              gp << "set object " << object++ << " rectangle from first " << number(iv.t0_s)
                 << ", graph 0 to first " << number(iv.t1_s) << ", graph 1 behind fillcolor rgb '" << m.colour
                 << "' fillstyle transparent solid " << m.opacity << " noborder\n";
        gp << "plot ";
        bool first = true;
        // Legend entries for the shading, only for the modes that occur.
        for (const ModeStyle& m : kModeStyles)
          if (std::any_of(intervals.begin(), intervals.end(), [&](const Interval& iv) { return iv.mode == m.mode; })) {
            gp << (first ? "" : ", \\\n  ") << "keyentry with boxes fillcolor rgb '" << m.colour
               << "' fillstyle transparent solid " << std::min(1.0, 2.0 * m.opacity) << " noborder title "
               << quoted(m.name + std::string(runs.size() > 1 ? " (" + labels[0] + ")" : ""));
            first = false;
          }
        for (std::size_t i = 0; i < runs.size(); ++i) {
          const std::string k = std::to_string(i);
          gp << (first ? "" : ", \\\n  ") << data("run" + k + (lateral ? "-lateral.dat" : "-heading.dat"))
             << " using 1:2 with lines linewidth 1.6 linecolor rgb '" << kRunColours[i % kRunColourCount]
             << "' title " << quoted(labels[i]);
          first = false;
        }
        gp << "\nunset xzeroaxis\nset autoscale x\nset offsets 0, 0, 0, 0\n";
      }
      written.push_back(file);
    }
  }
  gp << "set output\n";
  const fs::path script = tmp.at("figures.gp");
  write_text(script, gp.str());
  run_gnuplot(options.gnuplot, script, tmp.at("gnuplot.log"));

  // The figures replace those of an earlier plot together or not at all.
  std::vector<detail::FileMove> moves;
  std::vector<std::string> paths;
  for (const std::string& file : written) {
    moves.push_back({work / file, fs::path(out_dir) / file});
    paths.push_back(moves.back().to.string());
  }
  detail::move_all_or_none(moves);
  made.keep();
  return paths;
}

}  // namespace hitchpilot::io
