// The NMPC baseline (issue 3): its exact derivatives against finite
// differences, convergence forward and in reverse, the constraints along a
// closed loop, determinism, and the fallback when IPOPT fails.
//
// Closed loops run at a 0.05 s control period (the shipped scenarios use
// 0.02 s) to keep the suite well under 30 s on two cores; docs/nmpc.md has
// the 0.02 s results.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "hitchpilot/control/nmpc_controller.hpp"
#include "hitchpilot/sim/simulation.hpp"

using namespace hitchpilot;

namespace {

// ---- derivatives ------------------------------------------------------------

nmpc::Transcription make_transcription(bool curvature_corrected, double control_offset,
                                       double articulation_bound_rad = 1.0) {
  nmpc::Transcription::Config c;
  c.geometry = VehicleGeometry{};
  c.geometry.hitch_offset_m = 0.4;  // a visible off-axle hitch term
  c.steps = 5;
  c.step_s = 0.3;
  c.substeps = 2;
  c.control_offset_m = control_offset;
  c.articulation_bound_rad = articulation_bound_rad;
  c.curvature_corrected_errors = curvature_corrected;
  c.weights = {1.3, 2.1, 0.7, 4.5, 8.5, 2.5, 3.5};
  nmpc::Transcription tr(c);
  for (int k = 0; k < tr.steps(); ++k) tr.speeds()[static_cast<std::size_t>(k)] = -1.0 + 0.1 * k;
  for (int k = 0; k <= tr.steps(); ++k) {
    nmpc::ReferencePoint& r = tr.references()[static_cast<std::size_t>(k)];
    const double th = 0.2 + 0.05 * k;
    r.x_m = -0.8 * k + 0.3, r.y_m = 0.1 * k * k - 0.2;
    r.tx = -std::cos(th), r.ty = -std::sin(th);
    r.heading_rad = th;
    r.curvature_per_m = 0.08 - 0.01 * k;
    r.articulation_rad = 0.1 * std::sin(k);
  }
  tr.set_initial_state({0.5, 0.1, 0.15, 0.2, -0.1});
  return tr;
}

std::vector<double> random_point(const nmpc::Transcription& tr, std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(-2.0, 2.0), ang(-0.6, 0.6), rate(-0.5, 0.5);
  std::vector<double> w(static_cast<std::size_t>(tr.n()));
  for (int k = 0; k <= tr.steps(); ++k) {
    double* b = &w[static_cast<std::size_t>(nmpc::kBlock * k)];
    b[0] = pos(rng) - 0.8 * k, b[1] = pos(rng), b[2] = 0.2 + ang(rng), b[3] = ang(rng), b[4] = ang(rng);
    if (k < tr.steps()) b[5] = rate(rng);
  }
  return w;
}

// Dense constraint Jacobian and Lagrangian Hessian (symmetrised) from the
// transcription's sparse values.
std::vector<double> dense_jacobian(nmpc::Transcription& tr, const std::vector<double>& w) {
  const int n = tr.n(), m = tr.m(), nnz = tr.jacobian_nonzeros();
  std::vector<int> rows(static_cast<std::size_t>(nnz)), cols(static_cast<std::size_t>(nnz));
  std::vector<double> vals(static_cast<std::size_t>(nnz));
  tr.jacobian_structure(rows.data(), cols.data());
  tr.differentiate(w.data());
  tr.jacobian_values(vals.data());
  std::vector<double> J(static_cast<std::size_t>(n * m), 0.0);
  for (int i = 0; i < nnz; ++i) J[static_cast<std::size_t>(rows[i] * n + cols[i])] += vals[i];
  return J;
}

std::vector<double> gradient(nmpc::Transcription& tr, const std::vector<double>& w) {
  std::vector<double> g(static_cast<std::size_t>(tr.n()));
  tr.differentiate(w.data());
  tr.objective_gradient(g.data());
  return g;
}

// grad_w (sigma f + lambda^T c), the quantity whose Jacobian is the Hessian.
std::vector<double> lagrangian_gradient(nmpc::Transcription& tr, const std::vector<double>& w, double sigma,
                                        const std::vector<double>& lambda) {
  const int n = tr.n(), m = tr.m();
  std::vector<double> g = gradient(tr, w);
  const std::vector<double> J = dense_jacobian(tr, w);
  for (int j = 0; j < n; ++j) {
    double v = sigma * g[static_cast<std::size_t>(j)];
    for (int i = 0; i < m; ++i) v += lambda[static_cast<std::size_t>(i)] * J[static_cast<std::size_t>(i * n + j)];
    g[static_cast<std::size_t>(j)] = v;
  }
  return g;
}

void check_derivatives(bool curvature_corrected, double control_offset, double articulation_bound_rad = 1.0) {
  nmpc::Transcription tr = make_transcription(curvature_corrected, control_offset, articulation_bound_rad);
  const int n = tr.n(), m = tr.m();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> mult(-3.0, 3.0);
  const double h = 1e-6;
  for (int trial = 0; trial < 3; ++trial) {
    const std::vector<double> w = random_point(tr, rng);
    std::vector<double> lambda(static_cast<std::size_t>(m));
    for (double& l : lambda) l = mult(rng);
    const double sigma = 0.7;

    const std::vector<double> g = gradient(tr, w);
    const std::vector<double> J = dense_jacobian(tr, w);
    // Hessian from the sparse lower triangle.
    const int nnz_h = tr.hessian_nonzeros();
    std::vector<int> hr(static_cast<std::size_t>(nnz_h)), hc(static_cast<std::size_t>(nnz_h));
    std::vector<double> hv(static_cast<std::size_t>(nnz_h));
    tr.hessian_structure(hr.data(), hc.data());
    tr.differentiate(w.data());
    tr.hessian_values(sigma, lambda.data(), hv.data());
    std::vector<double> H(static_cast<std::size_t>(n * n), 0.0);
    for (int i = 0; i < nnz_h; ++i) {
      ASSERT_GE(hr[i], hc[i]) << "lower triangle only";
      H[static_cast<std::size_t>(hr[i] * n + hc[i])] += hv[i];
      if (hr[i] != hc[i]) H[static_cast<std::size_t>(hc[i] * n + hr[i])] += hv[i];
    }

    for (int j = 0; j < n; ++j) {
      std::vector<double> wp = w, wm = w;
      wp[static_cast<std::size_t>(j)] += h, wm[static_cast<std::size_t>(j)] -= h;
      // Gradient of the objective.
      const double fd_f = (tr.objective(wp.data()) - tr.objective(wm.data())) / (2 * h);
      EXPECT_NEAR(g[static_cast<std::size_t>(j)], fd_f, 1e-6 * (1.0 + std::abs(fd_f))) << "df/dw" << j;
      // Jacobian column j.
      std::vector<double> cp(static_cast<std::size_t>(m)), cm(static_cast<std::size_t>(m));
      tr.constraints(wp.data(), cp.data());
      tr.constraints(wm.data(), cm.data());
      for (int i = 0; i < m; ++i) {
        const double fd = (cp[static_cast<std::size_t>(i)] - cm[static_cast<std::size_t>(i)]) / (2 * h);
        EXPECT_NEAR(J[static_cast<std::size_t>(i * n + j)], fd, 1e-6 * (1.0 + std::abs(fd)))
            << "dc" << i << "/dw" << j;
      }
      // Hessian column j, from the exact gradients (zeros outside the
      // declared structure are checked too).
      const std::vector<double> lp = lagrangian_gradient(tr, wp, sigma, lambda);
      const std::vector<double> lm = lagrangian_gradient(tr, wm, sigma, lambda);
      for (int i = 0; i < n; ++i) {
        const double fd = (lp[static_cast<std::size_t>(i)] - lm[static_cast<std::size_t>(i)]) / (2 * h);
        EXPECT_NEAR(H[static_cast<std::size_t>(i * n + j)], fd, 2e-6 * (1.0 + std::abs(fd)))
            << "d2L/dw" << i << "dw" << j;
      }
    }
  }
}

// ---- closed loops -------------------------------------------------------------

Scenario line_scenario(Direction dir, double offset_m, double length_m) {
  Scenario s;
  s.name = dir == Direction::kForward ? "nmpc-line-forward" : "nmpc-line-backward";
  const double sign = sign_of(dir);
  s.path = {{dir, {{0, 0, 0, 0}, {sign * length_m, 0, 0, 0}}}};
  s.start.pose = {0.0, offset_m, 0.0};
  s.duration_s = length_m + 30.0;
  s.control_period_s = 0.05;
  return s;
}

Scenario docking_scenario() {
  Scenario s;
  s.name = "nmpc-docking";
  s.path = {{Direction::kBackward, {{0, 0, 0, 0}, {-12, 0, 0, 0}, {-19, -7, 0.5 * kPi, 0}, {-19, -25, 0.5 * kPi, 0}}}};
  s.duration_s = 120.0;
  s.control_period_s = 0.05;
  return s;
}

NmpcParams params_for(const Scenario& sc) {
  NmpcParams p;
  p.tracking = sc.predictive.tracking;
  p.tracking.speed.cruise_mps = sc.speed_mps;
  return p;
}

struct LoopResult {
  RunResult run;
  NmpcStats stats;
  NmpcParams params;
};

LoopResult run_nmpc(const Scenario& sc, const NmpcParams& p) {
  const Path path(sc.path);
  NmpcController c(sc.vehicle, path, p);
  KinematicPlant plant(sc.vehicle, sc.kinematic);
  RunResult r = run_closed_loop(sc, path, c, plant);
  return {std::move(r), c.stats(), c.params()};
}

// Mean |lateral error| over the last `window_s` seconds at cruise speed,
// before the vehicle brakes for the end of the path.
double steady_lateral_error(const RunResult& r, double cruise_mps, double window_s) {
  double t_end = -1.0;
  for (const TraceRow& row : r.trace)
    if (std::abs(row.speed_command_mps) >= 0.99 * cruise_mps) t_end = row.t_s;
  double sum = 0.0;
  int count = 0;
  for (const TraceRow& row : r.trace)
    if (row.t_s <= t_end && row.t_s > t_end - window_s) sum += std::abs(row.lateral_error_m), ++count;
  return count ? sum / count : 1e9;
}

}  // namespace

