// The kinematic model against independent truths: the closed-form circular
// steady state, a much finer integrator of another kind, and the sign of the
// articulation dynamics forward and in reverse.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "hitchpilot/control/measurement_filter.hpp"
#include "hitchpilot/plant/plant.hpp"
#include "hitchpilot/vehicle/kinematic_model.hpp"
#include "hitchpilot/vehicle/steering_actuator.hpp"

using namespace hitchpilot;

namespace {

VehicleGeometry paper() { return VehicleGeometry{}; }
VehicleGeometry fifth_wheel() { return {3.8, 10.0, -0.5, 0.6, 0.5, {}}; }
VehicleGeometry ball_hitch() { return {2.6, 2.4, 1.2, 0.6, 0.7, {}}; }

VehicleState integrate_rk4(const VehicleGeometry& g, VehicleState s, double v, double kappa, double t, double dt) {
  const int n = static_cast<int>(std::round(t / dt));
  for (int i = 0; i < n; ++i) s = rk4_step(g, s, v, kappa, dt);
  return s;
}

class EveryGeometry : public ::testing::TestWithParam<VehicleGeometry> {};

}  // namespace

TEST_P(EveryGeometry, CircularSteadyStateMatchesClosedForm) {
  const VehicleGeometry g = GetParam();
  const double steer = 0.2;
  const double kappa = std::tan(steer) / g.tractor_wheelbase_m;
  const double R1 = 1.0 / kappa;
  // Forward, the articulation converges to its equilibrium: drive long enough.
  VehicleState s = integrate_rk4(g, {}, 1.0, kappa, 400.0, 0.01);
  ASSERT_NEAR(articulation_rate(g, s.articulation_rad, 1.0, kappa), 0.0, 1e-9);
  // Closed form: the rear axle circles around a centre at R1 to its left; the
  // hitch is at sqrt(R1^2 + M^2) from it and the trailer axle, whose velocity
  // is along the trailer, at sqrt(R1^2 + M^2 - L2^2).
  const Vec2 centre = s.tractor().position() + R1 * unit(s.heading_rad + 0.5 * kPi);
  const double R_hitch = std::sqrt(R1 * R1 + g.hitch_offset_m * g.hitch_offset_m);
  const double R2 = std::sqrt(R_hitch * R_hitch - g.trailer_wheelbase_m * g.trailer_wheelbase_m);
  EXPECT_NEAR(norm(hitch_pose(g, s).position() - centre), R_hitch, 1e-9);
  const Pose2 axle = trailer_axle_pose(g, s);
  EXPECT_NEAR(norm(axle.position() - centre), R2, 1e-6);
  // The trailer heading is tangent to its circle.
  EXPECT_NEAR(dot(unit(axle.heading_rad), axle.position() - centre), 0.0, 1e-6);
  // The library's steady-state maps agree with the simulated equilibrium.
  EXPECT_NEAR(s.articulation_rad, steady_state_articulation(g, 1.0 / R2), 1e-6);
  EXPECT_NEAR(steady_state_trailer_curvature(g, s.articulation_rad), 1.0 / R2, 1e-6);
  EXPECT_NEAR(equilibrium_tractor_curvature(g, s.articulation_rad), kappa, 1e-6);
}

TEST_P(EveryGeometry, Rk4AgreesWithAFineEulerIntegration) {
  const VehicleGeometry g = GetParam();
  for (double v : {1.0, -1.0}) {
    const VehicleState s0{1.0, -2.0, 0.3, 0.15};
    const double kappa = 0.08;
    const VehicleState coarse = integrate_rk4(g, s0, v, kappa, 5.0, 0.05);
    VehicleState fine = s0;
    for (int i = 0; i < 500000; ++i) fine = euler_step(g, fine, v, kappa, 1e-5);
    EXPECT_NEAR(coarse.x_m, fine.x_m, 2e-4) << "v=" << v;
    EXPECT_NEAR(coarse.y_m, fine.y_m, 2e-4) << "v=" << v;
    EXPECT_NEAR(coarse.heading_rad, fine.heading_rad, 2e-5) << "v=" << v;
    EXPECT_NEAR(coarse.articulation_rad, fine.articulation_rad, 2e-5) << "v=" << v;
  }
}

