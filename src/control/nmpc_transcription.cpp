// The NMPC's optimal control problem transcribed by multiple shooting, with
// exact first and second derivatives from a small forward-mode AD type
// (src/core/second_order_ad.hpp) over the six variables of one shooting block.

#include <algorithm>
#include <cmath>

#include "hitchpilot/control/nmpc_controller.hpp"
#include "../core/second_order_ad.hpp"

namespace hitchpilot::nmpc {

namespace {

constexpr int kHess = kBlock * (kBlock + 1) / 2;  // 21
constexpr int kNodeHess = kStates * (kStates + 1) / 2;  // 15
constexpr double kInf = 1e20;  // beyond IPOPT's nlp_*_bound_inf (1e19): no bound

using ad::tri;
/// Value, gradient and Hessian with respect to the kBlock variables.
using Ad = ad::Dual2<kBlock>;

// ---- the model and the cost, generic in the scalar type -------------------

template <class T>
void rate(const Transcription::Config& c, double v, const T* z, const T& u, T* out) {
  using std::cos;
  using std::sin;
  using std::tan;
  const VehicleGeometry& g = c.geometry;
  const double L2 = g.trailer_wheelbase_m;
  const T kappa = tan(z[4]) * (1.0 / g.tractor_wheelbase_m);
  out[0] = v * cos(z[2]);
  out[1] = v * sin(z[2]);
  out[2] = v * kappa;
  out[3] = v * (kappa * (1.0 + (g.hitch_offset_m / L2) * cos(z[3])) - sin(z[3]) * (1.0 / L2));
  out[4] = u;
}

/// One shooting interval: classical RK4 with `substeps` steps, u held.
template <class T>
void shoot(const Transcription::Config& c, double v, const T* z, const T& u, T* out) {
  const double h = c.step_s / c.substeps;
  T y[kStates], k1[kStates], k2[kStates], k3[kStates], k4[kStates], tmp[kStates];
  for (int i = 0; i < kStates; ++i) y[i] = z[i];
  for (int s = 0; s < c.substeps; ++s) {
    rate(c, v, y, u, k1);
    for (int i = 0; i < kStates; ++i) tmp[i] = y[i] + (0.5 * h) * k1[i];
    rate(c, v, tmp, u, k2);
    for (int i = 0; i < kStates; ++i) tmp[i] = y[i] + (0.5 * h) * k2[i];
    rate(c, v, tmp, u, k3);
    for (int i = 0; i < kStates; ++i) tmp[i] = y[i] + h * k3[i];
    rate(c, v, tmp, u, k4);
    for (int i = 0; i < kStates; ++i) y[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  for (int i = 0; i < kStates; ++i) out[i] = y[i];
}

/// Lateral and heading error of the control point of state z against r.
template <class T>
void control_point_errors(const Transcription::Config& c, const ReferencePoint& r, const T* z, T& lateral,
                          T& heading) {
  using std::cos;
  using std::sin;
  const VehicleGeometry& g = c.geometry;
  const double M = g.hitch_offset_m;
  const double Lc = g.trailer_wheelbase_m - c.control_offset_m;  // hitch to control point
  const T th2 = z[2] - z[3];
  const T px = z[0] - M * cos(z[2]) - Lc * cos(th2);
  const T py = z[1] - M * sin(z[2]) - Lc * sin(th2);
  const T dx = px - r.x_m, dy = py - r.y_m;
  const T along = r.tx * dx + r.ty * dy;   // along the travel tangent
  const T across = r.tx * dy - r.ty * dx;  // > 0 left of it, facing travel
  if (c.curvature_corrected_errors) {
    // The path near r, to second order: across = kappa along^2 / 2, heading
    // = heading_r + kappa along (heading and along both in travel terms).
    lateral = across - (0.5 * r.curvature_per_m) * (along * along);
    heading = th2 - r.heading_rad - r.curvature_per_m * along;
  } else {
    lateral = across;
    heading = th2 - r.heading_rad;
  }
}

inline double value_of(double x) { return x; }
template <int N>
double value_of(const ad::Dual2<N>& x) {
  return x.v;
}

/// Cost attributed to block k: node k's error terms (none at node 0, which is
/// fixed), an articulation beyond the bound, and, for k < N, the
/// steering-rate effort of interval k.
template <class T>
T block_cost(const Transcription::Config& c, const std::vector<ReferencePoint>& ref, int k, const T* z,
             const T* u) {
  const NmpcWeights& w = c.weights;
  const double dt = c.step_s;
  T cost(0.0);
  if (k > 0) {
    T e, h;
    control_point_errors(c, ref[static_cast<std::size_t>(k)], z, e, h);
    if (k < c.steps) {
      cost = (dt * w.lateral) * (e * e) + (dt * w.heading) * (h * h);
    } else {
      const T dphi = z[3] - ref[static_cast<std::size_t>(k)].articulation_rad;
      cost = w.terminal_lateral * (e * e) + w.terminal_heading * (h * h) + w.terminal_articulation * (dphi * dphi);
    }
    // The hard bound gives way to an articulation measured beyond it, so the
    // problem stays feasible; this term is what brings it back inside rather
    // than letting each solve's relaxed bound carry it further. Zero within.
    const double phi = value_of(z[3]);
    if (std::abs(phi) > c.articulation_bound_rad) {
      const T excess = phi > 0.0 ? z[3] - c.articulation_bound_rad : -z[3] - c.articulation_bound_rad;
      cost = cost + (dt * w.articulation_excess) * (excess * excess);
    }
  }
  if (u) cost = cost + (dt * w.steer_rate) * ((*u) * (*u));
  return cost;
}

}  // namespace

Transcription::Transcription(const Config& c) : c_(c) {
  c_.steps = std::max(1, c_.steps);
  c_.substeps = std::max(1, c_.substeps);
  const auto N = static_cast<std::size_t>(c_.steps);
  ref_.resize(N + 1);
  speeds_.assign(N, 1.0);
  dyn_grad_.assign(N * kStates * kBlock, 0.0);
  dyn_hess_.assign(N * kStates * kHess, 0.0);
  cost_grad_.assign((N + 1) * kBlock, 0.0);
  cost_hess_.assign((N + 1) * kHess, 0.0);
}

void Transcription::bounds(double* xl, double* xu, double* gl, double* gu) const {
  const VehicleGeometry& g = c_.geometry;
  // A measured articulation beyond the bound must not make the problem
  // infeasible at once: the bound then allows the current articulation.
  const double phi_bound = std::max(c_.articulation_bound_rad, std::abs(z0_[3]) + 0.01);
  for (int k = 0; k <= c_.steps; ++k) {
    double* l = xl + kBlock * k;
    double* u = xu + kBlock * k;
    if (k == 0) {
      for (int i = 0; i < kStates; ++i) l[i] = u[i] = z0_[static_cast<std::size_t>(i)];
    } else {
      l[0] = l[1] = l[2] = -kInf;
      u[0] = u[1] = u[2] = kInf;
      l[3] = -phi_bound, u[3] = phi_bound;
      l[4] = -g.max_steer_rad, u[4] = g.max_steer_rad;
    }
    if (k < c_.steps) l[5] = -g.max_steer_rate_radps, u[5] = g.max_steer_rate_radps;
  }
  for (int r = 0; r < m(); ++r) gl[r] = gu[r] = 0.0;
}

double Transcription::objective(const double* w) const {
  double f = 0.0;
  for (int k = 0; k <= c_.steps; ++k) {
    const double* b = w + kBlock * k;
    f += block_cost<double>(c_, ref_, k, b, k < c_.steps ? b + kStates : nullptr);
  }
  return f;
}

void Transcription::constraints(const double* w, double* gv) const {
  for (int k = 0; k < c_.steps; ++k) {
    const double* b = w + kBlock * k;
    double next[kStates];
    shoot<double>(c_, speeds_[static_cast<std::size_t>(k)], b, b[kStates], next);
    for (int i = 0; i < kStates; ++i) gv[kStates * k + i] = next[i] - w[kBlock * (k + 1) + i];
  }
}

void Transcription::propagate(int k, const double* z, double u, double* z_next) const {
  shoot<double>(c_, speeds_[static_cast<std::size_t>(std::clamp(k, 0, c_.steps - 1))], z, u, z_next);
}

std::array<double, 2> Transcription::errors(const double* z, int k) const {
  double e = 0.0, h = 0.0;
  control_point_errors<double>(c_, ref_[static_cast<std::size_t>(std::clamp(k, 0, c_.steps))], z, e, h);
  return {e, h};
}

void Transcription::jacobian_structure(int* rows, int* cols) const {
  int n = 0;
  for (int k = 0; k < c_.steps; ++k)
    for (int i = 0; i < kStates; ++i) {
      const int row = kStates * k + i;
      for (int j = 0; j < kBlock; ++j) rows[n] = row, cols[n++] = kBlock * k + j;
      rows[n] = row, cols[n++] = kBlock * (k + 1) + i;
    }
}

void Transcription::hessian_structure(int* rows, int* cols) const {
  int n = 0;
  for (int k = 0; k <= c_.steps; ++k) {
    const int size = k < c_.steps ? kBlock : kStates;
    for (int i = 0; i < size; ++i)
      for (int j = 0; j <= i; ++j) rows[n] = kBlock * k + i, cols[n++] = kBlock * k + j;
  }
}

void Transcription::differentiate(const double* w) {
  for (int k = 0; k <= c_.steps; ++k) {
    const double* b = w + kBlock * k;
    const bool interval = k < c_.steps;
    Ad z[kStates];
    for (int i = 0; i < kStates; ++i) z[i] = Ad::variable(b[i], i);
    const Ad u = interval ? Ad::variable(b[kStates], kStates) : Ad(0.0);
    const Ad cost = block_cost<Ad>(c_, ref_, k, z, interval ? &u : nullptr);
    const auto kk = static_cast<std::size_t>(k);
    std::copy(cost.g.begin(), cost.g.end(), cost_grad_.begin() + static_cast<long>(kk * kBlock));
    std::copy(cost.h.begin(), cost.h.end(), cost_hess_.begin() + static_cast<long>(kk * kHess));
    if (!interval) continue;
    Ad next[kStates];
    shoot<Ad>(c_, speeds_[kk], z, u, next);
    for (int i = 0; i < kStates; ++i) {
      const auto row = kk * kStates + static_cast<std::size_t>(i);
      std::copy(next[i].g.begin(), next[i].g.end(), dyn_grad_.begin() + static_cast<long>(row * kBlock));
      std::copy(next[i].h.begin(), next[i].h.end(), dyn_hess_.begin() + static_cast<long>(row * kHess));
    }
  }
}

void Transcription::objective_gradient(double* grad) const {
  for (int k = 0; k <= c_.steps; ++k) {
    const int size = k < c_.steps ? kBlock : kStates;
    for (int j = 0; j < size; ++j) grad[kBlock * k + j] = cost_grad_[static_cast<std::size_t>(kBlock * k + j)];
  }
}

void Transcription::jacobian_values(double* values) const {
  int n = 0;
  for (int k = 0; k < c_.steps; ++k)
    for (int i = 0; i < kStates; ++i) {
      const double* gr = &dyn_grad_[static_cast<std::size_t>((kStates * k + i) * kBlock)];
      for (int j = 0; j < kBlock; ++j) values[n++] = gr[j];
      values[n++] = -1.0;
    }
}

void Transcription::hessian_values(double obj_factor, const double* lambda, double* values) const {
  int n = 0;
  for (int k = 0; k <= c_.steps; ++k) {
    const bool interval = k < c_.steps;
    const int count = interval ? kHess : kNodeHess;
    const double* ch = &cost_hess_[static_cast<std::size_t>(k * kHess)];
    for (int t = 0; t < count; ++t) {
      double v = obj_factor * ch[t];
      if (interval)
        for (int i = 0; i < kStates; ++i)
          v += lambda[kStates * k + i] * dyn_hess_[static_cast<std::size_t>((kStates * k + i) * kHess + t)];
      values[n++] = v;
    }
  }
}

}  // namespace hitchpilot::nmpc
