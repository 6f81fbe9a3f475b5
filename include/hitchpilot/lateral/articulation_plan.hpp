#pragma once
// A feasible articulation plan for a path beyond the controller's reach (an
// extension of the paper's f_lat, docs/controller.md "Planning beyond
// reach"). Where a path's curvature changes faster than full steering can
// change the articulation, no controller keeps the trailer on it; the
// anticipation (anticipation.hpp) then asks for the articulation early, but
// the trailer still runs off the path while the articulation lags, by up to
// a quarter of a metre on the paper's docking turn. Solving once, offline,
// for the tractor curvature along the segment that keeps the trailer closest
// to the path (within the steering and articulation limits) tells the
// feed-forward to over-articulate before the exit of a turn, the way a
// predictive controller would; the lateral law then holds the trailer to
// that planned, feasible deviation rather than fighting it.

#include <vector>

#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot {

/// Bound on the plan's travel-heading error: its Frenet model, in the arc
/// length of the path, degenerates as the heading error nears 90 deg.
inline constexpr double kPlanMaxHeadingRad = 1.2;

struct ArticulationPlanSettings {
  double gear = 1.0;                 ///< +1 forward, -1 backward
  double limit_rad = 0.8;            ///< |phi| at most, > 0
  double steer_fraction = 1.0;       ///< share of the tractor's curvature reach in (0, 1]
  double start_articulation_rad = 0.0;
  /// The trailer's offset and travel-heading error at s = 0 (the path's
  /// Projection convention); non-zero when the plan starts from where the
  /// vehicle is rather than on the path. |start_heading_rad| < kPlanMaxHeadingRad.
  double start_offset_m = 0.0;
  double start_heading_rad = 0.0;
  /// Largest change of the road-wheel angle per metre of the trailer's
  /// travel, from the steering rate limit at the cruise speed (rad/m); 0: none.
  double max_steer_change_per_m = 0.0;
  /// Weight of the trailer's heading error against its lateral offset, in
  /// metres per radian: the cost is the integral of e^2 + (w psi)^2 over s.
  double heading_weight_m = 0.5;
  /// Smoothness: (w dkappa_1/ds)^2 is added, w in m^3, so that the plan is a
  /// steering the predictive stage can follow rather than bang-bang.
  double smoothness_m3 = 0.02;
  int max_iterations = 200;  ///< IPOPT's iteration limit: a plan not converged within it is not used
};

/// The plan on a grid of `step_m`, index 0 at the segment's start.
struct ArticulationPlan {
  bool solved = false;  ///< false: no usable plan (nothing to plan, or IPOPT failed); the vectors are empty
  double step_m = 0.0;
  std::vector<double> articulation_rad;     ///< phi(s)
  std::vector<double> offset_m;             ///< trailer axle's offset left of the travel direction
  std::vector<double> heading_offset_rad;   ///< trailer's travel heading minus the path's
  std::vector<double> tractor_curvature_per_m;
  /// IPOPT's iterations, also of a failed solve.
  int iterations = 0;
  /// Wall clock of the whole solve, also of a failed one (a diagnostic; not part of the result).
  double solve_time_ms = 0.0;
  /// IPOPT was called (if it could not start, iterations and solve_time_ms
  /// are 0). false: nothing to plan (fewer than 3 grid nodes, a start
  /// outside the model, bad steps).
  bool attempted = false;
};

/// Plans the trailer axle's motion along a segment whose travel curvature
/// (d travel heading / ds, the knot convention) is `path_curvature_per_m[i]`
/// at s = i * table_step_m: the kinematic model (algorithm.md, section 1) in
/// the path's Frenet frame, the tractor curvature as the control within
/// +-steer_fraction * kappa_max and its road-wheel angle changing by at most
/// max_steer_change_per_m per metre, |phi| <= limit_rad, e, psi and phi
/// given at s = 0 (start_offset_m, start_heading_rad, start_articulation_rad), solved by IPOPT on a grid of about
/// plan_step_m. Allocates; deterministic for the same input.
ArticulationPlan plan_articulation(const VehicleGeometry& g, const std::vector<double>& path_curvature_per_m,
                                   double table_step_m, double plan_step_m, const ArticulationPlanSettings& s);

}  // namespace hitchpilot
