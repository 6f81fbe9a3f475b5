#include "hitchpilot/control/tracking_controller.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "hitchpilot/vehicle/steering_actuator.hpp"

namespace hitchpilot {

const char* to_string(DrivingMode m) {
  switch (m) {
    case DrivingMode::kForward: return "forward";
    case DrivingMode::kBackward: return "backward";
    case DrivingMode::kCorrection: return "correction";
    case DrivingMode::kStopped: return "stopped";
  }
  return "stopped";
}

const char* to_string(ControlStatus s) {
  switch (s) {
    case ControlStatus::kOk: return "ok";
    case ControlStatus::kFinished: return "finished";
    case ControlStatus::kInvalidMeasurement: return "invalid-measurement";
    case ControlStatus::kLostPath: return "lost-path";
    case ControlStatus::kArticulationUnsafe: return "articulation-unsafe";
    case ControlStatus::kNumericalFailure: return "numerical-failure";
    case ControlStatus::kNotReset: return "not-reset";
  }
  return "invalid-measurement";
}

std::string TrackingParams::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(speed.cruise_mps)) return "speed: must be a finite number > 0";
  // Half the speed beyond which step() takes a measurement for a sensor
  // fault: a cruise near it tripped that check on the vehicle's own speed.
  if (speed.cruise_mps > kMaxCruiseSpeedMps) {
    char text[160];
    std::snprintf(text, sizeof text, "speed: must be at most %g m/s (a measured %g m/s is taken for a sensor fault), got %.9g",
                  kMaxCruiseSpeedMps, kMaxPlausibleSpeedMps, speed.cruise_mps);
    return text;
  }
  if (!positive(speed.max_accel_mps2)) return "max_accel: must be a finite number > 0";
  if (!positive(speed.max_decel_mps2)) return "max_decel: must be a finite number > 0";
  if (!positive(speed.creep_mps)) return "creep_speed: must be a finite number > 0";
  if (!positive(speed.stop_tolerance_m)) return "stop_tolerance: must be a finite number > 0";
  if (!std::isfinite(control_offset_m)) return "control_point: must be a finite number";
  if (!positive(lost_path_m)) return "lost_path: must be a finite number > 0";
  if (!positive(stopped_speed_mps)) return "stopped_speed: must be a finite number > 0";
  if (!(correction_speed_fraction > 0.0 && correction_speed_fraction <= 1.0))
    return "correction_speed_fraction: must be in (0, 1]";
  // Both tolerances must exceed stop_tolerance: blame the one of the pair
  // that was moved from its default (a larger stop_tolerance alone is the
  // stop_tolerance's fault, not the untouched overshoot_tolerance's).
  const TrackingParams defaults;
  const bool stop_moved = speed.stop_tolerance_m != defaults.speed.stop_tolerance_m;
  auto above_stop = [&](double tolerance_m, double default_m, const char* field) -> std::string {
    if (tolerance_m > speed.stop_tolerance_m && tolerance_m <= 1.0) return {};
    char text[200];
    if (tolerance_m <= 1.0 && stop_moved && tolerance_m == default_m)
      std::snprintf(text, sizeof text, "stop_tolerance: must be below %s (%.9g m), got %.9g m", field, tolerance_m,
                    speed.stop_tolerance_m);
    else
      std::snprintf(text, sizeof text, "%s: must be above stop_tolerance (%.9g m) and at most 1 m, got %.9g m", field,
                    speed.stop_tolerance_m, tolerance_m);
    return text;
  };
  if (std::string e = above_stop(overshoot_tolerance_m, defaults.overshoot_tolerance_m, "overshoot_tolerance");
      !e.empty())
    return e;
  if (!(end_settle_s >= 0.0 && end_settle_s <= 10.0)) return "end_settle: must be in [0, 10] s";
  if (end_retries && !(*end_retries >= 0 && *end_retries <= 10)) return "end_retries: must be an integer in [0, 10]";
  if (std::string e = above_stop(end_tolerance_m, defaults.end_tolerance_m, "end_tolerance"); !e.empty()) return e;
  if (!(measurement_filter_gain > 0.0 && measurement_filter_gain <= 1.0))
    return "measurement_filter_gain: must be in (0, 1]";
  if (retry_distance_m && !(*retry_distance_m > 0.0 && *retry_distance_m <= 1000.0))
    return "retry_distance: must be in (0, 1000] m";
  if (!(latency_compensation_s >= 0.0 && latency_compensation_s <= 1.0))
    return "latency_compensation: must be in [0, 1] s";
  return {};
}

