// `hitchpilot sweep` and `hitchpilot merge` as a user (or a batch scheduler)
// runs them: one machine or shards give the same bytes, bad input is refused
// with nothing written, and the worst cases replay with `hitchpilot run`.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "hitchpilot/io/sweep_io.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using hitchpilot::test::CliResult;
using hitchpilot::test::read_text;
using hitchpilot::test::TempDir;

namespace {

const fs::path kSmoke = fs::path(HITCHPILOT_SOURCE_DIR) / "sweeps" / "smoke.json";

CliResult cli(const std::vector<std::string>& args, const fs::path& scratch) {
  return hitchpilot::test::run_program(HITCHPILOT_CLI, args, scratch);
}

// Every file of a sweep folder but timing.json (wall time), by relative path.
std::map<std::string, std::string> result_files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename() != "timing.json")
      out[fs::relative(e.path(), dir).string()] = read_text(e.path());
  return out;
}

// The smoke sweep on one machine and as four shards, once for all tests here.
class SweepCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new TempDir("hitchpilot-sweep");
    const fs::path t = tmp_->path();
    ASSERT_EQ(cli({"sweep", kSmoke.string(), "--out", (t / "j1").string(), "--jobs", "1", "-q"}, t).status, 0);
    ASSERT_EQ(cli({"sweep", kSmoke.string(), "--out", (t / "j2").string(), "--jobs", "2", "-q"}, t).status, 0);
    for (int k = 1; k <= 4; ++k) {
      const CliResult r = cli({"sweep", kSmoke.string(), "--out", (t / ("s" + std::to_string(k))).string(),
                               "--shard", std::to_string(k) + "/4", "-q"},
                              t);
      ASSERT_EQ(r.status, 0) << r.err;
    }
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static fs::path dir(const std::string& name) { return tmp_->path() / name; }
  static std::vector<std::string> shards(std::vector<int> ks) {
    std::vector<std::string> out;
    for (int k : ks) out.push_back(dir("s" + std::to_string(k)).string());
    return out;
  }
  static TempDir* tmp_;
};
TempDir* SweepCli::tmp_ = nullptr;

}  // namespace

TEST_F(SweepCli, OneTwoJobsAndFourMergedShardsAreByteIdentical) {
  const auto one = result_files(dir("j1"));
  ASSERT_TRUE(one.count("runs.csv") && one.count("aggregate.json") && one.count("spec.json") && one.count("shard.json"));
  EXPECT_GT(std::count_if(one.begin(), one.end(), [](const auto& f) { return f.first.rfind("worst/", 0) == 0; }), 0);
  EXPECT_EQ(result_files(dir("j2")), one);

  std::vector<std::string> args = {"merge"};
  for (const auto& s : shards({3, 1, 4, 2})) args.push_back(s);  // any order
  args.insert(args.end(), {"--out", dir("merged").string()});
  const CliResult r = cli(args, tmp_->path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(result_files(dir("merged")), one);
  // The rows are the runs: smoke.json's 20 samples x 2 controllers.
  const auto aggregate = nlohmann::json::parse(one.at("aggregate.json"));
  EXPECT_EQ(aggregate["runs"], 40);
  EXPECT_TRUE(aggregate.contains("success_rate"));
  EXPECT_TRUE(aggregate.contains("jackknifes"));
  EXPECT_TRUE(aggregate["lateral_max"].contains("p99"));
}

TEST_F(SweepCli, MergeRefusesMissingDuplicateAndForeignShards) {
  const fs::path t = tmp_->path();
  auto merge = [&](std::vector<std::string> dirs, const std::string& out) {
    std::vector<std::string> args = {"merge"};
    args.insert(args.end(), dirs.begin(), dirs.end());
    args.insert(args.end(), {"--out", (t / out).string()});
    return cli(args, t);
  };
  CliResult r = merge(shards({1, 2, 4}), "m-missing");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("shard 3/4 is missing"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t / "m-missing"));

  r = merge(shards({1, 2, 2, 3, 4}), "m-twice");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("shard 2/4 given twice"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t / "m-twice"));

  // A shard of another sweep (another seed): refused, naming the folder.
  std::string spec = read_text(kSmoke);
  spec.replace(spec.find("\"seed\": 7"), 9, "\"seed\": 8");
  std::ofstream(t / "other.json") << spec;
  ASSERT_EQ(cli({"sweep", (t / "other.json").string(), "--out", (t / "o3").string(), "--shard", "3/4", "-q"}, t).status,
            0);
  r = merge({shards({1})[0], shards({2})[0], (t / "o3").string(), shards({4})[0]}, "m-foreign");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("different sweep specs"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find((t / "o3").string()), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(t / "m-foreign"));
}

