#pragma once
// Seeded Monte Carlo sweeps (docs/sweep.md): a spec of ranges, one sample per
// index, each sample run with every listed controller on every listed plant,
// one row per run, and the aggregate of the rows. Plain values and
// computation only: reading specs and writing results is hitchpilot_io's.
//
// Determinism is the point of the design: sample i is a pure function of
// (spec, i), never of a shared generator, of the thread that runs it or of the
// other indices in the same job, so a sweep split into shards or run on any
// number of threads gives the same rows, and the same rows give the same
// aggregate.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "hitchpilot/path/path.hpp"
#include "hitchpilot/scenario/scenario.hpp"
#include "hitchpilot/sim/simulation.hpp"
#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot {

/// A closed interval sampled uniformly; min == max is a constant.
/// Invariant (the I/O layer checks it): both finite, min <= max.
struct Range {
  double min = 0.0;
  double max = 0.0;
};

/// Splitmix64 (Steele, Lea, Flood 2014): a bijective 64-bit mix whose outputs
/// for consecutive inputs are statistically independent.
std::uint64_t splitmix64(std::uint64_t x);

/// A small counter-based generator: the n-th draw is splitmix64(key + n * golden),
/// so it is fully defined by its key and portable across standard libraries.
class SampleRng {
 public:
  explicit SampleRng(std::uint64_t key) : state_(key) {}
  std::uint64_t next_u64();
  /// Uniform in [0, 1) with 53 random bits: (next_u64() >> 11) * 2^-53.
  double uniform01();
  /// min + (max - min) * uniform01(); exactly min when min == max.
  double uniform(const Range& r);
  double uniform(double min, double max) { return uniform(Range{min, max}); }
  /// Integer uniform in [lo, hi] (lo <= hi), by rejection so it is unbiased.
  int uniform_int(int lo, int hi);
  /// +1 or -1 with equal probability.
  double sign();

 private:
  std::uint64_t state_;
};

/// The generator of one sample's quantity: keyed by (seed, sample index,
/// stream id), so adding a range to a spec leaves every other drawn value
/// of every sample as it was.
SampleRng sample_rng(std::uint64_t seed, std::size_t index, std::uint64_t stream);

/// How random feasible paths are generated (docs/sweep.md, "Random paths").
struct RandomPathSpec {
  int min_segments = 1;
  int max_segments = 3;
  /// Length of each segment, m; raised to min_trailer_lengths * L2 when shorter.
  Range segment_length_m{15.0, 40.0};
  double min_trailer_lengths = 3.0;
  /// Probability that a segment after the first changes gear (a cusp).
  double cusp_probability = 0.5;
  /// Probability that the first segment is driven backward.
  double backward_probability = 0.5;
  /// The body curvature of a forward segment stays within the steady-state
  /// curvature of this fraction of the controller's articulation limit
  /// (path_articulation_limit); backward segments use the second fraction,
  /// lower because a reversing trailer needs articulation to spare for
  /// corrections. Both in (0, 1].
  double forward_articulation_fraction = 0.7;
  double backward_articulation_fraction = 0.5;
};

/// What a generated path is allowed to demand of a vehicle: the articulation
/// limit the controllers work within (the lombard2026 default
/// max_desired_articulation, which the trailer-extended peers share), the
/// resulting body-curvature bounds per gear, and the spline check's spacing.
struct PathCurvatureBound {
  double articulation_limit_rad = 0.0;
  double forward_per_m = 0.0;   ///< |body curvature| bound on forward segments.
  double backward_per_m = 0.0;  ///< |body curvature| bound on backward segments.
};
PathCurvatureBound path_curvature_bound(const VehicleGeometry& g, const RandomPathSpec& spec);

/// A generated path and what it took to make it.
struct RandomPath {
  std::vector<SegmentSpec> segments;
  double length_m = 0.0;
  int cusps = 0;
  /// Curvature drafts drawn until one passed the checks (>= 1); more than
  /// 64 means none did and the segments are straight.
  int attempts = 0;
};

/// A random feasible path for `g`: 1 to 3 segments of quintic Hermite knots,
/// heading continuous; at a joint the trailer's body curvature (curvature per
/// metre of forward travel, i.e. the file's curvature times the gear's sign) is
/// the same on both sides, so a stop at a cusp holds one articulation. The
/// built spline's curvature, sampled every 0.05 m at most, stays within the
/// bound of path_curvature_bound; a draft that exceeds it (or that Path
/// refuses, or the feasibility check finds an error in) is discarded and its
/// curvature drawn again, gentler after repeated failures; the layout
/// (segment count, gears, lengths) is drawn once, so the accepted paths have
/// the spec's layout distribution. Curvature changes from zero to the bound
/// over no less than two trailer wheelbases. Straight segments end the search
/// if all else fails. Deterministic in (g, spec, rng's key). Starts at the
/// origin with a random heading.
RandomPath random_feasible_path(const VehicleGeometry& g, const RandomPathSpec& spec, SampleRng& rng);

