#include "hitchpilot/control/predictive_trailer_controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "hitchpilot/core/sampled.hpp"
#include "hitchpilot/lateral/articulation_plan.hpp"
#include "hitchpilot/vehicle/steering_actuator.hpp"

namespace hitchpilot {

namespace {

// Below these the measured start is the profile's own start (sensor
// resolution, not a deviation worth an IPOPT solve).
constexpr double kStartOnPlanM = 1e-3;
constexpr double kStartOnPlanRad = 1e-3;

void require(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string(field) + ": " + what);
}

// The articulation at which reversing keeps only `reserve` of the restoring
// rate it has at phi = 0: kappa_max (L2 + M cos phi) - sin phi = reserve * kappa_max (L2 + M).
double articulation_with_reserve(const VehicleGeometry& g, double reserve) {
  const double k = g.max_curvature_per_m();
  const double L2 = g.trailer_wheelbase_m, M = g.hitch_offset_m;
  auto margin = [&](double phi) {
    return k * (L2 + M * std::cos(phi)) - std::sin(phi) - reserve * k * (L2 + M);
  };
  double lo = 0.0, hi = 0.5 * kPi;
  if (margin(hi) > 0.0) return hi;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (margin(mid) > 0.0 ? lo : hi) = mid;
  }
  return lo;
}

std::unique_ptr<SteeringMinimiser> make_minimiser(const std::string& name, const VehicleGeometry& g) {
  if (name == "closed-form") return std::make_unique<ClosedFormMinimiser>(g);
  if (name == "candidate-search") return std::make_unique<CandidateSearchMinimiser>(g);
  return nullptr;
}

}  // namespace

double correction_gap(CorrectionTrigger trigger, double phi, double phi_des) {
  if (trigger == CorrectionTrigger::kAbsolute) return std::abs(phi_des - phi);
  // Reversing amplifies articulation: growing |phi| toward phi_des comes by
  // itself, only the part of the change that must shrink |phi| is fought for.
  const bool same_side = phi * phi_des > 0.0;
  return same_side ? std::max(0.0, std::abs(phi) - std::abs(phi_des)) : std::abs(phi);
}

