// The `hitchpilot` executable as a user runs it: exit statuses, what is (and
// is not) written, and the messages.

#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "hitchpilot/io/run_output.hpp"
#include "interrupt_cleanup.hpp"  // src/io: the held sections the writers use
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {

using hitchpilot::test::read_text;
using hitchpilot::test::TempDir;

using hitchpilot::test::CliResult;

CliResult run_cli(const std::vector<std::string>& args, const fs::path& scratch) {
  return hitchpilot::test::run_program(HITCHPILOT_CLI, args, scratch);
}

// A short forward straight: a whole run takes milliseconds.
const char* const kGoodScenario = R"({
  "name": "cli-line",
  "vehicle": {"tractor_wheelbase": 2.93, "trailer_wheelbase": 6.30, "hitch_offset": 0.14,
              "max_steer": 0.6, "max_steer_rate": 0.698},
  "path": [{"direction": "forward", "knots": [[0, 0, 0], [8, 0, 0]]}],
  "start": {"trailer": [0, 0.1, 0], "articulation": 0},
  "speed": 1.0,
  "duration": 10.0
})";

fs::path write_file(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

std::string with(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("test scenario lacks " + from);
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST(Cli, GoodScenarioExitsZeroAndWritesBothFiles) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const fs::path out = tmp.path() / "out" / "line";
  const CliResult r = run_cli({"run", scenario.string(), "--out", out.string()}, tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  ASSERT_TRUE(fs::is_regular_file(out / "trace.csv"));
  ASSERT_TRUE(fs::is_regular_file(out / "summary.json"));
  const std::string trace = read_text(out / "trace.csv");
  EXPECT_EQ(trace.rfind("t,x,y,heading,articulation,steer,speed,mode,lateral_error,heading_error", 0), 0u);
  const auto summary = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(summary["scenario"], "cli-line");
  EXPECT_TRUE(summary.contains("reached_end"));
  // The human summary and the paths written go to stdout.
  EXPECT_NE(r.out.find((out / "trace.csv").string()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find((out / "summary.json").string()), std::string::npos) << r.out;
  EXPECT_TRUE(r.err.empty()) << r.err;
}

TEST(Cli, QuietPrintsNothing) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const CliResult r = run_cli({"run", scenario.string(), "--out", (tmp.path() / "o").string(), "--quiet"}, tmp.path());
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST(Cli, BadScenarioExitsTwoAndCreatesNoOutput) {
  TempDir tmp;
  const fs::path scenario =
      write_file(tmp.path(), "bad.json", with(kGoodScenario, "\"trailer_wheelbase\": 6.30", "\"trailer_wheelbase\": -6.3"));
  const fs::path out = tmp.path() / "out";
  const CliResult r = run_cli({"run", scenario.string(), "--out", out.string()}, tmp.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_NE(r.err.find("error: " + scenario.string() + ": vehicle.trailer_wheelbase: "), std::string::npos) << r.err;
}

TEST(Cli, UnknownFieldExitsTwoAndCreatesNoOutput) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "bad.json", with(kGoodScenario, "\"speed\"", "\"spede\""));
  const fs::path out = tmp.path() / "out";
  const CliResult r = run_cli({"run", scenario.string(), "--out", out.string()}, tmp.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_NE(r.err.find("spede"), std::string::npos) << r.err;
}

TEST(Cli, MissingScenarioFileExitsTwo) {
  TempDir tmp;
  const fs::path out = tmp.path() / "out";
  const CliResult r = run_cli({"run", (tmp.path() / "nope.json").string(), "--out", out.string()}, tmp.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_NE(r.err.find("nope.json: file: "), std::string::npos) << r.err;
}

TEST(Cli, UnknownControllerOverrideExitsTwoAndCreatesNoOutput) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const fs::path out = tmp.path() / "out";
  const CliResult r =
      run_cli({"run", scenario.string(), "--out", out.string(), "--controller", "no-such"}, tmp.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_NE(r.err.find("--controller"), std::string::npos) << r.err;
}

TEST(Cli, UnknownOptionExitsNonZero) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const fs::path out = tmp.path() / "out";
  const CliResult r = run_cli({"run", scenario.string(), "--out", out.string(), "--frobnicate"}, tmp.path());
  EXPECT_NE(r.status, 0);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_NE(r.err.find("--frobnicate"), std::string::npos) << r.err;
}

TEST(Cli, MissingOutExitsNonZero) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const CliResult r = run_cli({"run", scenario.string()}, tmp.path());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
}

TEST(Cli, NoSubcommandExitsNonZero) {
  TempDir tmp;
  EXPECT_NE(run_cli({}, tmp.path()).status, 0);
  EXPECT_NE(run_cli({"simulate"}, tmp.path()).status, 0);
}

TEST(Cli, UnwritableOutputExitsOne) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const fs::path blocker = write_file(tmp.path(), "blocker", "a file, not a folder");
  EXPECT_EQ(run_cli({"run", scenario.string(), "--out", blocker.string()}, tmp.path()).status, 1);
  EXPECT_EQ(run_cli({"run", scenario.string(), "--out", (blocker / "sub").string()}, tmp.path()).status, 1);
  EXPECT_EQ(read_text(blocker), "a file, not a folder");
}

TEST(Cli, JackknifeIsAResultAndExitsZero) {
  TempDir tmp;
  // Starting beyond any safe articulation range: the run ends at once, as a jackknife.
  const fs::path scenario =
      write_file(tmp.path(), "jk.json", with(kGoodScenario, "\"articulation\": 0", "\"articulation\": 1.55"));
  const fs::path out = tmp.path() / "out";
  const CliResult r = run_cli({"run", scenario.string(), "--out", out.string()}, tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto summary = nlohmann::json::parse(read_text(out / "summary.json"));
  EXPECT_EQ(summary["jackknifed"], true);
  EXPECT_EQ(summary["reached_end"], false);
}

TEST(Cli, ValidateReportsEachFile) {
  TempDir tmp;
  const fs::path good = write_file(tmp.path(), "good.json", kGoodScenario);
  const fs::path bad = write_file(tmp.path(), "bad.json", with(kGoodScenario, "[8, 0, 0]", "[0, 0, 0]"));
  const CliResult ok = run_cli({"validate", good.string()}, tmp.path());
  EXPECT_EQ(ok.status, 0) << ok.err;
  EXPECT_NE(ok.out.find("OK"), std::string::npos) << ok.out;

  const CliResult mixed = run_cli({"validate", good.string(), bad.string()}, tmp.path());
  EXPECT_EQ(mixed.status, 2);
  EXPECT_NE(mixed.out.find("OK " + good.string()), std::string::npos) << mixed.out;
  EXPECT_NE(mixed.err.find("error: " + bad.string() + ": path[0].knots[1]: "), std::string::npos) << mixed.err;
}

TEST(Cli, ValidateWarnsWhereThePapersControllerPlans) {
  // semi-trailer-dock's turn is within the articulation the controller
  // holds, but its curvature rises faster per metre than the articulation
  // follows: the controller plans there, and validate says so. Where the
  // curvature warning already says it (docking), once is enough.
  TempDir tmp;
  const std::string dir = std::string(HITCHPILOT_SOURCE_DIR) + "/scenarios/";
  const CliResult semi = run_cli({"validate", dir + "semi-trailer-dock.json"}, tmp.path());
  EXPECT_EQ(semi.status, 0) << semi.err;
  EXPECT_NE(semi.out.find("warning: " + dir + "semi-trailer-dock.json: path[0]: its curvature changes faster per metre"),
            std::string::npos)
      << semi.out;
  const CliResult docking = run_cli({"validate", dir + "docking.json"}, tmp.path());
  EXPECT_EQ(docking.status, 0) << docking.err;
  EXPECT_NE(docking.out.find("exceeds the 0.17 1/m"), std::string::npos) << docking.out;
  EXPECT_EQ(docking.out.find("changes faster"), std::string::npos) << docking.out;
  // Another controller makes no such plan.
  const fs::path pp = write_file(tmp.path(), "pp.json",
                                 with(read_text(dir + "semi-trailer-dock.json"), "\"speed\"",
                                      "\"controller\": {\"name\": \"pure-pursuit-trailer\"}, \"speed\""));
  const CliResult peer = run_cli({"validate", pp.string()}, tmp.path());
  EXPECT_EQ(peer.status, 0) << peer.err;
  EXPECT_EQ(peer.out.find("changes faster"), std::string::npos) << peer.out;
  EXPECT_NE(peer.out.find("controller pure-pursuit-trailer"), std::string::npos) << peer.out;
}

TEST(Cli, ParamsPrintsTheNmpcParametersTheScenarioGives) {
  TempDir tmp;
  const fs::path scenario = write_file(
      tmp.path(), "nmpc.json",
      with(kGoodScenario, "\"duration\": 10.0",
           "\"duration\": 10.0, \"controller\": {\"name\": \"nmpc\", \"nmpc\": {\"horizon\": 3.5, "
           "\"horizon_steps\": 14, \"weights\": {\"steer_rate\": 0.03}}}"));
  const CliResult r = run_cli({"params", scenario.string()}, tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("3.500 s = 14 intervals of 0.250 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("steer_rate                  0.03 "), std::string::npos) << r.out;
  // The paper's controller prints no NMPC block unless asked.
  const fs::path plain = write_file(tmp.path(), "plain.json", kGoodScenario);
  EXPECT_EQ(run_cli({"params", plain.string()}, tmp.path()).out.find("nmpc (peer)"), std::string::npos);
  EXPECT_NE(run_cli({"params", plain.string(), "--nmpc"}, tmp.path()).out.find("nmpc (peer)"), std::string::npos);
}

TEST(Cli, ParamsAndValidateSayWhichPlansWereNotMadeAndWhy) {
  TempDir tmp;
  const fs::path planned = write_file(tmp.path(), "planned.json", kGoodScenario);
  const fs::path turned = write_file(tmp.path(), "turned.json",
                                     with(kGoodScenario, "[0, 0.1, 0]", "[0, 0.1, 1.3]"));
  const fs::path capped = write_file(
      tmp.path(), "capped.json",
      with(kGoodScenario, "\"duration\": 10.0",
           "\"duration\": 10.0, \"controller\": {\"articulation_plan_max_iterations\": 2}"));
  const CliResult a = run_cli({"params", planned.string()}, tmp.path());
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_NE(a.out.find("joining from the start"), std::string::npos) << a.out;
  const CliResult b = run_cli({"params", turned.string()}, tmp.path());
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_NE(b.out.find("start plan, path[0]: none, the start is outside the plan's model"), std::string::npos)
      << b.out;
  const CliResult c = run_cli({"params", capped.string()}, tmp.path());
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("start plan, path[0]: none, the solve failed (2 IPOPT iterations"), std::string::npos)
      << c.out;
  EXPECT_NE(c.out.find("articulation_plan_max_iterations      2\n"), std::string::npos) << c.out;
  // docking's turn is beyond reach: its plan, made when the controller is
  // built, fails in 2 iterations too, and both commands say so.
  const fs::path docking = write_file(
      tmp.path(), "docking.json",
      with(read_text(std::string(HITCHPILOT_SOURCE_DIR) + "/scenarios/docking.json"), "\"speed\"",
           "\"controller\": {\"articulation_plan_max_iterations\": 2}, \"speed\""));
  const CliResult p = run_cli({"params", docking.string()}, tmp.path());
  ASSERT_EQ(p.status, 0) << p.err;
  EXPECT_NE(p.out.find("articulation plan, path[0]: beyond reach, none: the solve failed (2 IPOPT iterations"),
            std::string::npos)
      << p.out;
  const CliResult v = run_cli({"validate", docking.string()}, tmp.path());
  ASSERT_EQ(v.status, 0) << v.err;
  EXPECT_NE(v.out.find("path[0]: beyond the controller's reach, and its articulation plan failed (IPOPT stopped "
                       "at controller.articulation_plan_max_iterations, 2)"),
            std::string::npos)
      << v.out;
  // At the default limit the plan converges, and neither command says it failed.
  const std::string shipped = std::string(HITCHPILOT_SOURCE_DIR) + "/scenarios/docking.json";
  for (const char* command : {"params", "validate"}) {
    const CliResult d = run_cli({command, shipped}, tmp.path());
    ASSERT_EQ(d.status, 0) << d.err;
    EXPECT_EQ(d.out.find("failed"), std::string::npos) << d.out;
    EXPECT_EQ(d.out.find("none"), std::string::npos) << d.out;
  }
}

TEST(Cli, BadNmpcParameterExitsTwoNamingItAndCreatesNoOutput) {
  TempDir tmp;
  const fs::path scenario = write_file(
      tmp.path(), "nmpc.json",
      with(kGoodScenario, "\"duration\": 10.0",
           "\"duration\": 10.0, \"controller\": {\"nmpc\": {\"solver\": {\"max_iter\": 0}}}"));
  const fs::path out = tmp.path() / "out";
  // The paper's controller runs this file, but compare may run the NMPC on it: it is refused either way.
  const CliResult r = run_cli({"run", scenario.string(), "--out", out.string()}, tmp.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(scenario.string() + ": controller.nmpc.solver.max_iter: "), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, ListPrintsControllersAndPlants) {
  TempDir tmp;
  const CliResult r = run_cli({"list"}, tmp.path());
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("lombard2026"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("kinematic"), std::string::npos) << r.out;
}

TEST(Cli, HelpAndVersionExitZero) {
  TempDir tmp;
  const CliResult help = run_cli({"--help"}, tmp.path());
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("run"), std::string::npos);
  EXPECT_NE(help.out.find("Exit status"), std::string::npos) << help.out;
  const CliResult run_help = run_cli({"run", "--help"}, tmp.path());
  EXPECT_EQ(run_help.status, 0);
  EXPECT_NE(run_help.out.find("trace.csv"), std::string::npos) << run_help.out;
  EXPECT_NE(run_help.out.find("--out"), std::string::npos) << run_help.out;
  const CliResult version = run_cli({"--version"}, tmp.path());
  EXPECT_EQ(version.status, 0);
  EXPECT_NE(version.out.find("hitchpilot"), std::string::npos) << version.out;
}

TEST(Cli, AScenarioFromAPipeIsCopiedWhole) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const fs::path out = tmp.path() / "out";
  // Read once: a pipe cannot be read a second time for the copy.
  const CliResult r = hitchpilot::test::run_program(
      "/bin/sh",
      {"-c", "cat " + hitchpilot::test::shell_quote(scenario.string()) + " | " +
                 hitchpilot::test::shell_quote(HITCHPILOT_CLI) + " run /dev/stdin -q --out " +
                 hitchpilot::test::shell_quote(out.string())},
      tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(read_text(out / "scenario.json"), kGoodScenario);
  EXPECT_TRUE(fs::exists(out / "trace.csv"));
}

// Starts `command` in the background, waits (no process forked per poll)
// until a path matching `glob` exists, then sends SIGTERM. Prints
// "status=S seen=0|1": seen=0 when the command ended before the path showed.
// SIGTERM, not SIGINT: a shell's background job ignores SIGINT, and an
// ignored signal stays ignored.
std::string interrupt_script(const std::string& command, const std::string& glob) {
  return command + " & pid=$!\n"
                   "seen=0\n"
                   "while kill -0 $pid 2>/dev/null; do\n"
                   "  for f in " + glob + "; do if [ -e \"$f\" ]; then seen=1; fi; done\n"
                   "  if [ $seen = 1 ]; then kill -TERM $pid; break; fi\n"
                   "done\n"
                   "wait $pid; echo \"status=$? seen=$seen\"\n";
}

// Whether the command ended by itself before the interrupt could catch it.
bool missed_interrupt(const CliResult& r) {
  return r.out.find("seen=0") != std::string::npos || r.out.find("status=0 ") != std::string::npos;
}

// Runs `hitchpilot ARGS` (each already shell-quoted) and interrupts it once
// `glob` shows; a try the command wins by finishing first removes `output`
// and goes again, at most three times: a lost race is the scheduler's,
// three in a row are the test's failure (nullopt).
std::optional<CliResult> interrupted_cli(const std::string& quoted_args, const std::string& glob,
                                         const fs::path& scratch, const fs::path& output) {
  for (int i = 0; i < 3; ++i) {
    CliResult r = hitchpilot::test::run_program(
        "/bin/sh",
        {"-c", interrupt_script(hitchpilot::test::shell_quote(HITCHPILOT_CLI) + " " + quoted_args, glob)}, scratch);
    if (!missed_interrupt(r)) return r;
    fs::remove_all(output);
  }
  return std::nullopt;
}

TEST(Cli, AnInterruptedWriteLeavesNoTemporaryAndNoHalfResult) {
  TempDir tmp;
  // Barely moving for 6000 s: a trace of about 50 MB, whose write lasts long enough to be caught.
  const fs::path scenario = write_file(
      tmp.path(), "long.json",
      with(with(kGoodScenario, "\"speed\": 1.0", "\"speed\": 1e-6"), "\"duration\": 10.0", "\"duration\": 6000.0"));
  const fs::path made = tmp.path() / "new", out = made / "out";  // two folders for the run to make
  const std::string q_out = hitchpilot::test::shell_quote(out.string());
  const std::optional<CliResult> caught =
      interrupted_cli("run " + hitchpilot::test::shell_quote(scenario.string()) + " -q --out " + q_out,
                      q_out + "/trace.csv.tmp.*", tmp.path(), made);
  ASSERT_TRUE(caught) << "the run finished before its write was interrupted, three times";
  const CliResult& r = *caught;
  EXPECT_NE(r.out.find("status=143"), std::string::npos) << r.out << r.err;  // 128 + SIGTERM
  // Nothing at all, not even the folders it made, or (the signal held until
  // the renames were done) the whole set.
  if (!fs::exists(out)) {
    EXPECT_FALSE(fs::exists(made));
    return;
  }
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(out)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"scenario.json", "summary.json", "trace.csv"}));
}