/// Largest |body curvature| of a built segment, sampled every `step_m` at
/// most (both ends included). Body curvature: per metre of forward travel.
double max_body_curvature(const PathSegment& segment, double step_m = 0.05);

/// A Monte Carlo sweep. Ranges left empty take the base scenario's value
/// (random paths: Scenario{}'s defaults) or, for noise, delays and
/// disturbances, none.
struct SweepSpec {
  std::string name;
  std::uint64_t seed = 1;
  std::size_t runs = 0;                  ///< Samples; each is run once per controller and plant.
  std::vector<std::string> controllers;  ///< Names of controller_names(), in output order.
  std::vector<std::string> plants;       ///< Names of plant_names(), in output order.

  /// Path source: base scenarios (non-empty) or random paths (empty).
  std::vector<Scenario> scenarios;
  enum class Choice { kRoundRobin, kUniform };
  /// Round robin: sample i uses scenarios[i % n] (every scenario equally
  /// often); uniform: an independent uniform draw per sample.
  Choice choice = Choice::kRoundRobin;
  RandomPathSpec random_paths;
  /// Starting point of a random-path sample (control period, plant
  /// settings, ...); its vehicle is the geometry when a range is absent.
  Scenario random_base;

  std::optional<Range> tractor_wheelbase_m, trailer_wheelbase_m, hitch_offset_m, max_steer_rad,
      max_steer_rate_radps;
  /// Start pose: the path's first point plus these offsets (lateral: left of
  /// the trailer heading; heading: added to it). Either given replaces the
  /// base scenario's start; both absent keep it (random paths: on the path).
  std::optional<Range> lateral_offset_m, heading_offset_rad;
  /// Initial articulation, relative to the steady-state articulation for the
  /// path's curvature at its first point; absent: the base scenario's.
  std::optional<Range> articulation_rad;
  std::optional<Range> speed_mps;
  std::optional<Range> position_noise_m, heading_noise_rad, articulation_noise_rad, delay_s, actuation_delay_s;

  /// One disturbance per sample at time_fraction * (path length / speed).
  /// Magnitudes are drawn from the ranges with a random sign.
  enum class DisturbanceKind { kBoth, kEither };
  /// kEither: a push or a kick, each with probability 1/2; kBoth: both at once.
  DisturbanceKind disturbance_kind = DisturbanceKind::kEither;
  std::optional<Range> push_m, kick_rad;
  Range disturbance_time_fraction{0.5, 0.5};

  /// Run time limit: factor * (path length / speed) + per_stop_s for each
  /// stop (every segment ends in one); for a base scenario at least its own
  /// duration scaled by its speed over the sampled one.
  double duration_factor = 2.0;
  double duration_per_stop_s = 30.0;

  /// Controllers x plants: the runs of one sample.
  std::size_t runs_per_sample() const { return controllers.size() * plants.size(); }
  /// Empty when usable, else "field: reason" (names as in the spec file).
  std::string validate() const;
};

/// One sample's inputs, as drawn: the scenario every controller and plant of
/// the sample runs (its controller and plant names set per run).
struct SweepSample {
  std::size_t index = 0;
  std::string source;         ///< Base scenario name, or "random".
  std::size_t base_index = 0; ///< Position of the base scenario in spec.scenarios (0 for random paths).
  Scenario scenario;
  int segments = 0, cusps = 0;
  double path_length_m = 0.0;
  /// Curvature drafts the random path took (RandomPath::attempts); 0 for a base scenario's path.
  int path_attempts = 0;
  double lateral_offset_m = 0.0, heading_offset_rad = 0.0;  ///< As drawn (0 when absent).
  double disturbance_t_s = 0.0, push_m = 0.0, kick_rad = 0.0;  ///< 0 when none.
};

/// Sample `index` of the sweep: a pure function of (spec, index).
/// Precondition: spec.validate() is empty.
SweepSample make_sample(const SweepSpec& spec, std::size_t index);

/// Name of a run's worst-case file stem: "<index>-<controller>-<plant>".
std::string run_name(std::size_t index, const std::string& controller, const std::string& plant);

/// The sweep's definition of success (docs/sweep.md): the run reached the
/// end, did not jackknife, and stopped with the control point within this
/// distance of the path's end point.
inline constexpr double kSweepSuccessDistanceM = 0.05;

