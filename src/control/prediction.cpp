#include "hitchpilot/control/prediction.hpp"

#include <algorithm>
#include <cmath>

#include "hitchpilot/vehicle/steering_actuator.hpp"

namespace hitchpilot {

PredictedState KinematicPrediction::step(const PredictedState& x, double cmd, double v, double dt) const {
  return step(x, body_trig(x.vehicle), cmd, v, dt);
}

PredictedState KinematicPrediction::step(const PredictedState& x, const BodyTrig& trig, double cmd, double v,
                                         double dt) const {
  // Rate-limited, the steering ramps over the step; holding the mean of the
  // ramp is accurate to the order a prediction step needs.
  const double end = rate_limited_ ? steer_toward(g_, x.steer_rad, cmd, dt) : clamp_abs(cmd, g_.max_steer_rad);
  const double held = rate_limited_ ? 0.5 * (x.steer_rad + end) : end;
  return step_at_curvature(x, trig, end, std::tan(held) / g_.tractor_wheelbase_m, v, dt);
}

PredictedState KinematicPrediction::step_at_curvature(const PredictedState& x, const BodyTrig& trig,
                                                     double steer, double kappa, double v, double dt) const {
  PredictedState out = x;
  out.vehicle = integrator_ == Integrator::kRk4 ? rk4_step(g_, x.vehicle, v, kappa, dt)
                                                : euler_step(g_, x.vehicle, trig, v, kappa, dt);
  out.steer_rad = steer;
  return out;
}

double ClosedFormMinimiser::solve(const PredictionModel&, const PredictedState& x, double phi_des,
                                  double v, double dt) const {
  return solve(x, body_trig(x.vehicle), phi_des, v, dt);
}

double ClosedFormMinimiser::solve(const PredictedState& x, const BodyTrig& trig, double phi_des, double v,
                                  double dt) const {
  return solve_with_curvature(x, trig, phi_des, v, dt).steer_rad;
}

ClosedFormMinimiser::Solution ClosedFormMinimiser::solve_with_curvature(const PredictedState& x,
                                                                        const BodyTrig& trig, double phi_des,
                                                                        double v, double dt) const {
  const double L1 = g_.tractor_wheelbase_m, L2 = g_.trailer_wheelbase_m;
  const double phi = x.vehicle.articulation_rad;
  const double vdt = v * dt;
  if (std::abs(vdt) < 1e-9) {
    // Standing still: any angle is as good; keep it, saturated as step() would hold it.
    const double steer = clamp_abs(x.steer_rad, g_.max_steer_rad);
    return {steer, std::tan(steer) / L1};
  }
  // The next predicted state needs only the curvature: unsaturated, it is
  // kappa, and the atan leaves the chain of dependent operations from one
  // predicted step to the next.
  const double gain = 1.0 + (g_.hitch_offset_m / L2) * trig.cos_articulation;
  const double kappa = ((phi_des - phi) / vdt + trig.sin_articulation / L2) / gain;
  const double raw = std::atan(kappa * L1);
  const double steer = clamp_abs(raw, g_.max_steer_rad);
  // A NaN (a non-finite phi_des) passes through as NaN, for the caller's
  // finiteness check to stop on, rather than becoming a full lock.
  if (steer == raw || std::isnan(raw)) return {steer, kappa};
  return {steer, steer > 0.0 ? max_curvature_per_m_ : -max_curvature_per_m_};
}

double CandidateSearchMinimiser::solve(const PredictionModel& model, const PredictedState& x,
                                       double phi_des, double v, double dt) const {
  auto cost = [&](double steer) {
    return std::abs(phi_des - model.step(x, steer, v, dt).vehicle.articulation_rad);
  };
  const double lim = g_.max_steer_rad;
  const int n = std::max(candidates_, 2);
  const double spacing = 2.0 * lim / (n - 1);
  double best = -lim, best_cost = cost(-lim);
  for (int i = 1; i < n; ++i) {
    const double c = -lim + i * spacing;
    const double k = cost(c);
    if (k < best_cost) best_cost = k, best = c;
  }
  // |phi_des - phi_next| is unimodal in steer (phi_next is monotonic), so a
  // golden-section search on the bracket around the best candidate converges.
  double a = std::max(-lim, best - spacing), b = std::min(lim, best + spacing);
  constexpr double kInvPhi = 0.6180339887498949;
  double c = b - kInvPhi * (b - a), d = a + kInvPhi * (b - a);
  double fc = cost(c), fd = cost(d);
  for (int i = 0; i < refinements_; ++i) {
    if (fc < fd) {
      b = d, d = c, fd = fc;
      c = b - kInvPhi * (b - a), fc = cost(c);
    } else {
      a = c, c = d, fc = fd;
      d = a + kInvPhi * (b - a), fd = cost(d);
    }
  }
  const double mid = 0.5 * (a + b);
  return cost(mid) <= best_cost ? mid : best;
}

PredictiveSteering::PredictiveSteering(const VehicleGeometry& g, const TrailerLateralStage& stage,
                                       const PredictionModel& model, const SteeringMinimiser& minimiser,
                                       ControlPointModel control_point)
    : g_(g),
      stage_(&stage),
      model_(&model),
      minimiser_(&minimiser),
      cp_(control_point),
      kinematic_(dynamic_cast<const KinematicPrediction*>(&model)),
      closed_form_(dynamic_cast<const ClosedFormMinimiser*>(&minimiser)) {}

PredictiveResult PredictiveSteering::evaluate(const PredictedState& x0, const PathSegment& segment,
                                              const PathCursor& cursor0, double travel_sign,
                                              double speed_mps, const Horizon& h,
                                              const AnticipatedCurvature* anticipation) const {
  PredictedState x = x0;
  PathCursor cursor = cursor0;
  PredictiveResult out;
  double sum = 0.0;
  double last_s = 0.0;
  for (int k = 0; k < h.steps; ++k) {
    const BodyTrig trig = body_trig(x.vehicle);
    const Pose2 cp = trailer_point_pose(g_, x.vehicle, trig, cp_.offset_m);
    const Projection proj = segment.project_near(cp.position(), cp.heading_rad, cursor);
    cursor = proj.cursor;
    // The articulation asked for at this step is reached at the end of it,
    // so the feed-forward is read one predicted step ahead: the control
    // point's last predicted advance, or the tractor's for the first step.
    // Read where the step starts, a ramp of the profile (a turn's entry, a
    // plan) is followed one step late (docs/controller.md, "Stage two").
    const double lead =
        !h.feed_forward_lead ? 0.0 : (k == 0 ? speed_mps * travel_sign * h.step_s : proj.s_m - last_s);
    last_s = proj.s_m;
    const double phi_des =
        stage_->desired_articulation({proj, &segment, travel_sign, travel_sign * cp_.offset_m, anticipation, lead});
    if (k == 0) out.first_phi_des_rad = phi_des;
    double steer;
    if (closed_form_ && kinematic_ && !kinematic_->rate_limited()) {
      // The defaults: the model steps with the curvature the minimiser solved for.
      const ClosedFormMinimiser::Solution sol =
          closed_form_->solve_with_curvature(x, trig, phi_des, speed_mps, h.step_s);
      steer = sol.steer_rad;
      x = kinematic_->step_at_curvature(x, trig, sol.steer_rad, sol.curvature_per_m, speed_mps, h.step_s);
    } else {
      steer = closed_form_ ? closed_form_->solve(x, trig, phi_des, speed_mps, h.step_s)
                           : minimiser_->solve(*model_, x, phi_des, speed_mps, h.step_s);
      x = kinematic_ ? kinematic_->step(x, trig, steer, speed_mps, h.step_s)
                     : model_->step(x, steer, speed_mps, h.step_s);
    }
    sum += steer;
  }
  if (h.averaging == Averaging::kMean) {
    out.steer_rad = sum / h.steps;
    return out;
  }
  const double phi0 = x0.vehicle.articulation_rad, phi_end = x.vehicle.articulation_rad;
  const double vt = speed_mps * h.step_s * h.steps;
  if (std::abs(vt) < 1e-9) {
    out.steer_rad = sum / h.steps;
    return out;
  }
  const double mid = 0.5 * (phi0 + phi_end);
  const double L2 = g_.trailer_wheelbase_m;
  const double kappa = ((phi_end - phi0) / vt + std::sin(mid) / L2) / (1.0 + (g_.hitch_offset_m / L2) * std::cos(mid));
  out.steer_rad = clamp_abs(std::atan(kappa * g_.tractor_wheelbase_m), g_.max_steer_rad);
  return out;
}

}  // namespace hitchpilot
