#include "hitchpilot/control/tracking_controller.hpp"

#include <algorithm>
#include <cmath>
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
  }
  return "invalid-measurement";
}

std::string TrackingParams::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(speed.cruise_mps)) return "speed: must be a finite number > 0";
  if (!positive(speed.max_accel_mps2)) return "max_accel: must be a finite number > 0";
  if (!positive(speed.max_decel_mps2)) return "max_decel: must be a finite number > 0";
  if (!positive(speed.creep_mps)) return "creep_speed: must be a finite number > 0";
  if (!positive(speed.stop_tolerance_m)) return "stop_tolerance: must be a finite number > 0";
  if (!std::isfinite(control_offset_m)) return "control_point: must be a finite number";
  if (!positive(lost_path_m)) return "lost_path: must be a finite number > 0";
  if (!positive(stopped_speed_mps)) return "stopped_speed: must be a finite number > 0";
  if (!(correction_speed_fraction > 0.0 && correction_speed_fraction <= 1.0))
    return "correction_speed_fraction: must be in (0, 1]";
  if (!(overshoot_tolerance_m > speed.stop_tolerance_m && overshoot_tolerance_m <= 1.0))
    return "overshoot_tolerance: must be above stop_tolerance and at most 1 m";
  if (!(end_settle_s >= 0.0 && end_settle_s <= 10.0)) return "end_settle: must be in [0, 10] s";
  return {};
}

TrackingController::TrackingController(const VehicleGeometry& g, const Path& path,
                                       const TrackingParams& params)
    : g_(g), params_(params), progress_(path) {
  if (const std::string why = params.validate(); !why.empty()) throw std::invalid_argument(why);
  if (const std::string why = g.validate(); !why.empty()) throw std::invalid_argument(why);
}

void TrackingController::reset(const Measurement& m) {
  const Pose2 cp = control_point(m.state);
  progress_.reset(cp.position(), cp.heading_rad);
  finished_ = false;
  reapproaching_ = false;
  settling_ = false;
  last_gear_ = sign_of(progress_.segment().direction());
  last_steer_rad_ = std::isfinite(m.steer_rad) ? clamp_abs(m.steer_rad, g_.max_steer_rad) : 0.0;
  last_time_s_ = std::isfinite(m.time_s) ? m.time_s : 0.0;
  last_speed_command_mps_ = 0.0;
  on_reset();
}

Command TrackingController::safe_stop(ControlStatus why, const Measurement&) {
  last_speed_command_mps_ = 0.0;
  Command c;
  c.steer_rad = last_steer_rad_;
  c.speed_mps = 0.0;
  c.mode = DrivingMode::kStopped;
  c.status = why;
  c.segment = progress_.segment_index();
  return c;
}

Command TrackingController::step(const Measurement& m) noexcept {
  const VehicleState& s = m.state;
  if (!all_finite(m.time_s, s.x_m, s.y_m, s.heading_rad, s.articulation_rad, m.speed_mps, m.steer_rad))
    return safe_stop(ControlStatus::kInvalidMeasurement, m);
  // Finite but impossible: no tractor-trailer moves at 100 m/s or steers its
  // wheels across; a sensor that says so is broken, and driving on it is not safe.
  if (std::abs(m.speed_mps) > kMaxPlausibleSpeedMps || std::abs(m.steer_rad) >= 0.5 * kPi)
    return safe_stop(ControlStatus::kInvalidMeasurement, m);
  if (finished_) return safe_stop(ControlStatus::kFinished, m);
  if (std::abs(s.articulation_rad) > g_.max_articulation())
    return safe_stop(ControlStatus::kArticulationUnsafe, m);

  const Pose2 cp = control_point(s);
  const Projection& p = progress_.update(cp.position(), cp.heading_rad);
  if (!all_finite(p.s_m, p.lateral_error_m, p.heading_error_rad, p.curvature_per_m))
    return safe_stop(ControlStatus::kNumericalFailure, m);
  // Lost: too far across the path, or too far before its start or past its
  // end along the straight extensions.
  if (std::abs(p.lateral_error_m) > params_.lost_path_m || std::abs(p.cursor.beyond_m) > params_.lost_path_m)
    return safe_stop(ControlStatus::kLostPath, m);

  const bool standing = std::abs(m.speed_mps) < params_.stopped_speed_mps;
  const double remaining = progress_.remaining_m();
  if (standing && reapproaching_ && remaining >= 0.0) reapproaching_ = false;
  if (!standing) settling_ = false;
  if (standing && !reapproaching_ && (settling_ || remaining <= params_.speed.stop_tolerance_m)) {
    if (progress_.on_last_segment()) {
      if (!settling_) {
        settling_ = true;
        settle_start_s_ = m.time_s;
        settle_sum_m_ = 0.0;
        settle_count_ = 0;
      }
      settle_sum_m_ += remaining;
      ++settle_count_;
      if (m.time_s - settle_start_s_ + 1e-9 < params_.end_settle_s) {
        // Hold still while the window fills.
        Command hold = safe_stop(ControlStatus::kOk, m);
        hold.articulation_target_rad = s.articulation_rad;
        return hold;
      }
      settling_ = false;
      const double judged = settle_sum_m_ / settle_count_;
      if (std::abs(judged) <= params_.overshoot_tolerance_m) {
        finished_ = true;
        return safe_stop(ControlStatus::kFinished, m);
      }
      // Past the end: creep back; short of it: drive on below.
      reapproaching_ = judged < 0.0;
    } else {
      progress_.advance(cp.position(), cp.heading_rad);
      // Standing at the cusp, the next gear is the new segment's.
      last_gear_ = sign_of(progress_.segment().direction());
    }
  }

  // The speed command moves from the previous command by at most one control
  // period's worth of acceleration (the first call and any pause count as one
  // 20 ms period). Ramping from the command, not the measurement, keeps an
  // overspeed the plant did not ask for (a loaded trailer pushing the tractor)
  // out of the command: the speed loop below brakes it instead of following it.
  const double dt = m.time_s > last_time_s_ ? std::min(m.time_s - last_time_s_, 0.1) : 0.02;
  last_time_s_ = m.time_s;

  if (reapproaching_) {
    // A few centimetres against the segment's gear at creep speed, steering
    // held: too short a move for the articulation to change.
    const double gear = -sign_of(progress_.segment().direction());
    Command c;
    c.steer_rad = last_steer_rad_;
    c.articulation_target_rad = s.articulation_rad;
    c.segment = progress_.segment_index();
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
  c.segment = progress_.segment_index();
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
