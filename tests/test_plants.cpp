// The dynamic plant (docs/plants.md): tyre model, agreement with the
// kinematic model where it must hold, departure where it must not, the
// pedal-level speed loop, multi-axle scrub, determinism, measurement
// imperfections, and the paper's scenarios with the default controller.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>

#include "hitchpilot/io/scenario_json.hpp"
#include "hitchpilot/plant/dynamic_plant.hpp"
#include "hitchpilot/plant/mujoco_plant.hpp"
#include "hitchpilot/plant/tire.hpp"
#include "hitchpilot/sim/measurement.hpp"
#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

std::string scenario_path(const std::string& name) {
  return std::string(HITCHPILOT_SOURCE_DIR) + "/scenarios/" + name + ".json";
}

double distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m); }

struct Gap {
  double tractor_m = 0, trailer_m = 0, articulation_rad = 0;
};

// Drives both plants with the same open-loop commands; largest gaps.
template <class SteerFn, class P = DynamicPlant>
Gap open_loop_gap(const VehicleGeometry& g, const DynamicPlantSettings& ds, double speed, double duration,
                  SteerFn steer) {
  KinematicPlant kin(g, {});
  P dyn(g, ds);
  kin.reset({}, 0.0, speed);
  dyn.reset({}, 0.0, speed);
  Gap gap;
  const double dt = 0.02;
  for (int k = 0; k * dt < duration; ++k) {
    const PlantCommand c{steer(k * dt), speed};
    kin.advance(c, dt);
    dyn.advance(c, dt);
    const VehicleState a = kin.state(), b = dyn.state();
    gap.tractor_m = std::max(gap.tractor_m, distance(a.tractor(), b.tractor()));
    gap.trailer_m = std::max(gap.trailer_m, distance(trailer_axle_pose(g, a), trailer_axle_pose(g, b)));
    gap.articulation_rad = std::max(gap.articulation_rad, std::abs(a.articulation_rad - b.articulation_rad));
  }
  return gap;
}

}  // namespace

TEST(Tire, FialaIsLinearWhenSmallAndSaturatesAtMuFz) {
  const double c = 80000.0, mu_fz = 9000.0;
  EXPECT_NEAR(fiala_lateral_force(1e-5, c, mu_fz), -c * 1e-5, 1e-3 * c * 1e-5);
  EXPECT_GT(fiala_lateral_force(-0.01, c, mu_fz), 0.0);
  EXPECT_DOUBLE_EQ(fiala_lateral_force(1.0, c, mu_fz), -mu_fz);
  const double s_sl = 3.0 * mu_fz / c;
  EXPECT_NEAR(fiala_lateral_force(s_sl * (1 - 1e-9), c, mu_fz), -mu_fz, 1e-3);
  // Monotonic up to saturation.
  double prev = 0.0;
  for (double s = 0.001; s < 1.2 * s_sl; s += 0.001) {
    const double f = -fiala_lateral_force(s, c, mu_fz);
    EXPECT_GE(f, prev - 1e-9);
    prev = f;
  }
}

TEST(Tire, CorneringStiffnessIsDegressiveInLoad) {
  TireParams p;
  const double c1 = axle_cornering_stiffness(p, 5000, 2), c2 = axle_cornering_stiffness(p, 20000, 2);
  EXPECT_NEAR(c1, p.cornering_coefficient * 5000, 0.05 * p.cornering_coefficient * 5000);
  EXPECT_GT(c2, c1);
  EXPECT_LT(c2 / 20000, c1 / 5000);  // less stiffness per newton when loaded
  // The blend keeps the slip finite at standstill.
  EXPECT_TRUE(std::isfinite(blended_slip(p, 0.0, 0.1)));
}

TEST(DynamicPlant, ResetReproducesTheStateItIsGiven) {
  const VehicleGeometry g;
  DynamicPlant p(g, {});
  const VehicleState s{3.0, -2.0, 0.7, 0.25};
  p.reset(s, 0.1, 1.0);
  EXPECT_NEAR(p.state().x_m, s.x_m, 1e-12);
  EXPECT_NEAR(p.state().y_m, s.y_m, 1e-12);
  EXPECT_NEAR(p.state().heading_rad, s.heading_rad, 1e-12);
  EXPECT_NEAR(p.state().articulation_rad, s.articulation_rad, 1e-12);
  EXPECT_NEAR(p.speed_mps(), 1.0, 1e-12);
  EXPECT_NEAR(p.steer_rad(), 0.1, 1e-12);
}

