#include "hitchpilot/lateral/lateral_law.hpp"

#include <algorithm>
#include <cmath>

namespace hitchpilot {

RearWheelFeedbackLaw::RearWheelFeedbackLaw(double settle_distance_m, double approach_max_rad)
    : k_e_(1.0 / (settle_distance_m * settle_distance_m)), k_th_(2.0 / settle_distance_m),
      approach_max_rad_(approach_max_rad) {}

double RearWheelFeedbackLaw::travel_curvature(const LateralInput& in) const {
  const double e = in.at_point.lateral_error_m;
  const double th = in.at_point.heading_error_rad;
  const double kp =
      in.anticipation ? in.anticipation->curvature_at(in.at_point.s_m + in.feed_forward_lead_m)
                      : in.at_point.curvature_per_m;
  // Near the centre of curvature the feed-forward term diverges: keep it bounded.
  const double denom = std::max(1.0 - kp * e, 0.2);
  // feed_forward is written out in each branch: computed before them, its
  // cos(th) is fused with the sin(th) below into a sincos, which costs the
  // default (approach-angle) branch more than the cos alone.
  if (approach_max_rad_ <= 0.0) {
    const double feed_forward = kp * std::cos(th) / denom;
    const double sinc = std::abs(th) < 1e-6 ? 1.0 : std::sin(th) / th;
    return feed_forward - k_th_ * th - k_e_ * sinc * e;
  }
  // The same linearisation written as a heading target, -k_e e / k_th near
  // the path, saturated at the approach angle: far from the path the law
  // asks for a steady approach rather than a heading it would overshoot.
  const double feed_forward = kp * std::cos(th) / denom;
  const double slope = k_e_ / k_th_;
  const double th_ref = -approach_max_rad_ * std::tanh(slope * e / approach_max_rad_);
  return feed_forward - k_th_ * (th - th_ref);
}

CurvatureBasedLaw::CurvatureBasedLaw(double target_distance_m, double lookahead_m)
    : target_distance_m_(target_distance_m), lookahead_m_(lookahead_m) {}

double CurvatureBasedLaw::travel_curvature(const LateralInput& in) const {
  const Projection& p = in.at_point;
  // Target on the local tangent, d ahead of the projection; in the frame of
  // the travelling point it sits at (d cos th + e sin th, -d sin th - e cos th)
  // rotated by the heading error (th) and shifted by the lateral error (e).
  const double e = p.lateral_error_m, th = p.heading_error_rad, d = target_distance_m_;
  const double fx = d * std::cos(th) + (-e) * std::sin(th);
  const double fy = -d * std::sin(th) + (-e) * std::cos(th);
  const double dist2 = fx * fx + fy * fy;
  const double pursuit = 2.0 * fy / std::max(dist2, 1e-9);
  const Projection ahead = in.segment->at(p.s_m + lookahead_m_);
  const double mean_curvature = wrap_angle(ahead.heading_rad - p.heading_rad) / lookahead_m_;
  return pursuit + mean_curvature;
}

double GuidePointLaw::travel_curvature(const LateralInput& in) const {
  const double l = in.control_lead_m;
  if (l < 0.05) return fallback_.travel_curvature(in);
  const double e = in.at_point.lateral_error_m;
  // Beyond +-60 deg of heading error the linearisation's gain 1/cos blows up;
  // steer at the bound, which still turns the point toward the path.
  const double th = std::clamp(in.at_point.heading_error_rad, -1.05, 1.05);
  return -(e / lambda_m_ + std::sin(th)) / (l * std::cos(th));
}

std::unique_ptr<LateralLaw> make_lateral_law(std::string_view name, double scale_m, double approach_max_rad) {
  if (name == "rear-wheel-feedback") return std::make_unique<RearWheelFeedbackLaw>(scale_m, approach_max_rad);
  if (name == "guide-point") return std::make_unique<GuidePointLaw>(scale_m, approach_max_rad);
  if (name == "curvature-based") return std::make_unique<CurvatureBasedLaw>(scale_m, 0.5 * scale_m);
  return nullptr;
}

TrailerLateralStage::TrailerLateralStage(const VehicleGeometry& g, const LateralLaw& law,
                                         double max_articulation_rad)
    : g_(g), law_(&law), limit_rad_(max_articulation_rad) {}

double TrailerLateralStage::desired_articulation(const LateralInput& in) const {
  // The unicycle's travel heading turns with the body in both gears, but per
  // metre of travel a reversing trailer's body curvature has the other sign.
  double travel_curvature;
  if (in.anticipation && in.anticipation->planned()) {
    // The law holds the control point to the plan's feasible offset from the
    // path, not to the path (anticipation.hpp).
    LateralInput planned = in;
    const AnticipatedCurvature::PlannedOffset d = in.anticipation->offset_at(in.at_point.s_m);
    planned.at_point.lateral_error_m -= d.offset_m;
    planned.at_point.heading_error_rad -= d.heading_rad;
    travel_curvature = law_->travel_curvature(planned);
  } else {
    travel_curvature = law_->travel_curvature(in);
  }
  const double body_curvature = in.travel_sign * travel_curvature;
  const double phi = steady_state_articulation(g_, body_curvature);
  return std::clamp(phi, -limit_rad_, limit_rad_);
}

}  // namespace hitchpilot
