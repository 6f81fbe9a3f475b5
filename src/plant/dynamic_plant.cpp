#include "hitchpilot/plant/dynamic_plant.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

#include "hitchpilot/vehicle/steering_actuator.hpp"

namespace hitchpilot {

namespace {

constexpr double kG = 9.81;
constexpr double kRollingBlendMps = 0.05;  // rolling resistance sign blend
constexpr double kRefSignBlendMps = 0.05;  // feed-forward sign blend

struct Preset {
  double m1, a1_frac, k1_frac;            // tractor mass, CG/L1 ahead of rear axle, radius of gyration/L1
  double m2, c2_frac, k2_frac;            // empty trailer mass, CG/L2 ahead of axle centre, gyration/(L2+1 m)
  double payload, payload_c2_frac;
  int axles;
  double spread;
  int tyres_front, tyres_rear, tyres_trailer;
  double peak_load, friction, cc;
};

// docs/plants.md, "Presets".
Preset preset(const std::string& name) {
  if (name == "pickup") return {2700, 0.55, 0.45, 1200, 0.08, 0.30, 1500, 0.08, 1, 0.9, 2, 2, 2, 12000, 0.9, 8.0};
  if (name == "semi-trailer")
    return {8000, 0.60, 0.50, 7000, 0.45, 0.30, 20000, 0.45, 3, 1.31, 2, 4, 4, 35000, 0.8, 7.0};
  if (name == "farm-trailer")
    return {6000, 0.35, 0.45, 3000, 0.10, 0.30, 8000, 0.10, 2, 1.0, 2, 2, 2, 30000, 0.8, 6.0};
  throw std::invalid_argument("preset: unknown preset \"" + name +
                              "\"; known: \"pickup\", \"semi-trailer\", \"farm-trailer\"");
}

[[noreturn]] void bad(const std::string& field, const std::string& why) {
  throw std::invalid_argument(field + ": " + why);
}

// Solves a 4x4 system by Gaussian elimination with partial pivoting.
std::array<double, 4> solve4(std::array<std::array<double, 4>, 4> a, std::array<double, 4> b) {
  for (int c = 0; c < 4; ++c) {
    int piv = c;
    for (int r = c + 1; r < 4; ++r)
      if (std::abs(a[r][c]) > std::abs(a[piv][c])) piv = r;
    std::swap(a[c], a[piv]);
    std::swap(b[c], b[piv]);
    for (int r = c + 1; r < 4; ++r) {
      const double f = a[r][c] / a[c][c];
      for (int k = c; k < 4; ++k) a[r][k] -= f * a[c][k];
      b[r] -= f * b[c];
    }
  }
  std::array<double, 4> x{};
  for (int r = 3; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < 4; ++k) s -= a[r][k] * x[k];
    x[r] = s / a[r][r];
  }
  return x;
}

Vec2 normal(double heading) { return {-std::sin(heading), std::cos(heading)}; }

DynamicPlant::Q axpy(const DynamicPlant::Q& q, const DynamicPlant::Q& d, double h) {
  return {q.hx + h * d.hx,   q.hy + h * d.hy,   q.p1 + h * d.p1,   q.p2 + h * d.p2,
          q.dhx + h * d.dhx, q.dhy + h * d.dhy, q.dp1 + h * d.dp1, q.dp2 + h * d.dp2};
}

}  // namespace