TEST(Cli, AnInterruptedPlotLeavesNoWorkingFolder) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const fs::path run = tmp.path() / "run", figures = tmp.path() / "figures";
  ASSERT_EQ(run_cli({"run", scenario.string(), "-q", "--out", run.string()}, tmp.path()).status, 0);
  const std::string q_figures = hitchpilot::test::shell_quote(figures.string());
  const std::optional<CliResult> caught =
      interrupted_cli("plot " + hitchpilot::test::shell_quote(run.string()) + " -q --out " + q_figures,
                      q_figures + "/.hitchpilot-plot-*/figures.gp", tmp.path(), figures);
  ASSERT_TRUE(caught) << "the plot finished before it was interrupted, three times";
  const CliResult& r = *caught;
  EXPECT_NE(r.out.find("status=143"), std::string::npos) << r.out << r.err;
  // The folder plot made for the figures goes too, once empty.
  EXPECT_FALSE(fs::exists(figures));
}

// What a forked child wrote to the pipe it is given, and how it ended.
// `body` runs in the child, which _exit(0)s after it unless it ended before.
struct ChildEnd {
  std::string marks;
  int status = 0;
};
template <typename Body>
ChildEnd in_child(Body&& body) {
  ChildEnd end;
  int fds[2];
  if (::pipe(fds) != 0) {
    ADD_FAILURE() << "pipe";
    return end;
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    ADD_FAILURE() << "fork";
    return end;
  }
  if (pid == 0) {
    ::close(fds[0]);
    body(fds[1]);
    ::_exit(0);
  }
  ::close(fds[1]);
  char c;
  while (::read(fds[0], &c, 1) == 1) end.marks += c;
  ::close(fds[0]);
  EXPECT_EQ(::waitpid(pid, &end.status, 0), pid);
  return end;
}