TEST(NmpcDerivatives, MatchFiniteDifferences) {
  check_derivatives(true, 0.0);
  check_derivatives(true, -1.5);
  check_derivatives(false, 0.7);
  // A bound the random articulations (|phi| < 0.6) pass: the excess term too.
  check_derivatives(true, 0.0, 0.3);
}

TEST(NmpcParams, DefaultsResolveAndBadValuesAreNamed) {
  const VehicleGeometry g;
  NmpcParams p;
  const NmpcParams r = p.resolved(g);
  ASSERT_TRUE(r.horizon_s.has_value());
  // Reversing a 6.3 m trailer at 1 m/s: several seconds of preview.
  EXPECT_GE(*r.horizon_s, 4.0);
  EXPECT_LE(*r.horizon_s, 6.0);
  EXPECT_GE(r.substeps, 1);
  EXPECT_NEAR(*r.max_articulation_rad, 0.9 * g.max_articulation(), 1e-12);
  p.horizon_steps = 1;
  EXPECT_THROW(p.resolved(g), std::invalid_argument);
  p = NmpcParams{};
  p.weights.steer_rate = 0.0;
  EXPECT_THROW(p.resolved(g), std::invalid_argument);
  p = NmpcParams{};
  p.max_articulation_rad = 2.0 * g.max_articulation();
  EXPECT_THROW(p.resolved(g), std::invalid_argument);
  // A derived horizon out of range says what it came from: the caller set
  // none of it (4 cm/s, which the other controllers take).
  p = NmpcParams{};
  p.tracking.speed.cruise_mps = 0.04;
  try {
    (void)p.resolved(g);
    ADD_FAILURE() << "resolved a 4 cm/s horizon";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("horizon: derived as ", 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find("give horizon"), std::string::npos) << e.what();
  }
}

