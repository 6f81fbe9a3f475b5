// `hitchpilot sweep` and `hitchpilot merge`: seeded Monte Carlo sweeps, in
// one process or as shards of a batch job (docs/sweep.md).

#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <regex>
#include <thread>

#include "cli_common.hpp"
#include "hitchpilot/io/sweep_io.hpp"
#include "hitchpilot/sweep/sweep.hpp"
#include "progress.hpp"

namespace hitchpilot::cli {

namespace {

struct SweepOptions {
  std::string spec_path;
  std::string out_dir;
  unsigned jobs = 0;  // 0: hardware concurrency
  std::string shard;  // "K/N", empty: the whole sweep
  std::size_t runs = 0;  // 0: the spec's
  bool quiet = false;
};

struct MergeOptions {
  std::vector<std::string> dirs;
  std::string out_dir;
  bool quiet = false;
};

unsigned default_jobs() { return std::max(1u, std::thread::hardware_concurrency()); }

// CLI11's PositiveNumber names its range with a 309-digit bound; this says it in words.
const CLI::Validator kWholeAtLeastOne(
    [](std::string& text) -> std::string {
      std::size_t used = 0;
      try {
        if (!text.empty() && text[0] != '-' && std::stoull(text, &used) >= 1 && used == text.size()) return {};
      } catch (const std::exception&) {
      }
      return "must be a whole number >= 1, got \"" + text + "\"";
    },
    "N >= 1");

// "K/N" with 1 <= K <= N; empty optional when malformed.
std::optional<std::pair<std::size_t, std::size_t>> parse_shard(const std::string& s) {
  static const std::regex form(R"(^([0-9]{1,9})/([0-9]{1,9})$)");
  std::smatch m;
  if (!std::regex_match(s, m, form)) return std::nullopt;
  const std::size_t k = std::stoul(m[1]), n = std::stoul(m[2]);
  if (k < 1 || k > n) return std::nullopt;
  return std::make_pair(k, n);
}

std::string percent(double fraction) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%5.1f%%", 100.0 * fraction);
  return buf;
}

void print_table(const hitchpilot::SweepAggregate& agg) {
  std::printf("%-22s %-10s %6s %8s %10s %12s %12s %12s\n", "controller", "plant", "runs", "success", "jackknifes",
              "lat max p50", "lat max p90", "end dist p90");
  for (const auto& g : agg.groups)
    std::printf("%-22s %-10s %6zu %8s %10zu %10.3f m %10.3f m %10.3f m\n", g.controller.c_str(), g.plant.c_str(),
                g.runs, percent(g.success_rate).c_str(), g.jackknifes, g.lateral_max_m.p50, g.lateral_max_m.p90,
                g.end_distance_m.p90);
}

void print_written(const std::string& dir, const hitchpilot::SweepAggregate& agg) {
  const std::filesystem::path d(dir);
  for (const char* f : {"runs.csv", "aggregate.json", "spec.json", "shard.json", "timing.json"})
    std::printf("wrote %s\n", (d / f).string().c_str());
  if (!agg.overall.worst.empty())
    std::printf("wrote %zu worst cases in %s (replay commands in aggregate.json)\n", agg.overall.worst.size(),
                (d / "worst").string().c_str());
}

int sweep_command(const SweepOptions& o) {
  if (const int status = check_output_folder("--out", o.out_dir); status != kExitOk) return status;
  std::size_t k = 1, n = 1;
  if (!o.shard.empty()) {
    const auto parsed = parse_shard(o.shard);
    if (!parsed) {
      print_error("--shard: expected K/N with 1 <= K <= N, got \"" + o.shard + "\"");
      return kExitInvalidInput;
    }
    std::tie(k, n) = *parsed;
  }
  hitchpilot::io::SweepInput in;
  try {
    in = hitchpilot::io::load_sweep_spec(o.spec_path,
                                         o.runs ? std::optional<std::size_t>(o.runs) : std::nullopt);
  } catch (const hitchpilot::io::SweepSpecError& e) {
    print_error(e.what());
    return kExitInvalidInput;
  }
  const unsigned jobs = o.jobs ? o.jobs : default_jobs();
  const std::vector<std::size_t> indices = hitchpilot::shard_indices(in.spec.runs, k, n);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<hitchpilot::SweepRow> rows;
  {
    Progress progress(in.spec.name + (n > 1 ? " " + o.shard : ""), "runs", !o.quiet && stderr_is_interactive());
    rows = hitchpilot::run_sweep(in.spec, indices, jobs, [&progress](std::size_t done, std::size_t total) {
      progress.update(static_cast<double>(done), static_cast<double>(total));
    });
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // What ran, not what was asked: never more threads than runs.
  const unsigned threads = hitchpilot::sweep_threads(jobs, rows.size());
  char timing[256];
  std::snprintf(timing, sizeof timing,
                "{\n  \"shard\": \"%zu/%zu\",\n  \"runs\": %zu,\n  \"jobs\": %u,\n  \"wall_time_s\": %.3f\n}\n", k, n,
                rows.size(), threads, wall_s);
  try {
    hitchpilot::io::write_sweep_output(in, hitchpilot::io::shard_info(in, k, n), rows, timing, o.out_dir);
  } catch (const std::exception& e) {
    print_error(std::string("cannot write the sweep: ") + e.what());
    return kExitFailure;
  }
  if (!o.quiet) {
    const hitchpilot::SweepAggregate agg = hitchpilot::aggregate(rows);
    std::printf("sweep %s%s: %zu samples x %zu controllers x %zu plants = %zu runs in %.1f s on %u threads\n",
                in.spec.name.c_str(), n > 1 ? (" shard " + o.shard).c_str() : "", indices.size(),
                in.spec.controllers.size(), in.spec.plants.size(), rows.size(), wall_s, threads);
    print_table(agg);
    print_written(o.out_dir, agg);
  }
  return kExitOk;
}

int merge_command(const MergeOptions& o) {
  if (const int status = check_output_folder("--out", o.out_dir); status != kExitOk) return status;
  hitchpilot::io::MergeSummary m;
  try {
    m = hitchpilot::io::merge_sweep_dirs(o.dirs, o.out_dir);
  } catch (const hitchpilot::io::SweepMergeError& e) {
    print_error(e.what());
    return kExitInvalidInput;
  } catch (const std::exception& e) {
    print_error(std::string("cannot merge: ") + e.what());
    return kExitFailure;
  }
  if (!o.quiet) {
    std::printf("merged %zu shards of sweep %s: %zu runs\n", o.dirs.size(), m.whole.name.c_str(), m.rows);
    print_table(m.aggregate);
    print_written(o.out_dir, m.aggregate);
  }
  return kExitOk;
}

}  // namespace

void add_sweep_commands(CLI::App& app, Action& action) {
  auto o = std::make_shared<SweepOptions>();
  CLI::App* cmd = app.add_subcommand("sweep", "Run a seeded Monte Carlo sweep of a spec, or one shard of it");
  cmd->add_option("spec", o->spec_path, "Sweep spec (JSON, docs/sweep.md)")->required()->type_name("SPEC.json");
  cmd->add_option("--out,-o", o->out_dir, "Output folder")->required()->type_name("DIR");
  cmd->add_option("--jobs,-j", o->jobs, "Worker threads (default: every core, " + std::to_string(default_jobs()) + ")")
      ->check(kWholeAtLeastOne)
      ->type_name("N");
  cmd->add_option("--shard", o->shard, "Run only shard K of N: the samples i with i % N == K - 1")
      ->type_name("K/N");
  cmd->add_option("--runs", o->runs, "Override the spec's sample count (a quick look)")
      ->check(kWholeAtLeastOne)
      ->type_name("N");
  cmd->add_flag("--quiet,-q", o->quiet, "Print nothing on success");
  cmd->footer(std::string("Writes DIR/runs.csv (one row per run: the sampled inputs and the outcome),\n"
                          "DIR/aggregate.json (success rate, jackknifes, error percentiles per controller and\n"
                          "plant, the worst cases with the command that replays each), DIR/worst/*.json (those\n"
                          "scenarios), DIR/spec.json, DIR/shard.json and DIR/timing.json (wall time; the only\n"
                          "file that differs between two runs of one sweep). The result does not depend on\n"
                          "--jobs, and `hitchpilot merge` of the N shards gives the files of one run.\n"
                          "Success: reached the end, no jackknife, end within 0.05 m.\n") +
              kUnitsText + kExitCodesText +
              "\nExamples:\n"
              "  hitchpilot sweep sweeps/kinematic-1000.json --out out/k1000\n"
              "  hitchpilot sweep sweeps/kinematic-1000.json --out out/k1000-3 --shard 3/8   # a batch array task\n");
  cmd->callback([&action, o] { action = [o] { return sweep_command(*o); }; });

  auto mo = std::make_shared<MergeOptions>();
  CLI::App* merge = app.add_subcommand("merge", "Merge the shard folders of one sweep into one result");
  merge->add_option("dirs", mo->dirs, "Shard output folders (every shard 1..N exactly once)")
      ->required()
      ->type_name("DIR...");
  merge->add_option("--out,-o", mo->out_dir, "Output folder for the merged result")->required()->type_name("DIR");
  merge->add_flag("--quiet,-q", mo->quiet, "Print nothing on success");
  merge->footer(std::string("Checks that the folders are the shards 1..N of one spec (same spec hash, each\n"
                            "shard once) and writes the files a one-machine run writes, byte for byte\n"
                            "(timing.json lists the shards' times instead).\n") +
                kExitCodesText + "\nExample:\n  hitchpilot merge out/k1000-* --out out/k1000\n");
  merge->callback([&action, mo] { action = [mo] { return merge_command(*mo); }; });
}

}  // namespace hitchpilot::cli