double retry_pull_away_m(const VehicleGeometry& g, const TrackingParams& p, double final_segment_length_m) {
  const double vehicle_m = 2.0 * (g.tractor_wheelbase_m + g.trailer_wheelbase_m);
  return std::min(p.retry_distance_m.value_or(vehicle_m), final_segment_length_m);
}

namespace {

constexpr std::size_t kNoSegment = static_cast<std::size_t>(-1);

// An articulation computed as the difference of two headings in [0, 2 pi)
// comes in (-2 pi, 2 pi): 2 pi - 0.05 is -0.05, the same angle, not a folded
// rig. Anything beyond that (7 rad, 1e6, infinite) is no such difference but
// a broken sensor, and stays as it is for the checks to refuse.
double same_branch(double articulation_rad) {
  return std::abs(articulation_rad) < 2.0 * kPi ? wrap_angle(articulation_rad) : articulation_rad;
}
// The end is judged at this many standard errors of the settle window's
// mean (for Gaussian noise on one axis, a 0.13 % chance of accepting a stop
// just outside; about that for the distance).
constexpr double kEndConfidence = 3.0;
// How long, in settle times, the window may grow while undecided.
constexpr double kMaxSettleWindows = 4.0;
// Once the settle window has started, only a speed above this (or above the
// stop threshold, if that is higher) ends it: a wheel-speed signal that
// dithers around zero (MuJoCo's contact creep: +-1.2 mm/s on a stopped
// semi-trailer) would otherwise restart the window every few samples and the
// end would never be judged. An absolute band, since the dither is the
// sensor's and not the threshold's; over the longest window (4 x end_settle)
// it lets a stop drift at most a few centimetres, which the window's mean
// and spread then see.
constexpr double kSettleExitSpeedMps = 0.01;
// The creep back past the end steers as the stop left it, without feedback.
// It starts only where the kinematic model, creeping that far with that
// steering, turns the articulation by at most kCreepBackArticulationRad, and
// from at most half the trailer's length past the end (a state the model
// would hold, an articulation of exactly 0, still drifts on a real rig).
// Farther (a hand-over beyond the end, a wheel left at a lock), the end is
// approached again, or judged missed.
constexpr double kCreepBackArticulationRad = 0.15;
constexpr double kCreepBackPerTrailerLength = 0.5;
constexpr double kCreepBackStepM = 0.01;
// The shortest control period whose commands across_latency() keeps in full:
// the scenario reader's shortest control_period.
constexpr double kMinLatencyPeriodS = 1e-4;
// Longest step of the prediction across the latency: at 2 m/s and a 5 m
// radius, RK4 over 20 ms is exact to well under a millimetre.
constexpr double kMaxLatencyStepS = 0.02;

// The given path, and when retries are enabled its final segment driven back
// (pull-away) and forth (new approach): exact copies of the same curve.
Path tracked_path_of(const Path& path, bool retries) {
  std::vector<SegmentSpec> specs;
  specs.reserve(path.segment_count() + 2);
  for (std::size_t i = 0; i < path.segment_count(); ++i) specs.push_back(path.segment(i).spec());
  if (retries) {
    const SegmentSpec final_spec = specs.back();
    specs.push_back(reversed(final_spec));
    specs.push_back(final_spec);
  }
  return Path(specs);
}

}  // namespace

