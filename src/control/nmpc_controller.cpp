// The NMPC baseline controller: references along the path, the IPOPT adapter
// of the transcription, warm starts and the fallback when a solve fails.

#include "hitchpilot/control/nmpc_controller.hpp"

#include "../core/ipopt_lock.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <mutex>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "hitchpilot/vehicle/steering_actuator.hpp"

namespace hitchpilot {

namespace {

void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw std::invalid_argument(std::string(field) + ": " + what);
}

bool finite_nonnegative(double v) { return std::isfinite(v) && v >= 0.0; }

nmpc::Transcription::Config transcription_config(const VehicleGeometry& g, const NmpcParams& p) {
  nmpc::Transcription::Config c;
  c.geometry = g;
  c.steps = p.horizon_steps;
  c.step_s = p.step_s();
  c.substeps = p.substeps;
  c.control_offset_m = p.tracking.control_offset_m;
  c.articulation_bound_rad = *p.max_articulation_rad;
  c.curvature_corrected_errors = p.curvature_corrected_errors;
  c.weights = p.weights;
  return c;
}

}  // namespace

// Longer than any maneuver's preview; beyond it a shooting interval's RK4
// step would span minutes of travel.
constexpr double kMaxHorizonS = 120.0;

NmpcParams NmpcParams::resolved(const VehicleGeometry& g) const {
  NmpcParams r = *this;
  const double cruise = r.tracking.speed.cruise_mps;
  require(std::isfinite(cruise) && cruise > 0.0, "speed", "must be > 0");
  require(horizon_steps >= 2 && horizon_steps <= 200, "horizon_steps", "must be an integer in [2, 200]");
  const bool derived_horizon = !r.horizon_s;
  if (!r.horizon_s) {
    // Long enough to see the trailer's own response in reverse (a distance
    // of the order of its wheelbase) and to sweep the steering a few times
    // at the rate limit; docs/nmpc.md, "Horizon".
    const double sweep_s = g.max_steer_rad / g.max_steer_rate_radps;
    const double along_m = 0.8 * (g.trailer_wheelbase_m + std::abs(g.hitch_offset_m));
    r.horizon_s = std::max(along_m / cruise, 3.0 * sweep_s);
  }
  if (!(std::isfinite(*r.horizon_s) && *r.horizon_s > 0.0 && *r.horizon_s <= kMaxHorizonS)) {
    // A derived one: the caller set none of it, so say what it came from.
    char derived[300];
    std::snprintf(derived, sizeof derived,
                  "derived as %.6g s from the speed (%.6g m/s), the trailer and max_steer / max_steer_rate, beyond "
                  "the 120 s it may be: give horizon, or a higher speed or steering rate",
                  *r.horizon_s, cruise);
    require(false, "horizon", derived_horizon ? derived : "must be > 0 s and at most 120 s");
  }
  require(r.substeps >= 0 && r.substeps <= 50, "substeps", "must be 0 (auto) or in [1, 50]");
  if (r.substeps == 0) {
    const double auto_substeps = std::ceil(cruise * r.step_s() / 0.25 - 1e-9);
    require(auto_substeps <= 50.0, "horizon",
            std::string(derived_horizon ? "the horizon derived from max_steer / max_steer_rate, the trailer and the "
                                          "speed is"
                                        : "is") +
                " too long for its horizon_steps: each shooting interval would need more than 50 RK4 substeps "
                "of 0.25 m; give a shorter horizon or more horizon_steps");
    r.substeps = std::max(1, static_cast<int>(auto_substeps));
  }
  if (!r.max_articulation_rad) r.max_articulation_rad = 0.9 * g.max_articulation();
  require(std::isfinite(*r.max_articulation_rad) && *r.max_articulation_rad > 0.0 &&
              *r.max_articulation_rad <= g.max_articulation(),
          "max_articulation", "must be in (0, the vehicle's max_articulation]");
  require(std::isfinite(r.control_period_s) && r.control_period_s > 0.0, "control_period", "must be > 0");
  require(std::isfinite(r.command_anchor_s) && r.command_anchor_s >= 0.0, "command_anchor", "must be >= 0 s");
  const NmpcWeights& w = r.weights;
  require(finite_nonnegative(w.lateral), "weights.lateral", "must be finite and >= 0");
  require(finite_nonnegative(w.heading), "weights.heading", "must be finite and >= 0");
  require(finite_nonnegative(w.terminal_lateral), "weights.terminal_lateral", "must be finite and >= 0");
  require(finite_nonnegative(w.terminal_heading), "weights.terminal_heading", "must be finite and >= 0");
  require(finite_nonnegative(w.terminal_articulation), "weights.terminal_articulation", "must be finite and >= 0");
  require(finite_nonnegative(w.articulation_excess), "weights.articulation_excess", "must be finite and >= 0");
  require(std::isfinite(w.steer_rate) && w.steer_rate > 0.0, "weights.steer_rate",
          "must be finite and > 0 (the problem needs it to be well posed)");
  const NmpcSolverOptions& s = r.solver;
  require(s.max_iter >= 1 && s.max_iter <= 10000, "solver.max_iter", "must be an integer in [1, 10000]");
  // IPOPT's own range; outside it IPOPT keeps its default, 5, and logs every solve.
  require(s.print_level >= 0 && s.print_level <= 12, "solver.print_level", "must be an integer in [0, 12]");
  require(std::isfinite(s.tolerance) && s.tolerance > 0.0, "solver.tolerance", "must be > 0");
  require(std::isfinite(s.acceptable_tolerance) && s.acceptable_tolerance > 0.0, "solver.acceptable_tolerance",
          "must be > 0");
  require(std::isfinite(s.max_cpu_time_s) && s.max_cpu_time_s > 0.0, "solver.max_cpu_time", "must be > 0");
  require(std::isfinite(s.warm_start_mu) && s.warm_start_mu > 0.0, "solver.warm_start_mu", "must be > 0");
  return r;
}