TEST(NmpcClosedLoop, ForwardLineWithOneMetreOffsetConverges) {
  const Scenario sc = line_scenario(Direction::kForward, 1.0, 45.0);
  const LoopResult r = run_nmpc(sc, params_for(sc));
  EXPECT_TRUE(r.run.summary.reached_end) << r.run.summary.end_reason;
  EXPECT_FALSE(r.run.summary.jackknifed);
  EXPECT_LT(steady_lateral_error(r.run, sc.speed_mps, 10.0), 0.005);
  EXPECT_LT(r.run.summary.lateral_error.final_abs, 0.005);
  EXPECT_EQ(r.stats.failures, 0);
  ASSERT_TRUE(r.run.summary.solver.has_value());
  EXPECT_EQ(r.run.summary.solver->failures, 0);
  EXPECT_EQ(r.run.summary.solver->solves, r.stats.solves);
  // One solve per moving step: all but the stops at the start and the end.
  EXPECT_LE(r.run.summary.solver->solves, static_cast<long>(r.run.trace.size()));
  EXPECT_GT(r.run.summary.solver->solves, static_cast<long>(0.9 * static_cast<double>(r.run.trace.size())));
  EXPECT_EQ(r.run.summary.solver->cold_starts, 1);  // one segment, one gear: the first solve only
}