TEST(DynamicPlant, MatchesTheKinematicModelAtLowSpeedAndSmallSteering) {
  const VehicleGeometry g;  // the paper's pickup and 6.3 m trailer
  const auto steer = [](double t) { return 0.15 * std::sin(2.0 * kPi * t / 12.0); };
  const Gap fwd = open_loop_gap(g, {}, 1.0, 40.0, steer);
  EXPECT_LT(fwd.tractor_m, 0.05) << "tractor";
  EXPECT_LT(fwd.trailer_m, 0.05) << "trailer";
  EXPECT_LT(fwd.articulation_rad, 0.01);
  // Reversing, over a stretch short enough for the open loop to stay bounded
  // (6 m: the gaps are 3 mm and 1.5 mrad). The tractor's path does not
  // depend on the trailer; the trailer and articulation gaps do, and a
  // trailer 20 % longer in one of the models would open them to 4 cm and
  // 6.5 mrad.
  const Gap rev = open_loop_gap(g, {}, -1.0, 6.0, [](double t) { return 0.05 * std::sin(t); });
  EXPECT_LT(rev.tractor_m, 0.01);
  EXPECT_LT(rev.trailer_m, 0.01);
  EXPECT_LT(rev.articulation_rad, 0.003);
  // Loaded tridem semi-trailer geometry too.
  VehicleGeometry semi;
  semi.tractor_wheelbase_m = 3.8, semi.trailer_wheelbase_m = 8.2, semi.hitch_offset_m = -0.3;
  DynamicPlantSettings ss;
  ss.preset = "semi-trailer";
  const Gap s = open_loop_gap(semi, ss, 1.0, 40.0, steer);
  // The tridem's scrub moment pushes the tractor a little: centimetres still.
  EXPECT_LT(s.tractor_m, 0.10);
  EXPECT_LT(s.trailer_m, 0.10);
}

TEST(DynamicPlant, DepartsFromTheKinematicModelAtSpeedWithLargeSteering) {
  const VehicleGeometry g;
  DynamicPlantSettings ds;
  const auto steer = [](double t) { return t < 1.0 ? 0.0 : 0.25; };
  const Gap fast = open_loop_gap(g, ds, 9.0, 6.0, steer);
  // Tyre slip: the tractor runs wide of the kinematic circle, the trailer
  // off-tracks differently, by metres rather than centimetres.
  EXPECT_GT(fast.tractor_m, 0.5);
  EXPECT_GT(fast.trailer_m, 0.5);
  EXPECT_GT(fast.articulation_rad, 0.02);
  DynamicPlant p(g, ds);
  p.reset({}, 0.0, 9.0);
  for (int k = 0; k < 200; ++k) p.advance({0.25, 9.0}, 0.02);
  EXPECT_GT(p.max_slip_angle_rad(), 0.03);  // slip angles of degrees, not milliradians
  // The same path (same distance) at 1 m/s departs an order of magnitude less.
  const Gap slow = open_loop_gap(g, ds, 1.0, 54.0, [](double t) { return t < 9.0 ? 0.0 : 0.25; });
  EXPECT_LT(slow.tractor_m, 0.1 * fast.tractor_m) << slow.tractor_m << " vs " << fast.tractor_m;
  EXPECT_LT(slow.trailer_m, 0.1 * fast.trailer_m) << slow.trailer_m << " vs " << fast.trailer_m;
}

// The linear single-track tractor-semitrailer in steady turning (small
// angles, linear tyres F = C alpha, no longitudinal forces): per body, the
// lateral force balance against m omega U and the yaw moment about the CG,
// with the hitch force H between them. Unknowns: the tractor's lateral
// velocity at its rear axle v, the articulation phi, the yaw rate omega and
// H, for a steering angle delta at speed U. Solved by Gaussian elimination.
struct LinearSteadyState {
  double v_mps, phi_rad, omega_radps;
};
LinearSteadyState linear_steady_state(const VehicleGeometry& g, const DynamicParams& p, double delta, double U) {
  const double L1 = g.tractor_wheelbase_m, L2 = g.trailer_wheelbase_m, M = g.hitch_offset_m;
  const double Cf = axle_cornering_stiffness(p.tire, p.fz_front, p.tyres_front);
  const double Cr = axle_cornering_stiffness(p.tire, p.fz_rear, p.tyres_rear);
  const double Ct = axle_cornering_stiffness(p.tire, p.fz_trailer_axle, p.tyres_trailer);
  // Slips: front delta - (v + omega L1) / U, rear -v / U, trailer axle
  // -(v - omega M + phi U - omega L2) / U (the hitch's lateral velocity seen
  // in the trailer's frame, minus the trailer's yaw over L2).
  double A[4][5] = {
      // tractor lateral: Ff + Fr + H = m1 omega U
      {-(Cf + Cr) / U, 0.0, -Cf * L1 / U - p.m1 * U, 1.0, -Cf * delta},
      // tractor yaw about its CG (a1 ahead of the rear axle, the hitch M behind it)
      {(-(L1 - p.a1) * Cf + p.a1 * Cr) / U, 0.0, -(L1 - p.a1) * Cf * L1 / U, -(M + p.a1), -(L1 - p.a1) * Cf * delta},
      // trailer lateral: Ft - H = m2 omega U
      {-Ct / U, -Ct, Ct * (M + L2) / U - p.m2 * U, -1.0, 0.0},
      // trailer yaw about its CG (c2 ahead of the axle)
      {p.c2 * Ct / U, p.c2 * Ct, -p.c2 * Ct * (M + L2) / U, -(L2 - p.c2), 0.0},
  };
  for (int c = 0; c < 4; ++c) {
    int pivot = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::abs(A[r][c]) > std::abs(A[pivot][c])) pivot = r;
    std::swap(A[c], A[pivot]);
    for (int r = 0; r < 4; ++r) {
      if (r == c) continue;
      const double f = A[r][c] / A[c][c];
      for (int k = c; k < 5; ++k) A[r][k] -= f * A[c][k];
    }
  }
  return {A[0][4] / A[0][0], A[1][4] / A[1][1], A[2][4] / A[2][2]};
}