PredictiveParams PredictiveParams::resolved(const VehicleGeometry& g) const {
  PredictiveParams r = *this;
  const double L2 = g.trailer_wheelbase_m;
  require(horizon_steps >= 1 && horizon_steps <= 200, "horizon_steps", "must be an integer in [1, 200]");
  if (!r.tracking.end_retries) r.tracking.end_retries = kDefaultEndRetries;
  if (!r.horizon_m) {
    // Long enough in time for the rate-limited actuator to deliver what the
    // prediction assumes (a fraction of a full steering sweep), and otherwise
    // short in distance: the averaging offset grows with the horizon's length
    // relative to the trailer (docs/controller.md, horizon sweep).
    const double sweep_s = g.max_steer_rad / g.max_steer_rate_radps;
    r.horizon_m = std::max(0.08 * L2, 0.7 * sweep_s * r.tracking.speed.cruise_mps);
  }
  if (!r.law_distance_m) r.law_distance_m = std::max(0.4 * L2, g.tractor_wheelbase_m);
  if (!r.max_desired_articulation_rad)
    r.max_desired_articulation_rad = std::min(articulation_with_reserve(g, 0.5), 0.7 * g.max_articulation());
  if (!r.correction_enter_rad) r.correction_enter_rad = 0.6 * *r.max_desired_articulation_rad;
  if (!r.correction_exit_rad) r.correction_exit_rad = 0.25 * *r.correction_enter_rad;
  // The same length both ways unless given: longer reversing horizons (0.16 and
  // 0.2 L2) held a noisy sensor better but cost accuracy on the clean
  // scenarios, and the measurement filter does the former without the latter
  // (docs/controller.md).
  if (!r.reverse_horizon_m) r.reverse_horizon_m = r.horizon_m;
  require(std::isfinite(*r.horizon_m) && *r.horizon_m > 0.0, "horizon_m", "must be > 0");
  require(std::isfinite(*r.reverse_horizon_m) && *r.reverse_horizon_m > 0.0, "reverse_horizon", "must be > 0");
  require(std::isfinite(*r.law_distance_m) && *r.law_distance_m > 0.0, "law_distance_m", "must be > 0");
  require(std::isfinite(r.anticipation) && r.anticipation >= 0.0 && r.anticipation <= 1.0, "anticipation",
          "must be in [0, 1]");
  require(std::isfinite(r.approach_angle_rad) && r.approach_angle_rad >= 0.0 && r.approach_angle_rad < 0.5 * kPi,
          "approach_angle", "must be in [0, pi/2)");
  require(std::isfinite(*r.max_desired_articulation_rad) && *r.max_desired_articulation_rad > 0.0 &&
              *r.max_desired_articulation_rad <= g.max_articulation(),
          "max_desired_articulation", "must be in (0, the vehicle's max_articulation]");
  require(std::isfinite(*r.correction_enter_rad) && *r.correction_enter_rad > 0.0, "correction_enter",
          "must be > 0");
  require(std::isfinite(*r.correction_exit_rad) && *r.correction_exit_rad >= 0.0 &&
              *r.correction_exit_rad < *r.correction_enter_rad,
          "correction_exit", "must be >= 0 and below correction_enter (hysteresis)");
  if (r.lateral_law == "auto")
    r.lateral_law = std::abs(r.tracking.control_offset_m) > 0.0 ? "guide-point" : "rear-wheel-feedback";
  require(make_lateral_law(r.lateral_law, 1.0) != nullptr, "lateral_law",
          "must be \"auto\", \"rear-wheel-feedback\", \"guide-point\" or \"curvature-based\"");
  require(r.prediction_integrator == "euler" || r.prediction_integrator == "rk4", "prediction_integrator",
          "must be \"euler\" or \"rk4\"");
  require(r.minimiser == "closed-form" || r.minimiser == "candidate-search", "minimiser",
          "must be \"closed-form\" or \"candidate-search\"");
  require(std::isfinite(r.tracking.speed.cruise_mps) && r.tracking.speed.cruise_mps > 0.0, "speed",
          "must be > 0");
  require(!r.plan_steering_feed_forward.value_or(false) || r.tracking.control_offset_m == 0.0,
          "articulation_plan_feed_forward",
          "needs the control point at the trailer axle (control_point 0): the plan is the axle's motion");
  if (!r.plan_steering_feed_forward) r.plan_steering_feed_forward = r.tracking.control_offset_m == 0.0;
  require(std::isfinite(r.plan_steer_rate_share) && r.plan_steer_rate_share > 0.0 && r.plan_steer_rate_share <= 1.0,
          "articulation_plan_rate_share", "must be in (0, 1]");
  constexpr int kMaxIterations = PredictiveParams::kMaxPlanIterations;
  require(r.plan_max_iterations >= 1 && r.plan_max_iterations <= kMaxIterations, "articulation_plan_max_iterations",
          ("must be an integer in [1, " + std::to_string(kMaxIterations) + "]").c_str());
  // The feed-forward hands the plan's steering to the actuator: it must be
  // one the actuator can drive (unbounded, it was worse: docs/controller.md).
  if (*r.plan_steering_feed_forward) r.plan_steer_rate_limit = true;
  return r;
}

