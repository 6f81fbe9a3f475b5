// Reports and figures: reading run folders back, the self-contained HTML
// report (size, content, determinism), `hitchpilot report` / `plot` /
// `run --report` as a user runs them, and the progress display.
// (The report in a real browser: tests/browser/report_browser.mjs.)

#include <fcntl.h>
#include <gtest/gtest.h>
#include <linux/fs.h>
#include <sys/ioctl.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "hitchpilot/io/figures.hpp"
#include "hitchpilot/io/report_html.hpp"
#include "hitchpilot/io/run_output.hpp"
#include "hitchpilot/io/run_reader.hpp"
#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "hitchpilot/vehicle/kinematic_model.hpp"
#include "progress.hpp"

#include "test_util.hpp"

namespace fs = std::filesystem;
using hitchpilot::io::RunData;

namespace {

using hitchpilot::test::read_text;
using hitchpilot::test::TempDir;

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

using hitchpilot::test::CliResult;

CliResult run_cli(const std::vector<std::string>& args, const fs::path& scratch) {
  return hitchpilot::test::run_program(HITCHPILOT_CLI, args, scratch);
}

fs::path source_file(const std::string& relative) { return fs::path(HITCHPILOT_SOURCE_DIR) / relative; }

// A short reverse S-bend: a whole run takes milliseconds.
const char* const kShortScenario = R"({
  "name": "report-bend",
  "vehicle": {"tractor_wheelbase": 2.93, "trailer_wheelbase": 6.30, "hitch_offset": 0.14,
              "max_steer": 0.6, "max_steer_rate": 0.698},
  "path": [{"direction": "backward", "knots": [[0, 0, 0], [-10, 0, 0], [-20, 3, 0]]}],
  "start": {"trailer": [0, 0.3, 0], "articulation": 0},
  "speed": 1.0,
  "duration": 40.0
})";

// 300 s of driving (the size budget of the issue): the path is longer than
// the vehicle gets in that time, so the run ends by its duration.
const char* const kLongScenario = R"({
  "name": "report-300s",
  "vehicle": {"tractor_wheelbase": 2.93, "trailer_wheelbase": 6.30, "hitch_offset": 0.14,
              "max_steer": 0.6, "max_steer_rate": 0.698},
  "path": [{"direction": "backward",
            "knots": [[0, 0, 0], [-80, 0, 0], [-140, 25, 0], [-220, 25, 0], [-280, 0, 0], [-400, 0, 0]]}],
  "start": {"trailer": [0, 0.5, 0], "articulation": 0},
  "speed": 1.0,
  "duration": 300.0
})";

// Runs `scenario_text` (optionally with another controller) into dir as
// `hitchpilot run` does, scenario.json included.
void make_run(const std::string& scenario_text, const fs::path& dir, const std::string& controller = "") {
  hitchpilot::Scenario sc = hitchpilot::io::parse_scenario(scenario_text, "test scenario");
  const hitchpilot::RunResult result = hitchpilot::run_scenario(sc, controller);
  hitchpilot::io::write_run_output(result, dir.string());
  hitchpilot::io::write_run_scenario(scenario_text, dir.string());
}

// The JSON inside <script type="application/json" id="hp-data">.
nlohmann::json embedded_data(const std::string& html) {
  const std::string open = "<script type=\"application/json\" id=\"hp-data\">";
  const std::size_t a = html.find(open);
  if (a == std::string::npos) throw std::runtime_error("no data element");
  const std::size_t b = html.find("</script>", a);
  return nlohmann::json::parse(html.substr(a + open.size(), b - a - open.size()));
}

std::vector<double> decoded(const nlohmann::json& run, const std::string& column) {
  const auto& c = run["columns"][column];
  return hitchpilot::io::decode_column(c["data"].get<std::string>(), c["scale"].get<double>());
}

// --- reading run folders ---------------------------------------------------