DynamicParams resolve_dynamic_params(const VehicleGeometry& g, const DynamicPlantSettings& s) {
  // The geometry and the stepping first: everything below derives from them.
  (void)g.checked();
  if (!(s.step_s >= kMinPlantStepS) || !std::isfinite(s.step_s)) bad("step", "must be at least 1e-06 s");
  if (!(s.max_accel_mps2 > 0.0) || !std::isfinite(s.max_accel_mps2)) bad("max_accel", "must be > 0");
  const Preset pr = preset(s.preset);
  const double L1 = g.tractor_wheelbase_m, L2 = g.trailer_wheelbase_m, M = g.hitch_offset_m;
  DynamicParams p;
  auto pos = [](const std::optional<double>& v, double def, const char* field) {
    const double x = v.value_or(def);
    if (!(x > 0.0) || !std::isfinite(x)) bad(field, "must be > 0");
    return x;
  };
  auto nonneg = [](const std::optional<double>& v, double def, const char* field) {
    const double x = v.value_or(def);
    if (!(x >= 0.0) || !std::isfinite(x)) bad(field, "must be >= 0");
    return x;
  };
  p.m1 = pos(s.tractor_mass_kg, pr.m1, "tractor_mass");
  p.a1 = s.tractor_cg_m.value_or(pr.a1_frac * L1);
  if (!(p.a1 >= 0.0 && p.a1 < L1)) bad("tractor_cg", "must be in [0, tractor_wheelbase)");
  p.iz1 = pos(s.tractor_inertia_kgm2, p.m1 * std::pow(pr.k1_frac * L1, 2), "tractor_inertia");

  const double me = pos(s.trailer_mass_kg, pr.m2, "trailer_mass");
  const double ce = s.trailer_cg_m.value_or(pr.c2_frac * L2);
  if (!(ce >= 0.0 && ce < L2)) bad("trailer_cg", "must be in [0, trailer_wheelbase)");
  const double ie = pos(s.trailer_inertia_kgm2, me * std::pow(pr.k2_frac * (L2 + 1.0), 2), "trailer_inertia");
  const double mp = nonneg(s.payload_mass_kg, pr.payload, "payload_mass");
  const double cp = s.payload_cg_m.value_or(pr.payload_c2_frac * L2);
  if (!(cp >= 0.0 && cp < L2)) bad("payload_cg", "must be in [0, trailer_wheelbase)");
  p.m2 = me + mp;
  p.c2 = (me * ce + mp * cp) / p.m2;
  // Payload as a uniform load 0.7 L2 long centred at its CG.
  p.iz2 = ie + me * std::pow(ce - p.c2, 2) + mp * (std::pow(0.7 * L2, 2) / 12.0 + std::pow(cp - p.c2, 2));

  p.trailer_axles = s.trailer_axles.value_or(pr.axles);
  if (p.trailer_axles < 1 || p.trailer_axles > 3) bad("trailer_axles", "must be 1, 2 or 3");
  p.axle_spread_m = nonneg(s.axle_spread_m, p.trailer_axles == 1 ? 0.0 : pr.spread, "axle_spread");
  if (p.trailer_axles > 1 && !(p.axle_spread_m > 0.0)) bad("axle_spread", "must be > 0 with several axles");
  if ((p.trailer_axles - 1) * 0.5 * p.axle_spread_m >= 0.5 * L2)
    bad("axle_spread", "the axle group must fit within half the trailer wheelbase");
  p.tyres_front = pr.tyres_front;
  p.tyres_rear = pr.tyres_rear;
  p.tyres_trailer = pr.tyres_trailer;
  p.tire.peak_load_n = pr.peak_load;
  p.tire.friction = pos(s.friction, pr.friction, "friction");
  p.tire.cornering_coefficient = pos(s.cornering_coefficient, pr.cc, "cornering_coefficient");
  p.steer_lag_s = nonneg(s.steer_lag_s, 0.05, "steer_lag");
  p.pedal_limit_g = pos(s.pedal_limit_g, 0.3, "pedal_limit");
  p.rolling_resistance = nonneg(s.rolling_resistance, 0.01, "rolling_resistance");

  // Static loads: trailer about the hitch, then the tractor with the hitch load at M.
  p.fz_hitch = p.m2 * kG * p.c2 / L2;
  p.fz_trailer_axle = (p.m2 * kG - p.fz_hitch) / p.trailer_axles;
  p.fz_front = (p.m1 * kG * p.a1 - p.fz_hitch * M) / L1;
  p.fz_rear = p.m1 * kG + p.fz_hitch - p.fz_front;
  if (!(p.fz_front > 0.05 * p.m1 * kG)) bad("tractor_cg", "the front axle carries under 5% of the tractor's weight");
  if (!(p.fz_rear > 0.0)) bad("tractor_cg", "the rear axle is unloaded");
  return p;
}

DynamicPlant::DynamicPlant(const VehicleGeometry& g, const DynamicPlantSettings& settings)
    : g_(g), settings_(settings), p_(resolve_dynamic_params(g, settings)) {
  const double mu = p_.tire.friction;
  axles_.clear();
  axles_.push_back({0, g_.hitch_offset_m + g_.tractor_wheelbase_m, true,
                    axle_cornering_stiffness(p_.tire, p_.fz_front, p_.tyres_front), mu * p_.fz_front,
                    p_.fz_front});
  axles_.push_back({0, g_.hitch_offset_m, false, axle_cornering_stiffness(p_.tire, p_.fz_rear, p_.tyres_rear),
                    mu * p_.fz_rear, p_.fz_rear});
  for (int j = 0; j < p_.trailer_axles; ++j) {
    const double off = (j - 0.5 * (p_.trailer_axles - 1)) * p_.axle_spread_m;
    axles_.push_back({1, -g_.trailer_wheelbase_m + off, false,
                      axle_cornering_stiffness(p_.tire, p_.fz_trailer_axle, p_.tyres_trailer),
                      mu * p_.fz_trailer_axle, p_.fz_trailer_axle});
  }
  slips_.assign(axles_.size(), 0.0);
  reset(VehicleState{}, 0.0, 0.0);
}