TEST_P(EveryGeometry, Rk4IsFourthOrder) {
  const VehicleGeometry g = GetParam();
  const VehicleState s0{0.0, 0.0, 0.0, 0.3};
  const VehicleState ref = integrate_rk4(g, s0, -1.0, 0.1, 4.0, 0.0005);
  const double e1 = std::abs(integrate_rk4(g, s0, -1.0, 0.1, 4.0, 0.2).articulation_rad - ref.articulation_rad);
  const double e2 = std::abs(integrate_rk4(g, s0, -1.0, 0.1, 4.0, 0.1).articulation_rad - ref.articulation_rad);
  EXPECT_GT(e1 / e2, 12.0);  // 16 in theory
  EXPECT_LT(e1 / e2, 20.0);
}

TEST_P(EveryGeometry, ReversingAmplifiesArticulationForwardDampsIt) {
  const VehicleGeometry g = GetParam();
  const VehicleState s0{0.0, 0.0, 0.0, 0.1};
  EXPECT_LT(articulation_rate(g, 0.1, 1.0, 0.0), 0.0);
  EXPECT_GT(articulation_rate(g, 0.1, -1.0, 0.0), 0.0);
  const double forward = integrate_rk4(g, s0, 1.0, 0.0, 3.0, 0.01).articulation_rad;
  const double backward = integrate_rk4(g, s0, -1.0, 0.0, 3.0, 0.01).articulation_rad;
  EXPECT_LT(std::abs(forward), 0.1);
  EXPECT_GT(std::abs(backward), 0.1);
  // phi' is increasing in kappa forward and decreasing in reverse (the
  // monotonicity the closed-form minimiser relies on).
  EXPECT_GT(articulation_rate(g, 0.2, 1.0, 0.1), articulation_rate(g, 0.2, 1.0, 0.05));
  EXPECT_LT(articulation_rate(g, 0.2, -1.0, 0.1), articulation_rate(g, 0.2, -1.0, 0.05));
}

TEST_P(EveryGeometry, PointPosesKeepTheirDistances) {
  const VehicleGeometry g = GetParam();
  const VehicleState s{3.0, -1.0, 0.7, -0.4};
  EXPECT_NEAR(norm(hitch_pose(g, s).position() - s.tractor().position()), std::abs(g.hitch_offset_m), 1e-12);
  EXPECT_NEAR(norm(trailer_axle_pose(g, s).position() - hitch_pose(g, s).position()), g.trailer_wheelbase_m, 1e-12);
  EXPECT_NEAR(norm(tractor_front_axle_pose(g, s).position() - s.tractor().position()), g.tractor_wheelbase_m, 1e-12);
  EXPECT_NEAR(trailer_axle_pose(g, s).heading_rad, s.heading_rad - s.articulation_rad, 1e-12);
  // A point 1 m behind the axle is 1 m from it, on the trailer axis.
  const Pose2 rear = trailer_point_pose(g, s, -1.0);
  const Pose2 axle = trailer_axle_pose(g, s);
  EXPECT_NEAR(norm(rear.position() - axle.position()), 1.0, 1e-12);
  EXPECT_NEAR(cross(unit(axle.heading_rad), rear.position() - axle.position()), 0.0, 1e-12);
  // Building the state from the trailer pose gives back that pose.
  const VehicleState back = state_from_trailer(g, axle, s.articulation_rad);
  EXPECT_NEAR(back.x_m, s.x_m, 1e-12);
  EXPECT_NEAR(back.y_m, s.y_m, 1e-12);
  EXPECT_NEAR(back.heading_rad, s.heading_rad, 1e-12);
}