TEST_F(SweepCli, WorstCasesReplayWithTheCommandGiven) {
  const auto aggregate = nlohmann::json::parse(read_text(dir("j1") / "aggregate.json"));
  ASSERT_FALSE(aggregate["worst"].empty());
  const auto rows = hitchpilot::io::parse_runs_csv(read_text(dir("j1") / "runs.csv"), "runs.csv");
  int replayed = 0;
  for (const auto& w : aggregate["worst"]) {
    if (replayed == 3) break;
    ++replayed;
    // The documented command, run from the sweep folder.
    const std::string command = w["replay"].get<std::string>();
    ASSERT_EQ(command.rfind("hitchpilot run ", 0), 0u) << command;
    std::vector<std::string> args;
    std::istringstream words(command.substr(std::string("hitchpilot ").size()));
    for (std::string a; words >> a;) args.push_back(a);
    // Its paths are relative to the sweep folder: the scenario and --out's.
    ASSERT_EQ(args.size(), 8u) << command;
    ASSERT_EQ(args[6], "--out") << command;
    args[1] = (dir("j1") / args[1]).string();
    args[7] = (dir("j1") / args[7]).string();
    const CliResult r = cli(args, tmp_->path());
    ASSERT_EQ(r.status, 0) << command << "\n" << r.err;
    const auto summary = nlohmann::json::parse(read_text(dir("j1") / "replay" /
                                                         (std::to_string(w["index"].get<int>()) + "-" +
                                                          w["controller"].get<std::string>() + "-" +
                                                          w["plant"].get<std::string>()) /
                                                         "summary.json"));
    const auto row = std::find_if(rows.begin(), rows.end(), [&](const hitchpilot::SweepRow& x) {
      return x.index == w["index"].get<std::size_t>() && x.controller == w["controller"];
    });
    ASSERT_NE(row, rows.end());
    EXPECT_EQ(summary["reached_end"], row->reached_end);
    EXPECT_EQ(summary["jackknifed"], row->jackknifed);
    EXPECT_EQ(summary["end_reason"], row->end_reason);
    EXPECT_EQ(summary["corrections"], row->corrections);
    EXPECT_EQ(summary["sim_time"].get<double>(), row->sim_time_s);
    EXPECT_EQ(summary["end_distance"].get<double>(), row->end_distance_m);
    EXPECT_EQ(summary["lateral_error"]["rms"].get<double>(), row->lateral_error.rms);
    EXPECT_EQ(summary["lateral_error"]["max_abs"].get<double>(), row->lateral_error.max_abs);
    EXPECT_EQ(summary["heading_error"]["final"].get<double>(), row->heading_error.final_abs);
  }
  EXPECT_EQ(replayed, 3);
}