void DynamicPlant::reset(const VehicleState& s, double steer_rad, double speed) {
  steer_ = clamp_abs(steer_rad, g_.max_steer_rad);
  const double M = g_.hitch_offset_m, L1 = g_.tractor_wheelbase_m, L2 = g_.trailer_wheelbase_m;
  const Vec2 e1 = unit(s.heading_rad), n1 = normal(s.heading_rad);
  const double kappa = std::tan(steer_) / L1;
  q_.p1 = s.heading_rad;
  q_.p2 = s.heading_rad - s.articulation_rad;
  q_.hx = s.x_m - M * e1.x;
  q_.hy = s.y_m - M * e1.y;
  q_.dp1 = speed * kappa;
  q_.dp2 = speed * (std::sin(s.articulation_rad) - M * kappa * std::cos(s.articulation_rad)) / L2;
  q_.dhx = speed * e1.x - M * q_.dp1 * n1.x;
  q_.dhy = speed * e1.y - M * q_.dp1 * n1.y;
  v_ref_ = speed;
  integ_ = 0.0;
  pedal_force_ = 0.0;
  max_slip_ = 0.0;
  hitch_force_ = {};
  std::fill(slips_.begin(), slips_.end(), 0.0);
}

void DynamicPlant::disturb(double lateral_push_m, double heading_kick_rad) {
  const VehicleState moved = disturbed_state(g_, state(), lateral_push_m, heading_kick_rad);
  // The hitch velocity turns with the bodies, so the tyres see the same slip
  // after the kick as before it; yaw rates do not depend on the heading.
  const Vec2 e1 = unit(q_.p1), n1 = normal(q_.p1);
  const Vec2 dh{q_.dhx, q_.dhy};
  const double u = dot(dh, e1), w = dot(dh, n1);
  const double M = g_.hitch_offset_m;
  q_.p1 = moved.heading_rad;
  q_.p2 = moved.heading_rad - moved.articulation_rad;
  const Vec2 e1_new = unit(q_.p1), n1_new = normal(q_.p1);
  q_.hx = moved.x_m - M * e1_new.x;
  q_.hy = moved.y_m - M * e1_new.y;
  q_.dhx = u * e1_new.x + w * n1_new.x;
  q_.dhy = u * e1_new.y + w * n1_new.y;
}

VehicleState DynamicPlant::state() const {
  const double M = g_.hitch_offset_m;
  return {q_.hx + M * std::cos(q_.p1), q_.hy + M * std::sin(q_.p1), q_.p1, q_.p1 - q_.p2};
}

double DynamicPlant::speed_mps() const {
  // Rear-axle velocity along the tractor axis (the hitch lies on that axis).
  return q_.dhx * std::cos(q_.p1) + q_.dhy * std::sin(q_.p1);
}