TEST_P(EveryGeometry, TrailerAxleMovesAlongItsBody) {
  // The trailer axle has no side slip: its velocity (finite difference) is
  // along the trailer heading, with the speed trailer_axle_speed() gives.
  const VehicleGeometry g = GetParam();
  const VehicleState s{0.0, 0.0, 0.2, 0.3};
  const double v = -1.0, kappa = 0.12, dt = 1e-6;
  const Pose2 a0 = trailer_axle_pose(g, s);
  const Pose2 a1 = trailer_axle_pose(g, rk4_step(g, s, v, kappa, dt));
  const Vec2 vel = (1.0 / dt) * (a1.position() - a0.position());
  EXPECT_NEAR(cross(unit(a0.heading_rad), vel), 0.0, 1e-5);
  EXPECT_NEAR(dot(unit(a0.heading_rad), vel), trailer_axle_speed(g, s.articulation_rad, v, kappa), 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Geometries, EveryGeometry,
                         ::testing::Values(paper(), fifth_wheel(), ball_hitch()));

TEST(Geometry, WithoutHitchOffsetTheSteadyStateIsAtanL2Kappa) {
  VehicleGeometry g;
  g.hitch_offset_m = 0.0;
  for (double k : {-0.1, -0.01, 0.0, 0.03, 0.12})
    EXPECT_NEAR(steady_state_articulation(g, k), std::atan(g.trailer_wheelbase_m * k), 1e-12);
}

TEST(Geometry, ReverseRecoverableArticulationIsWhereFullSteeringStopsHelping) {
  const VehicleGeometry g{2.0, 8.0, 0.3, 0.1, 0.5, {}};  // little steering, long trailer
  const double phi = reverse_recoverable_articulation(g);
  ASSERT_LT(phi, 0.5 * kPi);
  EXPECT_NEAR(articulation_rate(g, phi, -1.0, g.max_curvature_per_m()), 0.0, 1e-9);
  EXPECT_LT(articulation_rate(g, phi - 0.01, -1.0, g.max_curvature_per_m()), 0.0);
  EXPECT_GT(articulation_rate(g, phi + 0.01, -1.0, g.max_curvature_per_m()), 0.0);
  // The paper's vehicle can always turn its articulation back in reverse.
  EXPECT_DOUBLE_EQ(reverse_recoverable_articulation(VehicleGeometry{}), 0.5 * kPi);
}

TEST(Geometry, ValidateNamesTheField) {
  VehicleGeometry g;
  EXPECT_EQ(g.validate(), "");
  g.trailer_wheelbase_m = -1.0;
  EXPECT_EQ(g.validate().rfind("trailer_wheelbase", 0), 0u);
  g = VehicleGeometry{};
  g.max_steer_rad = std::nan("");
  EXPECT_EQ(g.validate().rfind("max_steer", 0), 0u);
}

TEST(Actuator, SteeringIsRateLimitedAndSaturated) {
  const VehicleGeometry g;
  EXPECT_NEAR(steer_toward(g, 0.0, 0.5, 0.1), 0.0698, 1e-12);
  EXPECT_NEAR(steer_toward(g, 0.0, -0.5, 0.1), -0.0698, 1e-12);
  EXPECT_NEAR(steer_toward(g, 0.58, 2.0, 0.1), 0.6, 1e-12);
  EXPECT_NEAR(steer_toward(g, 0.3, 0.31, 0.1), 0.31, 1e-12);
}

TEST(KinematicPlant, FollowsCommandsWithinActuatorLimits) {
  const VehicleGeometry g;
  KinematicPlant plant(g, {0.002, 1.0});
  plant.reset({}, 0.0, 0.0);
  plant.advance({0.6, 2.0}, 0.5);
  EXPECT_NEAR(plant.speed_mps(), 0.5, 1e-9);      // 1 m/s^2 for 0.5 s
  EXPECT_NEAR(plant.steer_rad(), 0.349, 1e-9);    // 0.698 rad/s for 0.5 s
  // Straight ahead at constant speed it drives exactly v t.
  plant.reset({}, 0.0, 1.0);
  plant.advance({0.0, 1.0}, 10.0);
  EXPECT_NEAR(plant.state().x_m, 10.0, 1e-9);
  EXPECT_NEAR(plant.state().y_m, 0.0, 1e-12);
}

// --- the controller's measurement filter (control/measurement_filter.hpp)

namespace {
Measurement on_arc(double t, double v, double steer, const VehicleGeometry& g) {
  // The model's own motion at constant speed and steering, finely integrated.
  const double k = std::tan(steer) / g.tractor_wheelbase_m;
  VehicleState x{0.0, 0.0, 0.0, 0.0};
  const double dt = 0.001;
  for (double s = 0.0; s + 1e-12 < t; s += dt) x = rk4_step(g, x, v, k, dt);
  return {t, x, v, steer};
}
}  // namespace

TEST(MeasurementFilter, PassesMotionTheModelExplainsAndAveragesNoise) {
  const VehicleGeometry g;
  MeasurementFilter f(g, 0.15);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  double raw_sq = 0.0, filtered_sq = 0.0, clean_worst = 0.0;
  MeasurementFilter clean(g, 0.15);
  int n = 0;
  for (int k = 0; k <= 500; ++k) {
    const Measurement truth = on_arc(0.02 * k, 1.0, 0.2, g);
    const Measurement c = clean.update(truth);
    clean_worst = std::max({clean_worst, std::abs(c.state.x_m - truth.state.x_m), std::abs(c.state.y_m - truth.state.y_m),
                            std::abs(c.state.heading_rad - truth.state.heading_rad),
                            std::abs(c.state.articulation_rad - truth.state.articulation_rad)});
    Measurement z = truth;
    z.state.heading_rad += noise(rng);
    const Measurement e = f.update(z);
    if (k > 50) {
      raw_sq += std::pow(z.state.heading_rad - truth.state.heading_rad, 2);
      filtered_sq += std::pow(e.state.heading_rad - truth.state.heading_rad, 2);
      ++n;
    }
  }
  // Euler over 20 ms against the true motion: under 0.1 mm (78 um at the
  // worst row), no lag.
  EXPECT_LT(clean_worst, 1e-4);
  // White noise through a first-order filter of gain a keeps a / (2 - a) of
  // its variance (0.081 at 0.15): the std at least halves.
  EXPECT_LT(std::sqrt(filtered_sq / n), 0.5 * std::sqrt(raw_sq / n));
}

TEST(MeasurementFilter, FollowsAJumpAndGainOnePassesThrough) {
  const VehicleGeometry g;
  MeasurementFilter f(g, 0.15), identity(g, 1.0);
  Measurement m{0.0, {0.0, 0.0, 0.0, 0.0}, 0.0, 0.0};
  f.update(m);
  m.state.y_m = 0.3;  // pushed sideways while standing
  Measurement e;
  for (int k = 1; k <= 50; ++k) {
    m.time_s = 0.02 * k;
    e = f.update(m);
    if (k == 1) EXPECT_NEAR(e.state.y_m, 0.045, 1e-12);  // one gain's share
  }
  EXPECT_NEAR(e.state.y_m, 0.3, 1e-3);  // 1 s later: (0.85)^50 of it left
  // A heading that counts turns stays on its branch: 7 rad measured against
  // an estimate of 0 (2 pi - 7 away) moves 0.15 of the wrapped gap from 7.
  m.state.heading_rad = 7.0;
  m.time_s = 1.02;
  EXPECT_NEAR(f.update(m).state.heading_rad, 7.0 + 0.85 * (2.0 * kPi - 7.0), 1e-9);
  m.time_s = 1.04;
  EXPECT_EQ(identity.update(m).state.heading_rad, 7.0);  // gain 1 passes it through
}