TEST(SweepCliInput, BadSpecExitsTwoNamingFileAndFieldAndWritesNothing) {
  TempDir tmp;
  std::string spec = read_text(kSmoke);
  spec.replace(spec.find("\"trailer_wheelbase\""), 19, "\"trailer_whelbase\"");
  const fs::path bad = tmp.path() / "bad.json";
  std::ofstream(bad) << spec;
  const fs::path out = tmp.path() / "out";
  const CliResult r = cli({"sweep", bad.string(), "--out", out.string()}, tmp.path());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(bad.string() + ": vehicle.trailer_whelbase: unknown field"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(SweepCliInput, ShardMustBeKOfN) {
  TempDir tmp;
  for (const char* s : {"0/4", "5/4", "4", "a/b", "1/0", "-1/2"}) {
    const CliResult r = cli({"sweep", kSmoke.string(), "--out", (tmp.path() / "o").string(), "--shard", s}, tmp.path());
    EXPECT_EQ(r.status, 2) << s;
    EXPECT_NE(r.err.find("--shard: expected K/N with 1 <= K <= N"), std::string::npos) << s << ": " << r.err;
    EXPECT_FALSE(fs::exists(tmp.path() / "o")) << s;
  }
}

TEST(SweepCliInput, RunsOverrideRunsFewerSamples) {
  TempDir tmp;
  const CliResult r =
      cli({"sweep", kSmoke.string(), "--out", (tmp.path() / "o").string(), "--runs", "3", "--jobs", "1"}, tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = hitchpilot::io::parse_runs_csv(read_text(tmp.path() / "o" / "runs.csv"), "runs.csv");
  EXPECT_EQ(rows.size(), 6u);
  EXPECT_NE(read_text(tmp.path() / "o" / "spec.json").find("\"runs\": 3"), std::string::npos);
  EXPECT_NE(r.out.find("lombard2026"), std::string::npos) << r.out;
}

TEST(SweepCliInput, TheThreadsReportedAreTheThreadsThatRan) {
  // -j beyond the runs ran one thread a run, but printed and recorded -j.
  TempDir tmp;
  const CliResult r =
      cli({"sweep", kSmoke.string(), "--out", (tmp.path() / "o").string(), "--runs", "2", "-j", "100000"}, tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("= 4 runs in "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" on 4 threads"), std::string::npos) << r.out;
  EXPECT_NE(read_text(tmp.path() / "o" / "timing.json").find("\"jobs\": 4,"), std::string::npos);
}

TEST(SweepCliInput, RunsOverrideDoesNotHideAMalformedOrMissingRunsField) {
  TempDir tmp;
  const std::string smoke = read_text(kSmoke);
  const std::size_t at = smoke.find("\"runs\"");
  ASSERT_NE(at, std::string::npos);
  const std::size_t end = smoke.find_first_of(",}", at);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"\"runs\": \"many\"", "runs: "}, {"\"runs\": 0", "runs: "}, {"\"runs\": 2.5", "runs: "}, {"", "runs: "}};
  for (const auto& [replacement, message] : cases) {
    std::string spec = smoke;
    spec.replace(at, end - at, replacement);
    // Without the field, its comma would be left dangling.
    if (replacement.empty() && spec[at] == ',') spec.erase(at, 1);
    const fs::path file = tmp.path() / "spec.json";
    std::ofstream(file) << spec;
    const CliResult r =
        cli({"sweep", file.string(), "--out", (tmp.path() / "o").string(), "--runs", "3"}, tmp.path());
    EXPECT_EQ(r.status, 2) << replacement << ": " << r.err;
    EXPECT_NE(r.err.find(file.string() + ": " + message), std::string::npos) << replacement << ": " << r.err;
    EXPECT_FALSE(fs::exists(tmp.path() / "o")) << replacement;
  }
}

TEST(SweepCliInput, DurationAndLengthBeyondWhatAReplayFileHoldsAreRefused) {
  TempDir tmp;
  const std::string smoke = read_text(kSmoke);
  // The spec with one more top-level field, or one range replaced.
  auto with_field = [&](const std::string& field) {
    std::string spec = smoke;
    return spec.insert(spec.find_last_not_of(" \n", spec.rfind('}') - 1) + 1, ",\n  " + field);
  };
  auto with_range = [&](const std::string& from, const std::string& to) {
    std::string spec = smoke;
    return spec.replace(spec.find(from), from.size(), to);
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {with_field("\"duration\": {\"factor\": 1e300}"), "duration.factor: must be at most 100"},
      {with_field("\"duration\": {\"per_stop\": 1e9}"), "duration.per_stop: must be at most 3600 s"},
      {with_range("\"segment_length\": [10, 15]", "\"segment_length\": [15, 100000]"),
       "paths.segment_length: must be at most 1000 m"}};
  for (const auto& [spec, message] : cases) {
    const fs::path file = tmp.path() / "spec.json";
    std::ofstream(file) << spec;
    const CliResult r = cli({"sweep", file.string(), "--out", (tmp.path() / "o").string()}, tmp.path());
    EXPECT_EQ(r.status, 2) << message << ": " << r.err;
    EXPECT_NE(r.err.find(file.string() + ": " + message), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp.path() / "o"));
  }
  const CliResult zero = cli({"sweep", kSmoke.string(), "--out", (tmp.path() / "o").string(), "--runs", "0"}, tmp.path());
  EXPECT_EQ(zero.status, 2);
  EXPECT_NE(zero.err.find("must be a whole number >= 1, got \"0\""), std::string::npos) << zero.err;
}

TEST(SweepCliInput, OnlyAnEarlierSweepsCaseFilesAreRemovedFromWorst) {
  TempDir tmp;
  const fs::path out = tmp.path() / "o";
  fs::create_directories(out / "worst");
  std::ofstream(out / "worst" / "mynotes.json") << "{}";
  std::ofstream(out / "worst" / "99999-lombard2026-kinematic.json") << "{}";
  const CliResult r = cli({"sweep", kSmoke.string(), "--out", out.string(), "--runs", "3", "-q"}, tmp.path());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "worst" / "mynotes.json"));
  EXPECT_FALSE(fs::exists(out / "worst" / "99999-lombard2026-kinematic.json"));
}