TEST(DynamicPlant, SteadyTurningMatchesTheLinearSingleTrackModel) {
  // Held steering at a steady speed, the plant settles on a circle whose
  // departure from the kinematic one (tyre slip: the trailer runs at a slip
  // angle and articulates less, the tractor understeers slightly) is the
  // linear model's. Each departure is taken from its own model's kinematic
  // limit: the plant's from the exact kinematic circle, the linear model's
  // from its small-angle one (it is fed tan(delta), so the tractor's limits
  // agree). At about 0.4 m/s^2 of lateral acceleration, at three speeds (the
  // m omega U terms grow with speed); rolling resistance off, so no drawbar
  // force turns into lateral force.
  const VehicleGeometry g;
  const double L1 = g.tractor_wheelbase_m, L2 = g.trailer_wheelbase_m, M = g.hitch_offset_m;
  DynamicPlantSettings ds;
  ds.rolling_resistance = 0.0;
  for (const auto& [U, delta] : {std::pair{5.0, 0.05}, std::pair{6.5, 0.03}, std::pair{8.0, 0.02}}) {
    SCOPED_TRACE(U);
    DynamicPlant plant(g, ds);
    ASSERT_EQ(plant.params().trailer_axles, 1);  // as the linear model has it
    plant.reset({}, delta, U);
    const double dt = 0.02;
    for (int k = 0; k < 3000; ++k) plant.advance({delta, U}, dt);  // 60 s
    const double h0 = plant.state().heading_rad;
    for (int k = 0; k < 250; ++k) plant.advance({delta, U}, dt);  // 5 s more
    const double omega = (plant.state().heading_rad - h0) / (250 * dt);
    const double phi = plant.state().articulation_rad;
    ASSERT_NEAR(plant.speed_mps(), U, 1e-3 * U);
    // The exact kinematic circle: the rear axle on radius R1, the hitch M
    // behind it on Rh, the trailer axle L2 behind the hitch.
    const double R1 = L1 / std::tan(delta), Rh = std::hypot(R1, M);
    const double omega_kin = U / R1, phi_kin = std::atan(M / R1) + std::asin(L2 / Rh);
    const LinearSteadyState lin = linear_steady_state(g, plant.params(), std::tan(delta), U);
    const double phi_kin_lin = omega_kin * (M + L2) / U;  // the linear model's own limit
    const double dphi = phi - phi_kin, dphi_lin = lin.phi_rad - phi_kin_lin;
    const double domega = omega - omega_kin, domega_lin = lin.omega_radps - omega_kin;
    std::printf("U %.1f m/s, steer %.2f rad: yaw rate %.6f rad/s (kinematic %.6f; departure %.2e, linear %.2e), "
                "articulation %.5f rad (kinematic %.5f; departure %.2e, linear %.2e)\n",
                U, delta, omega, omega_kin, domega, domega_lin, phi, phi_kin, dphi, dphi_lin);
    // The trailer's slip takes several percent off the articulation. What
    // the linear model drops adds up to about 3 % of that departure (Fiala's
    // curvature about 1.6 % of the force at these slips, the low-speed slip
    // blend 0.2 to 0.5 %, second-order angles about phi^2): held to 10 %.
    EXPECT_LT(dphi, -0.02 * phi_kin);
    EXPECT_NEAR(dphi, dphi_lin, 0.10 * std::abs(dphi_lin));
    // The tractor is nearly neutral: its yaw departure is the small
    // difference of front and rear slips, where the dropped terms weigh as
    // much as the kept ones; it understeers, within twice the linear model's.
    EXPECT_LT(domega_lin, 0.0);
    EXPECT_LT(domega, 0.0);
    EXPECT_GT(domega, 2.0 * domega_lin);
  }
}

TEST(DynamicPlant, TandemAndTridemAxlesScrub) {
  VehicleGeometry g;
  g.trailer_wheelbase_m = 6.3;
  for (int axles : {2, 3}) {
    DynamicPlantSettings ds;
    ds.trailer_axles = axles;
    ds.axle_spread_m = 1.2;
    DynamicPlant p(g, ds);
    p.reset({}, 0.3, 1.0);
    for (int k = 0; k < 2000; ++k) p.advance({0.3, 1.0}, 0.02);
    const auto& slip = p.axle_slip_angles_rad();
    ASSERT_EQ(slip.size(), static_cast<std::size_t>(2 + axles));
    // In a steady turn the leading and trailing axles slip in opposite
    // directions: the group fights itself (scrub).
    EXPECT_LT(slip[2] * slip.back(), 0.0) << axles << " axles";
    EXPECT_GT(std::abs(slip[2] - slip.back()), 0.01);
  }
}

