#pragma once
// Can this vehicle follow this path? A check before the run: curvature the
// trailer cannot hold, cusps that would need the articulation to change while
// the vehicle stands, and legs too short for the trailer to settle.
//
// Conventions (scenario-format.md): the path's curvature is d(heading)/ds with
// s increasing in the direction of travel and heading the trailer's body
// heading in both gears. The vehicle functions (steady_state_articulation and
// friends) take curvature per metre of the trailer's *forward* travel, so a
// backward segment's curvature changes sign on the way in.
//
// Off-axle control point (offset d along the trailer axis, > 0 towards the
// hitch): in steady state the trailer turns about a centre on its axle line,
// so the axle runs on a circle of radius R and the control point on one of
// radius sqrt(R^2 + d^2), both at the same yaw rate. The path's curvature
// kappa_p therefore needs the axle curvature kappa_p / sqrt(1 - (d kappa_p)^2),
// and no axle curvature gives |kappa_p| >= 1/|d|. Away from steady state
// (curvature changing along the path) this is the quasi-steady value, which
// is what "can be held" means here.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/path/path.hpp"
#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot {

enum class FindingSeverity {
  kWarning,  ///< The run may work, but the controller will not track this part as asked.
  kError,    ///< The vehicle physically cannot follow this part of the path.
};
const char* to_string(FindingSeverity s);

enum class FindingKind {
  kCurvatureBeyondVehicle,     ///< error: beyond the steady-state reach within the safe articulation
  kCurvatureBeyondController,  ///< warning: beyond the controller's articulation limit (its reverse reserve)
  kCuspArticulationJump,       ///< error: the two sides of a cusp need different articulations
  kShortLeg,                   ///< warning: a stretch in one gear (between gear changes) shorter than the trailer settles in
};

struct FeasibilityFinding {
  FindingSeverity severity = FindingSeverity::kWarning;
  FindingKind kind = FindingKind::kCurvatureBeyondController;
  std::size_t segment = 0;   ///< Index of the segment the finding is on.
  std::string field;         ///< Scenario field: "path[1]" or, for a cusp, "path[2].knots[0]".
  double s_m = 0.0;          ///< Arc length on the segment, in travel direction (the worst point).
  double value = 0.0;        ///< The path's number: |curvature| 1/m, articulation jump rad, or length m.
  double limit = 0.0;        ///< The limit it breaks, same unit.
  std::string message;       ///< Human-readable reason with the numbers (without the field).
};

struct FeasibilityReport {
  std::vector<FeasibilityFinding> findings;  ///< Errors and warnings, in path order.
  bool has_errors() const;
  /// The first error, or nullptr.
  const FeasibilityFinding* first_error() const;
};

struct FeasibilityOptions {
  /// Control point offset from the trailer axle, positive towards the hitch (scenario `control_point`).
  double control_offset_m = 0.0;
  /// Articulation the controller allows itself (PredictiveParams::max_desired_articulation_rad,
  /// which keeps half of the reverse restoring rate as reserve). Empty: the default
  /// controller's, PredictiveParams{}.resolved(g).
  std::optional<double> controller_articulation_limit_rad;
  /// Largest difference of the steady-state articulations either side of a cusp.
  /// Standing still, the articulation stays what it was; after the cusp the path asks
  /// for the other one at once. A mismatch dphi makes the trailer run at the wrong
  /// curvature (about dphi / L2) for roughly a trailer length while it is taken
  /// back, a lateral error of about dphi L2 / 2: 0.1 rad gives 0.3 m on the paper's
  /// 6.3 m trailer, about what the shipped maneuvers tolerate at a cusp.
  double cusp_articulation_tolerance_rad = 0.1;
  /// A leg (segments in one gear, between gear changes) shorter than this many trailer
  /// wheelbases warns. Driving forward, an articulation error decays over about one
  /// L2 of travel (linearised: dphi/ds = -phi / L2 + tractor curvature); reversing,
  /// the controller needs a comparable distance. Below that the trailer never
  /// reaches the path's curvature before the next stop.
  double settle_wheelbases = 1.0;
};

/// The options for a scenario's controller parameters: its control point and
/// the articulation limit PredictiveParams::resolved(g) derives (or was given).
/// Throws std::invalid_argument like resolved() for parameters out of range.
FeasibilityOptions feasibility_options(const VehicleGeometry& g, const PredictiveParams& params);

/// Largest |curvature| (1/m, of the trailer axle) the vehicle can hold in
/// steady state within its safe articulation range and its steering limit;
/// +infinity when the trailer can turn on the spot within that range.
double holdable_trailer_curvature(const VehicleGeometry& g);

/// Samples every segment (at least 16 and at most 64 points per spline piece,
/// about every L2 / 20, plus each knot) and checks curvature, cusps and leg
/// lengths. Bounded work: O(knots). Never throws for a built Path and a valid geometry.
FeasibilityReport check_feasibility(const Path& path, const VehicleGeometry& g, const FeasibilityOptions& options = {});

}  // namespace hitchpilot
