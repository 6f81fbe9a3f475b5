#include "hitchpilot/lateral/articulation_plan.hpp"

#include "hitchpilot/core/sampled.hpp"

#include "../core/ipopt_lock.hpp"
#include "../core/second_order_ad.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

namespace hitchpilot {

namespace {

constexpr double kInf = 1e20;  // beyond IPOPT's nlp_*_bound_inf (1e19): no bound
constexpr int kVars = 4;       // per node: e, psi, phi, kappa_1
constexpr int kRows = 3;       // per interval: e, psi, phi continuity
// A long segment gets a coarser grid rather than a solve that takes seconds
// (a 1.2 km zigzag at this cap: 34 iterations, about 1 s).
constexpr std::size_t kMaxNodes = 1500;

using Dual = ad::Dual2<4>;  // e, psi, phi, kappa_1 of one node

double floor_at(double x, double lo) { return std::max(x, lo); }
double reciprocal(double x) { return 1.0 / x; }
using ad::reciprocal;
Dual floor_at(const Dual& x, double lo) { return x.v < lo ? Dual(lo) : x; }

struct Frenet {
  const VehicleGeometry& g;
  double gear;
  // d(e, psi, phi)/ds at a node, with the path's travel curvature k.
  template <class T>
  std::array<T, 3> rate(const T& e, const T& psi, const T& phi, const T& kappa, double k) const {
    using std::cos;
    using std::sin;
    using std::tan;
    const double M = g.hitch_offset_m, L2 = g.trailer_wheelbase_m;
    const T sp = sin(phi), cp = cos(phi);
    // Trailer speed per unit of tractor speed; floored so that a trial point
    // of the solver far outside the feasible set stays finite.
    const T inv_den = reciprocal(floor_at(cp + M * kappa * sp, 0.05));
    const T trailer_curvature = (gear / L2) * (sp - M * kappa * cp) * inv_den;
    const T phi_per_m = gear * (kappa * (1.0 + (M / L2) * cp) - sp * (1.0 / L2)) * inv_den;
    const T along = floor_at(1.0 - k * e, 0.05);  // metres of the offset curve per metre of path
    const T ds_trailer = along * reciprocal(cos(psi));
    return {along * tan(psi), trailer_curvature * ds_trailer - k, phi_per_m * ds_trailer};
  }
};

class PlanTnlp final : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;

  PlanTnlp(const VehicleGeometry& g, const ArticulationPlanSettings& s, std::vector<double> k, double h,
           std::vector<double> guess)
      : model_{g, s.gear}, s_(s), k_(std::move(k)), h_(h), guess_(std::move(guess)) {
    nodes_ = static_cast<Index>(k_.size());
  }

  std::vector<double> x;
  bool finalized = false;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = kVars * nodes_;
    // Continuity, then one row per interval for the steering rate: the change
    // of road-wheel angle over the interval.
    m = (kRows + 1) * (nodes_ - 1);
    nnz_jac = (nodes_ - 1) * (kRows * kVars + kRows + 2);
    nnz_h = 10 * nodes_ + (nodes_ - 1);
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    const VehicleGeometry& g = model_.g;
    const double kmax = s_.steer_fraction * g.max_curvature_per_m();
    for (Index i = 0; i < nodes_; ++i) {
      Number* l = xl + kVars * i;
      Number* u = xu + kVars * i;
      l[0] = -kInf, u[0] = kInf;
      l[1] = -kPlanMaxHeadingRad, u[1] = kPlanMaxHeadingRad;
      l[2] = -s_.limit_rad, u[2] = s_.limit_rad;
      l[3] = -kmax, u[3] = kmax;
    }
    xl[0] = xu[0] = s_.start_offset_m;
    xl[1] = xu[1] = s_.start_heading_rad;
    xl[2] = xu[2] = std::clamp(s_.start_articulation_rad, -s_.limit_rad, s_.limit_rad);
    const Index continuity = kRows * (nodes_ - 1);
    for (Index r = 0; r < continuity; ++r) gl[r] = gu[r] = 0.0;
    const double step_change = s_.max_steer_change_per_m > 0.0 ? s_.max_steer_change_per_m * h_ : kInf;
    for (Index r = continuity; r < m; ++r) gl[r] = -step_change, gu[r] = step_change;
    return true;
  }