PredictiveTrailerController::PredictiveTrailerController(const VehicleGeometry& g, const Path& path,
                                                         const PredictiveParams& params)
    : TrackingController(g, path, params.resolved(g.checked()).tracking),
      p_(params.resolved(g)),
      law_(make_lateral_law(p_.lateral_law, *p_.law_distance_m, p_.approach_angle_rad)),
      stage_(g, *law_, *p_.max_desired_articulation_rad),
      model_(g, p_.rate_limited_prediction,
             p_.prediction_integrator == "rk4" ? KinematicPrediction::Integrator::kRk4
                                               : KinematicPrediction::Integrator::kEuler),
      minimiser_(make_minimiser(p_.minimiser, g)),
      predictive_(g, stage_, model_, *minimiser_, ControlPointModel{p_.tracking.control_offset_m}) {
  horizon_.steps = p_.horizon_steps;
  // Empty: the mean forward (the paper), the terminal articulation in reverse,
  // where the mean leaves an articulation offset that grows with the horizon.
  horizon_.averaging = p_.averaging.value_or(Averaging::kMean);
  horizon_.feed_forward_lead = p_.feed_forward_lead;
  horizon_.step_s = *p_.horizon_m / (p_.horizon_steps * p_.tracking.speed.cruise_mps);
  reverse_horizon_ = horizon_;
  reverse_horizon_.step_s = *p_.reverse_horizon_m / (p_.horizon_steps * p_.tracking.speed.cruise_mps);
  reverse_horizon_.averaging = p_.averaging.value_or(Averaging::kTerminalArticulation);
  if (p_.anticipation > 0.0 || (p_.hitch_transient && std::abs(g.hitch_offset_m) >= kMinTransientHitchOffsetM)) {
    // Indexed like the progress steer() receives: the tracked path, retry legs included.
    const Path& tracked = tracked_path();
    anticipation_.reserve(tracked.segment_count());
    if (*p_.plan_steering_feed_forward) plan_steer_defect_rad_.reserve(tracked.segment_count());
    for (std::size_t i = 0; i < tracked.segment_count(); ++i) {
      // A retry's approach leg repeats the final segment when the retry
      // distance covers all of it: reuse that profile, plan and feed-forward
      // table included.
      std::size_t same = 0;
      while (same < i && !(tracked.segment(same).spec() == tracked.segment(i).spec())) ++same;
      if (same < i) {
        anticipation_.push_back(anticipation_[same]);
        if (*p_.plan_steering_feed_forward) plan_steer_defect_rad_.push_back(plan_steer_defect_rad_[same]);
        continue;
      }
      anticipation_.emplace_back(g, tracked.segment(i), *p_.max_desired_articulation_rad, p_.anticipation,
                                 p_.hitch_transient, p_.plan_beyond_reach,
                                 p_.plan_steer_rate_limit ? p_.tracking.speed.cruise_mps : 0.0, nullptr,
                                 p_.plan_steer_rate_share, p_.plan_max_iterations);
      if (*p_.plan_steering_feed_forward)
        plan_steer_defect_rad_.push_back(plan_steer_defect(anticipation_.back(), tracked.segment(i)));
    }
  }
}

std::vector<double> PredictiveTrailerController::plan_steer_defect(const AnticipatedCurvature& plan,
                                                                   const PathSegment& segment) const {
  std::vector<double> defect;
  if (!plan.planned()) return defect;
  const VehicleGeometry& g = geometry();
  const double travel_sign = sign_of(segment.direction());
  const PredictiveSteering::Horizon& h = travel_sign < 0.0 ? reverse_horizon_ : horizon_;
  defect.resize(plan.samples());
  for (std::size_t i = 0; i < plan.samples(); ++i) {
    // The vehicle on the plan at s: its trailer axle at the planned offset
    // (left of travel) and heading error, at the planned articulation and
    // steering, predicted as steer() predicts in the segment's gear.
    // Segment plans start at s = 0 (a start plan, whose tables may begin
    // behind the segment, gets no feed-forward); the clamp keeps the last
    // sample's rounding on the segment.
    const double s_m =
        std::clamp(plan.origin_m() + static_cast<double>(i) * plan.step_m(), 0.0, segment.length_m());
    const Projection on = segment.at(s_m);
    const AnticipatedCurvature::PlannedOffset off = plan.offset_at(s_m);
    const double travel_heading = on.heading_rad + (travel_sign < 0.0 ? kPi : 0.0);
    const Pose2 axle{on.point.x - off.offset_m * std::sin(travel_heading),
                     on.point.y + off.offset_m * std::cos(travel_heading), on.heading_rad + off.heading_rad};
    const double steer_plan = plan.planned_steer_at(s_m);
    const PredictedState x{state_from_trailer(g, axle, plan.articulation_at(s_m)), steer_plan};
    const PredictiveResult r = predictive_.evaluate(x, segment, on.cursor, travel_sign,
                                                    travel_sign * p_.tracking.speed.cruise_mps, h, &plan);
    defect[i] = steer_plan - r.steer_rad;
    // The step must never pass a NaN on: a sample the evaluation cannot
    // make sense of adds nothing.
    if (!std::isfinite(defect[i])) defect[i] = 0.0;
  }
  return defect;
}