// A signal the kernel gives to a thread that does not hold it (a BLAS's
// worker thread, say) while a set of renames is being made whole: the
// handler defers it, and the section's end sends it again, which removes
// the temporaries and ends the process with that signal. In a child
// process, which the signal ends.
TEST(InterruptCleanup, ASignalTakenByAnotherThreadWaitsForTheSetOfRenames) {
  namespace io = hitchpilot::io;
  TempDir tmp;
  const fs::path temporary = tmp.path() / "out.csv.tmp";
  std::ofstream(temporary) << "half";
  const ChildEnd end = in_child([&temporary](int marks) {
    io::install_interrupt_cleanup();
    const io::detail::PendingPath pending(temporary, io::detail::PendingKind::kFile);
    std::atomic<bool> stop{false};
    std::thread worker([&stop] {
      while (!stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    });
    {
      const io::detail::SignalsHeld held;
      ::pthread_kill(worker.native_handle(), SIGTERM);
      // The worker takes it at once: deferred, or the process is gone.
      for (int i = 0; i < 10000 && io::detail::deferred_signal() == 0; ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      const char mark = io::detail::deferred_signal() == SIGTERM ? 'd' : 'n';
      (void)!::write(marks, &mark, 1);
    }
    // The signal sent again ends the process before this wait does.
    for (int i = 0; i < 10000; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    (void)!::write(marks, "s", 1);
    stop.store(true);
    worker.join();
  });
  EXPECT_EQ(end.marks, "d") << "d: deferred while held; n: not deferred; s: survived the section's end";
  ASSERT_TRUE(WIFSIGNALED(end.status)) << "exit status " << WEXITSTATUS(end.status);
  EXPECT_EQ(WTERMSIG(end.status), SIGTERM);
  EXPECT_FALSE(fs::exists(temporary));
}

TEST(Cli, AReportOrOutputThatCannotBeCreatedIsRefusedBeforeTheRun) {
  // Where no file can be made (a special file system, a name longer than
  // a folder takes), the run must not be simulated and written first, only
  // for the report to fail after it.
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const fs::path out = tmp.path() / "out";
  const std::string too_long = (tmp.path() / (std::string(300, 'r') + ".html")).string();
  // In a folder still to be made: the name is judged before the folder is.
  const std::string too_long_below = (tmp.path() / "new" / (std::string(300, 'r') + ".html")).string();
  for (const std::string& report : {std::string("/proc/hitchpilot-report.html"), too_long, too_long_below}) {
    const CliResult r = run_cli({"run", scenario.string(), "-q", "--out", out.string(), "--report", report}, tmp.path());
    EXPECT_EQ(r.status, 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: --report " + report + ": cannot create a file there: ", 0), 0u) << r.err;
    EXPECT_FALSE(fs::exists(out)) << report;
  }
  const CliResult r = run_cli({"run", scenario.string(), "-q", "--out", "/proc/hitchpilot-out"}, tmp.path());
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("--out /proc/hitchpilot-out: cannot create a file there"), std::string::npos) << r.err;
  const fs::path long_folder = tmp.path() / std::string(300, 'o') / "out";
  const CliResult l = run_cli({"run", scenario.string(), "-q", "--out", long_folder.string()}, tmp.path());
  EXPECT_EQ(l.status, 1) << l.err;
  EXPECT_NE(l.err.find(": cannot create a file there: File name too long"), std::string::npos) << l.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "new"));
  // Out of a folder still to be made and on into /proc: judged where it lands.
  std::string climbing = (tmp.path() / "new").string();
  for (const auto& part : tmp.path()) if (part != "/") climbing += "/..";
  climbing += "/../proc/hitchpilot-report.html";
  const CliResult c = run_cli({"run", scenario.string(), "-q", "--out", out.string(), "--report", climbing}, tmp.path());
  EXPECT_EQ(c.status, 1) << climbing << ": " << c.err;
  EXPECT_NE(c.err.find("cannot create a file there"), std::string::npos) << c.err;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(tmp.path() / "new"));
  // The trial leaves nothing where it succeeds either.
  const fs::path work = tmp.path() / "work", fine = work / "fine";
  fs::create_directory(work);
  ASSERT_EQ(run_cli({"run", scenario.string(), "-q", "--out", fine.string(), "--report", (work / "r.html").string()},
                    tmp.path()).status, 0);
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(fine)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"scenario.json", "summary.json", "trace.csv"}));
  left.clear();
  for (const auto& e : fs::directory_iterator(work)) left.push_back(e.path().filename().string());
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"fine", "r.html"}));
}