// ---- IPOPT ----------------------------------------------------------------

namespace {

/// The transcription as an IPOPT TNLP. The starting point comes from the
/// controller's guess vectors; the solution is copied out in finalize_solution.
class NmpcTnlp final : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  explicit NmpcTnlp(nmpc::Transcription& tr) : tr_(tr) {
    const auto n = static_cast<std::size_t>(tr.n()), m = static_cast<std::size_t>(tr.m());
    x.assign(n, 0.0), z_l.assign(n, 0.0), z_u.assign(n, 0.0), lambda.assign(m, 0.0);
  }

  // Starting point, set by the controller before each solve.
  const double* start_x = nullptr;
  const double* start_z_l = nullptr;
  const double* start_z_u = nullptr;
  const double* start_lambda = nullptr;
  // Result.
  std::vector<double> x, z_l, z_u, lambda;
  Ipopt::SolverReturn status = Ipopt::INTERNAL_ERROR;
  bool finalized = false;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = tr_.n(), m = tr_.m();
    nnz_jac_g = tr_.jacobian_nonzeros(), nnz_h_lag = tr_.hessian_nonzeros();
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    tr_.bounds(x_l, x_u, g_l, g_u);
    return true;
  }
  bool get_starting_point(Index n, bool init_x, Number* x0, bool init_z, Number* zl, Number* zu, Index m,
                          bool init_lambda, Number* lam) override {
    const auto nn = static_cast<std::size_t>(n), mm = static_cast<std::size_t>(m);
    if (init_x) std::copy(start_x, start_x + nn, x0);
    if (init_z) std::copy(start_z_l, start_z_l + nn, zl), std::copy(start_z_u, start_z_u + nn, zu);
    if (init_lambda) std::copy(start_lambda, start_lambda + mm, lam);
    finalized = false;
    derivatives_valid_ = false;
    return true;
  }
  bool eval_f(Index, const Number* w, bool new_x, Number& f) override {
    touch(new_x);
    f = tr_.objective(w);
    return std::isfinite(f);
  }
  bool eval_grad_f(Index, const Number* w, bool new_x, Number* grad) override {
    differentiate(w, new_x);
    tr_.objective_gradient(grad);
    return true;
  }
  bool eval_g(Index, const Number* w, bool new_x, Index, Number* g) override {
    touch(new_x);
    tr_.constraints(w, g);
    return true;
  }
  bool eval_jac_g(Index, const Number* w, bool new_x, Index, Index, Index* rows, Index* cols,
                  Number* values) override {
    if (!values) {
      tr_.jacobian_structure(rows, cols);
      return true;
    }
    differentiate(w, new_x);
    tr_.jacobian_values(values);
    return true;
  }
  bool eval_h(Index, const Number* w, bool new_x, Number obj_factor, Index, const Number* lam, bool, Index,
              Index* rows, Index* cols, Number* values) override {
    if (!values) {
      tr_.hessian_structure(rows, cols);
      return true;
    }
    differentiate(w, new_x);
    tr_.hessian_values(obj_factor, lam, values);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn s, Index n, const Number* w, const Number* zl, const Number* zu,
                         Index m, const Number*, const Number* lam, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status = s;
    const auto nn = static_cast<std::size_t>(n), mm = static_cast<std::size_t>(m);
    std::copy(w, w + nn, x.begin());
    std::copy(zl, zl + nn, z_l.begin());
    std::copy(zu, zu + nn, z_u.begin());
    std::copy(lam, lam + mm, lambda.begin());
    finalized = true;
  }

 private:
  void touch(bool new_x) {
    if (new_x) derivatives_valid_ = false;
  }
  void differentiate(const Number* w, bool new_x) {
    touch(new_x);
    if (!derivatives_valid_) tr_.differentiate(w);
    derivatives_valid_ = true;
  }

  nmpc::Transcription& tr_;
  bool derivatives_valid_ = false;
};

}  // namespace

