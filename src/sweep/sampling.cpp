// Deterministic sampling of a sweep (docs/sweep.md, "Sampling").

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "hitchpilot/sweep/sweep.hpp"
#include "hitchpilot/control/tracking_controller.hpp"

namespace hitchpilot {

namespace {

constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ULL;

// One stream per drawn quantity. The numbers are part of the sweep's
// definition: changing one changes every sample of every sweep.
enum Stream : std::uint64_t {
  kScenarioChoice = 1,
  kTractorWheelbase,
  kTrailerWheelbase,
  kHitchOffset,
  kMaxSteer,
  kMaxSteerRate,
  kLateralOffset,
  kHeadingOffset,
  kArticulation,
  kSpeed,
  kPositionNoise,
  kHeadingNoise,
  kArticulationNoise,
  kDelay,
  kActuationDelay,
  kNoiseSeed,
  kDisturbanceKind,
  kPush,
  kKick,
  kDisturbanceTime,
  kPath,
};

// Largest seed a scenario file accepts (measurement.seed in [0, 2^53]).
constexpr std::uint64_t kMaxScenarioSeed = (1ULL << 53) - 1;

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string check_range(const std::optional<Range>& r, const std::string& field, double lo, double hi,
                        bool lo_open) {
  if (!r) return {};
  if (!std::isfinite(r->min) || !std::isfinite(r->max)) return field + ": must be finite";
  if (r->min > r->max) return field + ": min must not exceed max";
  if (lo_open ? !(r->min > lo) : !(r->min >= lo)) return field + ": must be " + (lo_open ? "> " : ">= ") + fmt(lo);
  if (!(r->max <= hi)) return field + ": must be <= " + fmt(hi);
  return {};
}

}  // namespace

std::uint64_t splitmix64(std::uint64_t x) {
  x += kGolden;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

std::uint64_t SampleRng::next_u64() {
  // splitmix64 adds the golden ratio itself: the state walks by it.
  const std::uint64_t out = splitmix64(state_);
  state_ += kGolden;
  return out;
}

double SampleRng::uniform01() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }

double SampleRng::uniform(const Range& r) {
  const double u = uniform01();
  if (r.min == r.max) return r.min;
  return r.min + (r.max - r.min) * u;
}

int SampleRng::uniform_int(int lo, int hi) {
  const std::uint64_t span = static_cast<std::uint64_t>(static_cast<std::int64_t>(hi) - lo) + 1;
  // Rejection below the largest multiple of span keeps every value equally likely.
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() - std::numeric_limits<std::uint64_t>::max() % span;
  std::uint64_t x;
  do x = next_u64();
  while (x >= limit);
  return static_cast<int>(lo + static_cast<std::int64_t>(x % span));
}

double SampleRng::sign() { return (next_u64() >> 63) ? 1.0 : -1.0; }

SampleRng sample_rng(std::uint64_t seed, std::size_t index, std::uint64_t stream) {
  // Nested mixing, not a sum, so (seed, index, stream) triples never collide
  // by arithmetic coincidence (seed + 1 with index 0 vs seed with index 1).
  return SampleRng(splitmix64(splitmix64(splitmix64(seed) ^ static_cast<std::uint64_t>(index)) ^ stream));
}

std::string SweepSpec::validate() const {
  if (runs == 0) return "runs: must be at least 1";
  if (controllers.empty()) return "controllers: needs at least one controller";
  if (plants.empty()) return "plants: needs at least one plant";
  const auto cn = controller_names(), pn = plant_names();
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    if (std::find(cn.begin(), cn.end(), controllers[i]) == cn.end())
      return "controllers[" + std::to_string(i) + "]: unknown controller \"" + controllers[i] + "\"";
    if (std::find(controllers.begin(), controllers.begin() + static_cast<long>(i), controllers[i]) !=
        controllers.begin() + static_cast<long>(i))
      return "controllers[" + std::to_string(i) + "]: \"" + controllers[i] + "\" is listed twice";
  }
  for (std::size_t i = 0; i < plants.size(); ++i) {
    if (std::find(pn.begin(), pn.end(), plants[i]) == pn.end())
      return "plants[" + std::to_string(i) + "]: unknown plant \"" + plants[i] + "\"";
    if (std::find(plants.begin(), plants.begin() + static_cast<long>(i), plants[i]) !=
        plants.begin() + static_cast<long>(i))
      return "plants[" + std::to_string(i) + "]: \"" + plants[i] + "\" is listed twice";
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (const std::string& e :
       {check_range(tractor_wheelbase_m, "vehicle.tractor_wheelbase", 0.0, inf, true),
        check_range(trailer_wheelbase_m, "vehicle.trailer_wheelbase", 0.0, inf, true),
        check_range(hitch_offset_m, "vehicle.hitch_offset", -inf, inf, false),
        check_range(max_steer_rad, "vehicle.max_steer", 0.0, 0.5 * kPi - 1e-9, true),
        check_range(max_steer_rate_radps, "vehicle.max_steer_rate", 0.0, inf, true),
        check_range(lateral_offset_m, "start.lateral_offset", -1000.0, 1000.0, false),
        check_range(heading_offset_rad, "start.heading_offset", -kPi, kPi, false),
        check_range(articulation_rad, "start.articulation", -kPi, kPi, false),
        check_range(speed_mps, "speed", 0.0, inf, true),
        check_range(position_noise_m, "measurement.position_noise", 0.0, 10.0, false),
        check_range(heading_noise_rad, "measurement.heading_noise", 0.0, 1.0, false),
        check_range(articulation_noise_rad, "measurement.articulation_noise", 0.0, 1.0, false),
        check_range(delay_s, "measurement.delay", 0.0, 10.0, false),
        check_range(actuation_delay_s, "measurement.actuation_delay", 0.0, 10.0, false),
        check_range(push_m, "disturbance.push", 0.0, inf, false),
        check_range(kick_rad, "disturbance.kick", 0.0, kPi, false),
        check_range(disturbance_time_fraction, "disturbance.time_fraction", 0.0, inf, false)})
    if (!e.empty()) return e;
  // The hitch must stay inside the trailer for every draw (|M| < L2),
  // sampled or the base's own.
  {
    auto largest = [&](const Scenario& s) {
      return hitch_offset_m ? std::max(std::abs(hitch_offset_m->min), std::abs(hitch_offset_m->max))
                            : std::abs(s.vehicle.hitch_offset_m);
    };
    auto shortest = [&](const Scenario& s) {
      return trailer_wheelbase_m ? trailer_wheelbase_m->min : s.vehicle.trailer_wheelbase_m;
    };
    bool inside = true;
    if (scenarios.empty()) inside = largest(random_base) < shortest(random_base);
    for (const Scenario& s : scenarios) inside = inside && largest(s) < shortest(s);
    if (!inside)
      return hitch_offset_m ? "vehicle.hitch_offset: |hitch_offset| must stay below the shortest trailer_wheelbase"
                            : "vehicle.trailer_wheelbase: must stay above the base's |hitch_offset|";
  }
  // A base filled in code is not checked by the scenario reader.
  for (std::size_t i = 0; i < scenarios.size(); ++i)
    if (scenarios[i].path.empty() || scenarios[i].start.segment >= scenarios[i].path.size())
      return "scenarios[" + std::to_string(i) + "].start.segment: past the path's last segment";
  if (scenarios.empty()) {
    const RandomPathSpec& r = random_paths;
    if (r.min_segments < 1 || r.max_segments < r.min_segments || r.max_segments > 10)
      return "paths.segments: must be [min, max] with 1 <= min <= max <= 10";
    if (const std::string e = check_range(r.segment_length_m, "paths.segment_length", 0.0, inf, true); !e.empty())
      return e;
    if (!(r.min_trailer_lengths >= 0.0 && r.min_trailer_lengths <= 100.0))
      return "paths.min_trailer_lengths: must be in [0, 100]";
    // Segments are at least min_trailer_lengths trailer wheelbases long: the
    // longest must still be a scenario's (at most 10 of 1000 m stay within
    // the format's 10 km).
    const double longest_l2 = trailer_wheelbase_m ? trailer_wheelbase_m->max : random_base.vehicle.trailer_wheelbase_m;
    const double longest_segment = std::max(r.segment_length_m.max, r.min_trailer_lengths * longest_l2);
    if (longest_segment > 1000.0)
      return "paths.min_trailer_lengths: segments of min_trailer_lengths x the longest trailer_wheelbase (" +
             fmt(r.min_trailer_lengths * longest_l2) + " m) must be at most 1000 m";
    if (!(r.cusp_probability >= 0.0 && r.cusp_probability <= 1.0)) return "paths.cusp_probability: must be in [0, 1]";
    if (!(r.backward_probability >= 0.0 && r.backward_probability <= 1.0))
      return "paths.backward_probability: must be in [0, 1]";
    if (!(r.forward_articulation_fraction > 0.0 && r.forward_articulation_fraction <= 1.0))
      return "paths.forward_articulation_fraction: must be in (0, 1]";
    if (!(r.backward_articulation_fraction > 0.0 && r.backward_articulation_fraction <= 1.0))
      return "paths.backward_articulation_fraction: must be in (0, 1]";
  }
  if (!(std::isfinite(duration_factor) && duration_factor >= 1.0)) return "duration.factor: must be >= 1";
  if (!(std::isfinite(duration_per_stop_s) && duration_per_stop_s >= 0.0)) return "duration.per_stop: must be >= 0";
  return {};
}

std::string run_name(std::size_t index, const std::string& controller, const std::string& plant) {
  return std::to_string(index) + "-" + controller + "-" + plant;
}

SweepSample make_sample(const SweepSpec& spec, std::size_t index) {
  auto rng = [&](Stream s) { return sample_rng(spec.seed, index, s); };
  auto draw = [&](const std::optional<Range>& r, Stream s, double otherwise) {
    return r ? rng(s).uniform(*r) : otherwise;
  };

  SweepSample out;
  out.index = index;
  const bool random_paths = spec.scenarios.empty();
  std::size_t base_index = 0;
  if (!random_paths) {
    const std::size_t n = spec.scenarios.size();
    base_index = spec.choice == SweepSpec::Choice::kRoundRobin
                     ? index % n
                     : static_cast<std::size_t>(rng(kScenarioChoice).uniform_int(0, static_cast<int>(n) - 1));
  }
  const Scenario& base = random_paths ? spec.random_base : spec.scenarios[base_index];
  Scenario sc = base;
  out.source = random_paths ? "random" : base.name;
  out.base_index = base_index;
  sc.name = spec.name + "-" + std::to_string(index);

  VehicleGeometry& g = sc.vehicle;
  g.tractor_wheelbase_m = draw(spec.tractor_wheelbase_m, kTractorWheelbase, g.tractor_wheelbase_m);
  g.trailer_wheelbase_m = draw(spec.trailer_wheelbase_m, kTrailerWheelbase, g.trailer_wheelbase_m);
  g.hitch_offset_m = draw(spec.hitch_offset_m, kHitchOffset, g.hitch_offset_m);
  g.max_steer_rad = draw(spec.max_steer_rad, kMaxSteer, g.max_steer_rad);
  g.max_steer_rate_radps = draw(spec.max_steer_rate_radps, kMaxSteerRate, g.max_steer_rate_radps);

  if (random_paths) {
    SampleRng path_rng = rng(kPath);
    RandomPath drawn = random_feasible_path(g, spec.random_paths, path_rng);
    sc.path = std::move(drawn.segments);
    out.path_attempts = drawn.attempts;
  }
  // An offset start is placed on the first segment's first point (below),
  // so on segment 0 even where the base starts later on its path
  // (start.segment). Otherwise the base's start is kept, segment included.
  const bool moved_start = spec.lateral_offset_m || spec.heading_offset_rad || random_paths;
  if (moved_start) sc.start.segment = 0;
  const std::size_t first = sc.start.segment;
  // What the run drives: from the start's segment on. The time limit and the
  // disturbance's time scale with it.
  const Path path(sc.path);
  out.segments = static_cast<int>(sc.path.size() - first);
  for (std::size_t j = first + 1; j < sc.path.size(); ++j)
    if (sc.path[j].direction != sc.path[j - 1].direction) ++out.cusps;
  out.path_length_m = path.total_length_m(first);

  // Speed, and what the scenario reader derives from it: the controller's
  // cruise speed and a creep speed no faster than the cruise.
  sc.speed_mps = draw(spec.speed_mps, kSpeed, base.speed_mps);
  SpeedLimits& limits = sc.predictive.tracking.speed;
  limits.cruise_mps = sc.speed_mps;
  const double default_creep = SpeedLimits{}.creep_mps;
  if (limits.creep_mps == base.speed_mps && base.speed_mps < default_creep)
    limits.creep_mps = default_creep;  // lowered by the reader for the base's own speed, not given
  limits.creep_mps = std::min(limits.creep_mps, sc.speed_mps);

  // Start: on the path's first point, moved by the offsets. The articulation
  // is drawn about the steady state where the start's segment begins.
  const Knot& k0 = sc.path[first].knots.front();
  const double body_curvature0 = sign_of(sc.path[first].direction) * k0.curvature_per_m;
  if (moved_start) {
    out.lateral_offset_m = draw(spec.lateral_offset_m, kLateralOffset, 0.0);
    out.heading_offset_rad = draw(spec.heading_offset_rad, kHeadingOffset, 0.0);
    const Vec2 left{-std::sin(k0.heading_rad), std::cos(k0.heading_rad)};
    const Vec2 point = Vec2{k0.x_m, k0.y_m} + out.lateral_offset_m * left;
    const double heading = k0.heading_rad + out.heading_offset_rad;
    // The knots give the control point; the start names the trailer axle.
    const Vec2 axle = point - sc.predictive.tracking.control_offset_m * unit(heading);
    sc.start.reference = StartSpec::Reference::kTrailer;
    sc.start.pose = {axle.x, axle.y, heading};
  }
  const double steady = steady_state_articulation(g, body_curvature0);
  if (spec.articulation_rad)
    sc.start.articulation_rad = steady + rng(kArticulation).uniform(*spec.articulation_rad);
  else if (random_paths)
    sc.start.articulation_rad = steady;
  sc.start.articulation_rad = std::clamp(sc.start.articulation_rad, -kPi, kPi);
  sc.start.steer_rad = std::clamp(sc.start.steer_rad, -g.max_steer_rad, g.max_steer_rad);

  MeasurementSettings& m = sc.measurement;
  m.position_noise_m = draw(spec.position_noise_m, kPositionNoise, m.position_noise_m);
  m.heading_noise_rad = draw(spec.heading_noise_rad, kHeadingNoise, m.heading_noise_rad);
  m.articulation_noise_rad = draw(spec.articulation_noise_rad, kArticulationNoise, m.articulation_noise_rad);
  m.delay_s = draw(spec.delay_s, kDelay, m.delay_s);
  m.actuation_delay_s = draw(spec.actuation_delay_s, kActuationDelay, m.actuation_delay_s);
  if (spec.position_noise_m || spec.heading_noise_rad || spec.articulation_noise_rad)
    m.seed = rng(kNoiseSeed).next_u64() & kMaxScenarioSeed;

  const double nominal_s = out.path_length_m / sc.speed_mps;
  if (spec.push_m || spec.kick_rad) {
    bool push = spec.push_m.has_value(), kick = spec.kick_rad.has_value();
    if (push && kick && spec.disturbance_kind == SweepSpec::DisturbanceKind::kEither) {
      const bool pick_push = rng(kDisturbanceKind).uniform01() < 0.5;
      push = pick_push;
      kick = !pick_push;
    }
    Disturbance d;
    d.t_s = rng(kDisturbanceTime).uniform(spec.disturbance_time_fraction) * nominal_s;
    if (push) {
      SampleRng r = rng(kPush);
      const double magnitude = r.uniform(*spec.push_m);
      d.lateral_push_m = r.sign() * magnitude;
    }
    if (kick) {
      SampleRng r = rng(kKick);
      const double magnitude = r.uniform(*spec.kick_rad);
      d.heading_kick_rad = r.sign() * magnitude;
    }
    if (d.lateral_push_m != 0.0 || d.heading_kick_rad != 0.0) {
      sc.disturbances.push_back(d);
      out.disturbance_t_s = d.t_s;
      out.push_m = d.lateral_push_m;
      out.kick_rad = d.heading_kick_rad;
    }
  }

  double duration = spec.duration_factor * nominal_s + spec.duration_per_stop_s * out.segments;
  // Time for the controller's own end retries, at the same allowance: each
  // drives the pull-away leg out and back and stops twice.
  const TrackingParams& tracking = sc.predictive.tracking;
  const double pull_away_m = retry_pull_away_m(g, tracking, path.segment(path.segment_count() - 1).length_m());
  duration += tracking.end_retries.value_or(kDefaultEndRetries) *
              (spec.duration_factor * 2.0 * pull_away_m / sc.speed_mps + 2.0 * spec.duration_per_stop_s);
  if (!random_paths) duration = std::max(duration, base.duration_s * base.speed_mps / sc.speed_mps);
  // Whole seconds: a limit that reads as what it is in the replay file. At
  // most the scenario format's, which the replay file must pass.
  sc.duration_s = std::min(std::ceil(duration), kMaxScenarioDurationS);
  out.scenario = std::move(sc);
  return out;
}

}  // namespace hitchpilot
