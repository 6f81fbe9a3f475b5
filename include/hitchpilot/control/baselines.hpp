#pragma once
// The classical peers the paper compares with, behind the same Controller
// interface (via TrackingController, so the speed profile, gear changes and
// safe stops are identical for every controller):
//
//  - pure-pursuit, stanley: the classic laws on the tractor alone. Forward
//    they track the path with the tractor (rear axle for pure pursuit, front
//    axle for Stanley); in reverse the rear axle leads and is steered as a
//    car reverses. They ignore the trailer, so on the trailer's path they
//    off-track forward and are expected to jackknife in reverse.
//  - pure-pursuit-trailer, stanley-trailer: the same laws "extended to
//    articulated systems" (Pradalier and Usher 2008; Evestedt, Ljungqvist and
//    Axehill 2016): the law, applied to the trailer, gives a reference
//    articulation, and an inner hitch-angle loop turns it into steering.
//    The inner loop is a proportional law made exact by feedback
//    linearisation of phi' (algorithm.md section 1):
//      kappa = (sin(phi)/L2 + sign(v) k_phi (phi_ref - phi)) / (1 + (M/L2) cos(phi))
//    so that d(phi)/ds = k_phi (phi_ref - phi) in both gears.

#include <memory>
#include <optional>
#include <string_view>

#include "hitchpilot/control/tracking_controller.hpp"

namespace hitchpilot {

struct BaselineParams {
  TrackingParams tracking;
  /// Pure-pursuit look-ahead distance. Empty: 2 L1 for the tractor laws,
  /// L2 for the trailer laws (docs/peer-tuning.md).
  std::optional<double> lookahead_m;
  /// Stanley gain k in delta = -th_e - atan(k e / (|v| + v_soft)), 1/s.
  double stanley_gain_per_s = 0.5;
  double stanley_soft_speed_mps = 0.3;
  /// Stanley gain of stanley-trailer, 1/s. Empty: |v| / (2 L2) (damping 0.7).
  std::optional<double> stanley_trailer_gain_per_s;
  /// Inner hitch-angle loop gain, per metre of travel. Empty: 3 / L1
  /// (docs/peer-tuning.md).
  std::optional<double> hitch_gain_per_m;
  /// Limit on the reference articulation. Empty: as the paper's method derives it.
  std::optional<double> max_reference_articulation_rad;
};

/// "pure-pursuit", "stanley", "pure-pursuit-trailer" or "stanley-trailer";
/// nullptr for another name. Throws std::invalid_argument for bad parameters.
std::unique_ptr<TrackingController> make_baseline_controller(std::string_view name, const VehicleGeometry& g,
                                                             const Path& path, const BaselineParams& params);

}  // namespace hitchpilot