/// One run: the sample's inputs and the run's summary, without wall-clock
/// times (they would make two sweeps differ).
struct SweepRow {
  std::size_t index = 0;
  std::string controller, plant, source;
  int segments = 0, cusps = 0;
  double path_length_m = 0.0;
  double tractor_wheelbase_m = 0.0, trailer_wheelbase_m = 0.0, hitch_offset_m = 0.0, max_steer_rad = 0.0,
         max_steer_rate_radps = 0.0;
  double lateral_offset_m = 0.0, heading_offset_rad = 0.0;
  double articulation_rad = 0.0;  ///< Initial articulation (absolute).
  double speed_mps = 0.0;
  double position_noise_m = 0.0, heading_noise_rad = 0.0, articulation_noise_rad = 0.0, delay_s = 0.0,
         actuation_delay_s = 0.0;
  double disturbance_t_s = 0.0, push_m = 0.0, kick_rad = 0.0;
  double duration_s = 0.0;

  bool success = false;
  bool reached_end = false, jackknifed = false;
  std::string end_reason;  ///< As in summary.json; "setup-error" when the run could not be built.
  int corrections = 0;
  int end_retries = 0;
  double sim_time_s = 0.0, end_distance_m = 0.0;
  ErrorStats lateral_error, heading_error;
};

/// success as the sweep defines it, from a run's summary.
bool sweep_success(const RunSummary& s);
/// Why a row failed: "ok", "jackknife", the end_reason when the end was not
/// reached, or "end_distance" (stopped at the end, farther than 0.05 m).
std::string failure_reason(const SweepRow& row);

/// The row of one run of a sample.
SweepRow make_row(const SweepSample& sample, const std::string& controller, const std::string& plant,
                  const RunSummary& summary);

/// Called as runs finish with (finished, total); under a lock, from worker threads.
using SweepProgress = std::function<void(std::size_t done, std::size_t total)>;

/// Runs every listed sample with every controller and plant on `jobs`
/// threads (0: one) and returns the rows ordered by the position of the
/// index in `indices`, then controller, then plant, as listed in the spec;
/// the result does not depend on `jobs`. A run that cannot be built gives a
/// row with end_reason "setup-error". nmpc runs are serialised (IPOPT 3.11
/// with MUMPS is not documented thread-safe); everything else runs in
/// parallel. Precondition: spec.validate() is empty, every index < spec.runs.
std::vector<SweepRow> run_sweep(const SweepSpec& spec, const std::vector<std::size_t>& indices, unsigned jobs,
                                const SweepProgress& progress = {});

/// The threads run_sweep() uses for `runs` runs on `jobs` (0: one): no more
/// than there are runs, at least one.
unsigned sweep_threads(unsigned jobs, std::size_t runs);

/// Indices of shard k of n (1 <= k <= n): i in [0, runs) with i % n == k - 1.
std::vector<std::size_t> shard_indices(std::size_t runs, std::size_t k, std::size_t n);

/// Nearest-rank percentiles of a set of values (all 0 when empty).
struct Quantiles {
  double p50 = 0.0, p90 = 0.0, p99 = 0.0, max = 0.0;
};
Quantiles quantiles(std::vector<double> values);

struct WorstCase {
  std::size_t index = 0;
  std::string controller, plant, reason;
  double lateral_max_m = 0.0, end_distance_m = 0.0;
  std::string name() const { return run_name(index, controller, plant); }
};

/// Statistics of a set of runs.
struct GroupAggregate {
  std::string controller, plant;  ///< Empty for the overall group.
  std::size_t runs = 0, successes = 0, jackknifes = 0, reached_end = 0;
  double success_rate = 0.0;  ///< successes / runs (0 for no runs).
  std::map<std::string, std::size_t> end_reasons;
  Quantiles lateral_rms_m, lateral_max_m, lateral_final_m, end_distance_m, heading_rms_rad, heading_final_rad;
  /// Failures, worst first (jackknifes, then runs that did not reach the
  /// end, each by lateral max; then runs that stopped too far from the end,
  /// by end distance; ties in row order) up to max_failures, then, while
  /// fewer than min_listed are listed, the successful runs with the largest
  /// lateral max.
  std::vector<WorstCase> worst;
};

struct SweepAggregate {
  GroupAggregate overall;             ///< Its `worst` is the union of the groups', in group order.
  std::vector<GroupAggregate> groups; ///< Per (controller, plant), in the rows' order of appearance.
};

struct AggregateOptions {
  std::size_t max_failures = 20;  ///< Per group.
  std::size_t min_listed = 5;     ///< Per group.
};

/// The aggregate of rows ordered as run_sweep returns them. A function of
/// the rows' values and order only, so rows read back from runs.csv (exact
/// round trip) give the same aggregate as the rows in memory.
SweepAggregate aggregate(const std::vector<SweepRow>& rows, const AggregateOptions& options = {});

}  // namespace hitchpilot
