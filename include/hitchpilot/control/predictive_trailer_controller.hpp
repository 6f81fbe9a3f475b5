#pragma once
// The paper's method (Lombard, Perronnet, Gaud, Abbas-Turki 2026): f_lat on
// the trailer, Algorithm 1's predictive steering, and the driving-mode
// statechart with the forward correction maneuver.

#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "hitchpilot/control/prediction.hpp"
#include "hitchpilot/control/tracking_controller.hpp"

namespace hitchpilot {

/// What the driving-mode statechart compares with T_u and T_l.
enum class CorrectionTrigger {
  /// |phi_des - phi|, the paper's statechart.
  kAbsolute,
  /// Only the articulation reversing has to take back: |phi| - |phi_des| on
  /// the same side, |phi| across zero. Growing |phi| toward phi_des needs no
  /// correction, since reversing amplifies articulation by itself.
  kShrink,
};

/// The deviation the statechart watches, for a trigger.
double correction_gap(CorrectionTrigger trigger, double phi_rad, double phi_des_rad);

/// Parameters of the method. Every optional one is derived from the geometry
/// and speed by resolve() when left empty, so one set of defaults serves every
/// vehicle (see docs/controller.md for the derivations and the sweep behind them).
struct PredictiveParams {
  /// "auto": rear-wheel feedback at the axle, guide point for an off-axle control point.
  std::string lateral_law = "auto";
  std::string minimiser = "closed-form";   ///< or "candidate-search"
  bool rate_limited_prediction = false;     ///< ModelUpdate with the steering rate limit
  /// ModelUpdate's integrator: "euler" (one model evaluation per predicted
  /// step, the step the closed-form minimiser inverts exactly) or "rk4".
  /// Over the horizon's 5 cm steps they differ by millimetres (docs/controller.md).
  std::string prediction_integrator = "euler";
  /// How the horizon's steering becomes one command; empty: by gear, the
  /// mean forward and the terminal articulation reversing (docs/controller.md).
  std::optional<Averaging> averaging;
  int horizon_steps = 10;                   ///< N
  std::optional<double> horizon_m;          ///< N * dt_p * cruise speed, in metres of travel
  /// The same while reversing; empty: derived from the geometry (resolved()).
  std::optional<double> reverse_horizon_m;
  std::optional<double> law_distance_m;     ///< the lateral law's distance scale
  /// Largest approach angle the rear-wheel-feedback law asks for far from the
  /// path (0: Samson's law unmodified).
  double approach_angle_rad = 0.2;
  std::optional<double> max_desired_articulation_rad;  ///< limit on phi_des
  std::optional<double> correction_enter_rad;  ///< T_u
  std::optional<double> correction_exit_rad;   ///< T_l
  CorrectionTrigger correction_trigger = CorrectionTrigger::kShrink;
  /// Share, in [0, 1], of the full-steering articulation rate with which the
  /// feed-forward plans the articulation ahead of curvature changes
  /// (lateral/anticipation.hpp); 0 uses the path's curvature where it is, as
  /// the paper does.
  double anticipation = 1.0;
  /// Feed forward the articulation that keeps an off-axle-hitched trailer
  /// exactly on the path while its curvature changes (the hitch offset's
  /// transient, path_articulation_profile() in lateral/anticipation.hpp),
  /// rather than the steady state of the curvature at each point. Does
  /// nothing for a hitch on the axle.
  bool hitch_transient = true;
  /// Where a segment asks for articulation faster or larger than the vehicle
  /// gives (beyond reach), feed forward an offline optimal plan of the
  /// trailer's motion and hold the trailer to its planned offsets
  /// (lateral/articulation_plan.hpp) instead of the anticipation's profile
  /// alone. Needs anticipation > 0.
  bool plan_beyond_reach = true;
  /// Bound the plan's steering rate by plan_steer_rate_share of the
  /// actuator's at the cruise speed. Without the feed-forward below the plan
  /// is a reference for the feedback, and the bounded plan leaves the
  /// tracking's lag uncompensated; it tracked worse on the docking path at
  /// 1 and 2 m/s on both plants (docs/controller.md). The feed-forward sets it.
  bool plan_steer_rate_limit = false;
  /// The share, in (0, 1], of the actuator's steering rate that a
  /// rate-bounded plan of a segment beyond reach may use; the rest is left to
  /// the feedback that holds the trailer to it. Followed with the full rate,
  /// a trailer that a disturbance has put behind the plan cannot catch up
  /// (docs/controller.md, "Steering along the plan"). The join from the
  /// start is planned with the full rate, since it is not fed forward.
  double plan_steer_rate_share = 0.5;
  /// IPOPT's iteration limit for every plan (beyond reach, when the
  /// controller is built, and from the start, in reset()), in [1, 1000]: a
  /// plan IPOPT has not converged within it is not used. It bounds what a
  /// failing solve costs, not the wait for ipopt_mutex() while another
  /// thread solves (docs/controller.md, "What building and resetting cost",
  /// has it measured); a plan that converges within the limit is the same
  /// plan whatever the limit (IPOPT's iterates do not depend on it).
  int plan_max_iterations = 200;
  /// The most plan_max_iterations may be: seconds of a failing solve on a long segment.
  static constexpr int kMaxPlanIterations = 1000;
  /// When reset() finds the vehicle off the path (or off the plan), make the
  /// plan of the segment it starts on (the first, or the one given to
  /// reset(m, segment)) from the measured state, so that the trailer joins
  /// the path along a feasible optimal approach rather than by the lateral
  /// law alone. reset() then allocates and runs IPOPT (tens to hundreds of
  /// ms; start_plan_report() tells what it did, plan_max_iterations bounds it). Needs
  /// plan_beyond_reach and anticipation > 0.
  bool plan_from_start = true;
  /// Algorithm 1 reads the anticipated feed-forward where each predicted
  /// step ends, since the articulation its minimiser asks for is reached
  /// there; false: where the step starts, which follows every ramp of the
  /// profile one predicted step late (docs/controller.md, "Stage two").
  bool feed_forward_lead = true;
  /// While a beyond-reach plan is followed in its gear, add to the command
  /// the plan's steering less what Algorithm 1 itself gives on the plan, so
  /// that a vehicle on the plan gets exactly the plan's steering (a
  /// feed-forward; the feedback is unchanged). The plan is then bounded by
  /// the steering rate: resolved() sets plan_steer_rate_limit. Needs the
  /// control point at the trailer axle (the plan is the axle's motion). Not
  /// applied on the segment a start plan serves (reset() made one): there
  /// the join is followed. Empty: on where the control point is at the
  /// trailer axle, off elsewhere; true with an off-axle control point is
  /// refused (docs/controller.md, "Steering along the plan").
  std::optional<bool> plan_steering_feed_forward;
  TrackingParams tracking;