TEST(DynamicPlant, SpeedLoopFollowsTheTargetAndStopsWithoutOvershoot) {
  const VehicleGeometry g;
  for (const char* preset : {"pickup", "semi-trailer", "farm-trailer"}) {
    DynamicPlantSettings ds;
    ds.preset = preset;
    KinematicPlant kin(g, {});
    DynamicPlant dyn(g, ds);
    kin.reset({}, 0.0, 0.0);
    dyn.reset({}, 0.0, 0.0);
    // A speed profile like the controller's: up at 0.4 m/s^2, cruise, down to 0 and hold.
    double v = 0.0, max_err = 0.0, min_speed_after_stop = 0.0;
    bool stopped = false;
    for (int k = 0; k < 2000; ++k) {
      const double t = k * 0.02;
      const double target = t < 12.0 ? 1.5 : 0.0;
      v += std::clamp(target - v, -0.4 * 0.02, 0.4 * 0.02);
      kin.advance({0.0, v}, 0.02);
      dyn.advance({0.0, v}, 0.02);
      if (t > 2.0 && t < 12.0) max_err = std::max(max_err, std::abs(dyn.speed_mps() - v));
      if (v == 0.0) stopped = true;
      if (stopped) min_speed_after_stop = std::min(min_speed_after_stop, dyn.speed_mps());
    }
    EXPECT_LT(max_err, 0.05) << preset;
    EXPECT_LT(std::abs(dyn.state().x_m - kin.state().x_m), 0.02) << preset << ": stopping position";
    EXPECT_GT(min_speed_after_stop, -0.002) << preset << ": rolls back";
    EXPECT_LT(std::abs(dyn.speed_mps()), 1e-3) << preset;
  }
}

TEST(DynamicPlant, ReversesAtACuspWithoutOvershoot) {
  const VehicleGeometry g;
  KinematicPlant kin(g, {});
  DynamicPlant dyn(g, {});
  kin.reset({}, 0.0, 1.0);
  dyn.reset({}, 0.0, 1.0);
  double v = 1.0, max_x_kin = 0.0, max_x_dyn = 0.0;
  for (int k = 0; k < 1500; ++k) {
    const double t = k * 0.02;
    const double target = t < 5.0 ? 1.0 : (t < 12.0 ? 0.0 : -1.0);
    v += std::clamp(target - v, -0.4 * 0.02, 0.4 * 0.02);
    kin.advance({0.1, v}, 0.02);
    dyn.advance({0.1, v}, 0.02);
    max_x_kin = std::max(max_x_kin, kin.state().x_m);
    max_x_dyn = std::max(max_x_dyn, dyn.state().x_m);
  }
  EXPECT_LT(std::abs(max_x_dyn - max_x_kin), 0.02);
}

TEST(DynamicPlant, SteeringHasLagRateLimitAndSaturation) {
  const VehicleGeometry g;
  DynamicPlant p(g, {});
  p.reset({}, 0.0, 1.0);
  p.advance({1.0, 1.0}, 0.02);
  EXPECT_LE(p.steer_rad(), g.max_steer_rate_radps * 0.02 + 1e-12);
  for (int k = 0; k < 200; ++k) p.advance({1.0, 1.0}, 0.02);
  EXPECT_NEAR(p.steer_rad(), g.max_steer_rad, 1e-6);
  // A small step is lag-limited: after one time constant about 63 %.
  p.reset({}, 0.0, 1.0);
  const double lag = p.params().steer_lag_s;
  p.advance({0.01, 1.0}, lag);
  EXPECT_NEAR(p.steer_rad(), 0.01 * (1 - std::exp(-1.0)), 1e-4);
}

TEST(DynamicPlant, PresetsAndOverridesResolve) {
  const VehicleGeometry g;
  for (const char* preset : {"pickup", "semi-trailer", "farm-trailer"}) {
    DynamicPlantSettings s;
    s.preset = preset;
    const DynamicParams p = resolve_dynamic_params(g, s);
    EXPECT_GT(p.fz_front, 0.0) << preset;
    EXPECT_GT(p.fz_rear, 0.0) << preset;
    EXPECT_NEAR(p.fz_front + p.fz_rear + p.fz_trailer_axle * p.trailer_axles, (p.m1 + p.m2) * 9.81, 1e-6);
    // Static moments. The trailer about its axle centre: the hitch carries
    // m2 g c2 / L2. The tractor about its rear axle: the hitch load, M behind
    // it, lifts the front. A sum check alone would pass a wrong split.
    const double L1 = g.tractor_wheelbase_m, L2 = g.trailer_wheelbase_m, M = g.hitch_offset_m;
    EXPECT_NEAR(p.fz_hitch * L2, p.m2 * 9.81 * p.c2, 1e-6 * p.m2 * 9.81 * L2) << preset;
    EXPECT_NEAR(p.fz_trailer_axle * p.trailer_axles, p.m2 * 9.81 - p.fz_hitch, 1e-6 * p.m2 * 9.81) << preset;
    EXPECT_NEAR(p.fz_front * L1, p.m1 * 9.81 * p.a1 - p.fz_hitch * M, 1e-6 * p.m1 * 9.81 * L1) << preset;
  }
  DynamicPlantSettings s;
  s.payload_mass_kg = 0.0;
  s.trailer_axles = 2;
  EXPECT_EQ(resolve_dynamic_params(g, s).trailer_axles, 2);
  s.trailer_axles = 4;
  EXPECT_THROW(resolve_dynamic_params(g, s), std::invalid_argument);
  s = {};
  s.preset = "tank";
  EXPECT_THROW(resolve_dynamic_params(g, s), std::invalid_argument);
}