TEST(ReportReader, ReadsBackWhatRunWrites) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "run";
  make_run(kShortScenario, dir);
  const RunData run = hitchpilot::io::read_run_dir(dir.string());
  const hitchpilot::RunSummary written =
      hitchpilot::io::parse_summary_json(read_text(dir / "summary.json"), "summary.json");
  const auto rows = hitchpilot::io::parse_trace_csv(read_text(dir / "trace.csv"), "trace.csv");
  ASSERT_EQ(run.trace.size(), rows.size());
  ASSERT_GT(run.trace.size(), 100u);
  EXPECT_EQ(run.summary.scenario, "report-bend");
  EXPECT_EQ(run.summary.controller, written.controller);
  EXPECT_DOUBLE_EQ(run.summary.lateral_error.final_abs, written.lateral_error.final_abs);
  EXPECT_EQ(run.scenario.name, "report-bend");
  EXPECT_TRUE(run.control_point_from_trace);
  // The trace has 9 significant digits; the state must come back to them.
  hitchpilot::Scenario sc = hitchpilot::io::parse_scenario(kShortScenario, "x");
  const hitchpilot::RunResult again = hitchpilot::run_scenario(sc);
  ASSERT_EQ(again.trace.size(), run.trace.size());
  for (std::size_t i = 0; i < run.trace.size(); i += 97) {
    EXPECT_NEAR(run.trace[i].state.x_m, again.trace[i].state.x_m, 1e-6);
    EXPECT_NEAR(run.trace[i].lateral_error_m, again.trace[i].lateral_error_m, 1e-9 + 1e-8 * std::fabs(again.trace[i].lateral_error_m));
    EXPECT_EQ(run.trace[i].mode, again.trace[i].mode);
    EXPECT_NEAR(run.trace[i].control_point.x_m, again.trace[i].control_point.x_m, 1e-6);
  }
}

TEST(ReportReader, NamesTheFileLineAndColumnOfABadValue) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "run";
  make_run(kShortScenario, dir);
  std::string trace = read_text(dir / "trace.csv");
  // Row 3 (line 4): its 7th field, speed, becomes text.
  std::size_t line_start = 0;
  for (int i = 0; i < 3; ++i) line_start = trace.find('\n', line_start) + 1;
  std::size_t field = line_start;
  for (int i = 0; i < 6; ++i) field = trace.find(',', field) + 1;
  trace.replace(field, trace.find(',', field) - field, "fast");
  write_text(dir / "trace.csv", trace);
  try {
    hitchpilot::io::read_run_dir(dir.string());
    FAIL() << "a bad number was accepted";
  } catch (const hitchpilot::io::RunReadError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("trace.csv:4: column speed: \"fast\" is not a number"), std::string::npos) << what;
  }
}

TEST(ReportReader, NamesMissingColumnsAndFields) {
  EXPECT_THROW(
      {
        try {
          hitchpilot::io::parse_trace_csv("t,x,y,heading\n0,0,0,0\n", "a/trace.csv");
        } catch (const hitchpilot::io::RunReadError& e) {
          EXPECT_NE(std::string(e.what()).find("a/trace.csv:1: missing column articulation"), std::string::npos)
              << e.what();
          throw;
        }
      },
      hitchpilot::io::RunReadError);
  TempDir tmp;
  const fs::path dir = tmp.path() / "run";
  make_run(kShortScenario, dir);
  auto summary = nlohmann::json::parse(read_text(dir / "summary.json"));
  summary["lateral_error"].erase("final");
  write_text(dir / "summary.json", summary.dump());
  try {
    hitchpilot::io::read_run_dir(dir.string());
    FAIL() << "a summary without lateral_error.final was accepted";
  } catch (const hitchpilot::io::RunReadError& e) {
    EXPECT_NE(std::string(e.what()).find("summary.json: lateral_error.final: missing"), std::string::npos) << e.what();
  }
}

TEST(ReportReader, AFolderWithoutScenarioAsksForOne) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "run";
  make_run(kShortScenario, dir);
  fs::remove(dir / "scenario.json");
  try {
    hitchpilot::io::read_run_dir(dir.string());
    FAIL() << "a folder without scenario.json was accepted";
  } catch (const hitchpilot::io::RunReadError& e) {
    EXPECT_NE(std::string(e.what()).find("--scenario"), std::string::npos) << e.what();
  }
  write_text(tmp.path() / "given.json", kShortScenario);
  EXPECT_EQ(hitchpilot::io::read_run_dir(dir.string(), (tmp.path() / "given.json").string()).scenario.name,
            "report-bend");
}

