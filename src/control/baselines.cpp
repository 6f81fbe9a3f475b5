#include "hitchpilot/control/baselines.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "hitchpilot/control/predictive_trailer_controller.hpp"

namespace hitchpilot {

namespace {

// The reverse-recovery margin the paper's method keeps on phi_des: the same
// limit on the reference articulation keeps the comparison about the laws.
double default_reference_limit(const VehicleGeometry& g) {
  return *PredictiveParams{}.resolved(g).max_desired_articulation_rad;
}

// Pure-pursuit curvature of a point travelling with heading `travel_heading`
// toward `target`: 2 sin(alpha) / distance.
double pursuit_curvature(Vec2 from, double travel_heading, Vec2 target) {
  const Vec2 d = target - from;
  const double dist = std::max(norm(d), 1e-6);
  const double alpha = wrap_angle(std::atan2(d.y, d.x) - travel_heading);
  return 2.0 * std::sin(alpha) / dist;
}

// Stanley's heading correction for a point with errors (e, th_e) at speed |v|.
double stanley_angle(double e, double th_e, double speed_mps, double k, double soft) {
  const double speed = std::abs(speed_mps) + soft;
  // Standing with no softening (soft 0): the law's limit, a full correction
  // toward the path, or none on it (0/0 would be a NaN step() must refuse).
  if (speed == 0.0 && !std::isnan(k * e)) return -th_e - (k * e == 0.0 ? 0.0 : std::copysign(0.5 * kPi, k * e));
  return -th_e - std::atan(k * e / speed);
}

// The tractor-only laws: they track the path with a point of the tractor,
// projected by their own cursor (the base class projects the trailer's
// control point, which these laws do not look at).
class TractorLaw final : public TrackingController {
 public:
  enum class Kind { kPurePursuit, kStanley };
  TractorLaw(Kind kind, const VehicleGeometry& g, const Path& path, const BaselineParams& p)
      : TrackingController(g, path, p.tracking), kind_(kind), p_(p),
        lookahead_m_(p.lookahead_m ? *p.lookahead_m : 2.0 * g.tractor_wheelbase_m) {}
  std::string_view name() const override { return kind_ == Kind::kPurePursuit ? "pure-pursuit" : "stanley"; }

 protected:
  void on_reset(const Measurement&, const PathProgress&) override { segment_ = static_cast<std::size_t>(-1); }

  SteeringDecision steer(const Measurement& m, const PathProgress& progress, double motion_sign) noexcept override {
    const VehicleGeometry& g = geometry();
    const PathSegment& seg = progress.segment();
    const double travel_sign = sign_of(seg.direction());
    // Stanley forward looks at the front axle; everything else at the rear axle.
    const bool front = kind_ == Kind::kStanley && motion_sign > 0.0;
    const Pose2 ref = front ? tractor_front_axle_pose(g, m.state) : m.state.tractor();
    if (segment_ != progress.segment_index()) {
      segment_ = progress.segment_index();
      cursor_ = seg.project_global(ref.position(), ref.heading_rad).cursor;
    }
    const Projection p = seg.project_near(ref.position(), ref.heading_rad, cursor_);
    cursor_ = p.cursor;
    const double travel_heading = ref.heading_rad + (motion_sign < 0.0 ? kPi : 0.0);
    double travel_curvature = 0.0;
    if (kind_ == Kind::kPurePursuit) {
      const Vec2 target = seg.at(p.s_m + lookahead_m_).point;
      travel_curvature = pursuit_curvature(ref.position(), travel_heading, target);
    } else {
      // Stanley's angle is a road-wheel angle forward; reversing, the leading
      // rear axle turns the travel heading by that angle over a wheelbase.
      const double a = stanley_angle(p.lateral_error_m, p.heading_error_rad, m.speed_mps,
                                     p_.stanley_gain_per_s, p_.stanley_soft_speed_mps);
      travel_curvature = std::tan(std::clamp(a, -1.4, 1.4)) / g.tractor_wheelbase_m;
    }
    SteeringDecision d;
    d.steer_rad = std::atan(g.tractor_wheelbase_m * motion_sign * travel_curvature);
    d.gear = travel_sign;
    d.mode = travel_sign > 0 ? DrivingMode::kForward : DrivingMode::kBackward;
    return d;
  }

 private:
  Kind kind_;
  BaselineParams p_;
  double lookahead_m_;
  std::size_t segment_ = static_cast<std::size_t>(-1);
  PathCursor cursor_;
};

// The trailer-extended laws: outer law on the trailer's control point gives
// phi_ref, the inner hitch-angle loop gives the steering.
constexpr double kLookaheadPerTrailerWheelbase = 1.0;
constexpr double kHitchGainTimesWheelbase = 3.0;  // the inner loop's gain, 1/m, times L1

class TrailerCascade final : public TrackingController {
 public:
  enum class Kind { kPurePursuit, kStanley };
  TrailerCascade(Kind kind, const VehicleGeometry& g, const Path& path, const BaselineParams& p)
      : TrackingController(g, path, p.tracking), kind_(kind), p_(p),
        // The defaults come from a gain sweep on the committed random sweep
        // (kinematic-1000: fewest jackknifes, then most runs to the end, then
        // most within 5 cm), one geometry-scaled setting for every rig:
        // docs/peer-tuning.md, scripts/peer_tuning.sh.
        lookahead_m_(p.lookahead_m ? *p.lookahead_m : kLookaheadPerTrailerWheelbase * g.trailer_wheelbase_m),
        hitch_gain_(p.hitch_gain_per_m ? *p.hitch_gain_per_m : kHitchGainTimesWheelbase / g.tractor_wheelbase_m),
        phi_limit_(p.max_reference_articulation_rad ? *p.max_reference_articulation_rad
                                                    : default_reference_limit(g)) {}
  std::string_view name() const override {
    return kind_ == Kind::kPurePursuit ? "pure-pursuit-trailer" : "stanley-trailer";
  }