// --- measurement imperfections

TEST(Measurement, GaussianSourceIsFixedBySeedAndStandard) {
  GaussianSource a(42), b(42), c(43);
  double sum = 0, sq = 0;
  const int n = 200000;
  bool differs = false;
  for (int i = 0; i < n; ++i) {
    const double x = a.next();
    ASSERT_EQ(x, b.next());
    if (x != c.next()) differs = true;
    sum += x, sq += x * x;
  }
  EXPECT_TRUE(differs);
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sq / n, 1.0, 0.02);
}

TEST(Measurement, ChannelDelaysByWholePeriods) {
  MeasurementSettings s;
  s.delay_s = 0.06;
  MeasurementChannel ch(s, 0.02);
  EXPECT_EQ(ch.delay_steps(), 3);
  for (int k = 0; k < 10; ++k) {
    Measurement m;
    m.time_s = k * 0.02;
    m.state.x_m = k;
    const Measurement out = ch.observe(m);
    EXPECT_EQ(out.state.x_m, std::max(0, k - 3));
    EXPECT_EQ(out.time_s, m.time_s);
  }
  ActuationDelay act(0.04, 0.02, {0.0, 0.0});
  EXPECT_EQ(act.push({1.0, 1.0}).steer_rad, 0.0);
  EXPECT_EQ(act.push({2.0, 1.0}).steer_rad, 0.0);
  EXPECT_EQ(act.push({3.0, 1.0}).steer_rad, 1.0);
}

TEST(Measurement, NoisyRunsAreReproducibleAndGradedOnTheTruth) {
  Scenario sc = io::load_scenario_file(scenario_path("line-backward"));
  sc.duration_s = 40.0;
  const RunResult clean = run_scenario(sc, "", "dynamic");
  sc.measurement.position_noise_m = 0.02;
  sc.measurement.heading_noise_rad = 0.002;
  sc.measurement.articulation_noise_rad = 0.002;
  sc.measurement.delay_s = 0.04;
  sc.measurement.actuation_delay_s = 0.02;
  sc.measurement.seed = 7;
  const RunResult a = run_scenario(sc, "", "dynamic"), b = run_scenario(sc, "", "dynamic");
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    ASSERT_EQ(a.trace[i].state.x_m, b.trace[i].state.x_m);
    ASSERT_EQ(a.trace[i].steer_command_rad, b.trace[i].steer_command_rad);
  }
  sc.measurement.seed = 8;
  const RunResult c = run_scenario(sc, "", "dynamic");
  bool differs = false;
  for (std::size_t i = 0; i < std::min(a.trace.size(), c.trace.size()); ++i)
    differs = differs || a.trace[i].steer_command_rad != c.trace[i].steer_command_rad;
  EXPECT_TRUE(differs);
  // The trace holds the true pose: it is smooth, not noisy.
  double max_jump = 0.0;
  for (std::size_t i = 1; i < a.trace.size(); ++i)
    max_jump = std::max(max_jump, std::abs(a.trace[i].state.y_m - a.trace[i - 1].state.y_m));
  EXPECT_LT(max_jump, 0.03);
  // The errors are those of the true pose: on this line along -x, travelled
  // toward -x, the lateral error (left of travel positive) is -y of the
  // true control point, the heading error the trailer's heading (reversing,
  // the body faces +x along it).
  const double offset = sc.predictive.tracking.control_offset_m;
  double worst_lateral = 0.0, worst_heading = 0.0;
  for (const TraceRow& row : a.trace) {
    const Pose2 cp = trailer_point_pose(sc.vehicle, row.state, offset);
    worst_lateral = std::max(worst_lateral, std::abs(row.lateral_error_m - -cp.y_m));
    worst_heading = std::max(worst_heading, std::abs(row.heading_error_rad - wrap_angle(cp.heading_rad)));
  }
  EXPECT_LT(worst_lateral, 1e-9);
  EXPECT_LT(worst_heading, 1e-9);
  EXPECT_FALSE(a.summary.jackknifed);
  EXPECT_NE(clean.trace.back().steer_command_rad, a.trace.back().steer_command_rad);
}