TEST(ReportReader, ASpecOnlyTraceGetsItsControlPointFromTheState) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "run";
  make_run(kShortScenario, dir);
  // Keep the spec's ten columns only, as another simulator would write them.
  std::istringstream in(read_text(dir / "trace.csv"));
  std::string line, out;
  while (std::getline(in, line)) {
    std::size_t cut = 0;
    for (int i = 0; i < 10; ++i) cut = line.find(',', cut) + 1;
    out += line.substr(0, cut - 1) + "\n";
  }
  write_text(dir / "trace.csv", out);
  const RunData run = hitchpilot::io::read_run_dir(dir.string());
  EXPECT_FALSE(run.control_point_from_trace);
  const auto& r = run.trace.back();
  const hitchpilot::Pose2 axle = hitchpilot::trailer_axle_pose(run.scenario.vehicle, r.state);
  EXPECT_DOUBLE_EQ(r.control_point.x_m, axle.x_m);
  EXPECT_DOUBLE_EQ(r.control_point.y_m, axle.y_m);
}

// --- the HTML report ---------------------------------------------------------

TEST(ReportHtml, ColumnCodeRoundTrips) {
  const std::vector<double> values = {0.0, 1.5, -1.5, 12345.6789, -0.0001, 3e9, -3e9, 0.0, NAN, 7.25, INFINITY, 7.5};
  std::vector<std::size_t> non_finite;
  const std::string text = hitchpilot::io::encode_column(values, 1e4, non_finite);
  EXPECT_EQ(non_finite, (std::vector<std::size_t>{8, 10}));
  EXPECT_EQ(text.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_"),
            std::string::npos);
  const std::vector<double> back = hitchpilot::io::decode_column(text, 1e4);
  ASSERT_EQ(back.size(), values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      EXPECT_EQ(back[i], back[i - 1]) << "a non-finite value repeats the one before it";
      continue;
    }
    EXPECT_NEAR(back[i], values[i], 0.5e-4 + 1e-12) << i;
  }
}

