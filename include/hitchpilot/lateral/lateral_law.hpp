#pragma once
// Stage one of the method (f_lat): a lateral law on the trailer. A law sees
// the trailer as a unicycle driving in the direction of travel and returns the
// curvature it wants that unicycle to drive; TrailerLateralStage turns that
// into the desired articulation through the exact steady state of the model.

#include <memory>
#include <string>
#include <string_view>

#include "hitchpilot/lateral/anticipation.hpp"
#include "hitchpilot/path/path.hpp"
#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot {

/// What a lateral law sees, all in the frame of travel.
struct LateralInput {
  Projection at_point;          ///< Projection of the control point.
  const PathSegment* segment = nullptr;  ///< For look-ahead queries; never null in a call.
  double travel_sign = 1.0;     ///< +1 forward, -1 backward.
  /// Distance of the control point ahead of the trailer axle in the direction
  /// of travel: > 0 when it leads (the trailer's rear, reversing), 0 at the axle.
  double control_lead_m = 0.0;
  /// When set, the curvature feed-forward of the laws that have one comes
  /// from this segment's anticipated profile instead of the path's curvature
  /// at the projection (anticipation.hpp). Not owned.
  const AnticipatedCurvature* anticipation = nullptr;
  /// Arc length ahead of the projection at which the anticipated feed-forward
  /// is read. The predictive stage sets it to one predicted step: the
  /// articulation asked for now is reached at the end of that step.
  double feed_forward_lead_m = 0.0;
};

/// A lateral law. Implementations are stateless and allocation-free in
/// travel_curvature(), so the predictive stage can call them at every
/// predicted step.
class LateralLaw {
 public:
  virtual ~LateralLaw() = default;
  virtual std::string_view name() const = 0;
  /// Desired curvature of the control point's motion, d(travel heading)/ds
  /// per metre of travel (positive: turn left as seen facing the travel).
  virtual double travel_curvature(const LateralInput& in) const = 0;
};

/// Samson's rear-wheel feedback on the trailer axle: exact for a unicycle
/// reference point, with curvature feed-forward.
/// kappa = k_p cos(th)/(1 - k_p e) - k_th th - k_e sinc(th) e, where the gains
/// put the linearised error on a critically damped response over distance:
/// e'' + (2/lambda) e' + (1/lambda^2) e = 0 (primes: d/ds).
/// With approach_max_rad > 0 the error term becomes a heading target that
/// saturates at that approach angle (same linearisation, no overshoot from a
/// large offset); 0 keeps Samson's law as published.
class RearWheelFeedbackLaw final : public LateralLaw {
 public:
  explicit RearWheelFeedbackLaw(double settle_distance_m, double approach_max_rad = 0.0);
  std::string_view name() const override { return "rear-wheel-feedback"; }
  double travel_curvature(const LateralInput& in) const override;

 private:
  double k_e_, k_th_, approach_max_rad_;
};

/// A curvature-based law after Lombard et al. (2020): pure-pursuit geometry
/// toward a target point on the path's local tangent, plus the mean path
/// curvature over a look-ahead arc (the heading change over that arc divided
/// by its length), which makes it exact on arcs of constant curvature.
/// Linearised on a line, e'' + (2/d) e' + (2/d^2) e = 0 (damping 0.707).
class CurvatureBasedLaw final : public LateralLaw {
 public:
  CurvatureBasedLaw(double target_distance_m, double lookahead_m);
  std::string_view name() const override { return "curvature-based"; }
  double travel_curvature(const LateralInput& in) const override;

 private:
  double target_distance_m_, lookahead_m_;
};

/// A guide-point law (input-output linearisation) for a control point that
/// leads the axle by l > 0 in the direction of travel. Its lateral error obeys
/// de/ds = sin(th) + l u cos(th) exactly, so u = -(e/lambda + sin th)/(l cos th)
/// gives de/ds = -e/lambda; the heading then settles to the sideslip the point
/// must have on a curve (sin th = -l kappa_path). For a control point at or
/// behind the axle (l < 5 cm) the zero dynamics are not stable and the law
/// falls back to rear-wheel feedback.
class GuidePointLaw final : public LateralLaw {
 public:
  GuidePointLaw(double settle_distance_m, double approach_max_rad)
      : lambda_m_(settle_distance_m), fallback_(settle_distance_m, approach_max_rad) {}
  std::string_view name() const override { return "guide-point"; }
  double travel_curvature(const LateralInput& in) const override;

 private:
  double lambda_m_;
  RearWheelFeedbackLaw fallback_;
};

/// Builds a law by name ("rear-wheel-feedback", "curvature-based",
/// "guide-point") with its distance scale; nullptr for an unknown name.
/// approach_max_rad: see RearWheelFeedbackLaw (used by the laws that have it).
std::unique_ptr<LateralLaw> make_lateral_law(std::string_view name, double distance_scale_m,
                                             double approach_max_rad = 0.0);

/// Maps the law's curvature to a desired articulation, limited to the safe range.
class TrailerLateralStage {
 public:
  TrailerLateralStage(const VehicleGeometry& g, const LateralLaw& law, double max_articulation_rad);
  /// phi_des for the given projection of the control point.
  double desired_articulation(const LateralInput& in) const;
  double limit_rad() const { return limit_rad_; }
  const LateralLaw& law() const { return *law_; }

 private:
  VehicleGeometry g_;
  const LateralLaw* law_;
  double limit_rad_;
};

}  // namespace hitchpilot