TEST(NmpcClosedLoop, ReverseLineWithHalfMetreOffsetConvergesWithoutJackknife) {
  const Scenario sc = line_scenario(Direction::kBackward, 0.5, 45.0);
  const LoopResult r = run_nmpc(sc, params_for(sc));
  EXPECT_TRUE(r.run.summary.reached_end) << r.run.summary.end_reason;
  EXPECT_FALSE(r.run.summary.jackknifed);
  double max_phi = 0.0;
  for (const TraceRow& row : r.run.trace) max_phi = std::max(max_phi, std::abs(row.state.articulation_rad));
  EXPECT_LE(max_phi, *r.params.max_articulation_rad);
  EXPECT_LT(steady_lateral_error(r.run, sc.speed_mps, 10.0), 0.005);
  EXPECT_LT(r.run.summary.lateral_error.final_abs, 0.005);
  EXPECT_EQ(r.stats.failures, 0);
}

TEST(NmpcClosedLoop, ConstraintsHoldAlongReverseDocking) {
  const Scenario sc = docking_scenario();
  const LoopResult r = run_nmpc(sc, params_for(sc));
  const VehicleGeometry& g = sc.vehicle;
  EXPECT_TRUE(r.run.summary.reached_end) << r.run.summary.end_reason;
  EXPECT_FALSE(r.run.summary.jackknifed);
  EXPECT_EQ(r.stats.failures, 0);
  EXPECT_LT(r.run.summary.lateral_error.max_abs, 0.15);
  EXPECT_LT(r.run.summary.lateral_error.final_abs, 0.02);
  EXPECT_LT(r.run.summary.heading_error.final_abs, 0.005);
  // The articulation bound holds at the shooting nodes; between them the
  // closed loop may exceed it by what one interval can add.
  const double phi_bound = *r.params.max_articulation_rad;
  for (std::size_t i = 0; i < r.run.trace.size(); ++i) {
    const TraceRow& row = r.run.trace[i];
    ASSERT_TRUE(std::isfinite(row.steer_command_rad));
    EXPECT_LE(std::abs(row.steer_command_rad), g.max_steer_rad + 1e-12);
    EXPECT_LE(std::abs(row.steer_rad), g.max_steer_rad + 1e-12);
    EXPECT_LE(std::abs(row.state.articulation_rad), phi_bound + 1e-3);
    if (i > 0) {
      // The command asks for no more than the rate limit allows in one period.
      const double dt = row.t_s - r.run.trace[i - 1].t_s;
      EXPECT_LE(std::abs(row.steer_command_rad - row.steer_rad), g.max_steer_rate_radps * dt + 1e-9);
      EXPECT_LE(std::abs(row.steer_rad - r.run.trace[i - 1].steer_rad), g.max_steer_rate_radps * dt + 1e-9);
    }
  }
  // The default bound does not bind here. With one 0.15 rad below the run's
  // peak (below the turn's steady state too), the NMPC must reach it and hold
  // it: to within what the loop adds between nodes (the bound holds at the
  // nodes; each solve relaxes it to the measured articulation + 0.01, and
  // without the cost on the excess the articulation crept 0.077 rad past).
  double peak = 0.0;
  for (const TraceRow& row : r.run.trace) peak = std::max(peak, std::abs(row.state.articulation_rad));
  ASSERT_LT(peak, phi_bound - 0.1);
  NmpcParams tight = params_for(sc);
  tight.max_articulation_rad = peak - 0.15;
  const LoopResult t = run_nmpc(sc, tight);
  double tight_peak = 0.0;
  for (const TraceRow& row : t.run.trace) tight_peak = std::max(tight_peak, std::abs(row.state.articulation_rad));
  EXPECT_LE(tight_peak, *tight.max_articulation_rad + 0.005);
  EXPECT_GT(tight_peak, *tight.max_articulation_rad - 0.02);
  EXPECT_TRUE(t.run.summary.reached_end) << t.run.summary.end_reason;
  EXPECT_FALSE(t.run.summary.jackknifed);
  // Reversing, the bound can be out of reach before it is met (the
  // articulation still grows at the steering-rate limit): IPOPT finds those
  // few problems infeasible and the previous plan is kept.
  EXPECT_LT(t.stats.failures, t.stats.solves / 100);
}

