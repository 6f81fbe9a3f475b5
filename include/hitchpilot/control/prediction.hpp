#pragma once
// Stage two of the method (Algorithm 1): the swappable parts, ModelUpdate
// (a PredictionModel) and the minimisation (a SteeringMinimiser), and the
// predictive steering loop that composes them with a lateral stage.

#include <memory>
#include <string_view>

#include "hitchpilot/lateral/lateral_law.hpp"
#include "hitchpilot/vehicle/kinematic_model.hpp"

namespace hitchpilot {

/// A state as the prediction carries it: the vehicle and its road-wheel angle.
struct PredictedState {
  VehicleState vehicle;
  double steer_rad = 0.0;
};

/// ModelUpdate: advances a predicted state by one step under a steering command.
class PredictionModel {
 public:
  virtual ~PredictionModel() = default;
  virtual std::string_view name() const = 0;
  virtual PredictedState step(const PredictedState& x, double steer_command_rad, double speed_mps,
                              double dt_s) const = 0;
};

/// The kinematic model of algorithm.md section 1, one RK4 (default) or Euler
/// step. With rate_limited, the steering follows the command through the
/// actuator's rate limit during the step (the paper's ModelUpdate has no actuator).
class KinematicPrediction final : public PredictionModel {
 public:
  enum class Integrator { kRk4, kEuler };
  KinematicPrediction(const VehicleGeometry& g, bool rate_limited, Integrator integrator = Integrator::kRk4)
      : g_(g), rate_limited_(rate_limited), integrator_(integrator) {}
  std::string_view name() const override { return rate_limited_ ? "kinematic-rate-limited" : "kinematic"; }
  PredictedState step(const PredictedState& x, double steer_command_rad, double speed_mps,
                      double dt_s) const override;
  /// The same step, given trig = body_trig(x.vehicle) (which the Euler step
  /// reuses rather than computing again); bit-for-bit the result of step().
  PredictedState step(const PredictedState& x, const BodyTrig& trig, double steer_command_rad,
                      double speed_mps, double dt_s) const;
  /// The same step for a command within the saturation whose curvature
  /// tan(steer)/L1 the caller already has (then no tan is computed). Without
  /// the rate limit only: with it the steering held is not the command.
  PredictedState step_at_curvature(const PredictedState& x, const BodyTrig& trig, double steer_rad,
                                   double curvature_per_m, double speed_mps, double dt_s) const;
  bool rate_limited() const { return rate_limited_; }
  const VehicleGeometry& geometry() const { return g_; }

 private:
  VehicleGeometry g_;
  bool rate_limited_;
  Integrator integrator_;
};

/// The minimisation: the steering angle in [-max_steer, max_steer] whose one
/// step brings the articulation closest to phi_des.
class SteeringMinimiser {
 public:
  virtual ~SteeringMinimiser() = default;
  virtual std::string_view name() const = 0;
  virtual double solve(const PredictionModel& model, const PredictedState& x, double phi_des_rad,
                       double speed_mps, double dt_s) const = 0;
};

/// Closed form: phi' is affine in kappa, so the explicit-Euler step
/// phi + dt phi'(kappa) = phi_des is solved for kappa, then clamped. Exact to
/// first order in dt; the model is not called.
class ClosedFormMinimiser final : public SteeringMinimiser {
 public:
  explicit ClosedFormMinimiser(const VehicleGeometry& g) : g_(g), max_curvature_per_m_(g.max_curvature_per_m()) {}
  std::string_view name() const override { return "closed-form"; }
  double solve(const PredictionModel& model, const PredictedState& x, double phi_des_rad,
               double speed_mps, double dt_s) const override;
  /// The same, given trig = body_trig(x.vehicle); bit-for-bit the result of solve().
  double solve(const PredictedState& x, const BodyTrig& trig, double phi_des_rad, double speed_mps,
               double dt_s) const;
  /// solve()'s steering angle and the tractor curvature it steers, tan(steer)/L1.
  struct Solution {
    double steer_rad = 0.0;
    double curvature_per_m = 0.0;
  };
  /// Where the angle is not saturated that curvature is the one solved for,
  /// so the caller needs no tan(atan(.)) (equal up to rounding).
  Solution solve_with_curvature(const PredictedState& x, const BodyTrig& trig, double phi_des_rad,
                                double speed_mps, double dt_s) const;