TrackingController::TrackingController(const VehicleGeometry& g, const Path& path,
                                       const TrackingParams& params)
    : g_(g),
      params_(params),
      path_([&] {
        if (const std::string why = params.validate(); !why.empty()) throw std::invalid_argument(why);
        if (const std::string why = g.validate(); !why.empty()) throw std::invalid_argument(why);
        // Negated so that a NaN length is refused too, should one ever arise.
        if (!(path.total_length_m() <= kMaxControllerPathLengthM)) {
          char text[160];
          std::snprintf(text, sizeof text, "path: %.9g m long in all, longer than the %g m a controller takes",
                        path.total_length_m(), kMaxControllerPathLengthM);
          throw std::invalid_argument(text);
        }
        return tracked_path_of(path, params.end_retries.value_or(0) > 0);
      }()),
      progress_(path_),
      filter_(g, params.measurement_filter_gain),
      final_index_(path.segment_count() - 1),
      max_articulation_rad_(g.max_articulation()),
      pull_away_index_(params.end_retries.value_or(0) > 0 ? final_index_ + 1 : kNoSegment),
      approach_index_(params.end_retries.value_or(0) > 0 ? final_index_ + 2 : kNoSegment) {
  pull_away_m_ = retry_pull_away_m(g, params, path.segment(final_index_).length_m());
  max_creep_back_m_ = std::max(2.0 * params.overshoot_tolerance_m,
                               kCreepBackPerTrailerLength * (g.trailer_wheelbase_m + std::abs(g.hitch_offset_m)));
  // The latency's commands plus the one active when it starts.
  if (params.latency_compensation_s > 0.0)
    sent_.resize(static_cast<std::size_t>(std::ceil(params.latency_compensation_s / kMinLatencyPeriodS)) + 2);
}

void Controller::reset(const Measurement& m, std::size_t segment) {
  if (segment != 0)
    throw std::invalid_argument("segment: " + std::string(name()) + " starts only on the path's first segment (0), not " +
                                std::to_string(segment));
  reset(m);
}

void TrackingController::reset(const Measurement& measured, std::size_t segment) {
  // The retry legs after the final segment are the controller's, not the caller's.
  if (segment > final_index_)
    throw std::out_of_range("segment: " + std::to_string(segment) + " is past the path's last segment (" +
                            std::to_string(final_index_) + ")");
  // The pose places the run on the path: projected from a NaN, the progress
  // would search from the path's start for good (a later finite pose 20 m
  // on would stay lost). A missing speed, steering or time has a safe
  // default below; a missing pose has none.
  const VehicleState& s = measured.state;
  if (!std::isfinite(s.x_m) || !std::isfinite(s.y_m) || !std::isfinite(s.heading_rad) ||
      !std::isfinite(s.articulation_rad))
    throw std::invalid_argument(
        "measurement.state: x_m, y_m, heading_rad and articulation_rad must be finite to reset on (reset once the "
        "vehicle is localised)");
  // Until the whole reset has run: a throw from below (a plan's allocation
  // in on_reset, say) leaves step() stopping with kNotReset, not driving on a
  // state half the old run's and half the new one's.
  was_reset_ = false;
  // On the articulation's own branch, as step() takes it.
  Measurement m = measured;
  m.state.articulation_rad = same_branch(m.state.articulation_rad);
  const Pose2 cp = control_point(m.state);
  progress_.reset(cp.position(), cp.heading_rad, segment);
  filter_.clear();
  finished_ = false;
  reapproaching_ = false;
  crept_back_ = false;
  creep_backs_ = 0;
  settling_ = false;
  retries_ = 0;
  last_gear_ = sign_of(progress_.segment().direction());
  last_steer_rad_ = std::isfinite(m.steer_rad) ? clamp_abs(m.steer_rad, g_.max_steer_rad) : 0.0;
  last_time_s_ = std::isfinite(m.time_s) ? m.time_s : 0.0;
  stepped_ = false;
  // Engaged on a moving vehicle (a hand-over from a driver), the speed ramp
  // starts from the speed it has, not from a stop it would brake toward; a
  // standing one (within the band a dithering wheel-speed signal stays in)
  // starts from 0.
  const double moving_mps = std::max(kSettleExitSpeedMps, params_.stopped_speed_mps);
  last_speed_command_mps_ = std::isfinite(m.speed_mps) && std::abs(m.speed_mps) > moving_mps &&
                                    std::abs(m.speed_mps) <= kMaxPlausibleSpeedMps
                                ? m.speed_mps
                                : 0.0;
  // Before the first command: the steering and the speed it starts with.
  sent_first_ = sent_count_ = 0;
  if (!sent_.empty()) {
    sent_[0] = {std::numeric_limits<double>::lowest(), last_steer_rad_, std::isfinite(m.speed_mps) ? m.speed_mps : 0.0};
    sent_count_ = 1;
  }
  on_reset(m, progress_);
  was_reset_ = true;
}