struct NmpcController::Solver {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
  Ipopt::SmartPtr<NmpcTnlp> nlp;
  bool optimized = false;  ///< OptimizeTNLP has run once: later solves may reuse its structures
  // Destroying the application frees MUMPS: under the lock too, also when a
  // throwing constructor unwinds.
  ~Solver() {
    const std::lock_guard<std::mutex> lock(detail::ipopt_mutex());
    nlp = nullptr;
    app = nullptr;
  }
};

// ---- the controller ---------------------------------------------------------

NmpcController::NmpcController(const VehicleGeometry& g, const Path& path, const NmpcParams& params)
    : TrackingController(g, path, params.resolved(g.checked()).tracking),
      p_(params.resolved(g)),
      tr_(transcription_config(g, p_)),
      solver_(std::make_unique<Solver>()) {
  const auto n = static_cast<std::size_t>(tr_.n()), m = static_cast<std::size_t>(tr_.m());
  plan_w_.assign(n, 0.0), plan_zl_.assign(n, 0.0), plan_zu_.assign(n, 0.0), plan_lambda_.assign(m, 0.0);
  guess_w_ = plan_w_, guess_zl_ = plan_zl_, guess_zu_ = plan_zu_, guess_lambda_ = plan_lambda_;
  residual_.assign(m, 0.0);
  stats_.solve_time_us.reserve(NmpcStats::kMaxTimedSolves);
  stats_.solve_cpu_us.reserve(NmpcStats::kMaxTimedSolves);
  stats_.solve_iterations.reserve(NmpcStats::kMaxTimedSolves);
  period_s_ = p_.control_period_s;

  const NmpcSolverOptions& s = p_.solver;
  const std::lock_guard<std::mutex> lock(detail::ipopt_mutex());
  solver_->app = new Ipopt::IpoptApplication(s.print_level > 0, false);
  Ipopt::SmartPtr<Ipopt::OptionsList> o = solver_->app->Options();
  o->SetIntegerValue("print_level", s.print_level);
  o->SetStringValue("sb", "yes");
  // The KKT systems are small and well scaled: MUMPS's scaling passes cost
  // a quarter of the solve time and change nothing measurable (docs/nmpc.md).
  o->SetIntegerValue("mumps_permuting_scaling", 0);
  o->SetIntegerValue("mumps_scaling", 0);
  o->SetIntegerValue("max_iter", s.max_iter);
  o->SetNumericValue("tol", s.tolerance);
  o->SetNumericValue("acceptable_tol", s.acceptable_tolerance);
  o->SetNumericValue("max_cpu_time", s.max_cpu_time_s);
  o->SetStringValue("hessian_approximation", s.exact_hessian ? "exact" : "limited-memory");
  o->SetStringValue("mu_strategy", "monotone");
  // Warm starts: keep the shifted plan where it is instead of pushing it
  // away from its active bounds.
  o->SetNumericValue("warm_start_bound_push", 1e-6);
  o->SetNumericValue("warm_start_bound_frac", 1e-6);
  o->SetNumericValue("warm_start_slack_bound_push", 1e-6);
  o->SetNumericValue("warm_start_slack_bound_frac", 1e-6);
  o->SetNumericValue("warm_start_mult_bound_push", 1e-6);
  if (solver_->app->Initialize("") != Ipopt::Solve_Succeeded)
    throw std::runtime_error("nmpc: IPOPT failed to initialise");
  solver_->nlp = new NmpcTnlp(tr_);
}