  bool get_starting_point(Index n, bool, Number* x0, bool, Number*, Number*, Index, bool, Number*) override {
    std::copy(guess_.begin(), guess_.begin() + n, x0);
    return true;
  }

  bool eval_f(Index, const Number* w, bool, Number& f) override {
    f = 0.0;
    for (Index i = 0; i < nodes_; ++i) {
      const Number* xi = w + kVars * i;
      const double wpsi = s_.heading_weight_m * xi[1];
      f += weight(i) * (xi[0] * xi[0] + wpsi * wpsi);
      if (i + 1 < nodes_) {
        const double dk = s_.smoothness_m3 * (w[kVars * (i + 1) + 3] - xi[3]) / h_;
        f += h_ * dk * dk;
      }
    }
    return std::isfinite(f);
  }

  bool eval_grad_f(Index n, const Number* w, bool, Number* grad) override {
    std::fill(grad, grad + n, 0.0);
    const double ws2 = s_.smoothness_m3 * s_.smoothness_m3 / h_;
    for (Index i = 0; i < nodes_; ++i) {
      const Number* xi = w + kVars * i;
      grad[kVars * i + 0] += 2.0 * weight(i) * xi[0];
      grad[kVars * i + 1] += 2.0 * weight(i) * s_.heading_weight_m * s_.heading_weight_m * xi[1];
      if (i + 1 < nodes_) {
        const double d = 2.0 * ws2 * (w[kVars * (i + 1) + 3] - xi[3]);
        grad[kVars * (i + 1) + 3] += d;
        grad[kVars * i + 3] -= d;
      }
    }
    return true;
  }

  bool eval_g(Index, const Number* w, bool, Index, Number* c) override {
    for (Index i = 0; i + 1 < nodes_; ++i) {
      const Number* a = w + kVars * i;
      const Number* b = a + kVars;
      const auto d = increment<double>(a[0], a[1], a[2], a[3], i);
      for (int r = 0; r < kRows; ++r) c[kRows * i + r] = b[r] - a[r] - d[static_cast<std::size_t>(r)];
      c[kRows * (nodes_ - 1) + i] = steer(b[3]) - steer(a[3]);
    }
    return true;
  }

  bool eval_jac_g(Index, const Number* w, bool, Index, Index, Index* rows, Index* cols, Number* values) override {
    Index t = 0;
    if (!values) {
      for (Index i = 0; i + 1 < nodes_; ++i)
        for (int r = 0; r < kRows; ++r) {
          for (int v = 0; v < kVars; ++v) rows[t] = kRows * i + r, cols[t] = kVars * i + v, ++t;
          rows[t] = kRows * i + r, cols[t] = kVars * (i + 1) + r, ++t;
        }
      for (Index i = 0; i + 1 < nodes_; ++i) {
        rows[t] = kRows * (nodes_ - 1) + i, cols[t] = kVars * i + 3, ++t;
        rows[t] = kRows * (nodes_ - 1) + i, cols[t] = kVars * (i + 1) + 3, ++t;
      }
      return true;
    }
    for (Index i = 0; i + 1 < nodes_; ++i) {
      const auto d = derivatives(w, i);
      for (int r = 0; r < kRows; ++r) {
        for (int v = 0; v < kVars; ++v)
          values[t++] = (v == r ? -1.0 : 0.0) - d[static_cast<std::size_t>(r)].g[static_cast<std::size_t>(v)];
        values[t++] = 1.0;
      }
    }
    for (Index i = 0; i + 1 < nodes_; ++i) {
      values[t++] = -steer_slope(w[kVars * i + 3]);
      values[t++] = steer_slope(w[kVars * (i + 1) + 3]);
    }
    return true;
  }