TEST(Measurement, NoImperfectionLeavesTheKinematicLoopUnchanged) {
  // A channel with nothing configured is the identity, bit for bit, and so
  // is an actuation delay of zero.
  MeasurementChannel channel(MeasurementSettings{}, 0.02);
  ActuationDelay actuation(0.0, 0.02, {0.1, 0.2});
  for (int k = 0; k < 50; ++k) {
    const Measurement truth{0.02 * k, {0.3 * k, -0.1 * k, 0.01 * k, 0.02 * std::sin(0.1 * k)}, 0.5, -0.05 * k};
    const Measurement seen = channel.observe(truth);
    EXPECT_EQ(seen.time_s, truth.time_s);
    EXPECT_EQ(seen.state.x_m, truth.state.x_m);
    EXPECT_EQ(seen.state.y_m, truth.state.y_m);
    EXPECT_EQ(seen.state.heading_rad, truth.state.heading_rad);
    EXPECT_EQ(seen.state.articulation_rad, truth.state.articulation_rad);
    EXPECT_EQ(seen.speed_mps, truth.speed_mps);
    EXPECT_EQ(seen.steer_rad, truth.steer_rad);
    const PlantCommand applied = actuation.push({0.01 * k, 1.0 - 0.01 * k});
    EXPECT_EQ(applied.steer_rad, 0.01 * k);
    EXPECT_EQ(applied.speed_mps, 1.0 - 0.01 * k);
  }
  // The run is then the bare loop written out here: the controller sees the
  // plant's state and its commands reach the plant unchanged.
  const Scenario sc = io::load_scenario_file(scenario_path("circle-forward"));
  ASSERT_FALSE(sc.measurement.active());
  const RunResult run = run_scenario(sc);
  const Path path(sc.path);
  auto controller = make_controller(sc, path);
  KinematicPlant plant(sc.vehicle, sc.kinematic);
  plant.reset(initial_state(sc), sc.start.steer_rad, 0.0);
  controller->reset({0.0, plant.state(), plant.speed_mps(), plant.steer_rad()});
  ASSERT_GT(run.trace.size(), 100u);
  for (std::size_t k = 0; k < run.trace.size(); ++k) {
    const TraceRow& row = run.trace[k];
    ASSERT_EQ(row.state.x_m, plant.state().x_m) << "row " << k;
    ASSERT_EQ(row.state.y_m, plant.state().y_m) << "row " << k;
    ASSERT_EQ(row.state.articulation_rad, plant.state().articulation_rad) << "row " << k;
    const Command cmd =
        controller->step({static_cast<double>(k) * sc.control_period_s, plant.state(), plant.speed_mps(), plant.steer_rad()});
    ASSERT_EQ(row.steer_command_rad, cmd.steer_rad) << "row " << k;
    ASSERT_EQ(row.speed_command_mps, cmd.speed_mps) << "row " << k;
    plant.advance({cmd.steer_rad, cmd.speed_mps}, sc.control_period_s);
  }
  EXPECT_LE(run.summary.lateral_error.steady_state, 0.005);
}

// --- the paper's scenarios on the dynamic plant, default controller

// The paper's BeamNG figures, which issue 4 sets as the limits on these plants.
void expect_paper_limits(const RunSummary& s, const std::string& scenario) {
  EXPECT_TRUE(s.reached_end) << scenario << ": " << s.end_reason;
  EXPECT_FALSE(s.jackknifed) << scenario;
  if (scenario == "line-backward") {
    EXPECT_LE(s.lateral_error.steady_state, 0.03) << scenario;
  } else if (scenario == "docking") {
    EXPECT_LE(s.lateral_error.final_abs, 0.05) << scenario;
    EXPECT_LE(s.heading_error.final_abs, 0.01) << scenario;
  } else {
    EXPECT_LE(s.lateral_error.steady_state, 0.02) << scenario;
    EXPECT_LE(s.heading_error.steady_state, 0.03) << scenario;
  }
}

// Every paper scenario on both plants (the docking turn is where a loaded
// trailer pushes the tractor: the controller's speed command ramps from its
// own previous command, so that overspeed is braked rather than followed).
class PaperScenarioOnPlant : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(PaperScenarioOnPlant, MeetsTheIssueLimits) {
  const auto& [plant, scenario] = GetParam();
  expect_paper_limits(run_scenario(io::load_scenario_file(scenario_path(scenario)), "", plant).summary, scenario);
}