NmpcController::~NmpcController() = default;

void NmpcController::on_reset(const Measurement&, const PathProgress&) {
  have_plan_ = false;
  have_command_ = false;
  seen_measurement_ = false;
  period_s_ = p_.control_period_s;
}

void NmpcController::build_references(const PathProgress& progress, double motion_sign, const Measurement& m) {
  const PathSegment& seg = progress.segment();
  const VehicleGeometry& g = geometry();
  const double travel_sign = sign_of(seg.direction());
  // +1 when the vehicle moves along the segment (always, except for an
  // instant at a gear change).
  const double along = motion_sign * travel_sign;
  const SpeedLimits& lim = p_.tracking.speed;
  const double d = p_.tracking.control_offset_m;
  const int N = tr_.steps();
  const double dt = p_.step_s();
  const int sub = std::max(1, static_cast<int>(std::ceil(dt / period_s_ - 1e-9)));
  const double h = dt / sub;
  // The speed profile of TrackingController::step, replayed: from the
  // measured speed toward the cruise or the braking curve to the segment's end.
  const bool standing = std::abs(m.speed_mps) < tracking_params().stopped_speed_mps;
  double v = standing || m.speed_mps * motion_sign <= 0.0 ? 0.0 : std::abs(m.speed_mps);
  double remaining = along > 0.0 ? progress.remaining_m() : 1e9;

  std::vector<nmpc::ReferencePoint>& ref = tr_.references();
  std::vector<double>& speeds = tr_.speeds();
  const double th2 = m.state.trailer_heading();
  double s = progress.projection().s_m;
  double path_heading = 0.0, previous = 0.0;  // unwrapped, and the last wrapped value
  for (int k = 0; k <= N; ++k) {
    const Projection pr = seg.at(s);
    path_heading = k == 0 ? th2 - wrap_angle(th2 - pr.heading_rad) : path_heading + wrap_angle(pr.heading_rad - previous);
    previous = pr.heading_rad;
    // Steady state on this curvature: the trailer axle's forward curvature
    // k2 that puts the control point on a circle of curvature c, the
    // articulation that holds it, the control point's speed per tractor
    // speed, and the point's side-slip angle relative to the trailer body.
    const double c = pr.curvature_per_m;
    const double k2 = travel_sign * c / std::sqrt(std::max(1e-6, 1.0 - c * c * d * d));
    const double phi_ss = steady_state_articulation(g, k2);
    const double kappa_ss = equilibrium_tractor_curvature(g, phi_ss);
    const double ratio = std::abs(std::cos(phi_ss) + g.hitch_offset_m * kappa_ss * std::sin(phi_ss)) *
                         std::sqrt(1.0 + k2 * d * k2 * d);
    const double slip = std::atan(k2 * d);

    nmpc::ReferencePoint& r = ref[static_cast<std::size_t>(k)];
    r.x_m = pr.point.x, r.y_m = pr.point.y;
    const double travel_heading = travel_sign > 0.0 ? pr.heading_rad : pr.heading_rad + kPi;
    r.tx = std::cos(travel_heading), r.ty = std::sin(travel_heading);
    r.heading_rad = path_heading - (p_.steady_state_references ? slip : 0.0);
    r.curvature_per_m = c;
    r.articulation_rad = phi_ss;
    if (k == N) break;

    const double point_per_tractor = p_.steady_state_references ? ratio : 1.0;
    double dist = 0.0;
    if (p_.predict_speed_profile) {
      for (int i = 0; i < sub; ++i) {
        const double target = speed_to_stop(lim, remaining);
        v = target == 0.0 && v <= lim.creep_mps ? 0.0 : ramp_speed(lim, v, target, h);
        dist += v * h;
        remaining -= v * h * point_per_tractor;
      }
    } else {
      dist = lim.cruise_mps * dt;
    }
    speeds[static_cast<std::size_t>(k)] = motion_sign * dist / dt;
    s += along * dist * point_per_tractor;
  }
}