  bool eval_h(Index, const Number* w, bool, Number obj_factor, Index, const Number* lambda, bool, Index,
              Index* rows, Index* cols, Number* values) override {
    Index t = 0;
    if (!values) {
      for (Index i = 0; i < nodes_; ++i) {
        for (int a = 0; a < kVars; ++a)
          for (int b = 0; b <= a; ++b) rows[t] = kVars * i + a, cols[t] = kVars * i + b, ++t;
        if (i + 1 < nodes_) rows[t] = kVars * (i + 1) + 3, cols[t] = kVars * i + 3, ++t;
      }
      return true;
    }
    const double ws2 = s_.smoothness_m3 * s_.smoothness_m3 / h_;
    for (Index i = 0; i < nodes_; ++i) {
      std::array<double, Dual::kHess> block{};
      block[ad::tri(0, 0)] = obj_factor * 2.0 * weight(i);
      block[ad::tri(1, 1)] = obj_factor * 2.0 * weight(i) * s_.heading_weight_m * s_.heading_weight_m;
      // Smoothness: (k_{i+1} - k_i)^2 touches k_i from both neighbours.
      const int neighbours = (i > 0 ? 1 : 0) + (i + 1 < nodes_ ? 1 : 0);
      block[ad::tri(3, 3)] = obj_factor * 2.0 * ws2 * neighbours;
      if (i + 1 < nodes_) {
        const auto d = derivatives(w, i);
        for (int r = 0; r < kRows; ++r) {
          const double l = -lambda[kRows * i + r];
          for (int q = 0; q < Dual::kHess; ++q)
            block[static_cast<std::size_t>(q)] += l * d[static_cast<std::size_t>(r)].h[static_cast<std::size_t>(q)];
        }
      }
      // The steering-rate row of interval i holds steer(kappa_{i+1}) - steer(kappa_i).
      const Index rate_rows = kRows * (nodes_ - 1);
      const double kappa = w[kVars * i + 3];
      if (i + 1 < nodes_) block[ad::tri(3, 3)] -= lambda[rate_rows + i] * steer_curvature(kappa);
      if (i > 0) block[ad::tri(3, 3)] += lambda[rate_rows + i - 1] * steer_curvature(kappa);
      for (double v : block) values[t++] = v;
      if (i + 1 < nodes_) values[t++] = -obj_factor * 2.0 * ws2;
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* w, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    x.assign(w, w + n);
    finalized = true;
  }

 private:
  // Trapezoid weights, and the end's error counted as if it lasted one more
  // trailer wheelbase: the segment's end (a dock, a cusp) is where the
  // trailer must be on the path, and the next segment starts from there.
  double weight(Index i) const {
    if (i + 1 == nodes_) return 0.5 * h_ + model_.g.trailer_wheelbase_m;
    return i == 0 ? 0.5 * h_ : h_;
  }

  // The change of (e, psi, phi) over interval i by Heun's method (explicit
  // trapezoid, kappa_1 held): second order, so that the plan on its 0.2 m
  // grid is a trajectory of the continuous model to millimetres, where
  // Euler's first order left centimetres (tests/test_articulation_plan.cpp).
  template <class T>
  std::array<T, 3> increment(const T& e, const T& psi, const T& phi, const T& kappa, Index i) const {
    const auto j = static_cast<std::size_t>(i);
    const std::array<T, 3> f0 = model_.rate(e, psi, phi, kappa, k_[j]);
    const std::array<T, 3> f1 = model_.rate(e + h_ * f0[0], psi + h_ * f0[1], phi + h_ * f0[2], kappa, k_[j + 1]);
    return {0.5 * h_ * (f0[0] + f1[0]), 0.5 * h_ * (f0[1] + f1[1]), 0.5 * h_ * (f0[2] + f1[2])};
  }

  std::array<Dual, 3> derivatives(const Number* w, Index i) const {
    const Number* a = w + kVars * i;
    return increment<Dual>(Dual::variable(a[0], 0), Dual::variable(a[1], 1), Dual::variable(a[2], 2),
                           Dual::variable(a[3], 3), i);
  }

  // Road-wheel angle of a tractor curvature, and its first two derivatives.
  double steer(double kappa) const { return std::atan(model_.g.tractor_wheelbase_m * kappa); }
  double steer_slope(double kappa) const {
    const double L1 = model_.g.tractor_wheelbase_m, q = L1 * kappa;
    return L1 / (1.0 + q * q);
  }
  double steer_curvature(double kappa) const {
    const double L1 = model_.g.tractor_wheelbase_m, q = L1 * kappa, d = 1.0 + q * q;
    return -2.0 * L1 * L1 * q / (d * d);
  }

  Frenet model_;
  ArticulationPlanSettings s_;
  std::vector<double> k_;
  double h_;
  std::vector<double> guess_;
  Index nodes_ = 0;
};

}  // namespace