 protected:
  SteeringDecision steer(const Measurement& m, const PathProgress& progress, double motion_sign) noexcept override {
    const VehicleGeometry& g = geometry();
    const PathSegment& seg = progress.segment();
    const double travel_sign = sign_of(seg.direction());
    const Projection& p = progress.projection();
    const Pose2 cp = control_point(m.state);
    const double L2 = g.trailer_wheelbase_m;
    double travel_curvature = 0.0;
    if (kind_ == Kind::kPurePursuit) {
      const double travel_heading = cp.heading_rad + (travel_sign < 0.0 ? kPi : 0.0);
      travel_curvature = pursuit_curvature(cp.position(), travel_heading, seg.at(p.s_m + lookahead_m_).point);
    } else {
      // The trailer as a bicycle whose steering is the articulation: Stanley's
      // angle steers it over its wheelbase. Its errors are those of the axle,
      // which (unlike a car's front axle) the steering does not move sideways
      // directly, so the loop is second order: e'' + e'/L2 + k e/(|v| L2) = 0
      // per metre; the gain k = |v| / (2 L2) damps it at 0.7.
      const double k = p_.stanley_trailer_gain_per_s ? *p_.stanley_trailer_gain_per_s
                                                     : std::abs(p_.tracking.speed.cruise_mps) / (2.0 * L2);
      // With the path curvature fed forward (as practical Stanley
      // implementations do), a circle needs no standing error to be followed.
      const double a = std::atan(L2 * p.curvature_per_m) +
                       stanley_angle(p.lateral_error_m, p.heading_error_rad, m.speed_mps, k,
                                     p_.stanley_soft_speed_mps);
      travel_curvature = std::tan(std::clamp(a, -1.4, 1.4)) / L2;
    }
    const double phi_ref =
        std::clamp(steady_state_articulation(g, travel_sign * travel_curvature), -phi_limit_, phi_limit_);
    const double phi = m.state.articulation_rad;
    const double kappa = (std::sin(phi) / L2 + motion_sign * hitch_gain_ * (phi_ref - phi)) /
                         (1.0 + (g.hitch_offset_m / L2) * std::cos(phi));
    SteeringDecision d;
    d.steer_rad = std::atan(g.tractor_wheelbase_m * kappa);
    d.gear = travel_sign;
    d.mode = travel_sign > 0 ? DrivingMode::kForward : DrivingMode::kBackward;
    d.articulation_target_rad = phi_ref;
    return d;
  }

 private:
  Kind kind_;
  BaselineParams p_;
  double lookahead_m_, hitch_gain_, phi_limit_;
};

void check(bool ok, const char* field, const char* what) {
  if (!ok) throw std::invalid_argument(std::string(field) + ": " + what);
}

}  // namespace

std::unique_ptr<TrackingController> make_baseline_controller(std::string_view name, const VehicleGeometry& g,
                                                             const Path& path, const BaselineParams& p) {
  (void)g.checked();
  check(!p.lookahead_m || (std::isfinite(*p.lookahead_m) && *p.lookahead_m > 0.0), "lookahead", "must be > 0");
  check(std::isfinite(p.stanley_gain_per_s) && p.stanley_gain_per_s > 0.0, "stanley_gain", "must be > 0");
  check(std::isfinite(p.stanley_soft_speed_mps) && p.stanley_soft_speed_mps >= 0.0, "stanley_soft_speed",
        "must be >= 0");
  check(!p.hitch_gain_per_m || (std::isfinite(*p.hitch_gain_per_m) && *p.hitch_gain_per_m > 0.0), "hitch_gain",
        "must be > 0");
  check(!p.stanley_trailer_gain_per_s ||
            (std::isfinite(*p.stanley_trailer_gain_per_s) && *p.stanley_trailer_gain_per_s > 0.0),
        "stanley_trailer_gain", "must be > 0");
  // Above the vehicle's safe range it limits nothing the jackknife check does not.
  check(!p.max_reference_articulation_rad ||
            (std::isfinite(*p.max_reference_articulation_rad) && *p.max_reference_articulation_rad > 0.0),
        "max_reference_articulation", "must be > 0");
  using TL = TractorLaw;
  using TC = TrailerCascade;
  if (name == "pure-pursuit") return std::make_unique<TL>(TL::Kind::kPurePursuit, g, path, p);
  if (name == "stanley") return std::make_unique<TL>(TL::Kind::kStanley, g, path, p);
  if (name == "pure-pursuit-trailer") return std::make_unique<TC>(TC::Kind::kPurePursuit, g, path, p);
  if (name == "stanley-trailer") return std::make_unique<TC>(TC::Kind::kStanley, g, path, p);
  return nullptr;
}

}  // namespace hitchpilot