void NmpcController::cold_guess() {
  const int N = tr_.steps();
  const auto& z0 = tr_.initial_state();
  std::copy(z0.begin(), z0.end(), guess_w_.begin());
  const double bound = std::max(*p_.max_articulation_rad, std::abs(z0[3]) + 0.01);
  for (int k = 0; k < N; ++k) {
    double* b = &guess_w_[static_cast<std::size_t>(nmpc::kBlock * k)];
    b[nmpc::kStates] = 0.0;  // hold the steering
    tr_.propagate(k, b, 0.0, b + nmpc::kBlock);
    b[nmpc::kBlock + 3] = clamp_abs(b[nmpc::kBlock + 3], bound);
  }
  std::fill(guess_zl_.begin(), guess_zl_.end(), 0.0);
  std::fill(guess_zu_.begin(), guess_zu_.end(), 0.0);
  std::fill(guess_lambda_.begin(), guess_lambda_.end(), 0.0);
}

void NmpcController::shifted_guess(double shift_s) {
  // The accepted plan read `shift_s` later: node k of the guess is the plan
  // at time k dt + shift (states interpolated linearly between nodes,
  // continued past the last node with its last rate); each interval takes
  // the rate of the plan's interval it starts in. Multipliers likewise.
  const int N = tr_.steps();
  const double dt = p_.step_s();
  constexpr int B = nmpc::kBlock, S = nmpc::kStates;
  // The plan continued by one interval, so interpolation never runs out.
  double beyond[S];
  const double* last = &plan_w_[static_cast<std::size_t>(B * N)];
  tr_.propagate(N - 1, last, plan_w_[static_cast<std::size_t>(B * (N - 1) + S)], beyond);
  auto plan_node = [&](int j) -> const double* {
    return j <= N ? &plan_w_[static_cast<std::size_t>(B * j)] : beyond;
  };
  const double bound = std::max(*p_.max_articulation_rad, std::abs(tr_.initial_state()[3]) + 0.01);
  const VehicleGeometry& g = geometry();
  for (int k = 0; k <= N; ++k) {
    const double tau = k * dt + shift_s;
    const int j = std::clamp(static_cast<int>(std::floor(tau / dt)), 0, N);
    const double f = std::clamp(tau / dt - j, 0.0, 1.0);
    const double* a = plan_node(j);
    const double* b = plan_node(j + 1);
    double* out = &guess_w_[static_cast<std::size_t>(B * k)];
    for (int i = 0; i < S; ++i) out[i] = (1.0 - f) * a[i] + f * b[i];
    out[3] = clamp_abs(out[3], bound);
    out[4] = clamp_abs(out[4], g.max_steer_rad);
    const int ja = std::min(j, N - 1), jb = std::min(j + 1, N - 1);
    const std::size_t sa = static_cast<std::size_t>(B * ja), sb = static_cast<std::size_t>(B * jb);
    const std::size_t so = static_cast<std::size_t>(B * k);
    const int width = k < N ? B : S;
    for (int i = 0; i < width; ++i) {
      const auto ii = static_cast<std::size_t>(i);
      // Node N's states take the multipliers of the plan's last node.
      const std::size_t ia = (k < N ? sa : static_cast<std::size_t>(B * N)) + ii;
      const std::size_t ib = (k < N ? sb : static_cast<std::size_t>(B * N)) + ii;
      guess_zl_[so + ii] = (1.0 - f) * plan_zl_[ia] + f * plan_zl_[ib];
      guess_zu_[so + ii] = (1.0 - f) * plan_zu_[ia] + f * plan_zu_[ib];
    }
    if (k < N) {
      out[S] = clamp_abs(plan_w_[sa + S], g.max_steer_rate_radps);
      for (int i = 0; i < S; ++i) {
        const auto ii = static_cast<std::size_t>(i);
        guess_lambda_[static_cast<std::size_t>(S * k) + ii] =
            (1.0 - f) * plan_lambda_[static_cast<std::size_t>(S * ja) + ii] +
            f * plan_lambda_[static_cast<std::size_t>(S * jb) + ii];
      }
    }
  }
  const auto& z0 = tr_.initial_state();
  std::copy(z0.begin(), z0.end(), guess_w_.begin());
}