DynamicPlant::Q DynamicPlant::rate(const Q& q, double steer, double drive, bool record) {
  const double heading[2] = {q.p1, q.p2};
  const double dp[2] = {q.dp1, q.dp2};
  const Vec2 e[2] = {unit(q.p1), unit(q.p2)};
  const Vec2 n[2] = {normal(q.p1), normal(q.p2)};
  const Vec2 dh{q.dhx, q.dhy};
  const double m[2] = {p_.m1, p_.m2};
  const double iz[2] = {p_.iz1, p_.iz2};
  const double bcg[2] = {g_.hitch_offset_m + p_.a1, -g_.trailer_wheelbase_m + p_.c2};

  std::array<std::array<double, 4>, 4> A{};
  std::array<double, 4> b{};
  for (int i = 0; i < 2; ++i) {
    A[0][0] += m[i];
    A[1][1] += m[i];
    A[0][2 + i] += m[i] * bcg[i] * n[i].x;
    A[1][2 + i] += m[i] * bcg[i] * n[i].y;
    A[2 + i][0] += m[i] * bcg[i] * n[i].x;
    A[2 + i][1] += m[i] * bcg[i] * n[i].y;
    A[2 + i][2 + i] += m[i] * bcg[i] * bcg[i] + iz[i];
    // Centripetal acceleration of the CG, -dp^2 b e, moved to the right side.
    b[0] += m[i] * dp[i] * dp[i] * bcg[i] * e[i].x;
    b[1] += m[i] * dp[i] * dp[i] * bcg[i] * e[i].y;
  }
  Vec2 tractor_tyres{};
  double max_slip = 0.0;
  for (const Axle& ax : axles_) {
    const int i = ax.body;
    const Vec2 v = dh + (dp[i] * ax.x) * n[i];
    const double wh = heading[i] + (ax.steered ? steer : 0.0);
    const Vec2 ew = unit(wh), nw = normal(wh);
    const double u = dot(v, ew), w = dot(v, nw);
    double fx = -p_.rolling_resistance * ax.fz * u / std::sqrt(u * u + kRollingBlendMps * kRollingBlendMps);
    double mu_fz = ax.mu_fz;
    if (!ax.steered && i == 0) {
      fx += drive;
      mu_fz = std::sqrt(std::max(0.0, mu_fz * mu_fz - drive * drive));
    }
    const double slip = blended_slip(p_.tire, u, w);
    if (record) {
      slips_[static_cast<std::size_t>(&ax - axles_.data())] = std::atan(slip);
      max_slip = std::max(max_slip, std::abs(std::atan(slip)));
    }
    const double fy = fiala_lateral_force(slip, ax.c, mu_fz);
    const Vec2 f = fx * ew + fy * nw;
    b[0] += f.x;
    b[1] += f.y;
    b[2 + i] += ax.x * dot(n[i], f);
    if (i == 0) tractor_tyres = tractor_tyres + f;
  }
  const std::array<double, 4> acc = solve4(A, b);
  if (record) {
    max_slip_ = max_slip;
    const Vec2 a1 = Vec2{acc[0], acc[1]} + (acc[2] * bcg[0]) * n[0] - (dp[0] * dp[0] * bcg[0]) * e[0];
    hitch_force_ = m[0] * a1 - tractor_tyres;
  }
  return {q.dhx, q.dhy, q.dp1, q.dp2, acc[0], acc[1], acc[2], acc[3]};
}

void DynamicPlant::advance(const PlantCommand& cmd, double dt_s) {
  require_advance_interval(dt_s);
  const int steps = std::max(1, static_cast<int>(std::ceil(dt_s / settings_.step_s - 1e-9)));
  const double h = dt_s / steps;
  const double mass = p_.m1 + p_.m2;
  const double f_max = std::min(p_.pedal_limit_g * mass * kG, 0.95 * p_.tire.friction * p_.fz_rear);
  const double i_max = 0.1 * mass * kG;
  const double target = clamp_abs(cmd.steer_rad, g_.max_steer_rad);
  const double lag_gain = p_.steer_lag_s > 0.0 ? 1.0 - std::exp(-h / p_.steer_lag_s) : 1.0;
  for (int k = 0; k < steps; ++k) {
    // Steering actuator: first-order lag, then the rate limit and saturation.
    const double max_step = g_.max_steer_rate_radps * h;
    const double steer_end =
        clamp_abs(steer_ + std::clamp((target - steer_) * lag_gain, -max_step, max_step), g_.max_steer_rad);
    // Speed reference: the commanded target within the slope limit.
    const double dv = std::clamp(cmd.speed_mps - v_ref_, -settings_.max_accel_mps2 * h,
                                 settings_.max_accel_mps2 * h);
    v_ref_ += dv;
    const double v = speed_mps();
    double force;
    if (v_ref_ == 0.0 && cmd.speed_mps == 0.0) {
      // Holding brake: at a zero target the brake opposes any motion.
      integ_ = 0.0;
      force = -mass * p_.hold_gain_per_s * v;
    } else {
      const double err = v_ref_ - v;
      const double rr = p_.rolling_resistance * mass * kG * v_ref_ /
                        std::sqrt(v_ref_ * v_ref_ + kRefSignBlendMps * kRefSignBlendMps);
      force = mass * (dv / h + p_.kp_per_s * err) + integ_ + rr;
      integ_ = std::clamp(integ_ + mass * p_.ki_per_s2 * err * h, -i_max, i_max);
    }
    force = std::clamp(force, -f_max, f_max);
    pedal_force_ = force;

    const double steer_mid = 0.5 * (steer_ + steer_end);
    const Q k1 = rate(q_, steer_mid, force, true);
    const Q k2 = rate(axpy(q_, k1, 0.5 * h), steer_mid, force, false);
    const Q k3 = rate(axpy(q_, k2, 0.5 * h), steer_mid, force, false);
    const Q k4 = rate(axpy(q_, k3, h), steer_mid, force, false);
    Q sum = axpy(axpy(axpy(k1, k2, 2.0), k3, 2.0), k4, 1.0);
    q_ = axpy(q_, sum, h / 6.0);
    steer_ = steer_end;
  }
}

}  // namespace hitchpilot