void PredictiveTrailerController::on_reset(const Measurement& m, const PathProgress& progress) {
  correcting_ = false;
  start_plan_.reset();
  start_segment_ = progress.segment_index();
  start_report_ = {};  // kNotReset until the outcome is known: an exception leaves it so
  const StartPlanOutcome outcome = start_plan_outcome(m, progress);
  if (outcome != StartPlanOutcome::kPlanned) {
    start_report_.outcome = outcome;
    return;
  }
  const Projection& at = progress.projection();
  // Bounded by the steering rate, unlike the beyond-reach plan: the join
  // starts at once, and an unbounded join is a bang-bang the actuator lags
  // (docs/controller.md, "Joining from the start"). Its first curvature is
  // free, not the measured steering's.
  const PlanStart start{at.s_m, at.lateral_error_m, at.heading_error_rad, m.state.articulation_rad};
  start_plan_.emplace(geometry(), progress.segment(), *p_.max_desired_articulation_rad, p_.anticipation,
                      p_.hitch_transient, true, p_.tracking.speed.cruise_mps, &start, 1.0, p_.plan_max_iterations);
  const AnticipatedCurvature::PlanSummary& solve = start_plan_->plan_summary();
  start_report_ = {StartPlanOutcome::kPlanned, solve.iterations, solve.solve_time_ms};
  // No plan: the profile built with the controller stays.
  if (!start_plan_->planned()) {
    start_report_.outcome = solve.attempted ? StartPlanOutcome::kSolverFailed : StartPlanOutcome::kNothingToPlan;
    start_plan_.reset();
  }
}

StartPlanOutcome PredictiveTrailerController::start_plan_outcome(const Measurement& m,
                                                                 const PathProgress& progress) const {
  if (!p_.plan_from_start || !p_.plan_beyond_reach || p_.anticipation <= 0.0 || anticipation_.empty())
    return StartPlanOutcome::kDisabled;
  const Projection& at = progress.projection();
  const double phi = m.state.articulation_rad;
  if (!std::isfinite(at.s_m) || !std::isfinite(at.lateral_error_m) || !std::isfinite(at.heading_error_rad) ||
      !std::isfinite(phi))
    return StartPlanOutcome::kNotFinite;
  // Beyond what the plan models (its articulation limit, a heading across
  // the path): the lateral law and the correction maneuver take it from there.
  if (std::abs(phi) > *p_.max_desired_articulation_rad || std::abs(at.heading_error_rad) >= kPlanMaxHeadingRad)
    return StartPlanOutcome::kOutsideModel;
  // Farther behind the segment than its own length, the approach is not a
  // join of this segment: the law brings the vehicle there.
  if (at.s_m < -progress.segment().length_m()) return StartPlanOutcome::kBehindSegment;
  // The first step stops there (kLostPath): no join to plan. A solve from
  // that far off would only fail, after up to its iteration limit (seconds
  // for a long path).
  if (lost(at)) return StartPlanOutcome::kLost;
  const AnticipatedCurvature& profile = anticipation_[start_segment_];
  const AnticipatedCurvature::PlannedOffset planned = profile.offset_at(at.s_m);
  // Numerically on the profile already: a new plan would change nothing.
  if (std::abs(at.lateral_error_m - planned.offset_m) < kStartOnPlanM &&
      std::abs(at.heading_error_rad - planned.heading_rad) < kStartOnPlanRad &&
      std::abs(phi - profile.articulation_at(at.s_m)) < kStartOnPlanRad)
    return StartPlanOutcome::kOnProfile;
  return StartPlanOutcome::kPlanned;
}