void TrackingController::rewind(double time_s) noexcept {
  // Time went back (a replayed log, a clock reset): what was sent before the
  // new time is not known any more (the ring keeps one latency's worth), so
  // the history starts again as at reset, with the last command sent
  // standing in for the whole span.
  if (sent_count_ == 0 || !(sent(sent_count_ - 1).time_s > time_s)) return;
  const Sent last = sent(sent_count_ - 1);
  sent_first_ = 0;
  sent_[0] = {std::numeric_limits<double>::lowest(), last.steer_rad, last.speed_mps};
  sent_count_ = 1;
}

void TrackingController::remember(double time_s, const Command& c) noexcept {
  // What no later span needs: all but the last command sent at or before
  // the latency's start.
  const double span_start_s = time_s - params_.latency_compensation_s;
  while (sent_count_ >= 2 && sent(1).time_s <= span_start_s) {
    sent_first_ = (sent_first_ + 1) % sent_.size();
    --sent_count_;
  }
  if (sent_count_ == sent_.size()) {
    sent_first_ = (sent_first_ + 1) % sent_.size();
    --sent_count_;
  }
  sent_[(sent_first_ + sent_count_) % sent_.size()] = {time_s, c.steer_rad, c.speed_mps};
  ++sent_count_;
}

Measurement TrackingController::across_latency(const Measurement& m) const noexcept {
  if (sent_count_ == 0) return m;
  const double start_s = m.time_s - params_.latency_compensation_s;
  std::size_t k = 0;
  while (k + 1 < sent_count_ && sent(k + 1).time_s <= start_s) ++k;
  // The plant's speed follows the commands, which change no faster than
  // this; from the measured speed it is reached at the same rate.
  const double speed_rate = std::max(params_.speed.max_accel_mps2, params_.speed.max_decel_mps2);
  Measurement out = m;
  VehicleState& s = out.state;
  double steer = m.steer_rad, speed = m.speed_mps, time_s = start_s;
  // When the ring has dropped commands still within the span (periods below
  // kMinLatencyPeriodS), the oldest kept stands in for them.
  for (; k < sent_count_; ++k) {
    const Sent& c = sent(k);
    const double until_s = k + 1 < sent_count_ ? std::min(sent(k + 1).time_s, m.time_s) : m.time_s;
    if (!(until_s > time_s)) continue;
    const int n = static_cast<int>(std::ceil((until_s - time_s) / kMaxLatencyStepS));
    const double h = (until_s - time_s) / n;
    for (int i = 0; i < n; ++i) {
      // The actuator's rate limit and the speed's ramp, held at their means
      // over the step, as the plants ramp them.
      const double steer_end = steer_toward(g_, steer, c.steer_rad, h);
      const double speed_end = speed + std::clamp(c.speed_mps - speed, -speed_rate * h, speed_rate * h);
      s = rk4_step(g_, s, 0.5 * (speed + speed_end), std::tan(0.5 * (steer + steer_end)) / g_.tractor_wheelbase_m, h);
      steer = steer_end, speed = speed_end;
    }
    time_s = until_s;
  }
  out.steer_rad = steer;
  return out;
}

Command TrackingController::safe_stop(ControlStatus why, const Measurement&) {
  last_speed_command_mps_ = 0.0;
  Command c;
  c.steer_rad = last_steer_rad_;
  c.speed_mps = 0.0;
  c.mode = DrivingMode::kStopped;
  c.status = why;
  label(c);
  return c;
}

Command TrackingController::step(const Measurement& raw) noexcept {
  // A non-finite time is refused by decide(); it has no place among the
  // commands' times either.
  const bool timed = !sent_.empty() && std::isfinite(raw.time_s);
  if (timed) rewind(raw.time_s);
  const Command c = decide(raw);
  if (timed) remember(raw.time_s, c);
  return c;
}

