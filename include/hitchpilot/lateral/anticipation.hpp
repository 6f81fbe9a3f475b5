#pragma once
// Anticipation of the articulation a path will need (an extension of the
// paper's f_lat, docs/controller.md). The lateral law's curvature
// feed-forward maps the path's curvature *here* to the steady-state
// articulation *here*; but the articulation cannot jump: per metre of travel
// it changes at most at the rate the tractor's full steering gives. Where the
// path's curvature changes faster than that (a docking turn), a trailer that
// starts building its articulation at the turn is late and swings out. This
// profile asks for the articulation early enough that the rate suffices.

#include <vector>

#include "hitchpilot/path/path.hpp"
#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot {

/// Fastest change of articulation per metre of travel in a gear, from the
/// kinematic model (algorithm.md, section 1) at full steering:
/// dphi/ds = g (kappa_1 (1 + (M/L2) cos phi) - sin(phi)/L2), g = +1 forward, -1 backward,
/// so rising phi at most at kappa_max (1 + (M/L2) cos phi) - g sin(phi)/L2 and
/// falling at kappa_max (1 + (M/L2) cos phi) + g sin(phi)/L2. Both >= 0.
struct ArticulationRates {
  double up_per_m = 0.0;
  double down_per_m = 0.0;
};
ArticulationRates max_articulation_rates(const VehicleGeometry& g, double articulation_rad, double gear);

/// The articulation that keeps the trailer exactly on a path whose body
/// curvature changes, for a hitch off the tractor's axle (M != 0): there the
/// trailer's curvature depends on the tractor's yaw rate as well as on phi,
///   kappa_b = (sin phi - M kappa_1 cos phi) / (L2 (cos phi + M kappa_1 sin phi)),
/// so while phi changes, the steady-state articulation of the curvature is
/// wrong by about M dphi/ds. Solving that for the tractor curvature kappa_1
/// and putting it into the model's dphi/ds gives an ODE in the arc length
/// whose solution is the articulation the path needs; it is unstable one way
/// (e-folding over |M|: forward with M > 0, reversing with M < 0) and is
/// integrated the other way, from the end where the path settles, so only the
/// bounded solution is kept. `body_curvature_per_m[i]` is the body curvature
/// at s = i * step_m (per metre of the body's forward motion); `gear` +1 or
/// -1. Returns one articulation per sample. With |M| below 2 cm, or where
/// the tractor cannot steer what is needed (the curvature is clamped to its
/// reach), it reduces to or stays near the steady state.
/// Below this hitch offset path_articulation_profile() is the steady state:
/// the correction, about M dphi/ds, stays under a few mrad on any path the
/// controller can follow, and the ODE gets stiff.
inline constexpr double kMinTransientHitchOffsetM = 0.02;

std::vector<double> path_articulation_profile(const VehicleGeometry& g,
                                              const std::vector<double>& body_curvature_per_m,
                                              double step_m, double gear);

/// Where the vehicle is when the controller is engaged, for a plan that
/// starts there rather than on the path: the tracked point's arc length on
/// the segment, its lateral and heading errors (Projection's convention) and
/// the articulation. The plan's first tractor curvature is free: it does not
/// start from the measured steering angle.
struct PlanStart {
  double s_m = 0.0;
  double offset_m = 0.0;
  double heading_rad = 0.0;
  double articulation_rad = 0.0;
};