TEST(NmpcClosedLoop, DeterministicTrace) {
  Scenario sc = line_scenario(Direction::kBackward, 0.5, 45.0);
  sc.duration_s = 15.0;
  const LoopResult a = run_nmpc(sc, params_for(sc));
  const LoopResult b = run_nmpc(sc, params_for(sc));
  ASSERT_EQ(a.run.trace.size(), b.run.trace.size());
  for (std::size_t i = 0; i < a.run.trace.size(); ++i) {
    const TraceRow &x = a.run.trace[i], &y = b.run.trace[i];
    ASSERT_EQ(x.steer_command_rad, y.steer_command_rad) << "row " << i;
    ASSERT_EQ(x.speed_command_mps, y.speed_command_mps) << "row " << i;
    ASSERT_EQ(x.state.x_m, y.state.x_m) << "row " << i;
    ASSERT_EQ(x.state.y_m, y.state.y_m) << "row " << i;
    ASSERT_EQ(x.state.articulation_rad, y.state.articulation_rad) << "row " << i;
    ASSERT_EQ(x.articulation_target_rad, y.articulation_target_rad) << "row " << i;
  }
  EXPECT_EQ(a.stats.iterations, b.stats.iterations);
}

TEST(NmpcClosedLoop, SolverFailureFallsBackAndKeepsGoing) {
  // One IPOPT iteration cannot close the shooting gaps of a cold start: the
  // solves fail, and the controller holds the steering or follows its last
  // plan, never returning a non-finite command.
  Scenario sc = line_scenario(Direction::kForward, 1.0, 45.0);
  sc.duration_s = 3.0;
  NmpcParams p = params_for(sc);
  p.solver.max_iter = 1;
  const LoopResult r = run_nmpc(sc, p);
  EXPECT_GT(r.stats.failures, 0);
  EXPECT_EQ(r.stats.solves, static_cast<long>(r.run.trace.size()));
  // The run's summary reports the solver as its stats counted it.
  ASSERT_TRUE(r.run.summary.solver.has_value());
  EXPECT_EQ(r.run.summary.solver->solves, r.stats.solves);
  EXPECT_EQ(r.run.summary.solver->failures, r.stats.failures);
  EXPECT_EQ(r.run.summary.solver->not_converged, r.stats.not_converged);
  EXPECT_EQ(r.run.summary.solver->cold_starts, r.stats.cold_starts);
  EXPECT_EQ(r.run.summary.solver->iterations, r.stats.iterations);
  for (const TraceRow& row : r.run.trace) {
    ASSERT_TRUE(std::isfinite(row.steer_command_rad));
    ASSERT_TRUE(std::isfinite(row.speed_command_mps));
  }
  EXPECT_EQ(r.run.summary.end_reason, "duration");
}
