#pragma once
// Sweep files (docs/sweep.md): the spec (JSON), and the output folder:
// runs.csv, aggregate.json, worst/*.json (scenario files that replay the
// worst runs), spec.json, shard.json and timing.json. The library computes;
// this layer reads and writes.

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hitchpilot/sweep/sweep.hpp"

namespace hitchpilot::io {

/// A sweep spec that cannot be used. what() reads "FILE: FIELD: reason",
/// FIELD a JSON path from the root ("vehicle.trailer_wheelbase", "paths.scenarios[1]").
class SweepSpecError : public std::runtime_error {
 public:
  /// In what(), control characters of the file and field (a key is the
  /// file's text) are shown as \xNN, so no message can drive a terminal;
  /// file() and field() keep them.
  SweepSpecError(std::string file, std::string field, const std::string& reason);
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }

 private:
  std::string file_, field_;
};

/// Merge inputs that do not fit together (missing or repeated shards,
/// different specs, a runs.csv that does not match its shard.json).
class SweepMergeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A parsed spec with what the output folder records of it.
struct SweepInput {
  SweepSpec spec;
  /// The spec as DIR/spec.json holds it: the file's JSON re-printed (2-space
  /// indent, the file's key order), with a --runs override applied.
  std::string spec_json;
  /// 16 hex digits: FNV-1a 64 of spec_json and the bytes of every base
  /// scenario file, in order. Equal hashes: the same sweep (an identity
  /// check for merging shards, not a cryptographic one).
  std::string spec_hash;
  std::vector<std::string> scenario_texts;  ///< Base scenario files as read, in spec order.
  /// The spec's "controller" object (random paths), as JSON text; empty when absent.
  std::string controller_json;
};

/// Parses and validates a spec. Scenario paths are relative to `base_dir`
/// and read with load_scenario_file. Throws SweepSpecError naming `source`
/// (or, for a bad scenario file, the spec field and the scenario's message).
SweepInput parse_sweep_spec(const std::string& json_text, const std::string& source, const std::string& base_dir,
                            std::optional<std::size_t> runs_override = {});
/// Reads a spec file (scenario paths relative to its folder).
SweepInput load_sweep_spec(const std::string& path, std::optional<std::size_t> runs_override = {});

/// Which part of a sweep a folder holds: shard k of n (1/1: all of it).
struct ShardInfo {
  std::size_t k = 1, n = 1;
  std::string name;       ///< The spec's name.
  std::string spec_hash;
  std::size_t runs = 0;   ///< Samples of the whole sweep.
  std::vector<std::string> controllers, plants;
};
ShardInfo shard_info(const SweepInput& in, std::size_t k, std::size_t n);
std::string shard_json(const ShardInfo& s);
/// Throws std::runtime_error "SOURCE: FIELD: reason".
ShardInfo parse_shard_json(const std::string& text, const std::string& source);

/// One row per run, a header first; doubles in shortest round-trip form
/// (std::to_chars), so parse_runs_csv gives back the very same values.
std::string runs_csv(const std::vector<SweepRow>& rows);
/// Throws std::runtime_error "SOURCE: line N: reason".
std::vector<SweepRow> parse_runs_csv(const std::string& text, const std::string& source);

/// `hitchpilot run worst/<name>.json --controller C --plant P --out replay/<name>`,
/// run from the sweep's output folder.
std::string replay_command(const WorstCase& w);
/// The folder-relative file that replays a worst case: "worst/<name>.json".
std::string worst_case_file(const WorstCase& w);

/// The aggregate as JSON: the overall group's fields at the top level, then
/// "groups" and "worst" (with file and replay command for each case).
std::string aggregate_json(const SweepAggregate& agg, const ShardInfo& shard);

/// A complete scenario file for one run of a sample: the base scenario's
/// JSON (random paths: a new one) with the sampled vehicle, path, start,
/// speed, duration, measurement and disturbances, and the run's controller
/// and plant. io::parse_scenario reads it back as sample.scenario.
std::string sample_scenario_json(const SweepInput& in, const SweepSample& sample, const std::string& controller,
                                 const std::string& plant);

/// Writes DIR/{spec.json, shard.json, runs.csv, aggregate.json, timing.json}
/// and DIR/worst/<name>.json for every worst case of the aggregate, as one
/// set (all or nothing), then removes worst/*.json files a previous sweep
/// left there. `rows` as run_sweep returns them for the shard's indices;
/// timing_json may be empty (no timing.json). Throws std::runtime_error.
void write_sweep_output(const SweepInput& in, const ShardInfo& shard, const std::vector<SweepRow>& rows,
                        const std::string& timing_json, const std::string& dir);

/// Reads shard folders, checks that they are the shards 1..n of one sweep
/// (same spec hash, each shard once, every index covered once, runs.csv as
/// shard.json says) and writes `out_dir` byte-for-byte as a one-machine run
/// of the whole sweep would (timing.json apart: it lists the shards').
/// Throws SweepMergeError for inputs that do not fit, std::runtime_error for I/O.
struct MergeSummary {
  ShardInfo whole;
  SweepAggregate aggregate;
  std::size_t rows = 0;
};
MergeSummary merge_sweep_dirs(const std::vector<std::string>& dirs, const std::string& out_dir);

}  // namespace hitchpilot::io