  /// The same parameters with every empty field filled from geometry and
  /// speed, and plan_steer_rate_limit set when plan_steering_feed_forward
  /// is on. Throws std::invalid_argument naming the field when a given value
  /// is out of range.
  PredictiveParams resolved(const VehicleGeometry& g) const;
};

/// What reset() did about a join from the measured start (plan_from_start),
/// in the order it checks; only kPlanned and kSolverFailed ran IPOPT.
enum class StartPlanOutcome {
  kNotReset,       ///< no reset() yet, or the last one threw while planning (a refused segment changes nothing, the report included)
  kDisabled,       ///< plan_from_start, plan_beyond_reach or the anticipation is off
  kNotFinite,      ///< the measurement or its projection is not finite
  kOutsideModel,   ///< |articulation| above max_desired_articulation, or the heading error at kPlanMaxHeadingRad or more
  kBehindSegment,  ///< farther behind the segment than its length: not a join of it
  kLost,           ///< beyond lost_path: the first step stops with kLostPath
  kOnProfile,      ///< within 1 mm and 1 mrad of the segment's profile: a plan would change nothing
  kNothingToPlan,  ///< too little of the segment left ahead to plan (under 3 grid nodes); no solve; the profile stays
  kPlanned,        ///< solved: start_plan() holds it
  kSolverFailed,   ///< no usable plan: IPOPT stopped at plan_max_iterations or failed otherwise; the profile stays
};
std::string_view to_string(StartPlanOutcome o);

/// The outcome of reset()'s start plan and the solve it made (iterations 0
/// and time 0 unless kPlanned or kSolverFailed).
struct StartPlanReport {
  StartPlanOutcome outcome = StartPlanOutcome::kNotReset;
  int iterations = 0;
  double solve_time_ms = 0.0;  ///< a diagnostic, machine-dependent
};

class PredictiveTrailerController final : public TrackingController {
 public:
  PredictiveTrailerController(const VehicleGeometry& g, const Path& path, const PredictiveParams& params);
  std::string_view name() const override { return "lombard2026"; }
  const PredictiveParams& params() const { return p_; }
  /// The feed-forward profile of a segment of tracked_path(), or null when
  /// the controller uses the path's curvature as it is.
  const AnticipatedCurvature* anticipation(std::size_t tracked_segment) const {
    return tracked_segment < anticipation_.size() ? &anticipation_[tracked_segment] : nullptr;
  }
  /// The plan reset() made from the measured start (plan_from_start), used on
  /// tracked segment start_segment() until the run leaves it; null if none.
  const AnticipatedCurvature* start_plan() const { return start_plan_ ? &*start_plan_ : nullptr; }
  std::size_t start_segment() const { return start_segment_; }
  /// Why the last reset() did or did not plan a join, and what its solve
  /// cost: a stack that bounds the time of a re-engagement reads it here.
  const StartPlanReport& start_plan_report() const { return start_report_; }

 protected:
  SteeringDecision steer(const Measurement& m, const PathProgress& progress, double motion_sign) noexcept override;
  void on_reset(const Measurement& m, const PathProgress& progress) override;

 private:
  /// The checks of on_reset() before a solve: kPlanned means "solve".
  StartPlanOutcome start_plan_outcome(const Measurement& m, const PathProgress& progress) const;
  std::vector<double> plan_steer_defect(const AnticipatedCurvature& plan, const PathSegment& segment) const;

  PredictiveParams p_;
  std::unique_ptr<LateralLaw> law_;
  TrailerLateralStage stage_;
  KinematicPrediction model_;
  std::unique_ptr<SteeringMinimiser> minimiser_;
  PredictiveSteering predictive_;
  PredictiveSteering::Horizon horizon_;          ///< used moving forward
  PredictiveSteering::Horizon reverse_horizon_;  ///< used moving backward
  /// plan_steering_feed_forward: per tracked segment, on its profile's
  /// samples, the plan's steering less Algorithm 1's on the plan; empty
  /// where there is no plan or no feed-forward.
  std::vector<std::vector<double>> plan_steer_defect_rad_;
  std::vector<AnticipatedCurvature> anticipation_;  ///< one per segment, or empty
  std::optional<AnticipatedCurvature> start_plan_;  ///< from the measured start, or empty
  std::size_t start_segment_ = 0;
  StartPlanReport start_report_;
  bool correcting_ = false;
};

}  // namespace hitchpilot