// A handler that found no set of renames under way ends the process: a set
// that would start meanwhile must wait for that end, not race the removal
// of its temporaries. In a child process, which _exit()s.
TEST(InterruptCleanup, ASetOfRenamesDoesNotStartWhileAHandlerEndsTheProcess) {
  namespace io = hitchpilot::io;
  const ChildEnd end = in_child([](int marks) {
    // What a handler does first: nothing held, so the process is its to end.
    const char first = io::defer_interrupt(SIGTERM) ? 'd' : 'e';
    (void)!::write(marks, &first, 1);
    std::thread renamer([marks] {
      const io::detail::SignalsHeld held;
      (void)!::write(marks, "x", 1);  // the set's renames would run here
    });
    renamer.detach();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    (void)!::write(marks, "w", 1);
  });
  EXPECT_EQ(end.marks, "ew") << "e: the handler ends the process; x: a set started anyway; w: waited";
  EXPECT_TRUE(WIFEXITED(end.status) && WEXITSTATUS(end.status) == 0);
}

TEST(Cli, AReportOverTheRunsOwnFilesOrUnderAFileIsRefusedBeforeTheRun) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const fs::path out = tmp.path() / "out";
  for (const char* own : {"trace.csv", "summary.json", "scenario.json"}) {
    const CliResult r = run_cli({"run", scenario.string(), "--out", out.string(), "--report", (out / own).string()},
                                tmp.path());
    EXPECT_EQ(r.status, 2) << own;
    EXPECT_NE(r.err.find("is the run's own " + std::string(own)), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out)) << own;
  }
  // However the two are written: absolute --out, --report relative to the
  // working folder, neither existing yet.
  const CliResult relative = hitchpilot::test::run_program(
      "/bin/sh",
      {"-c", "cd " + hitchpilot::test::shell_quote(tmp.path().string()) + " && " +
                 hitchpilot::test::shell_quote(HITCHPILOT_CLI) + " run line.json --out " +
                 hitchpilot::test::shell_quote(out.string()) + " --report out/trace.csv"},
      tmp.path());
  EXPECT_EQ(relative.status, 2) << relative.err;
  EXPECT_FALSE(fs::exists(out));
  // Nor the run folder, or a folder holding it.
  for (const fs::path& report : {out, tmp.path(), out / ".", out / "sub" / ".."}) {
    const CliResult r =
        run_cli({"run", scenario.string(), "--out", out.string(), "--report", report.string()}, tmp.path());
    EXPECT_EQ(r.status, 2) << report;
    EXPECT_FALSE(fs::exists(out)) << report;
  }
  const CliResult input =
      run_cli({"run", scenario.string(), "--out", out.string(), "--report", scenario.string()}, tmp.path());
  EXPECT_EQ(input.status, 2);
  EXPECT_NE(input.err.find("is the scenario file read"), std::string::npos) << input.err;
  EXPECT_EQ(read_text(scenario), kGoodScenario);
  const CliResult folder =
      run_cli({"run", scenario.string(), "--out", out.string(), "--report", (tmp.path() / "nd").string() + "/"},
              tmp.path());
  EXPECT_EQ(folder.status, 2);
  EXPECT_NE(folder.err.find("names a folder"), std::string::npos) << folder.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "nd"));
  const fs::path blocker = write_file(tmp.path(), "afile", "x");
  const CliResult under = run_cli(
      {"run", scenario.string(), "--out", out.string(), "--report", (blocker / "r.html").string()}, tmp.path());
  EXPECT_EQ(under.status, 1);
  EXPECT_NE(under.err.find("is not a folder"), std::string::npos) << under.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, AnEmptyOverrideIsRefusedNotIgnored) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const fs::path out = tmp.path() / "out";
  for (const char* option : {"--controller", "--plant"}) {
    const CliResult r = run_cli({"run", scenario.string(), "--out", out.string(), option, ""}, tmp.path());
    EXPECT_EQ(r.status, 2) << option;
    EXPECT_NE(r.err.find(std::string(option) + ": unknown"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST(Cli, AnOverrideNamesTheDerivedParameterItCannotUse) {
  TempDir tmp;
  // So slow a steering that the NMPC's derived horizon exceeds its limit.
  const fs::path scenario = write_file(
      tmp.path(), "slow.json",
      with(with(kGoodScenario, "\"max_steer_rate\": 0.698", "\"max_steer_rate\": 0.01"), "\"speed\": 1.0",
           "\"speed\": 5.0"));
  const fs::path out = tmp.path() / "out";
  const CliResult run = run_cli({"run", scenario.string(), "--out", out.string(), "--controller", "nmpc"}, tmp.path());
  EXPECT_EQ(run.status, 2);
  EXPECT_NE(run.err.find(scenario.string() + ": controller.nmpc.horizon: "), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("(with --controller nmpc)"), std::string::npos) << run.err;
  EXPECT_FALSE(fs::exists(out));
  const CliResult params = run_cli({"params", scenario.string(), "--nmpc"}, tmp.path());
  EXPECT_EQ(params.status, 2);
  EXPECT_NE(params.err.find(scenario.string() + ": controller.nmpc.horizon: "), std::string::npos) << params.err;
  const CliResult compare =
      run_cli({"compare", scenario.string(), "-c", "lombard2026,nmpc", "--out", out.string()}, tmp.path());
  EXPECT_EQ(compare.status, 2);
  EXPECT_NE(compare.err.find(scenario.string() + ": controller.nmpc.horizon: "), std::string::npos) << compare.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, AnEmptyOrBlockedOutIsRefusedBeforeAnyWork) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  const std::string spec = (fs::path(HITCHPILOT_SOURCE_DIR) / "sweeps" / "smoke.json").string();
  const fs::path blocker = write_file(tmp.path(), "afile", "x");
  const std::vector<std::vector<std::string>> commands = {
      {"run", scenario.string()}, {"compare", scenario.string()}, {"sweep", spec}, {"merge", tmp.path().string()}};
  for (const auto& command : commands) {
    std::vector<std::string> args = command;
    args.insert(args.end(), {"--out", ""});
    const CliResult empty = run_cli(args, tmp.path());
    EXPECT_EQ(empty.status, 2) << command[0];
    EXPECT_NE(empty.err.find("--out: must not be empty"), std::string::npos) << command[0] << ": " << empty.err;
    args.back() = (blocker / "sub").string();
    const CliResult blocked = run_cli(args, tmp.path());
    EXPECT_EQ(blocked.status, 1) << command[0];
    EXPECT_NE(blocked.err.find(blocker.string() + " is not a folder"), std::string::npos)
        << command[0] << ": " << blocked.err;
  }
  // A dangling symbolic link is the user's: refused, and left in place.
  const fs::path link = tmp.path() / "dangling";
  fs::create_symlink(tmp.path() / "nowhere", link);
  const CliResult dangling = run_cli({"run", scenario.string(), "--out", link.string()}, tmp.path());
  EXPECT_EQ(dangling.status, 1) << dangling.err;
  EXPECT_NE(dangling.err.find("--out " + link.string() + ": exists and is not a folder"), std::string::npos)
      << "refused by the check before the run: " << dangling.err;
  EXPECT_TRUE(fs::is_symlink(link));
  for (const char* list : {",,", ""}) {
    const CliResult none =
        run_cli({"compare", scenario.string(), "-c", list, "--out", (tmp.path() / "c").string()}, tmp.path());
    EXPECT_EQ(none.status, 2) << list;
    EXPECT_NE(none.err.find("names no controller"), std::string::npos) << none.err;
  }
  const CliResult twice = run_cli(
      {"compare", scenario.string(), "-c", "stanley,lombard2026,stanley", "--out", (tmp.path() / "c").string()},
      tmp.path());
  EXPECT_EQ(twice.status, 2);
  EXPECT_NE(twice.err.find("--controllers: \"stanley\" is named twice"), std::string::npos) << twice.err;
  // Two files of one name: their rows and tables could not be told apart.
  const fs::path twin = write_file(tmp.path(), "twin.json", kGoodScenario);
  const CliResult same_name =
      run_cli({"compare", scenario.string(), twin.string(), "--out", (tmp.path() / "c").string()}, tmp.path());
  EXPECT_EQ(same_name.status, 2);
  EXPECT_NE(same_name.err.find(twin.string() + ": name: \"cli-line\" is also the name of " + scenario.string()),
            std::string::npos)
      << same_name.err;
  const CliResult no_plant =
      run_cli({"compare", scenario.string(), "--plant", "", "--out", (tmp.path() / "c").string()}, tmp.path());
  EXPECT_EQ(no_plant.status, 2);
  EXPECT_NE(no_plant.err.find("--plant: unknown plant"), std::string::npos) << no_plant.err;
  EXPECT_FALSE(fs::exists(tmp.path() / "c"));
}

TEST(Cli, ARunAgainWithoutReportSaysTheEarlierReportIsTheEarlierRuns) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  // Run again into a folder without --report: the earlier report is left,
  // and said to be the earlier run's.
  const fs::path again = tmp.path() / "again";
  ASSERT_EQ(run_cli({"run", scenario.string(), "--out", again.string(), "--report", (again / "report.html").string()},
                    tmp.path())
                .status,
            0);
  const CliResult rerun = run_cli({"run", scenario.string(), "--out", again.string()}, tmp.path());
  EXPECT_EQ(rerun.status, 0) << rerun.err;
  EXPECT_NE(rerun.err.find("note: " + (again / "report.html").string() + " is an earlier run's"), std::string::npos)
      << rerun.err;
  EXPECT_TRUE(fs::exists(again / "report.html"));
  // A report written elsewhere leaves this one as stale: said too; remade in
  // place, it is not.
  const CliResult elsewhere =
      run_cli({"run", scenario.string(), "--out", again.string(), "--report", (tmp.path() / "other.html").string()},
              tmp.path());
  EXPECT_EQ(elsewhere.status, 0) << elsewhere.err;
  EXPECT_NE(elsewhere.err.find("is an earlier run's"), std::string::npos) << elsewhere.err;
  const CliResult in_place =
      run_cli({"run", scenario.string(), "--out", again.string(), "--report", (again / "report.html").string()},
              tmp.path());
  EXPECT_EQ(in_place.status, 0) << in_place.err;
  EXPECT_EQ(in_place.err.find("is an earlier run's"), std::string::npos) << in_place.err;
}

TEST(Cli, AMistypedCommandAndAStrayCommaAreNamed) {
  TempDir tmp;
  const fs::path scenario = write_file(tmp.path(), "line.json", kGoodScenario);
  // A mistyped command is named, with the commands there are.
  const CliResult typo = run_cli({"rnu", scenario.string(), "--out", (tmp.path() / "c").string()}, tmp.path());
  EXPECT_EQ(typo.status, 2);
  EXPECT_NE(typo.err.find("error: unknown command \"rnu\"; the commands are: "), std::string::npos) << typo.err;
  EXPECT_NE(typo.err.find("compare"), std::string::npos) << typo.err;
  const CliResult escape = run_cli({"r\x1b[2Jun"}, tmp.path());
  EXPECT_EQ(escape.status, 2);
  EXPECT_EQ(escape.err.find('\x1b'), std::string::npos) << "the escape reached the terminal";
  // A stray comma is refused, not dropped.
  for (const char* list : {"lombard2026,", ",stanley", "lombard2026,,stanley"}) {
    const CliResult stray =
        run_cli({"compare", scenario.string(), "-c", list, "--out", (tmp.path() / "c").string()}, tmp.path());
    EXPECT_EQ(stray.status, 2) << list;
    EXPECT_NE(stray.err.find("has an empty name between its commas"), std::string::npos) << stray.err;
    EXPECT_FALSE(fs::exists(tmp.path() / "c")) << list;
  }
}

TEST(Cli, AControlCharacterInANameNeverReachesTheTerminal) {
  TempDir tmp;
  const fs::path scenario =
      write_file(tmp.path(), "esc.json", with(kGoodScenario, "\"cli-line\"", "\"cli\\u001b[2Jline\""));
  const CliResult v = run_cli({"validate", scenario.string()}, tmp.path());
  ASSERT_EQ(v.status, 0) << v.err;
  EXPECT_EQ(v.out.find('\x1b'), std::string::npos) << v.out;
  EXPECT_NE(v.out.find("cli\\x1b[2Jline"), std::string::npos) << v.out;
  const CliResult r = run_cli({"run", scenario.string(), "--out", (tmp.path() / "o").string()}, tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.find('\x1b'), std::string::npos) << r.out;
  const CliResult c =
      run_cli({"compare", scenario.string(), "-c", "stanley", "--out", (tmp.path() / "c").string()}, tmp.path());
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_EQ(c.out.find('\x1b'), std::string::npos) << c.out;
  EXPECT_EQ(read_text(tmp.path() / "c" / "comparison.md").find('\x1b'), std::string::npos);
}