INSTANTIATE_TEST_SUITE_P(Paper, PaperScenarioOnPlant,
                         ::testing::Combine(::testing::Values("dynamic", "mujoco"),
                                            ::testing::Values("line-backward", "circle-forward", "circle-backward",
                                                              "docking")),
                         [](const auto& info) {
                           std::string n = std::get<0>(info.param) + "_" + std::get<1>(info.param);
                           for (char& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

// --- the MuJoCo plant (kept short: MuJoCo runs ~30x real time here)

namespace {
DynamicPlantSettings mujoco_settings() {
  DynamicPlantSettings s;
  s.step_s = 0.002;  // what make_plant uses by default
  return s;
}
}  // namespace

TEST(MujocoPlant, BuildsOneToThreeTrailerAxles) {
  const VehicleGeometry g;
  for (int axles = 1; axles <= 3; ++axles) {
    DynamicPlantSettings s;
    s.trailer_axles = axles;
    s.axle_spread_m = 1.0;
    const std::string xml = mujoco_vehicle_xml(g, resolve_dynamic_params(g, s), 0.002);
    std::size_t n = 0;
    for (std::size_t at = xml.find("name=\"spin_t"); at != std::string::npos; at = xml.find("name=\"spin_t", at + 1)) ++n;
    EXPECT_EQ(n, static_cast<std::size_t>(2 * axles));
    s.step_s = 0.002;
    MujocoPlant p(g, s);  // MuJoCo accepts the model
    p.reset({1.0, 2.0, 0.5, 0.1}, 0.0, 0.0);
    EXPECT_NEAR(p.state().x_m, 1.0, 1e-9);
    EXPECT_NEAR(p.state().articulation_rad, 0.1, 1e-9);
  }
}

TEST(MujocoPlant, MatchesTheKinematicModelAtLowSpeedAndSmallSteering) {
  const VehicleGeometry g;
  auto steer = [](double t) { return 0.15 * std::sin(2.0 * kPi * t / 12.0); };
  const Gap gap = open_loop_gap<decltype(steer), MujocoPlant>(g, mujoco_settings(), 1.0, 20.0, steer);
  EXPECT_LT(gap.tractor_m, 0.05);
  EXPECT_LT(gap.trailer_m, 0.05);
  EXPECT_LT(gap.articulation_rad, 0.01);
}

TEST(MujocoPlant, DepartsFromTheKinematicModelAtSpeedWithLargeSteering) {
  const VehicleGeometry g;
  auto steer = [](double t) { return t < 1.0 ? 0.0 : 0.25; };
  const Gap gap = open_loop_gap<decltype(steer), MujocoPlant>(g, mujoco_settings(), 9.0, 4.0, steer);
  EXPECT_GT(gap.tractor_m, 0.5);
  EXPECT_GT(gap.trailer_m, 0.5);
}


TEST(MujocoPlant, SettlesWhereTheDynamicPlantDoesInASteadyTurn) {
  // 40 s at 1 m/s and 0.3 rad. The two models of tyre and hitch are written
  // independently (MuJoCo's contacts; the Fiala single track) and settle
  // within 2 mrad of each other, both 17 mrad below the kinematic
  // equilibrium (the tyres slip). The hitch offset's side moves that
  // equilibrium by 28 mrad: a MuJoCo model with its hitch on the wrong side
  // of the rear axle fails here; the open-loop checks above barely see it.
  auto settle = [](Plant& p) {
    p.reset({}, 0.3, 1.0);
    for (int k = 0; k < 2000; ++k) p.advance({0.3, 1.0}, 0.02);
    return p.state().articulation_rad;
  };
  const VehicleGeometry g;
  DynamicPlantSettings s;
  DynamicPlant dyn(g, s);
  VehicleGeometry flipped = g;
  flipped.hitch_offset_m = -g.hitch_offset_m;
  DynamicPlant dyn_flipped(flipped, s);
  s.step_s = 0.002;
  MujocoPlant mj(g, s);
  const double d = settle(dyn), d_flipped = settle(dyn_flipped), m = settle(mj);
  ASSERT_GT(std::abs(d - d_flipped), 0.02);
  EXPECT_NEAR(m, d, 0.005) << "the hitch on the other side gives " << d_flipped;
  const double kappa = std::tan(0.3) / g.tractor_wheelbase_m;
  EXPECT_NEAR(equilibrium_tractor_curvature(g, d), kappa, 0.05 * kappa);
}

TEST(MujocoPlant, TurnsAtACuspWhereTheSpeedRampPutsIt) {
  // 8 s forward at 1 m/s, then reverse: the kinematic plant turns where the
  // speed ramp puts it. The speed loop feeds the rolling resistance forward;
  // MuJoCo's contacts roll without loss, so until each wheel was given the
  // resistance the loop's integrator had to cancel the feed-forward, and
  // where it changes sign at the cusp the rig overshot: 26 mm at c_rr 0.01,
  // and more the larger c_rr.
  auto turning_x = [](Plant& p) {
    p.reset({}, 0.0, 0.0);
    double x_max = -1e9;
    for (int k = 0; k < 700; ++k) {
      p.advance({0.0, k < 400 ? 1.0 : -1.0}, 0.02);
      x_max = std::max(x_max, p.state().x_m);
    }
    return x_max;
  };
  const VehicleGeometry g;
  KinematicPlant kin(g, {});
  const double x_kin = turning_x(kin);
  for (const double c_rr : {0.01, 0.05}) {
    DynamicPlantSettings s;
    s.step_s = 0.002;
    s.rolling_resistance = c_rr;
    MujocoPlant mj(g, s);
    EXPECT_NEAR(turning_x(mj), x_kin, 0.005) << "c_rr " << c_rr;
  }
}

TEST(MujocoPlant, KeepsTimeWhateverTheControlPeriod) {
  // 25 ms is not a whole number of 2 ms steps, 1 ms is shorter than one:
  // rounded to whole steps the model ran 4 % fast at 25 ms and twice as
  // fast at 1 ms. 4 s at 1 m/s in a slow turn: the same distance either way.
  auto drive = [](double dt_s) {
    DynamicPlantSettings two_ms;
    two_ms.step_s = 0.002;
    MujocoPlant p(VehicleGeometry{}, two_ms);
    p.reset({}, 0.0, 1.0);
    const int n = static_cast<int>(std::lround(4.0 / dt_s));
    for (int k = 0; k < n; ++k) p.advance({0.1, 1.0}, dt_s);
    return p.state();
  };
  const VehicleState ref = drive(0.02);
  EXPECT_NEAR(ref.x_m, 4.0, 0.1);
  for (double dt : {0.025, 0.003, 0.001}) {
    const VehicleState s = drive(dt);
    EXPECT_NEAR(s.x_m, ref.x_m, 0.005) << dt;
    EXPECT_NEAR(s.y_m, ref.y_m, 0.005) << dt;
    EXPECT_NEAR(s.articulation_rad, ref.articulation_rad, 0.002) << dt;
  }
  // Steps beyond 5 ms are refused, naming the field.
  try {
    DynamicPlantSettings ten_ms;
    ten_ms.step_s = 0.01;
    MujocoPlant p(VehicleGeometry{}, ten_ms);
    FAIL() << "accepted a 10 ms step";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("plant.step:", 0), 0u) << e.what();
  }
}

TEST(MujocoPlant, TheSameScenarioGivesTheSameTraceToTheBit) {
  // Determinism through the third-party engine too: two runs of one
  // scenario, each with its own MuJoCo model and data, row by row.
  Scenario sc = io::load_scenario_file(scenario_path("docking"));
  sc.duration_s = 20.0;
  const RunResult a = run_scenario(sc, "", "mujoco"), b = run_scenario(sc, "", "mujoco");
  ASSERT_EQ(a.trace.size(), b.trace.size());
  ASSERT_GT(a.trace.size(), 900u);
  for (std::size_t k = 0; k < a.trace.size(); ++k) {
    const TraceRow &x = a.trace[k], &y = b.trace[k];
    ASSERT_EQ(x.state.x_m, y.state.x_m) << "row " << k;
    ASSERT_EQ(x.state.y_m, y.state.y_m) << "row " << k;
    ASSERT_EQ(x.state.heading_rad, y.state.heading_rad) << "row " << k;
    ASSERT_EQ(x.state.articulation_rad, y.state.articulation_rad) << "row " << k;
    ASSERT_EQ(x.speed_mps, y.speed_mps) << "row " << k;
    ASSERT_EQ(x.steer_command_rad, y.steer_command_rad) << "row " << k;
  }
  // And it moved: the trace is not that of a rig standing still.
  EXPECT_GT(std::abs(a.trace.back().state.x_m - a.trace.front().state.x_m), 5.0);
}

TEST(MujocoPlant, ContactCreepAtTheStopDoesNotHoldOffTheEnd) {
  // Stopped, the tridem semi-trailer's speed reading creeps at about
  // +-1.2 mm/s on MuJoCo's soft contacts, above the 1 mm/s stop threshold:
  // the run stood 2 mm from the end until its duration ran out before the
  // settle window kept to a wider band once started.
  Scenario sc = io::load_scenario_file(scenario_path("semi-trailer-dock"));
  sc.plant = "mujoco";
  sc.dynamic.preset = "semi-trailer";
  sc.dynamic.trailer_axles = 3;
  sc.dynamic.axle_spread_m = 1.31;
  sc.dynamic.payload_mass_kg = 0.0;
  const RunSummary s = run_scenario(sc).summary;
  EXPECT_TRUE(s.reached_end) << s.end_reason;
  EXPECT_LE(s.end_distance_m, 0.05);
  EXPECT_LT(s.sim_time_s, 150.0);
}

TEST(EveryPlant, RefusesAnIntervalThatIsNotAForwardStepAndChangesNothing) {
  // A negative interval ran a plant backwards, a NaN made its state NaN, a
  // huge one overflowed its substep count (undefined behaviour).
  const Scenario sc;
  for (const std::string& name : plant_names()) {
    SCOPED_TRACE(name);
    auto p = make_plant(sc, name);
    p->reset({}, 0.1, 1.0);
    p->advance({0.1, 1.0}, 0.02);
    const VehicleState before = p->state();
    const double speed = p->speed_mps(), steer = p->steer_rad();
    for (const double dt : {0.0, -0.02, std::nan(""), double{INFINITY}, kMaxAdvanceS * 1.01, 1e300}) {
      try {
        p->advance({0.2, 1.0}, dt);
        ADD_FAILURE() << "advanced by " << dt;
      } catch (const std::invalid_argument& e) {
        EXPECT_EQ(std::string(e.what()).rfind("dt_s: ", 0), 0u) << e.what();
      }
      EXPECT_EQ(p->state().x_m, before.x_m) << dt;
      EXPECT_EQ(p->state().articulation_rad, before.articulation_rad) << dt;
      EXPECT_EQ(p->speed_mps(), speed) << dt;
      EXPECT_EQ(p->steer_rad(), steer) << dt;
    }
  }
}