/// The feed-forward curvature profile of one segment: at arc length s, the
/// travel curvature whose steady-state articulation is the articulation the
/// trailer must have at s so that, changing at rate_fraction of its fastest
/// rate, it meets the articulation the path needs at every point ahead
/// (clamped to the controller's articulation limit). That need is the
/// steady state of the path's curvature, or with hitch_transient the exact
/// articulation of path_articulation_profile(). Where the path asks for no
/// faster change than that and the hitch is on the axle, it is the path's
/// own curvature.
///
/// Built once per segment (allocates); curvature_at() is allocation-free,
/// O(1), and clamps s to the tables (the segment, and before it back to a
/// start behind it).
class AnticipatedCurvature {
 public:
  /// rate_fraction in [0, 1]: the share of the full-steering rate the
  /// anticipation may plan with (the rest stays for feedback); 0 plans no
  /// rise or fall ahead of the need.
  /// limit_rad: the articulation the controller asks for at most, > 0.
  /// plan_beyond_reach: where the profile cannot give the path's own
  /// articulation (the passes above change it, or the limit clips it), solve
  /// plan_articulation() for the segment instead and keep its articulation
  /// and its planned offsets (articulation_plan.hpp); on a solver failure the
  /// rate passes' profile stays.
  /// cruise_speed_mps > 0 bounds the plan's steering rate by
  /// rate_share * the vehicle's max_steer_rate at that speed (rate_share in
  /// (0, 1]: the rest of the rate stays for the feedback); 0 plans without
  /// that bound.
  /// start: plan from that state at its arc length, whether or not the
  /// segment is beyond reach (needs plan_beyond_reach and rate_fraction > 0);
  /// null: the plan, if any, starts on the path at s = 0. Before start->s_m
  /// the tables hold the plan's first values. A start more than the
  /// segment's length behind it is planned as if that far behind.
  /// plan_max_iterations >= 1: IPOPT's iteration limit for the plan.
  AnticipatedCurvature(const VehicleGeometry& g, const PathSegment& segment, double limit_rad,
                       double rate_fraction, bool hitch_transient = true, bool plan_beyond_reach = false,
                       double cruise_speed_mps = 0.0, const PlanStart* start = nullptr,
                       double rate_share = 1.0, int plan_max_iterations = 200);
  double curvature_at(double s_m) const;
  double articulation_at(double s_m) const;
  /// True when the profile is a plan with offsets from the path.
  bool planned() const { return !offset_m_.empty(); }
  /// The plan's offset left of the travel direction and its travel heading
  /// minus the path's, at arc length s_m; zeros unless planned(). Like the
  /// whole profile, the plan treats the point that tracks the path as the
  /// trailer axle: exact for a control point at the axle, and for one ahead
  /// or behind it the same profile is read at that point's own arc length.
  struct PlannedOffset {
    double offset_m = 0.0;
    double heading_rad = 0.0;
  };
  PlannedOffset offset_at(double s_m) const;
  /// The plan's road-wheel angle at arc length s_m (the tractor steering that
  /// drives the trailer along the plan, atan(L1 kappa_1)); 0 unless planned().
  double planned_steer_at(double s_m) const;
  /// The tables' samples: s = origin_m() + i * step_m() for i < samples().
  std::size_t samples() const { return articulation_rad_.size(); }
  double origin_m() const { return origin_m_; }
  double step_m() const { return step_m_; }
  /// The plan's own deviation from the path over the segment (its grid),
  /// zeros unless planned(); and the IPOPT solve, if one was made: its
  /// iterations and time also when it failed (attempted, not solved, not
  /// planned()).
  struct PlanSummary {
    double offset_rms_m = 0.0;
    double offset_max_m = 0.0;
    double max_steer_change_per_m = 0.0;  ///< road-wheel angle, rad per metre of travel
    int iterations = 0;
    double solve_time_ms = 0.0;  ///< a diagnostic, machine-dependent
    bool attempted = false;      ///< IPOPT was called for this profile
    bool solved = false;         ///< and converged: planned()
  };
  const PlanSummary& plan_summary() const { return plan_summary_; }

 private:
  double step_m_ = 0.1;
  double origin_m_ = 0.0;  ///< arc length of the tables' first sample (< 0 for a start behind the segment)
  std::vector<double> curvature_per_m_;  ///< travel curvature at s = origin_m_ + i * step_m_
  std::vector<double> articulation_rad_;
  std::vector<double> offset_m_;            ///< empty unless planned
  std::vector<double> heading_offset_rad_;  ///< empty unless planned
  std::vector<double> planned_steer_rad_;   ///< empty unless planned
  PlanSummary plan_summary_;
};

}  // namespace hitchpilot