std::string_view to_string(StartPlanOutcome o) {
  switch (o) {
    case StartPlanOutcome::kNotReset: return "not reset";
    case StartPlanOutcome::kDisabled: return "disabled";
    case StartPlanOutcome::kNotFinite: return "not finite";
    case StartPlanOutcome::kOutsideModel: return "outside the plan's model";
    case StartPlanOutcome::kBehindSegment: return "behind the segment";
    case StartPlanOutcome::kLost: return "beyond lost_path";
    case StartPlanOutcome::kOnProfile: return "on the profile";
    case StartPlanOutcome::kNothingToPlan: return "too near the segment's end to plan";
    case StartPlanOutcome::kPlanned: return "planned";
    case StartPlanOutcome::kSolverFailed: return "solver failed";
  }
  return "unknown";
}

TrackingController::SteeringDecision PredictiveTrailerController::steer(const Measurement& m,
                                                                      const PathProgress& progress,
                                                                      double motion_sign) noexcept {
  const PathSegment& seg = progress.segment();
  const double travel_sign = sign_of(seg.direction());
  const double cruise = p_.tracking.speed.cruise_mps;
  const PredictedState x{m.state, m.steer_rad};
  // The progress never returns to the segment a run starts on (retry legs
  // have their own indices), so this is the start plan's first and only pass.
  const std::size_t segment = progress.segment_index();
  const bool on_start_plan = start_plan_ && segment == start_segment_;
  const AnticipatedCurvature* ahead =
      on_start_plan ? &*start_plan_ : (anticipation_.empty() ? nullptr : &anticipation_[segment]);

  SteeringDecision d;
  if (seg.direction() == Direction::kBackward) {
    // The statechart judges the articulation the trailer has against the one
    // wanted where it is now, so no feed-forward lead here (the predictive
    // stage's lead is about where each predicted step ends).
    const double phi_des = stage_.desired_articulation(
        {progress.projection(), &seg, travel_sign, travel_sign * p_.tracking.control_offset_m, ahead});
    const double gap = correction_gap(p_.correction_trigger, m.state.articulation_rad, phi_des);
    if (!correcting_ && gap > *p_.correction_enter_rad) correcting_ = true;
    else if (correcting_ && gap <= *p_.correction_exit_rad) correcting_ = false;
  } else {
    correcting_ = false;
  }
  d.gear = correcting_ ? 1.0 : travel_sign;
  d.mode = correcting_ ? DrivingMode::kCorrection
                       : (travel_sign > 0 ? DrivingMode::kForward : DrivingMode::kBackward);
  // Predict with the way the vehicle really moves: while braking for a gear
  // change it still moves in the old direction; standing, it is about to move
  // in the gear just chosen (a correction starts or ends at a standstill).
  const bool standing = std::abs(m.speed_mps) < p_.tracking.stopped_speed_mps;
  const double sign = standing ? d.gear : motion_sign;
  const PredictiveResult r =
      predictive_.evaluate(x, seg, progress.projection().cursor, travel_sign, sign * cruise,
                           sign < 0.0 ? reverse_horizon_ : horizon_, ahead);
  d.steer_rad = r.steer_rad;
  // The plan's steering feed-forward, in the plan's gear only (a correction
  // maneuver or a braking in the other gear is not on the plan).
  if (!correcting_ && sign == travel_sign && !on_start_plan && segment < plan_steer_defect_rad_.size() &&
      !plan_steer_defect_rad_[segment].empty()) {
    const AnticipatedCurvature& plan = anticipation_[segment];
    const double defect = interpolate_uniform(plan_steer_defect_rad_[segment], plan.step_m(),
                                              progress.projection().s_m - plan.origin_m());
    d.steer_rad = clamp_abs(r.steer_rad + defect, geometry().max_steer_rad);
  }
  d.articulation_target_rad = r.first_phi_des_rad;
  return d;
}

}  // namespace hitchpilot
