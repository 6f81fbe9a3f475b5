// `hitchpilot report` (one self-contained HTML replay of runs) and
// `hitchpilot plot` (the paper-style static figures, SVG and PNG).

#include <exception>
#include <filesystem>
#include <memory>

#include "cli_common.hpp"
#include "hitchpilot/io/figures.hpp"
#include "hitchpilot/io/report_html.hpp"
#include "hitchpilot/io/run_output.hpp"
#include "hitchpilot/io/run_reader.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "progress.hpp"

namespace hitchpilot::cli {

namespace {

struct ReportCommandOptions {
  std::vector<std::string> run_dirs;
  std::string out;
  std::string scenario;             // override for folders without scenario.json
  std::string title;
  std::vector<std::string> labels;
  std::string prefix;               // plot only
  bool no_title = false;            // plot only
  bool quiet = false;
};

// Reads every folder, or prints the first error. Reading is what takes time
// for long runs, so it carries the progress display.
bool read_runs(const ReportCommandOptions& o, std::vector<hitchpilot::io::RunData>& runs) {
  Progress progress("reading runs", "runs", !o.quiet && stderr_is_interactive());
  for (std::size_t i = 0; i < o.run_dirs.size(); ++i) {
    progress.update(static_cast<double>(i), static_cast<double>(o.run_dirs.size()));
    try {
      runs.push_back(hitchpilot::io::read_run_dir(o.run_dirs[i], o.scenario));
    } catch (const std::exception& e) {
      progress.finish();
      print_error(e.what());
      return false;
    }
  }
  return true;
}

bool labels_match(const ReportCommandOptions& o) {
  if (o.labels.empty() || o.labels.size() == o.run_dirs.size()) return true;
  print_error("--label: given " + std::to_string(o.labels.size()) + (o.labels.size() == 1 ? " time" : " times") +
              " for " + std::to_string(o.run_dirs.size()) +
              " run folders; give it once per folder, in order, or not at all");
  return false;
}

int report_command(const ReportCommandOptions& o) {
  if (!labels_match(o)) return kExitInvalidInput;
  if (const int status = check_output_file("--out", o.out); status != kExitOk) return status;
  if (!o.scenario.empty() && same_file(o.out, o.scenario)) {
    print_error("--out " + o.out + ": is the --scenario file, which the report reads; give another file");
    return kExitInvalidInput;
  }
  for (const std::string& dir : o.run_dirs)
    if (const char* own = run_file_at(o.out, dir)) {
      print_error("--out " + o.out + ": is " + own + " of the run " + dir + ", which the report reads; give another file");
      return kExitInvalidInput;
    }
  std::vector<hitchpilot::io::RunData> runs;
  if (!read_runs(o, runs)) return kExitInvalidInput;
  hitchpilot::io::ReportOptions options;
  options.title = o.title;
  options.labels = o.labels;
  options.generator = "hitchpilot " HITCHPILOT_VERSION;
  std::string html;
  try {
    html = hitchpilot::io::report_html(runs, options);
  } catch (const std::exception& e) {
    print_error(std::string("cannot build the report: ") + e.what());
    return kExitFailure;
  }
  try {
    hitchpilot::io::write_file_atomically(o.out, html);
  } catch (const std::exception& e) {
    print_error("--out " + o.out + ": " + e.what());
    return kExitFailure;
  }
  if (!o.quiet)
    std::cout << "wrote " << o.out << " (" << runs.size() << " run" << (runs.size() == 1 ? "" : "s") << ", "
              << (html.size() + 512) / 1024 << " KiB)\n";
  return kExitOk;
}

int plot_command(const ReportCommandOptions& o) {
  if (!labels_match(o)) return kExitInvalidInput;
  if (const int status = check_output_folder("--out", o.out); status != kExitOk) return status;
  if (o.prefix.find('/') != std::string::npos || hitchpilot::io::printable_text(o.prefix) != o.prefix) {
    print_error("--prefix " + hitchpilot::io::printable_text(o.prefix) +
                ": must be part of a file name (no '/' or control character)");
    return kExitInvalidInput;
  }
  std::vector<hitchpilot::io::RunData> runs;
  if (!read_runs(o, runs)) return kExitInvalidInput;
  hitchpilot::io::FigureOptions options;
  options.prefix = o.prefix;
  options.title = o.title;
  options.titles = !o.no_title;
  options.labels = o.labels;
  std::vector<std::string> written;
  try {
    written = hitchpilot::io::write_figures(runs, o.out, options);
  } catch (const std::invalid_argument& e) {
    print_error(std::string("--out: ") + e.what());
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    print_error(e.what());
    return kExitFailure;
  }
  if (!o.quiet)
    for (const std::string& f : written) std::cout << "wrote " << f << "\n";
  return kExitOk;
}

void add_common_options(CLI::App* cmd, ReportCommandOptions& o) {
  cmd->add_option("runs", o.run_dirs, "Run folders written by `hitchpilot run` (several: overlaid)")
      ->required()
      ->type_name("RUN_DIR");
  cmd->add_option("--scenario", o.scenario,
                  "Scenario file to draw the path and vehicle from, for run folders without a "
                  "scenario.json (written by older versions); applies to every folder")
      ->type_name("SCENARIO.json");
  cmd->add_option("--label", o.labels,
                  "Legend name of each run, once per folder in order (default: the controller, or the "
                  "folder name when controllers repeat)")
      ->type_name("NAME")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--title", o.title, "Title (default: the scenario names)")->type_name("TEXT");
  cmd->add_flag("--quiet,-q", o.quiet, "Print nothing on success (errors still go to stderr)");
}

}  // namespace

void add_report_commands(CLI::App& app, Action& action) {
  auto report_opts = std::make_shared<ReportCommandOptions>();
  CLI::App* report = app.add_subcommand(
      "report", "Write one self-contained HTML file replaying runs, with their error plots");
  add_common_options(report, *report_opts);
  report->add_option("--out,-o", report_opts->out, "HTML file to write (replaced if it exists)")
      ->required()
      ->type_name("FILE.html");
  report->footer(std::string(
                     "The file needs nothing beside it and no network: open it in any browser, mail it.\n"
                     "Left: a top-down replay (path, tractor and trailer with wheels and hitch, the\n"
                     "control point and its trail, the dock) with play/pause, speed and a time slider;\n"
                     "drag to pan, wheel to zoom, double-click to fit. Right: lateral error, heading\n"
                     "error, articulation vs its target, steering and speed over time, the driving\n"
                     "mode shaded (forward, backward, correction), a cursor following the replay;\n"
                     "click a plot to jump there, drag across one to zoom the time axis. Several runs\n"
                     "(e.g. the peers on one scenario) are overlaid, each with its colour; the modes\n"
                     "shaded are those of the first run shown.\n"
                     "Each folder needs trace.csv, summary.json and scenario.json (written by `run`)\n"
                     "or --scenario. Body outlines are drawn from the wheelbases and hitch offset with\n"
                     "plausible overhangs and widths (the scenario gives none); see docs/report.md.\n") +
                 kExitCodesText +
                 "\nExamples:\n"
                 "  hitchpilot report out/docking --out out/docking/report.html\n"
                 "  hitchpilot report out/dock-lombard out/dock-stanley out/dock-pp --out peers.html\n");

  auto plot_opts = std::make_shared<ReportCommandOptions>();
  CLI::App* plot = app.add_subcommand(
      "plot", "Write the paper-style figures of runs (errors over time, path) as SVG and PNG");
  add_common_options(plot, *plot_opts);
  plot->add_option("--out,-o", plot_opts->out, "Folder to write the figures into (created if missing)")
      ->required()
      ->type_name("DIR");
  plot->add_option("--prefix", plot_opts->prefix, "Put this before every file name, e.g. docking-")
      ->type_name("TEXT");
  plot->add_flag("--no-title", plot_opts->no_title, "Leave the figures untitled (for a caption in a paper)");
  plot->footer(std::string(
                   "Writes into DIR, replacing files of the same names:\n"
                   "  PREFIXlateral-error.svg/.png  lateral error [cm] over time [s]\n"
                   "  PREFIXheading-error.svg/.png  heading error [deg] over time [s]\n"
                   "    both with the driving modes of the first run shaded (forward, backward,\n"
                   "    correction) and one line per run\n"
                   "  PREFIXpath.svg/.png           top-down path [m], the control point's trail of\n"
                   "    each run, the vehicle at the start and at the end, the dock or end line\n"
                   "SVG is 800x450 for papers, PNG 1200x675 for slides; the path figure takes the\n"
                   "data's shape instead (same width). Drawn by gnuplot (Debian package gnuplot-nox),\n"
                   "which must be on PATH.\n") +
               kExitCodesText +
               "\nExample:\n"
               "  hitchpilot plot out/docking --out figures --prefix docking-\n");

  report->callback([&action, report_opts] {
    action = [report_opts] { return report_command(*report_opts); };
  });
  plot->callback([&action, plot_opts] {
    action = [plot_opts] { return plot_command(*plot_opts); };
  });
}

}  // namespace hitchpilot::cli