 private:
  VehicleGeometry g_;
  /// tan(max_steer) / L1: a saturated solve (every step while the speed is
  /// low) then needs no tan.
  double max_curvature_per_m_;
};

/// The paper's search: evaluate `candidates` steering angles evenly spread over
/// the steering range through the model, then refine around the best by
/// golden-section search. Works with any PredictionModel.
class CandidateSearchMinimiser final : public SteeringMinimiser {
 public:
  CandidateSearchMinimiser(const VehicleGeometry& g, int candidates = 21, int refinements = 24)
      : g_(g), candidates_(candidates), refinements_(refinements) {}
  std::string_view name() const override { return "candidate-search"; }
  double solve(const PredictionModel& model, const PredictedState& x, double phi_des_rad,
               double speed_mps, double dt_s) const override;

 private:
  VehicleGeometry g_;
  int candidates_, refinements_;
};

/// How the N steering values of the horizon become one command.
enum class Averaging {
  kMean,  ///< The paper: S / N.
  /// The constant steering that, held over the whole horizon, ends at the
  /// articulation the greedy sequence ends at (midpoint rule, closed form).
  /// Unlike the mean, the swing that sets up an articulation and the hold
  /// that keeps it do not cancel, so a long horizon leaves no offset.
  kTerminalArticulation,
};

/// Tells the predictive loop where the control point is, so each predicted
/// step can ask f_lat for a fresh phi_des.
struct ControlPointModel {
  double offset_m = 0.0;  ///< Signed distance ahead of the trailer axle, along its axis.
};

/// Output of one predictive evaluation, with diagnostics for traces.
struct PredictiveResult {
  double steer_rad = 0.0;        ///< The averaged command.
  double first_phi_des_rad = 0.0;  ///< phi_des at the measured state.
};

/// Algorithm 1. Allocation-free; the three parts are injected and not owned.
class PredictiveSteering {
 public:
  struct Horizon {
    int steps = 10;            ///< N
    double step_s = 0.07;      ///< dt_p
    Averaging averaging = Averaging::kMean;
    /// Read the anticipated feed-forward where each predicted step ends (the
    /// articulation asked for is reached there), not where it starts.
    bool feed_forward_lead = true;
  };
  PredictiveSteering(const VehicleGeometry& g, const TrailerLateralStage& stage,
                     const PredictionModel& model, const SteeringMinimiser& minimiser,
                     ControlPointModel control_point);

  /// Runs the horizon from `x` along `segment`, starting the projection at
  /// `cursor` (the current projection of the control point). travel_sign is
  /// the gear whose law gives phi_des; speed_mps the signed speed simulated.
  /// anticipation: the segment's anticipated feed-forward, or null (the
  /// path's own curvature).
  PredictiveResult evaluate(const PredictedState& x, const PathSegment& segment, const PathCursor& cursor,
                            double travel_sign, double speed_mps, const Horizon& horizon,
                            const AnticipatedCurvature* anticipation = nullptr) const;

 private:
  VehicleGeometry g_;
  const TrailerLateralStage* stage_;
  const PredictionModel* model_;
  const SteeringMinimiser* minimiser_;
  ControlPointModel cp_;
  // The default parts, when they are the ones injected (else null): called
  // directly, with the trig of each predicted state computed once and shared
  // by the control point, the minimiser and the model step.
  const KinematicPrediction* kinematic_ = nullptr;
  const ClosedFormMinimiser* closed_form_ = nullptr;
};

}  // namespace hitchpilot