TEST(ReportHtml, IsSelfContainedAndHoldsTheRun) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "run";
  make_run(kShortScenario, dir);
  const RunData run = hitchpilot::io::read_run_dir(dir.string());
  const std::string html = hitchpilot::io::report_html({run}, {});

  // Nothing fetched from elsewhere: no external scripts, styles, images or imports.
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_FALSE(std::regex_search(html, std::regex(R"((src|href)\s*=\s*["']?\s*(https?:)?//)", std::regex::icase)));
  EXPECT_FALSE(std::regex_search(html, std::regex(R"(url\(\s*["']?\s*(https?:)?//)", std::regex::icase)));
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_NE(html.find("hitchpilotReport"), std::string::npos) << "the bundled viewer is inside";

  const nlohmann::json data = embedded_data(html);
  ASSERT_EQ(data["runs"].size(), 1u);
  const auto& r = data["runs"][0];
  EXPECT_EQ(r["rows"].get<std::size_t>(), run.trace.size());
  EXPECT_DOUBLE_EQ(r["summary"]["lateral_error"]["final"].get<double>(), run.summary.lateral_error.final_abs);
  const std::vector<double> lateral = decoded(r, "lateral_error");
  ASSERT_EQ(lateral.size(), run.trace.size());
  EXPECT_NEAR(std::fabs(lateral.back()), run.summary.lateral_error.final_abs, 1e-6);
  const std::vector<double> t = decoded(r, "t");
  EXPECT_NEAR(t.back(), run.trace.back().t_s, 1e-4);
  EXPECT_NEAR(r["vehicle"]["trailer_wheelbase"].get<double>(), 6.3, 1e-12);
  EXPECT_EQ(r["path"].size(), 1u);
  EXPECT_EQ(r["path"][0]["direction"], "backward");
  EXPECT_EQ(r["modes"][0][0], 0);
}

TEST(ReportHtml, A300sRunIsSmallEnoughToMail) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "long";
  make_run(kLongScenario, dir);
  const RunData run = hitchpilot::io::read_run_dir(dir.string());
  ASSERT_GE(run.trace.back().t_s, 299.9) << "the run must last 300 s";
  const std::string html = hitchpilot::io::report_html({run}, {});
  const std::uintmax_t trace_bytes = fs::file_size(dir / "trace.csv");
  std::cout << "300 s run: " << run.trace.size() << " rows, trace.csv " << trace_bytes / 1024 << " KiB, report "
            << html.size() / 1024 << " KiB\n";
  RecordProperty("report_bytes", std::to_string(html.size()));
  // "Well under 2 MB": half of it, with room for a second run.
  EXPECT_LT(html.size(), 1000u * 1000u);
}

TEST(ReportHtml, IsByteIdenticalForTheSameRuns) {
  TempDir tmp;
  make_run(kShortScenario, tmp.path() / "a");
  const RunData run = hitchpilot::io::read_run_dir((tmp.path() / "a").string());
  EXPECT_EQ(hitchpilot::io::report_html({run}, {}), hitchpilot::io::report_html({run}, {}));
  // A second simulation of the same scenario differs only in step_time_us;
  // everything the report draws is the same.
  make_run(kShortScenario, tmp.path() / "b");
  const RunData again = hitchpilot::io::read_run_dir((tmp.path() / "b").string());
  auto runs_of = [](const std::string& html) { return embedded_data(html)["runs"][0]["columns"].dump(); };
  EXPECT_EQ(runs_of(hitchpilot::io::report_html({run}, {})), runs_of(hitchpilot::io::report_html({again}, {})));
}

TEST(ReportHtml, LabelsTellRunsApart) {
  TempDir tmp;
  make_run(kShortScenario, tmp.path() / "one");
  make_run(kShortScenario, tmp.path() / "two", "stanley");
  const RunData a = hitchpilot::io::read_run_dir((tmp.path() / "one").string());
  const RunData b = hitchpilot::io::read_run_dir((tmp.path() / "two").string());
  EXPECT_EQ(hitchpilot::io::run_labels({a, b}), (std::vector<std::string>{a.summary.controller, "stanley"}));
  EXPECT_EQ(hitchpilot::io::run_labels({a, a}).size(), 2u);
  EXPECT_NE(hitchpilot::io::run_labels({a, a})[0], hitchpilot::io::run_labels({a, a})[1]);
  make_run(kShortScenario, tmp.path() / "three");
  const RunData c = hitchpilot::io::read_run_dir((tmp.path() / "three").string());
  EXPECT_EQ(hitchpilot::io::run_labels({a, c}), (std::vector<std::string>{"one", "three"}));
}

TEST(ReportHtml, TextFromTheUserCannotEndTheScript) {
  TempDir tmp;
  make_run(kShortScenario, tmp.path() / "run");
  const RunData run = hitchpilot::io::read_run_dir((tmp.path() / "run").string());
  hitchpilot::io::ReportOptions options;
  options.title = "a </script><script>alert(1)</script> title";
  options.labels = {"</SCRIPT> & <b>"};
  const std::string html = hitchpilot::io::report_html({run}, options);
  std::size_t ends = 0;
  for (std::size_t at = html.find("</script>"); at != std::string::npos; at = html.find("</script>", at + 1)) ++ends;
  EXPECT_EQ(ends, 2u) << "only the data element and the viewer end a script";
  EXPECT_EQ(embedded_data(html)["title"], options.title);
  EXPECT_EQ(embedded_data(html)["runs"][0]["label"], options.labels[0]);
}

// --- the command line ---------------------------------------------------------

TEST(ReportCli, RunWithReportWritesTheScenarioCopyAndTheReport) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "docking", report = tmp.path() / "docking.html";
  const std::string scenario = source_file("scenarios/docking.json").string();
  const CliResult r = run_cli({"run", scenario, "--out", dir.string(), "--report", report.string()}, tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(read_text(dir / "scenario.json"), read_text(scenario));
  ASSERT_TRUE(fs::exists(report));
  EXPECT_NE(r.out.find("wrote " + report.string()), std::string::npos) << r.out;
  EXPECT_EQ(r.err, "") << "nothing on stderr when it is not a terminal (no progress)";
  const nlohmann::json data = embedded_data(read_text(report));
  EXPECT_EQ(data["title"], "docking");

  // `report` on the same folder gives the same bytes.
  const fs::path again = tmp.path() / "again.html";
  const CliResult r2 = run_cli({"report", dir.string(), "--out", again.string()}, tmp.path());
  ASSERT_EQ(r2.status, 0) << r2.err;
  EXPECT_EQ(read_text(again), read_text(report));
}

TEST(ReportCli, OverlaysSeveralRuns) {
  TempDir tmp;
  const std::string scenario = source_file("scenarios/docking.json").string();
  for (const char* c : {"lombard2026", "stanley"}) {
    const CliResult r = run_cli({"run", scenario, "--out", (tmp.path() / c).string(), "--controller", c, "-q"},
                                tmp.path());
    ASSERT_EQ(r.status, 0) << r.err;
  }
  const fs::path out = tmp.path() / "sub" / "peers.html";
  const CliResult r = run_cli({"report", (tmp.path() / "lombard2026").string(), (tmp.path() / "stanley").string(),
                               "--out", out.string(), "--title", "docking peers"},
                              tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json data = embedded_data(read_text(out));
  ASSERT_EQ(data["runs"].size(), 2u);
  EXPECT_EQ(data["runs"][0]["label"], "lombard2026");
  EXPECT_EQ(data["runs"][1]["label"], "stanley");
  EXPECT_EQ(data["title"], "docking peers");

  const CliResult labelled = run_cli({"report", (tmp.path() / "lombard2026").string(),
                                      (tmp.path() / "stanley").string(), "--out", out.string(), "--label", "ours",
                                      "--label", "theirs"},
                                     tmp.path());
  ASSERT_EQ(labelled.status, 0) << labelled.err;
  EXPECT_EQ(embedded_data(read_text(out))["runs"][1]["label"], "theirs");
  const CliResult wrong = run_cli({"report", (tmp.path() / "lombard2026").string(), "--out", out.string(),
                                   "--label", "a", "--label", "b"},
                                  tmp.path());
  EXPECT_EQ(wrong.status, 2);
  EXPECT_NE(wrong.err.find("--label"), std::string::npos) << wrong.err;
}

TEST(ReportCli, ABadFolderIsInvalidInputNamingTheFile) {
  TempDir tmp;
  fs::create_directories(tmp.path() / "empty");
  const fs::path out = tmp.path() / "r.html";
  const CliResult r = run_cli({"report", (tmp.path() / "empty").string(), "--out", out.string()}, tmp.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("summary.json: cannot read: no such file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  const CliResult missing = run_cli({"report", (tmp.path() / "nowhere").string(), "--out", out.string()}, tmp.path());
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("no such folder"), std::string::npos) << missing.err;
}

// --- static figures -------------------------------------------------------------

TEST(PlotFigures, WritesSvgAndPng) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "run", figures = tmp.path() / "figures";
  make_run(kShortScenario, dir);
  const CliResult r = run_cli({"plot", dir.string(), "--out", figures.string(), "--prefix", "bend-"}, tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  for (const std::string& name : hitchpilot::io::figure_names()) {
    const std::string svg = read_text(figures / ("bend-" + name + ".svg"));
    const std::string png = read_text(figures / ("bend-" + name + ".png"));
    EXPECT_NE(svg.find("<svg"), std::string::npos) << name;
    EXPECT_NE(svg.find("</svg>"), std::string::npos) << name;
    ASSERT_GT(png.size(), 1000u) << name;
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << name;
    EXPECT_NE(r.out.find("bend-" + name + ".svg"), std::string::npos);
  }
  // The shading and the legend of the modes are in the error figures.
  const std::string lateral = read_text(figures / "bend-lateral-error.svg");
  EXPECT_NE(lateral.find("backward"), std::string::npos);
  EXPECT_NE(lateral.find("lateral error [cm]"), std::string::npos);
  // Only the figures: the working folder is gone.
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(figures)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 6u);
}

TEST(PlotFigures, AnOverlayDrawsEveryRunsStartVehicle) {
  // A stand-in gnuplot keeps the data it was given (then fails, which
  // write_figures reports): the start outlines of an overlay of two runs
  // from different starts are both there, those of two runs from one start
  // once.
  TempDir tmp;
  const fs::path kept = tmp.path() / "kept";
  const fs::path fake = tmp.path() / "fake-gnuplot";
  std::ofstream(fake) << "#!/bin/sh\ncp -r \"$(dirname \"$1\")\" " << hitchpilot::test::shell_quote(kept.string())
                      << "\nexit 1\n";
  fs::permissions(fake, fs::perms::owner_all);
  std::string moved = kShortScenario;
  moved.replace(moved.find("[0, 0.3, 0]"), 11, "[3, -2, 0]");
  make_run(kShortScenario, tmp.path() / "a");
  make_run(kShortScenario, tmp.path() / "b", "pure-pursuit-trailer");
  make_run(moved, tmp.path() / "c");
  hitchpilot::io::FigureOptions options;
  options.gnuplot = fake.string();
  auto start_blocks = [&](const std::vector<std::string>& names) {
    std::vector<RunData> runs;
    for (const std::string& n : names) runs.push_back(hitchpilot::io::read_run_dir((tmp.path() / n).string()));
    fs::remove_all(kept);
    EXPECT_THROW(hitchpilot::io::write_figures(runs, (tmp.path() / "figures").string(), options),
                 hitchpilot::io::FigureError);
    // Polylines are blocks of "x y" lines between blank lines.
    std::istringstream in(read_text(kept / "start.dat"));
    std::string line;
    int blocks = 0;
    bool in_block = false;
    while (std::getline(in, line)) {
      const bool blank = line.find_first_not_of(" \t") == std::string::npos;
      if (!blank && !in_block) ++blocks;
      in_block = !blank;
    }
    return blocks;
  };
  const int one = start_blocks({"a"});
  ASSERT_GT(one, 0);
  EXPECT_EQ(start_blocks({"a", "b"}), one);  // the same start, drawn once
  EXPECT_EQ(start_blocks({"a", "c"}), 2 * one);
}

TEST(PlotFigures, WithoutGnuplotSaysWhatToInstallAndLeavesNothing) {
  TempDir tmp;
  make_run(kShortScenario, tmp.path() / "run");
  const RunData run = hitchpilot::io::read_run_dir((tmp.path() / "run").string());
  hitchpilot::io::FigureOptions options;
  options.gnuplot = "hitchpilot-test-no-such-gnuplot";
  const fs::path figures = tmp.path() / "figures";
  try {
    hitchpilot::io::write_figures({run}, figures.string(), options);
    FAIL() << "no error without gnuplot";
  } catch (const hitchpilot::io::FigureError& e) {
    EXPECT_NE(std::string(e.what()).find("gnuplot-nox"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(figures)) << "the folder made for the figures is removed again";
  // A gnuplot that fails: the same, for folders made at any depth.
  options.gnuplot = "false";
  EXPECT_THROW(hitchpilot::io::write_figures({run}, (figures / "sub").string(), options), hitchpilot::io::FigureError);
  EXPECT_FALSE(fs::exists(figures));
  // Only folders the call made are removed: an empty one reached through a
  // folder it made ("made/../kept") stays.
  fs::create_directories(tmp.path() / "kept");
  EXPECT_THROW(hitchpilot::io::write_figures({run}, (tmp.path() / "made" / ".." / "kept").string(), options),
               hitchpilot::io::FigureError);
  EXPECT_TRUE(fs::is_directory(tmp.path() / "kept"));
  EXPECT_FALSE(fs::exists(tmp.path() / "made"));
}

TEST(PlotFigures, TextFromTheUserCannotRunGnuplotCommands) {
  TempDir tmp;
  const fs::path witness = tmp.path() / "pwned";
  // A newline ends a gnuplot string and starts a command: in the scenario's
  // name (drawn in the default title), in --title and in --label.
  const std::string command = "\nsystem \"touch " + witness.string() + "\"\n#";
  std::string scenario = kShortScenario;
  scenario.replace(scenario.find("\"report-bend\""), 13, nlohmann::json("x'" + command).dump());
  const fs::path dir = tmp.path() / "run";
  make_run(scenario, dir);
  EXPECT_EQ(run_cli({"plot", dir.string(), "--out", (tmp.path() / "f1").string()}, tmp.path()).status, 0);
  EXPECT_EQ(run_cli({"plot", dir.string(), "--out", (tmp.path() / "f2").string(), "--title", "t" + command},
                    tmp.path())
                .status,
            0);
  EXPECT_EQ(run_cli({"plot", dir.string(), "--out", (tmp.path() / "f3").string(), "--label", "l'" + command},
                    tmp.path())
                .status,
            0);
  EXPECT_FALSE(fs::exists(witness));
}

TEST(PlotFigures, APrefixIsPartOfAFileNameAndTheSixAreReplacedTogether) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "run", figures = tmp.path() / "figures";
  make_run(kShortScenario, dir);
  for (const char* prefix : {"../escape-", "sub/x-", "a\x7f" "b"}) {
    const CliResult r = run_cli({"plot", dir.string(), "--out", figures.string(), "--prefix", prefix}, tmp.path());
    EXPECT_EQ(r.status, 2) << prefix;
    EXPECT_NE(r.err.find("--prefix"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(tmp.path() / "escape-path.svg"));
  // One target that cannot be replaced: none of the six is.
  fs::create_directories(figures / "path.png");
  const CliResult r = run_cli({"plot", dir.string(), "--out", figures.string()}, tmp.path());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.err.find("it is a folder"), std::string::npos) << r.err;
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(figures)) {
    EXPECT_EQ(e.path().filename(), "path.png");
    ++entries;
  }
  EXPECT_EQ(entries, 1u);
}

namespace {
// Sets or clears the file system's immutable flag (root, on ext4 and the
// like): a rename onto an immutable file fails, the one real failure of a
// rename after the writers' checks. False where it cannot be set.
bool set_immutable(const fs::path& p, bool on) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_NONBLOCK);
  if (fd < 0) return false;
  int flags = 0;
  bool ok = ::ioctl(fd, FS_IOC_GETFLAGS, &flags) == 0;
  if (ok) {
    flags = on ? (flags | FS_IMMUTABLE_FL) : (flags & ~FS_IMMUTABLE_FL);
    ok = ::ioctl(fd, FS_IOC_SETFLAGS, &flags) == 0;
  }
  ::close(fd);
  return ok;
}
}  // namespace

TEST(PlotFigures, AFigureThatCannotBeReplacedLeavesTheEarlierSixAsTheyWere) {
  // An earlier plot's six figures; a second plot (another title, so other
  // bytes) whose rename onto one of them fails: whichever fails, the
  // figures renamed before it are put back and the six are the earlier ones.
  TempDir tmp;
  const fs::path dir = tmp.path() / "run", figures = tmp.path() / "figures";
  make_run(kShortScenario, dir);
  ASSERT_EQ(run_cli({"plot", dir.string(), "--out", figures.string(), "--title", "earlier"}, tmp.path()).status, 0);
  std::vector<std::string> names;
  std::vector<std::string> earlier;
  for (const auto& e : fs::directory_iterator(figures)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  ASSERT_EQ(names.size(), 6u);
  for (const std::string& n : names) earlier.push_back(read_text(figures / n));
  if (!set_immutable(figures / names[0], true)) GTEST_SKIP() << "cannot set the immutable flag here (not root?)";
  ASSERT_TRUE(set_immutable(figures / names[0], false));
  for (const std::string& locked : names) {
    ASSERT_TRUE(set_immutable(figures / locked, true));
    const CliResult r = run_cli({"plot", dir.string(), "--out", figures.string(), "--title", "later"}, tmp.path());
    ASSERT_TRUE(set_immutable(figures / locked, false));
    EXPECT_EQ(r.status, 1) << locked;
    EXPECT_NE(r.err.find((figures / locked).string()), std::string::npos) << r.err;
    std::vector<std::string> now;
    for (const auto& e : fs::directory_iterator(figures)) now.push_back(e.path().filename().string());
    std::sort(now.begin(), now.end());
    EXPECT_EQ(now, names) << "locked " << locked;  // no second name, no working folder left
    for (std::size_t i = 0; i < names.size(); ++i)
      EXPECT_EQ(read_text(figures / names[i]), earlier[i]) << names[i] << " after a failure at " << locked;
  }
  // Nothing locked: the later six replace the earlier ones.
  ASSERT_EQ(run_cli({"plot", dir.string(), "--out", figures.string(), "--title", "later"}, tmp.path()).status, 0);
  std::size_t changed = 0;
  for (std::size_t i = 0; i < names.size(); ++i) changed += read_text(figures / names[i]) != earlier[i];
  EXPECT_EQ(changed, names.size());
}

TEST(PlotFigures, ALongPrefixCanBePlottedAgain) {
  // The longest figure name, "heading-error.png" (17), after 236 characters
  // of prefix fills a 253-character name: the earlier figure's second name,
  // NAME.old.<pid>, would not fit, and every plot after the first failed.
  TempDir tmp;
  const fs::path dir = tmp.path() / "run", figures = tmp.path() / "figures";
  make_run(kShortScenario, dir);
  const std::string prefix(236, 'p');
  for (const char* title : {"earlier", "later"}) {
    const CliResult r =
        run_cli({"plot", dir.string(), "--out", figures.string(), "--prefix", prefix, "--title", title}, tmp.path());
    ASSERT_EQ(r.status, 0) << title << ": " << r.err;
  }
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(figures)) {
    EXPECT_EQ(e.path().filename().string().rfind(prefix, 0), 0u) << e.path();  // no second name left
    ++entries;
  }
  EXPECT_EQ(entries, 6u);
  EXPECT_NE(read_text(figures / (prefix + "path.svg")).find("later"), std::string::npos);
}

TEST(ReportCli, TheReportNeverReplacesWhatItReads) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "run";
  make_run(kShortScenario, dir);
  const std::string trace = read_text(dir / "trace.csv");
  for (const char* own : {"trace.csv", "summary.json", "scenario.json"}) {
    const CliResult r = run_cli({"report", dir.string(), "--out", (dir / own).string()}, tmp.path());
    EXPECT_EQ(r.status, 2) << own;
    EXPECT_NE(r.err.find("which the report reads"), std::string::npos) << r.err;
  }
  EXPECT_EQ(read_text(dir / "trace.csv"), trace);
  // Nor the scenario given for the run.
  const fs::path scenario = tmp.path() / "keep.json";
  write_text(scenario, kShortScenario);
  const CliResult r = run_cli({"report", dir.string(), "--scenario", scenario.string(), "--out", scenario.string()},
                              tmp.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(read_text(scenario), kShortScenario);
}

TEST(ReportCli, AnotherScenarioThanTheRunsIsRefused) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "run";
  make_run(kShortScenario, dir);
  fs::remove(dir / "scenario.json");
  const std::string other = source_file("scenarios/docking.json").string();
  const fs::path out = tmp.path() / "r.html";
  const CliResult r = run_cli({"report", dir.string(), "--scenario", other, "--out", out.string()}, tmp.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(other + ": name: is \"docking\""), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("is a run of \"report-bend\""), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

// --- progress display ---------------------------------------------------------------

TEST(ReportProgress, TextShowsHowFarAndHowLong) {
  using hitchpilot::cli::progress_text;
  const std::string half = progress_text("docking", 29.3, 58.6, "s simulated", 3.0, 10);
  EXPECT_EQ(half, "docking  [#####     ]  50%  29.3 / 58.6 s simulated, ~3 s left");
  EXPECT_EQ(progress_text("x", 0.0, 10.0, "runs", 0.5, 4), "x  [    ]   0%  0.0 / 10.0 runs");
  EXPECT_EQ(progress_text("x", 12.0, 10.0, "runs", 9.0, 4), "x  [####] 100%  12.0 / 10.0 runs");
}

// What a Progress writes to stderr, captured through a temporary file.
template <typename F>
std::string stderr_of(F&& f) {
  std::fflush(stderr);
  const int saved = ::dup(STDERR_FILENO);
  std::FILE* tmp = std::tmpfile();
  ::dup2(::fileno(tmp), STDERR_FILENO);
  f();
  std::fflush(stderr);
  ::dup2(saved, STDERR_FILENO);
  ::close(saved);
  std::rewind(tmp);
  std::string out;
  char buf[256];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, tmp)) out.append(buf, n);
  std::fclose(tmp);
  return out;
}

// The clock the progress tests drive by hand: no sleep, no race with the scheduler.
double g_fake_clock_s = 0.0;
double fake_clock() { return g_fake_clock_s; }

TEST(ReportProgress, QuietWhenDisabledOrQuick) {
  using hitchpilot::cli::Progress;
  EXPECT_EQ(stderr_of([] {
              Progress p("off", "s", false);
              for (int i = 0; i < 1000; ++i) p.update(i, 1000);
            }),
            "");
  // Enabled, but the work ends before the delay: nothing either.
  EXPECT_EQ(stderr_of([] {
              Progress p("quick", "s", true, fake_clock);
              g_fake_clock_s += 0.99 * Progress::kDelay_s;
              p.update(1, 2);
            }),
            "");
}

TEST(ReportProgress, ShowsALineAfterTheDelayAndErasesIt) {
  using hitchpilot::cli::Progress;
  const std::string out = stderr_of([] {
    g_fake_clock_s = 100.0;
    Progress p("slow", "s simulated", true, fake_clock);
    g_fake_clock_s += 0.9 * Progress::kDelay_s;
    p.update(4, 10);  // before the delay: not drawn
    g_fake_clock_s += 0.2 * Progress::kDelay_s;
    p.update(5, 10);
    g_fake_clock_s += 0.5 * Progress::kInterval_s;
    p.update(6, 10);  // within kInterval_s of the first: not drawn
    g_fake_clock_s += Progress::kInterval_s;
    p.update(7, 10);
  });
  EXPECT_EQ(out.rfind("\rslow  [##########          ]  50%  5.0 / 10.0 s simulated", 0), 0u) << out;
  EXPECT_EQ(out.find("4.0 / 10.0"), std::string::npos) << out;
  EXPECT_EQ(out.find("6.0 / 10.0"), std::string::npos) << out;
  EXPECT_NE(out.find("\rslow  [##############      ]  70%  7.0 / 10.0 s simulated"), std::string::npos) << out;
  EXPECT_EQ(out.substr(out.size() - 4), "\r\033[K") << "the line is erased at the end";
}

}  // namespace
