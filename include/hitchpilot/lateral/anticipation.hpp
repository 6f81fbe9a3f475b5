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

/// The feed-forward curvature profile of one segment: at arc length s, the
/// travel curvature whose steady-state articulation is the articulation the
/// trailer must have at s so that, changing at rate_fraction of its fastest
/// rate, it meets the steady-state articulation of every point ahead
/// (clamped to the controller's articulation limit). Where the path asks for
/// no faster change than that, it is the path's own curvature.
///
/// Built once per segment (allocates); curvature_at() is allocation-free,
/// O(1), and clamps s to the segment.
class AnticipatedCurvature {
 public:
  /// rate_fraction in (0, 1]: the share of the full-steering rate the
  /// anticipation may plan with (the rest stays for feedback).
  /// limit_rad: the articulation the controller asks for at most, > 0.
  AnticipatedCurvature(const VehicleGeometry& g, const PathSegment& segment, double limit_rad,
                       double rate_fraction);
  double curvature_at(double s_m) const;
  double articulation_at(double s_m) const;

 private:
  double step_m_ = 0.1;
  std::vector<double> curvature_per_m_;  ///< travel curvature at s = i * step_m_
  std::vector<double> articulation_rad_;
  double interpolate(const std::vector<double>& table, double s_m) const;
};

}  // namespace hitchpilot