double NmpcController::plan_steer_at(double t_s) const {
  const int N = tr_.steps();
  const double dt = p_.step_s();
  constexpr int B = nmpc::kBlock;
  const int j = std::clamp(static_cast<int>(std::floor(t_s / dt)), 0, N);
  const double* b = &plan_w_[static_cast<std::size_t>(B * j)];
  const double delta = j < N ? b[4] + b[5] * std::clamp(t_s - j * dt, 0.0, dt) : b[4];
  return clamp_abs(delta, geometry().max_steer_rad);
}

bool NmpcController::solve(bool cold, double shift_s, double& steer_out, double& phi_out) {
  Ipopt::OptionsList& o = *solver_->app->Options();
  const bool warm = !cold && p_.solver.warm_start;
  if (warm) shifted_guess(shift_s);
  else cold_guess();
  o.SetStringValue("warm_start_init_point", warm ? "yes" : "no");
  o.SetNumericValue("mu_init", warm ? p_.solver.warm_start_mu : 0.1);

  NmpcTnlp& nlp = *solver_->nlp;
  nlp.start_x = guess_w_.data();
  nlp.start_z_l = guess_zl_.data();
  nlp.start_z_u = guess_zu_.data();
  nlp.start_lambda = guess_lambda_.data();
  nlp.finalized = false;  // a solve that stops before finalize_solution leaves no result
  ++stats_.solves;
  if (!warm) ++stats_.cold_starts;
  const Ipopt::SmartPtr<Ipopt::TNLP> tnlp(&nlp);
  // Another thread's solve or articulation plan can hold the lock: the wall
  // time of this solve then includes the wait, its CPU time does not.
  std::unique_lock<std::mutex> lock(detail::ipopt_mutex());
  // Same structure every time: after the first solve IPOPT reuses its
  // algorithm objects (bit-identical results, a few percent faster).
  const Ipopt::ApplicationReturnStatus st =
      solver_->optimized ? solver_->app->ReOptimizeTNLP(tnlp) : solver_->app->OptimizeTNLP(tnlp);
  solver_->optimized = true;
  lock.unlock();
  stats_.last_status = static_cast<int>(st);
  const Ipopt::SmartPtr<Ipopt::SolveStatistics> ss = solver_->app->Statistics();
  stats_.last_iterations = Ipopt::IsValid(ss) ? ss->IterationCount() : 0;
  stats_.iterations += stats_.last_iterations;

  if (!nlp.finalized) return false;
  for (double v : nlp.x)
    if (!std::isfinite(v)) return false;
  const bool converged = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  if (!converged) {
    const bool out_of_budget = st == Ipopt::Maximum_Iterations_Exceeded || st == Ipopt::Maximum_CpuTime_Exceeded;
    if (!out_of_budget) return false;
    // Out of iterations or time: the iterate is usable only if it is a
    // trajectory of the model (interior point: the bounds hold already).
    tr_.constraints(nlp.x.data(), residual_.data());
    double violation = 0.0;
    for (double v : residual_) violation = std::max(violation, std::abs(v));
    if (!(violation <= 1e-5)) return false;
    ++stats_.not_converged;
  }
  plan_w_.swap(nlp.x);
  plan_zl_.swap(nlp.z_l);
  plan_zu_.swap(nlp.z_u);
  plan_lambda_.swap(nlp.lambda);
  steer_out = plan_steer_at(period_s_);
  phi_out = plan_w_[nmpc::kBlock + 3];
  return true;
}