bool TrackingController::creep_back_keeps_articulation(const VehicleState& from, double distance_m) const noexcept {
  if (!(distance_m <= max_creep_back_m_)) return false;
  // Against the final segment's gear, at the steering held, in steps of a centimetre.
  const double gear = -sign_of(progress_.segment().direction());
  const double curvature = std::tan(clamp_abs(last_steer_rad_, g_.max_steer_rad)) / g_.tractor_wheelbase_m;
  const int steps = static_cast<int>(std::ceil(distance_m / kCreepBackStepM));
  const double step_m = distance_m / std::max(steps, 1);
  VehicleState x = from;
  for (int k = 0; k < steps; ++k) {
    x = euler_step(g_, x, body_trig(x), gear, curvature, step_m);
    // Turned by no more than the budget, and not out of the safe range.
    if (!(std::abs(x.articulation_rad - from.articulation_rad) <= kCreepBackArticulationRad &&
          std::abs(x.articulation_rad) < max_articulation_rad_))
      return false;
  }
  return true;
}

Command TrackingController::decide(const Measurement& measured) noexcept {
  // Before reset() there is no progress along the path to follow.
  if (!was_reset_) return safe_stop(ControlStatus::kNotReset, measured);
  Measurement raw = measured;
  raw.state.articulation_rad = same_branch(raw.state.articulation_rad);
  {
    const VehicleState& s = raw.state;
    if (!all_finite(raw.time_s, s.x_m, s.y_m, s.heading_rad, s.articulation_rad, raw.speed_mps, raw.steer_rad))
      return safe_stop(ControlStatus::kInvalidMeasurement, raw);
    // Finite but impossible: no tractor-trailer moves at 100 m/s or steers its
    // wheels across; a sensor that says so is broken, and driving on it is not safe.
    if (std::abs(raw.speed_mps) > kMaxPlausibleSpeedMps || std::abs(raw.steer_rad) >= 0.5 * kPi)
      return safe_stop(ControlStatus::kInvalidMeasurement, raw);
  }
  if (finished_) return safe_stop(ControlStatus::kFinished, raw);
  // On the measurement itself, not the estimate: a sensor that reports the
  // rig folding must stop it at once, not after the filter believes it.
  if (std::abs(raw.state.articulation_rad) > max_articulation_rad_)
    return safe_stop(ControlStatus::kArticulationUnsafe, raw);
  // The filter estimates the state when it was measured; the decision is
  // for when the command acts.
  const Measurement m = across_latency(filter_.update(raw));
  const VehicleState& s = m.state;

  const Pose2 cp = control_point(s);
  const Projection& p = progress_.update(cp.position(), cp.heading_rad);
  if (!all_finite(p.s_m, p.lateral_error_m, p.heading_error_rad, p.curvature_per_m))
    return safe_stop(ControlStatus::kNumericalFailure, m);
  // Lost: too far across the path, or too far before its start or past its
  // end along the straight extensions.
  if (lost(p)) return safe_stop(ControlStatus::kLostPath, m);

  const bool standing = std::abs(m.speed_mps) <
                        (settling_ ? std::max(kSettleExitSpeedMps, params_.stopped_speed_mps) : params_.stopped_speed_mps);
  const double remaining = progress_.remaining_m();
  if (standing && reapproaching_ && remaining >= 0.0) reapproaching_ = false, crept_back_ = creep_backs_ > 1;
  if (!standing) settling_ = false;
  if (!standing && !reapproaching_) crept_back_ = false;
  // A creep back stops late too, by creep speed x delay, and so short of the
  // end, from where the vehicle drives on to it. With a long delay that
  // drive overshoots past the tolerance again (5 cm from 3 cm short with
  // 0.5 s: the stop profile reaches 12 cm/s), and the two hunt. From the
  // second creep back of an approach on, its stop is judged where it stands,
  // within overshoot_tolerance, as a stop past the end is. (Judged from the
  // first, stops 2 to 3 cm short finished less precisely, or on a retry,
  // where driving on reached the end: a third of the sweeps' runs changed.)
  const double stop_band_m = crept_back_ ? params_.overshoot_tolerance_m : params_.speed.stop_tolerance_m;
  if (standing && !reapproaching_ && (settling_ || remaining <= stop_band_m)) {
    if (on_final_leg()) {
      // A clock that went back (a time step-back, a replayed log) restarts
      // the window: its elapsed time would otherwise stay negative.
      if (!settling_ || m.time_s < settle_start_s_) {
        settling_ = true;
        settle_start_s_ = m.time_s;
        settle_sum_m_ = 0.0;
        settle_lateral_sum_m_ = settle_sq_sum_m2_ = settle_lateral_sq_sum_m2_ = 0.0;
        settle_count_ = 0;
      }
      // Judged on the raw measurements: the filter's samples are correlated,
      // so their spread would understate the sensor's noise.
      // A sample read twice is one sample: counted again, it would shrink
      // the window's spread below the sensor's.
      if (settle_count_ == 0 || !same_sample(raw, last_settle_sample_)) {
        const Pose2 raw_cp = control_point(raw.state);
        const Projection raw_p = progress_.segment().project_near(raw_cp.position(), raw_cp.heading_rad, p.cursor);
        const double raw_remaining = remaining + (p.s_m - raw_p.s_m);
        settle_sum_m_ += raw_remaining;
        settle_lateral_sum_m_ += raw_p.lateral_error_m;
        settle_sq_sum_m2_ += raw_remaining * raw_remaining;
        settle_lateral_sq_sum_m2_ += raw_p.lateral_error_m * raw_p.lateral_error_m;
        ++settle_count_;
        last_settle_sample_ = raw;
      }
      const double elapsed_s = m.time_s - settle_start_s_ + 1e-9;
      auto hold_still = [&] {
        Command hold = safe_stop(ControlStatus::kOk, m);
        hold.articulation_target_rad = s.articulation_rad;
        return hold;
      };
      if (elapsed_s < params_.end_settle_s) return hold_still();  // the window fills
      const double n = settle_count_;
      const double along = settle_sum_m_ / n;
      const double lateral = settle_lateral_sum_m_ / n;
      // A pull-away shorter than the overshoot tolerance would not move
      // the vehicle off its stop: nothing to retry on so short a segment.
      const bool can_retry = retries_ < params_.end_retries.value_or(0) && pull_away_m_ > params_.overshoot_tolerance_m;
      auto finish = [&](bool within, double miss_m) {
        finished_ = true;
        end_within_tolerance_ = within;
        end_miss_m_ = miss_m;
        return safe_stop(ControlStatus::kFinished, m);
      };
      // Pull away along the final segment in the other gear, then approach again.
      auto start_retry = [&] {
        ++retries_;
        creep_backs_ = 0;
        crept_back_ = false;
        progress_.start_segment(pull_away_index_, cp.position(), cp.heading_rad, 0.0);
        progress_.set_leg_end(pull_away_m_);
        last_gear_ = sign_of(progress_.segment().direction());
      };
      if (std::abs(along) <= params_.overshoot_tolerance_m) {
        // Standard error of a window's mean; 0 from a single sample.
        auto standard_error = [n](double mean, double sq_sum) {
          return n > 1.0 ? std::sqrt(std::max(sq_sum / n - mean * mean, 0.0) / (n - 1.0)) : 0.0;
        };
        const double miss_m = std::hypot(along, lateral);
        const double spread_m = std::hypot(standard_error(along, settle_sq_sum_m2_),
                                           standard_error(lateral, settle_lateral_sq_sum_m2_));
        // Decided at three standard errors; while the window cannot tell,
        // it grows (up to four settle times), which shrinks them.
        const bool within = miss_m + kEndConfidence * spread_m <= params_.end_tolerance_m;
        const bool outside = miss_m - kEndConfidence * spread_m > params_.end_tolerance_m;
        if (!within && !outside && elapsed_s < kMaxSettleWindows * params_.end_settle_s) return hold_still();
        settling_ = false;
        if (!can_retry || within) return finish(within, miss_m);
        start_retry();  // missed the end point sideways
      } else if (along > 0.0 || creep_back_keeps_articulation(s, -along)) {
        // Past the end by a late stop's distance: creep back; short of it: drive on below.
        settling_ = false;
        reapproaching_ = along < 0.0;
        // Driving on, the vehicle may still be measured standing for a
        // delay's time: the narrow band again, or the window it just closed
        // would open at once and cut the drive short.
        if (reapproaching_)
          ++creep_backs_;
        else
          crept_back_ = false;
      } else {
        // Too far past the end for a blind creep: a controlled approach
        // from behind it, or the end judged missed where the vehicle stands.
        settling_ = false;
        if (!can_retry) return finish(false, std::hypot(along, lateral));
        start_retry();
      }
    } else if (progress_.segment_index() == pull_away_index_) {
      // Pulled away: approach again from where the vehicle stands; the
      // reversed segment's arc length runs back from the end.
      const double from_end_m = progress_.projection().s_m;
      const double final_length_m = path_.segment(final_index_).length_m();
      progress_.start_segment(approach_index_, cp.position(), cp.heading_rad, final_length_m - from_end_m);
      last_gear_ = sign_of(progress_.segment().direction());
    } else {
      progress_.advance(cp.position(), cp.heading_rad);
      // Standing at the cusp, the next gear is the new segment's.
      last_gear_ = sign_of(progress_.segment().direction());
    }
  }

  // The speed command moves from the previous command by at most one control
  // period's worth of acceleration: the first call counts as one 20 ms
  // period, and a longer period or a pause (a safe stop, the end's settle
  // window) as at most 0.1 s, a 10 Hz loop's. Ramping from the command, not
  // the measurement, keeps an overspeed the plant did not ask for (a loaded
  // trailer pushing the tractor) out of the command: the speed loop below
  // brakes it instead of following it.
  // The same sample again (a 10 Hz localisation read by a 50 Hz loop): no
  // time has passed, so the command does not move. A time that went back,
  // or another sample at the same time, counts as one period, as the first
  // call does.
  const double dt = m.time_s > last_time_s_ ? std::min(m.time_s - last_time_s_, 0.1)
                                            : (stepped_ && same_sample(raw, last_stepped_) ? 0.0 : 0.02);
  last_time_s_ = m.time_s;
  last_stepped_ = raw;
  stepped_ = true;

  if (reapproaching_) {
    // A few centimetres against the segment's gear at creep speed, steering
    // held: too short a move for the articulation to change.
    const double gear = -sign_of(progress_.segment().direction());
    Command c;
    c.steer_rad = last_steer_rad_;
    c.articulation_target_rad = s.articulation_rad;
    label(c);
    c.speed_mps = ramp_speed(params_.speed, last_speed_command_mps_,
                             remaining < 0.0 ? gear * params_.speed.creep_mps : 0.0, dt);
    c.mode = gear > 0.0 ? DrivingMode::kForward : DrivingMode::kBackward;
    if (c.speed_mps == 0.0 && standing) c.mode = DrivingMode::kStopped;
    last_speed_command_mps_ = c.speed_mps;
    last_gear_ = gear;
    return c;
  }

  const double motion_sign = standing ? last_gear_ : (m.speed_mps > 0.0 ? 1.0 : -1.0);
  const SteeringDecision d = steer(m, progress_, motion_sign);
  if (!all_finite(d.steer_rad, d.articulation_target_rad, d.gear)) return safe_stop(ControlStatus::kNumericalFailure, m);

  Command c;
  c.steer_rad = clamp_abs(d.steer_rad, g_.max_steer_rad);
  c.articulation_target_rad = d.articulation_target_rad;
  label(c);
  c.mode = d.mode;
  double target = 0.0;  // brake to a stop before a gear change
  if (standing || motion_sign == d.gear) {
    if (standing) last_gear_ = d.gear;
    const double magnitude = d.mode == DrivingMode::kCorrection
                                 ? params_.correction_speed_fraction * params_.speed.cruise_mps
                                 : speed_to_stop(params_.speed, progress_.remaining_m());
    target = d.gear * magnitude;
  }
  c.speed_mps = ramp_speed(params_.speed, last_speed_command_mps_, target, dt);
  last_speed_command_mps_ = c.speed_mps;
  if (c.speed_mps == 0.0 && standing) c.mode = DrivingMode::kStopped;
  last_steer_rad_ = c.steer_rad;
  return c;
}

}  // namespace hitchpilot