ArticulationPlan plan_articulation(const VehicleGeometry& g, const std::vector<double>& path_curvature,
                                   double table_step_m, double plan_step_m, const ArticulationPlanSettings& s) {
  ArticulationPlan out;
  if (path_curvature.size() < 2 || !(table_step_m > 0.0) || !(plan_step_m > 0.0)) return out;
  // A start the model cannot hold (a heading across the path) is refused
  // rather than planned from a clamped, different state.
  if (!std::isfinite(s.start_offset_m) || !(std::abs(s.start_heading_rad) < kPlanMaxHeadingRad) ||
      !std::isfinite(s.start_articulation_rad))
    return out;
  const double length = table_step_m * static_cast<double>(path_curvature.size() - 1);
  const auto nodes =
      std::min(kMaxNodes, static_cast<std::size_t>(std::ceil(length / plan_step_m)) + 1);
  if (nodes < 3) return out;
  const double h = length / static_cast<double>(nodes - 1);
  std::vector<double> k(nodes), guess(kVars * nodes, 0.0);
  for (std::size_t i = 0; i < nodes; ++i) {
    k[i] = interpolate_uniform(path_curvature, table_step_m, static_cast<double>(i) * h);
    // Start from the trailer on the path at the steady state of its
    // curvature: infeasible where the plan is needed, which IPOPT repairs.
    const double phi = std::clamp(steady_state_articulation(g, s.gear * k[i]), -s.limit_rad, s.limit_rad);
    guess[kVars * i + 2] = phi;
    guess[kVars * i + 3] = std::clamp(equilibrium_tractor_curvature(g, phi),
                                      -s.steer_fraction * g.max_curvature_per_m(),
                                      s.steer_fraction * g.max_curvature_per_m());
  }
  guess[0] = s.start_offset_m;
  guess[1] = s.start_heading_rad;
  guess[2] = std::clamp(s.start_articulation_rad, -s.limit_rad, s.limit_rad);

  const std::lock_guard<std::mutex> lock(detail::ipopt_mutex());
  const auto t0 = std::chrono::steady_clock::now();
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(false, false);
  Ipopt::SmartPtr<Ipopt::OptionsList> o = app->Options();
  o->SetIntegerValue("print_level", 0);
  o->SetStringValue("sb", "yes");
  o->SetIntegerValue("max_iter", s.max_iterations);
  o->SetNumericValue("tol", 1e-7);
  o->SetNumericValue("acceptable_tol", 1e-5);
  o->SetIntegerValue("mumps_permuting_scaling", 0);
  o->SetIntegerValue("mumps_scaling", 0);
  out.attempted = true;  // from here a failure is IPOPT's
  if (app->Initialize("") != Ipopt::Solve_Succeeded) return out;
  Ipopt::SmartPtr<PlanTnlp> nlp = new PlanTnlp(g, s, std::move(k), h, std::move(guess));
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  // What the solve cost, whatever its outcome.
  const Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
  out.iterations = Ipopt::IsValid(stats) ? stats->IterationCount() : 0;
  out.solve_time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const bool ok = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  if (!ok || !nlp->finalized) return out;
  for (double v : nlp->x)
    if (!std::isfinite(v)) return out;
  out.solved = true;
  out.step_m = h;
  out.articulation_rad.resize(nodes);
  out.offset_m.resize(nodes);
  out.heading_offset_rad.resize(nodes);
  out.tractor_curvature_per_m.resize(nodes);
  for (std::size_t i = 0; i < nodes; ++i) {
    out.offset_m[i] = nlp->x[kVars * i + 0];
    out.heading_offset_rad[i] = nlp->x[kVars * i + 1];
    out.articulation_rad[i] = nlp->x[kVars * i + 2];
    out.tractor_curvature_per_m[i] = nlp->x[kVars * i + 3];
  }
  return out;
}

}  // namespace hitchpilot
