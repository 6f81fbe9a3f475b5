#pragma once
// Tractor-trailer geometry and actuator limits, and the derived quantities
// that the controller and the plants share.

#include <optional>
#include <string>

#include "hitchpilot/core/pose.hpp"

namespace hitchpilot {

/// Geometry and limits of a tractor with one trailer (extended bicycle model).
///
/// Invariants (checked by validate()): every length > 0 except hitch_offset_m,
/// which is signed; max_steer_rad in (0, pi/2); max_steer_rate_radps > 0;
/// max_articulation_rad, when given, in (0, pi).
struct VehicleGeometry {
  double tractor_wheelbase_m = 2.93;  ///< L1: front axle to rear axle.
  double trailer_wheelbase_m = 6.30;  ///< L2: hitch point to trailer axle (group centre).
  /// M: rear-axle centre to hitch, > 0 behind the axle (ball hitch), < 0 ahead (fifth wheel).
  double hitch_offset_m = 0.14;
  double max_steer_rad = 0.6;          ///< Road-wheel steering saturation.
  double max_steer_rate_radps = 0.698; ///< Steering rate limit (paper: 40 deg/s).
  /// Largest articulation considered safe; beyond it the run counts as a
  /// jackknife. Empty: derived by default_max_articulation().
  std::optional<double> max_articulation_rad;

  /// Empty when valid, else the name of the first offending field and why.
  std::string validate() const;
  /// *this, or std::invalid_argument with validate()'s message: for
  /// constructors that derive parameters from the geometry before anything
  /// else would check it (a bad length must be named, not the parameter it spoils).
  const VehicleGeometry& checked() const;

  double max_curvature_per_m() const;
  /// The safe articulation range actually used (given or derived).
  double max_articulation() const;
};

/// The largest articulation from which reversing can still reduce |phi| with
/// the steering available: the root of |sin phi| = kappa_max (L2 + M cos phi),
/// or pi/2 when there is no root below it (reversing can always reduce phi).
double reverse_recoverable_articulation(const VehicleGeometry& g);

/// Default safe articulation range: the reverse-recoverable articulation,
/// capped at 80 deg (body contact of a typical tractor and trailer).
double default_max_articulation(const VehicleGeometry& g);

/// Articulation at which the trailer, in steady state, drives with curvature
/// trailer_curvature (signed, per metre of trailer forward travel). Exact for
/// any hitch offset: solves sin phi = k2 (L2 cos phi + M).
double steady_state_articulation(const VehicleGeometry& g, double trailer_curvature_per_m);

/// Tractor curvature that holds articulation phi constant (phi' = 0).
double equilibrium_tractor_curvature(const VehicleGeometry& g, double articulation_rad);

/// Trailer curvature (per metre of its forward travel) produced in steady state
/// at articulation phi. Inverse of steady_state_articulation.
double steady_state_trailer_curvature(const VehicleGeometry& g, double articulation_rad);

}  // namespace hitchpilot
