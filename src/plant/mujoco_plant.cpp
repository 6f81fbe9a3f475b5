#include "hitchpilot/plant/mujoco_plant.hpp"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "hitchpilot/vehicle/steering_actuator.hpp"

namespace hitchpilot {

namespace {

constexpr double kG = 9.81;
constexpr double kWheelMass = 25.0;
constexpr double kKnuckleMass = 5.0;
constexpr double kRollingBlendMps = 0.05;  // the dynamic plant's sign blend of the rolling resistance

double yaw_of(const mjtNum* q) {  // q = (w, x, y, z)
  return std::atan2(2.0 * (q[0] * q[3] + q[1] * q[2]), 1.0 - 2.0 * (q[2] * q[2] + q[3] * q[3]));
}

double unwrap_near(double previous, double wrapped) { return previous + wrap_angle(wrapped - previous); }

// A wheel on a vertical suspension (spring and damper sized for 3 cm of
// static deflection under its share of the axle load), so that every wheel
// of the statically indeterminate chassis stays loaded.
void wheel(std::ostringstream& x, const char* name, double px, double py, double r, double mu, double load_n) {
  const double iw = kWheelMass * r * r / 4.0, is = kWheelMass * r * r / 2.0;
  const double k = std::max(load_n, 500.0) / 0.03, c = 2.0 * 0.7 * std::sqrt(k * std::max(load_n, 500.0) / 9.81);
  x << "<body name=\"" << name << "\" pos=\"" << px << " " << py << " 0\">"
    << "<inertial pos=\"0 0 0\" mass=\"" << kWheelMass << "\" diaginertia=\"" << iw << " " << is << " " << iw << "\"/>"
    << "<joint name=\"susp_" << name << "\" type=\"slide\" axis=\"0 0 1\" stiffness=\"" << k << "\" damping=\"" << c
    << "\"/>"
    << "<joint name=\"spin_" << name << "\" type=\"hinge\" axis=\"0 1 0\" damping=\"0.5\"/>"
    << "<geom type=\"cylinder\" size=\"" << r << " 0.1\" euler=\"1.5707963 0 0\" friction=\"" << mu
    << " 0.005 0.0001\"/></body>\n";
}

}  // namespace

std::string mujoco_vehicle_xml(const VehicleGeometry& g, const DynamicParams& p, double timestep) {
  const double L1 = g.tractor_wheelbase_m, L2 = g.trailer_wheelbase_m, M = g.hitch_offset_m;
  const double r = 0.35, w = 1.7, mu = p.tire.friction;
  const int tractor_wheels = 4, trailer_wheels = 2 * p.trailer_axles;
  // Chassis masses exclude the wheels so the totals match the dynamic plant's.
  const double m1 = std::max(0.2 * p.m1, p.m1 - tractor_wheels * kWheelMass - 2 * kKnuckleMass);
  const double m2 = std::max(0.2 * p.m2, p.m2 - trailer_wheels * kWheelMass);
  std::ostringstream x;
  x.precision(10);
  x << "<mujoco model=\"hitchpilot\">\n"
    << "<compiler angle=\"radian\"/>\n"
    << "<option timestep=\"" << timestep << "\" integrator=\"Euler\" impratio=\"1\" cone=\"pyramidal\"/>\n"
    << "<default><geom condim=\"3\" solref=\"0.005 1\" solimp=\"0.95 0.99 0.001\"/></default>\n"
    << "<worldbody>\n"
    << "<geom name=\"floor\" type=\"plane\" size=\"0 0 1\" friction=\"" << mu << " 0.005 0.0001\"/>\n"
    // Tractor frame: origin at the rear-axle centre, x forward.
    << "<body name=\"tractor\" pos=\"0 0 " << r << "\">\n<freejoint name=\"root\"/>\n"
    << "<inertial pos=\"" << p.a1 << " 0 0.3\" mass=\"" << m1 << "\" diaginertia=\"" << 0.3 * p.iz1 << " "
    << p.iz1 << " " << p.iz1 << "\"/>\n"
    << "<geom type=\"box\" size=\"" << 0.5 * L1 + 0.5 << " 0.8 0.3\" pos=\"" << 0.5 * L1 << " 0 0.5\" "
    << "contype=\"0\" conaffinity=\"0\" mass=\"0\"/>\n";
  for (int side = 0; side < 2; ++side) {
    const char* s = side == 0 ? "l" : "r";
    const double y = side == 0 ? 0.5 * w : -0.5 * w;
    x << "<body name=\"knuckle_" << s << "\" pos=\"" << L1 << " " << y << " 0\">"
      << "<inertial pos=\"0 0 0\" mass=\"" << kKnuckleMass << "\" diaginertia=\"5 5 5\"/>"
      << "<joint name=\"steer_" << s << "\" type=\"hinge\" axis=\"0 0 1\" damping=\"2000\"/>\n";
    wheel(x, side == 0 ? "fl" : "fr", 0.0, 0.0, r, mu, 0.5 * p.fz_front);
    x << "</body>\n";
  }
  wheel(x, "rl", 0.0, 0.5 * w, r, mu, 0.5 * p.fz_rear);
  wheel(x, "rr", 0.0, -0.5 * w, r, mu, 0.5 * p.fz_rear);
  // Trailer: a child of the tractor, the hitch a vertical hinge.
  x << "<body name=\"trailer\" pos=\"" << -M << " 0 0\">\n"
    << "<joint name=\"hitch\" type=\"hinge\" axis=\"0 0 1\"/>\n"
    << "<inertial pos=\"" << -L2 + p.c2 << " 0 0.4\" mass=\"" << m2 << "\" diaginertia=\"" << 0.3 * p.iz2 << " "
    << p.iz2 << " " << p.iz2 << "\"/>\n"
    << "<geom type=\"box\" size=\"" << 0.5 * L2 << " 0.9 0.2\" pos=\"" << -0.5 * L2 << " 0 0.6\" "
    << "contype=\"0\" conaffinity=\"0\" mass=\"0\"/>\n";
  for (int j = 0; j < p.trailer_axles; ++j) {
    const double off = (j - 0.5 * (p.trailer_axles - 1)) * p.axle_spread_m;
    wheel(x, ("t" + std::to_string(j) + "l").c_str(), -L2 + off, 0.5 * w, r, mu, 0.5 * p.fz_trailer_axle);
    wheel(x, ("t" + std::to_string(j) + "r").c_str(), -L2 + off, -0.5 * w, r, mu, 0.5 * p.fz_trailer_axle);
  }
  x << "</body>\n</body>\n</worldbody>\n<actuator>\n"
    << "<position name=\"steer_l\" joint=\"steer_l\" kp=\"200000\"/>\n"
    << "<position name=\"steer_r\" joint=\"steer_r\" kp=\"200000\"/>\n"
    << "<motor name=\"drive_l\" joint=\"spin_rl\"/>\n"
    << "<motor name=\"drive_r\" joint=\"spin_rr\"/>\n"
    << "</actuator>\n</mujoco>\n";
  return x.str();
}

MujocoPlant::MujocoPlant(const VehicleGeometry& g, const DynamicPlantSettings& settings)
    : g_(g), settings_(settings), p_(resolve_dynamic_params(g, settings)), step_s_(settings.step_s) {
  if (!(settings.step_s > 0.0 && settings.step_s <= kMaxMujocoStepS)) {
    char text[160];
    std::snprintf(text, sizeof text, "plant.step: must be in (0, %g] s for the mujoco plant (its contacts go "
                  "wrong beyond), got %g s", kMaxMujocoStepS, settings.step_s);
    throw std::invalid_argument(text);
  }
  const std::string xml = mujoco_vehicle_xml(g_, p_, settings_.step_s);
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* file = "hitchpilot_vehicle.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("mujoco: cannot create the model file in memory");
  const int idx = mj_findFileVFS(vfs.get(), file);
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char error[1000] = "";
  {
    // MuJoCo's XML loader keeps the last parsed model in a process-wide
    // global (for mj_saveLastXML); plants built on several threads at once
    // (a sweep) must not load concurrently. Stepping needs no lock: each
    // plant has its own mjModel and mjData.
    static std::mutex load_mutex;
    const std::lock_guard<std::mutex> lock(load_mutex);
    m_ = mj_loadXML(file, vfs.get(), error, sizeof error);
  }
  mj_deleteVFS(vfs.get());
  if (!m_) throw std::runtime_error(std::string("mujoco: ") + error);
  d_ = mj_makeData(m_);
  auto jid = [&](const char* n) {
    const int id = mj_name2id(m_, mjOBJ_JOINT, n);
    if (id < 0) throw std::runtime_error(std::string("mujoco: no joint ") + n);
    return id;
  };
  auto aid = [&](const char* n) { return mj_name2id(m_, mjOBJ_ACTUATOR, n); };
  const int root = jid("root"), hitch = jid("hitch");
  qadr_free_ = m_->jnt_qposadr[root];
  dadr_free_ = m_->jnt_dofadr[root];
  qadr_hitch_ = m_->jnt_qposadr[hitch];
  dadr_hitch_ = m_->jnt_dofadr[hitch];
  act_steer_l_ = aid("steer_l");
  act_steer_r_ = aid("steer_r");
  act_drive_l_ = aid("drive_l");
  act_drive_r_ = aid("drive_r");
  body_tractor_ = mj_name2id(m_, mjOBJ_BODY, "tractor");
  body_trailer_ = mj_name2id(m_, mjOBJ_BODY, "trailer");
  // The wheels' static loads, as the XML sized their suspensions.
  auto rolling_wheel = [&](const std::string& name, double load_n, bool on_trailer) {
    rolling_.push_back({m_->jnt_dofadr[jid(("spin_" + name).c_str())], load_n, on_trailer});
  };
  for (const char* n : {"fl", "fr"}) rolling_wheel(n, 0.5 * p_.fz_front, false);
  for (const char* n : {"rl", "rr"}) rolling_wheel(n, 0.5 * p_.fz_rear, false);
  for (int j = 0; j < p_.trailer_axles; ++j)
    for (const char* side : {"l", "r"}) rolling_wheel("t" + std::to_string(j) + side, 0.5 * p_.fz_trailer_axle, true);
  reset(VehicleState{}, 0.0, 0.0);
}

MujocoPlant::~MujocoPlant() {
  if (d_) mj_deleteData(d_);
  if (m_) mj_deleteModel(m_);
}

void MujocoPlant::reset(const VehicleState& s, double steer_rad, double speed) {
  mj_resetData(m_, d_);
  steer_ = clamp_abs(steer_rad, g_.max_steer_rad);
  const double L1 = g_.tractor_wheelbase_m, L2 = g_.trailer_wheelbase_m, M = g_.hitch_offset_m;
  const double kappa = std::tan(steer_) / L1;
  mjtNum* q = d_->qpos + qadr_free_;
  q[0] = s.x_m, q[1] = s.y_m, q[2] = wheel_radius_ - 0.002;
  q[3] = std::cos(0.5 * s.heading_rad), q[4] = 0, q[5] = 0, q[6] = std::sin(0.5 * s.heading_rad);
  d_->qpos[qadr_hitch_] = -s.articulation_rad;
  mjtNum* v = d_->qvel + dadr_free_;
  v[0] = speed * std::cos(s.heading_rad), v[1] = speed * std::sin(s.heading_rad), v[2] = 0;
  v[3] = 0, v[4] = 0, v[5] = speed * kappa;
  const double phi = s.articulation_rad;
  d_->qvel[dadr_hitch_] = -speed * (kappa * (1.0 + M / L2 * std::cos(phi)) - std::sin(phi) / L2);
  // Steering joints at the Ackermann angles, wheels spinning with the speed.
  const double t = std::tan(steer_), hw = 0.5 * track_;
  for (const char* n : {"steer_l", "steer_r"}) {
    const int j = mj_name2id(m_, mjOBJ_JOINT, n);
    const double side = n[6] == 'l' ? -1.0 : 1.0;
    d_->qpos[m_->jnt_qposadr[j]] = std::atan2(L1 * t, L1 + side * hw * t);
  }
  for (int j = 0; j < m_->njnt; ++j) {
    const char* n = mj_id2name(m_, mjOBJ_JOINT, j);
    if (n && std::strncmp(n, "spin_", 5) == 0) d_->qvel[m_->jnt_dofadr[j]] = speed / wheel_radius_;
  }
  d_->ctrl[act_steer_l_] = d_->qpos[m_->jnt_qposadr[mj_name2id(m_, mjOBJ_JOINT, "steer_l")]];
  d_->ctrl[act_steer_r_] = d_->qpos[m_->jnt_qposadr[mj_name2id(m_, mjOBJ_JOINT, "steer_r")]];
  mj_forward(m_, d_);
  v_ref_ = speed;
  integ_ = 0.0;
  state_ = s;
  speed_ = speed;
}

void MujocoPlant::disturb(double lateral_push_m, double heading_kick_rad) {
  const VehicleState moved = disturbed_state(g_, state_, lateral_push_m, heading_kick_rad);
  // Only the free joint changes: the hitch hinge keeps the articulation and
  // the wheels, steering knuckles and trailer follow as children. Height,
  // roll and pitch are kept, so the suspension stays where it was.
  mjtNum* q = d_->qpos + qadr_free_;
  q[0] = moved.x_m;
  q[1] = moved.y_m;
  const mjtNum turn[4] = {std::cos(0.5 * heading_kick_rad), 0.0, 0.0, std::sin(0.5 * heading_kick_rad)};
  mjtNum turned[4];
  mju_mulQuat(turned, turn, q + 3);
  mju_normalize4(turned);
  for (int i = 0; i < 4; ++i) q[3 + i] = turned[i];
  // The free joint's linear velocity is in the world frame: it turns with the
  // body. Its angular velocity is in the body frame and stays as it is.
  mjtNum* v = d_->qvel + dadr_free_;
  const double c = std::cos(heading_kick_rad), s = std::sin(heading_kick_rad);
  const double vx = v[0], vy = v[1];
  v[0] = c * vx - s * vy;
  v[1] = s * vx + c * vy;
  mj_forward(m_, d_);
  // read_back() unwraps the headings near the previous ones: start from the
  // disturbed state, not the one before the kick.
  state_ = moved;
  read_back();
}

void MujocoPlant::read_back() {
  const mjtNum* pos = d_->xpos + 3 * body_tractor_;
  const double th1 = unwrap_near(state_.heading_rad, yaw_of(d_->xquat + 4 * body_tractor_));
  const double th2 = unwrap_near(state_.heading_rad - state_.articulation_rad, yaw_of(d_->xquat + 4 * body_trailer_));
  state_ = {pos[0], pos[1], th1, th1 - th2};
  const mjtNum* v = d_->qvel + dadr_free_;
  speed_ = v[0] * std::cos(th1) + v[1] * std::sin(th1);
}

void MujocoPlant::apply_rolling_resistance() {
  // The dynamic plant's rolling resistance, -c_rr Fz u / sqrt(u^2 + (0.05 m/s)^2)
  // at each axle, as a torque on each wheel's spin: the contacts turn it into
  // the force at the ground, and the speed loop's feed-forward of it is then
  // a force the model has. u is the body's longitudinal speed, not the
  // wheel's spin: the vehicle's mass keeps the explicit step of it stable,
  // where a wheel's own small inertia would not be at MuJoCo's longest step.
  mjtNum vel[6];
  mj_objectVelocity(m_, d_, mjOBJ_BODY, body_tractor_, vel, 1);
  const double u_tractor = vel[3];
  mj_objectVelocity(m_, d_, mjOBJ_BODY, body_trailer_, vel, 1);
  const double u_trailer = vel[3];
  for (const RollingWheel& w : rolling_) {
    const double u = w.on_trailer ? u_trailer : u_tractor;
    d_->qfrc_applied[w.dof] =
        -p_.rolling_resistance * w.load_n * wheel_radius_ * u / std::sqrt(u * u + kRollingBlendMps * kRollingBlendMps);
  }
}

void MujocoPlant::advance(const PlantCommand& cmd, double dt_s) {
  require_advance_interval(dt_s);
  // Whole timesteps rounded would run the model faster or slower than the
  // clock (13 steps of 2 ms per 25 ms period: 4 % fast); such a period gets
  // equal, shorter steps instead.
  int steps = std::max(1, static_cast<int>(std::lround(dt_s / step_s_)));
  double h = step_s_;
  if (std::abs(steps * step_s_ - dt_s) > 1e-9 * dt_s) {
    steps = std::max(1, static_cast<int>(std::ceil(dt_s / step_s_)));
    h = dt_s / steps;
  }
  m_->opt.timestep = h;
  const double mass = p_.m1 + p_.m2;
  const double f_max = std::min(p_.pedal_limit_g * mass * kG, 0.95 * p_.tire.friction * p_.fz_rear);
  const double i_max = 0.1 * mass * kG;
  const double target = clamp_abs(cmd.steer_rad, g_.max_steer_rad);
  const double lag_gain = p_.steer_lag_s > 0.0 ? 1.0 - std::exp(-h / p_.steer_lag_s) : 1.0;
  const double L1 = g_.tractor_wheelbase_m, hw = 0.5 * track_;
  for (int k = 0; k < steps; ++k) {
    // The same steering actuator and pedal loop as the dynamic plant.
    const double max_step = g_.max_steer_rate_radps * h;
    steer_ = clamp_abs(steer_ + std::clamp((target - steer_) * lag_gain, -max_step, max_step), g_.max_steer_rad);
    const double t = std::tan(steer_);
    d_->ctrl[act_steer_l_] = std::atan2(L1 * t, L1 - hw * t);
    d_->ctrl[act_steer_r_] = std::atan2(L1 * t, L1 + hw * t);
    const double dv = std::clamp(cmd.speed_mps - v_ref_, -settings_.max_accel_mps2 * h, settings_.max_accel_mps2 * h);
    v_ref_ += dv;
    double force;
    if (v_ref_ == 0.0 && cmd.speed_mps == 0.0) {
      integ_ = 0.0;
      force = -mass * p_.hold_gain_per_s * speed_;
    } else {
      const double err = v_ref_ - speed_;
      const double rr = p_.rolling_resistance * mass * kG * v_ref_ /
                        std::sqrt(v_ref_ * v_ref_ + kRollingBlendMps * kRollingBlendMps);
      force = mass * (dv / h + p_.kp_per_s * err) + integ_ + rr;
      integ_ = std::clamp(integ_ + mass * p_.ki_per_s2 * err * h, -i_max, i_max);
    }
    force = std::clamp(force, -f_max, f_max);
    d_->ctrl[act_drive_l_] = 0.5 * force * wheel_radius_;
    d_->ctrl[act_drive_r_] = 0.5 * force * wheel_radius_;
    apply_rolling_resistance();
    mj_step(m_, d_);
    read_back();
  }
}

}  // namespace hitchpilot