TrackingController::SteeringDecision NmpcController::steer(const Measurement& m, const PathProgress& progress,
                                                           double motion_sign) noexcept {
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  stats_.last_iterations = 0;
  const PathSegment& seg = progress.segment();
  const double travel_sign = sign_of(seg.direction());
  SteeringDecision d;
  d.gear = travel_sign;
  d.mode = travel_sign > 0.0 ? DrivingMode::kForward : DrivingMode::kBackward;

  // Standing still, the vehicle is about to move in the segment's gear.
  const bool standing = std::abs(m.speed_mps) < tracking_params().stopped_speed_mps;
  const double sign = standing ? travel_sign : motion_sign;

  if (seen_measurement_ && m.time_s > last_time_s_)
    period_s_ = std::clamp(m.time_s - last_time_s_, 1e-4, p_.step_s());
  last_time_s_ = m.time_s;
  seen_measurement_ = true;

  const double shift = m.time_s - plan_time_s_;
  const bool cold = !have_plan_ || plan_segment_ != progress.segment_index() || plan_sign_ != sign ||
                    !(shift >= 0.0) || shift >= p_.horizon_steps * p_.step_s();

  const VehicleState& s = m.state;
  const VehicleGeometry& g = geometry();
  const double measured_steer = clamp_abs(m.steer_rad, g.max_steer_rad);
  const bool from_command = p_.plan_from_command && have_command_ &&
                            std::abs(last_command_rad_ - measured_steer) <= g.max_steer_rate_radps * p_.command_anchor_s;
  const double steer0 = from_command ? last_command_rad_ : measured_steer;
  tr_.set_initial_state({s.x_m, s.y_m, s.heading_rad, s.articulation_rad, steer0});
  double steer = steer0, phi = s.articulation_rad;
  bool ok = false;
  try {
    build_references(progress, sign, m);
    ok = solve(cold, shift, steer, phi);
  } catch (...) {
    ok = false;
  }
  if (ok) {
    have_plan_ = true;
    plan_time_s_ = m.time_s;
    plan_sign_ = sign;
    plan_segment_ = progress.segment_index();
  } else {
    ++stats_.failures;
    // Keep driving the previous plan if it is for this segment and gear.
    if (!cold) steer = plan_steer_at(shift + period_s_), phi = plan_w_[nmpc::kBlock + 3];
    else steer = steer0, phi = s.articulation_rad;
  }
  d.steer_rad = std::isfinite(steer) ? clamp_abs(steer, g.max_steer_rad) : steer0;
  last_command_rad_ = d.steer_rad;
  have_command_ = true;
  d.articulation_target_rad = std::isfinite(phi) ? phi : 0.0;
  const auto t1 = std::chrono::steady_clock::now();
  const std::clock_t c1 = std::clock();
  // Within the capacity reserved at construction: no allocation here.
  if (stats_.solve_time_us.size() < NmpcStats::kMaxTimedSolves) {
    stats_.solve_time_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    stats_.solve_cpu_us.push_back(1e6 * static_cast<double>(c1 - c0) / CLOCKS_PER_SEC);
    stats_.solve_iterations.push_back(stats_.last_iterations);
  }
  return d;
}

std::unique_ptr<TrackingController> make_nmpc_controller(const VehicleGeometry& g, const Path& path,
                                                         const NmpcParams& params) {
  return std::make_unique<NmpcController>(g, path, params);
}

}  // namespace hitchpilot
