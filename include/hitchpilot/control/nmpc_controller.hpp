#pragma once
// A nonlinear model-predictive baseline (issue 3): multiple shooting on the
// kinematic model of algorithm.md section 1, the trailer control point's
// lateral and heading errors in the cost, steering, steering-rate and
// articulation limits as constraints, solved by IPOPT with exact first and
// second derivatives and warm-started from the previous plan. docs/nmpc.md
// gives the formulation, the tuning and the measured solve times.
//
// IPOPT stays out of this header: the transcription below is plain C++ (it is
// what the tests check against finite differences); the IPOPT adapter lives
// in src/control/nmpc_controller.cpp.

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <vector>

#include "hitchpilot/control/tracking_controller.hpp"

namespace hitchpilot {

/// Cost weights. Errors are those of the trailer's control point against a
/// reference that advances along the path at the cruise speed (docs/nmpc.md).
/// Stage terms are integrated over time (multiplied by the shooting step), so
/// the weights do not depend on the number of steps.
struct NmpcWeights {
  double lateral = 1.0;              ///< per m^2 s: lateral error at nodes 1..N-1
  double heading = 2.0;              ///< per rad^2 s: heading error at nodes 1..N-1
  double steer_rate = 0.01;          ///< per (rad/s)^2 s: steering-rate effort on every interval
  double terminal_lateral = 10.0;    ///< per m^2: lateral error at node N
  double terminal_heading = 20.0;    ///< per rad^2: heading error at node N
  /// per rad^2: articulation at node N against the steady-state articulation
  /// of the path's curvature there (keeps a reversing trailer stabilisable
  /// beyond the horizon).
  double terminal_articulation = 2.0;
  /// per rad^2 s: articulation beyond max_articulation at nodes 1..N. Zero
  /// within the bound; beyond it (a measured articulation past the bound,
  /// which then relaxes to let the problem stay feasible) it brings the
  /// articulation back before anything else.
  double articulation_excess = 1000.0;
};

/// IPOPT settings. The defaults never let wall-clock or CPU time change a
/// result: max_cpu_time_s is IPOPT's own default (10^6 s); the solve time is
/// measured and reported instead (NmpcStats).
struct NmpcSolverOptions {
  int max_iter = 100;
  double tolerance = 1e-6;             ///< IPOPT tol
  double acceptable_tolerance = 1e-4;  ///< IPOPT acceptable_tol
  double max_cpu_time_s = 1e6;         ///< IPOPT max_cpu_time
  bool warm_start = true;              ///< Warm start from the shifted previous plan (primal and dual).
  /// mu_init of a warm-started solve (a cold start uses IPOPT's 0.1). The
  /// shifted plan is already near the optimum, so the barrier starts near
  /// where the last solve ended: one iteration is then typical.
  double warm_start_mu = 1e-8;
  bool exact_hessian = true;           ///< false: IPOPT's limited-memory quasi-Newton instead.
  int print_level = 0;                 ///< IPOPT print_level, [0, 12] (0: silent; above, IPOPT logs to stdout).
};

struct NmpcParams {
  int horizon_steps = 25;              ///< N shooting intervals.
  /// Horizon length in time; empty: derived from the geometry and the speed
  /// by resolved() (docs/nmpc.md, "Horizon").
  std::optional<double> horizon_s;
  /// RK4 steps per shooting interval; 0: enough that each covers at most
  /// 0.25 m at the cruise speed.
  int substeps = 0;
  /// Bound on |articulation| at the nodes; empty: 0.9 * the vehicle's max_articulation().
  std::optional<double> max_articulation_rad;
  /// Lateral error measured from the reference's osculating parabola and the
  /// heading error corrected by the curvature times the along-track offset
  /// (second order in the offset); false: the plain tangent-line errors.
  bool curvature_corrected_errors = true;
  /// Predict with the speed the tracking base will command (its cruise,
  /// acceleration and stop profile, from the measured speed and the distance
  /// left on the segment); false: a constant motion_sign * cruise speed, as
  /// the paper's controller predicts. With the constant speed a long horizon
  /// runs past the end of the segment onto its straight extension and the
  /// plan straightens out early before every stop on a curve.
  bool predict_speed_profile = true;
  /// Space the references by the control point's steady-state speed on the
  /// path's curvature (the trailer point moves slower than the tractor on a
  /// curve) and, for an off-axle control point, aim the trailer body at the
  /// steady-state side-slip of that point; false: spacing by the tractor's
  /// speed and the path heading as the body heading reference.
  bool steady_state_references = true;
  /// Start the plan's steering from the last command rather than the
  /// measured road-wheel angle, as long as the two agree within
  /// max_steer_rate * command_anchor_s (else, and after a reset, from the
  /// measurement). The steering servo tracks the command; planning from a
  /// lagging measurement would make every command only a fraction of the
  /// planned change (docs/nmpc.md, "Steering channel").
  bool plan_from_command = true;
  double command_anchor_s = 0.3;
  /// Control period assumed before two measurements have been seen; after
  /// that the measured spacing of the measurement times is used.
  double control_period_s = 0.02;
  NmpcWeights weights;
  NmpcSolverOptions solver;
  TrackingParams tracking;

  /// The same parameters with every empty field filled from the geometry and
  /// the speed. Throws std::invalid_argument naming the field when a value is
  /// out of range.
  NmpcParams resolved(const VehicleGeometry& g) const;
  double step_s() const { return horizon_s.value_or(0.0) / horizon_steps; }
};

/// Counters and per-solve timings of one controller since construction.
struct NmpcStats {
  long solves = 0;            ///< IPOPT calls.
  long cold_starts = 0;       ///< Of which started from a simulated guess (reset, segment change, no plan).
  long failures = 0;          ///< Solves whose result was not used (fallback to the previous plan or hold).
  long not_converged = 0;     ///< Iteration limit reached but the iterate was feasible and used.
  long iterations = 0;        ///< Sum of IPOPT iterations.
  int last_iterations = 0;
  int last_status = 0;        ///< Ipopt::ApplicationReturnStatus of the last solve.
  /// Per call of steer(), in call order: wall-clock time (building the
  /// problem, IPOPT, reading the result), the process CPU time over the same
  /// span (std::clock; less sensitive to other load on the machine), both in
  /// microseconds, and IPOPT's iteration count. Measured only, never fed back.
  /// The first kMaxTimedSolves calls only (about 5.5 min at 50 Hz), so that a
  /// controller left running does not grow them; the counters above count all.
  static constexpr std::size_t kMaxTimedSolves = std::size_t{1} << 14;
  std::vector<double> solve_time_us;
  std::vector<double> solve_cpu_us;
  std::vector<int> solve_iterations;
};

namespace nmpc {

inline constexpr int kStates = 5;  ///< x1, y1, th1, phi, delta at each node
inline constexpr int kBlock = 6;   ///< a node's states followed by its interval's steering rate

/// Reference at one node, on the current segment.
struct ReferencePoint {
  double x_m = 0.0, y_m = 0.0;      ///< point on the path
  double tx = 1.0, ty = 0.0;        ///< unit tangent in the segment's direction of travel
  /// Trailer body heading to aim at: the path heading, unwrapped near the
  /// trailer's heading (minus an off-axle point's steady-state side slip).
  double heading_rad = 0.0;
  double curvature_per_m = 0.0;     ///< d(heading)/ds, s in the direction of travel
  double articulation_rad = 0.0;    ///< steady-state articulation for that curvature
};

/// The optimal control problem transcribed by multiple shooting, as IPOPT
/// sees it. Variables, in order: block k = (x1, y1, th1, phi, delta)_k,
/// steering rate u_k for k = 0..N-1, then the states of node N: n = 6N + 5.
/// Constraints: 5 per interval, F(z_k, u_k) - z_{k+1} = 0 with F an RK4
/// step (substeps) of the kinematic model at the given speed, the steering
/// following delta' = u. Node 0 is fixed to the measurement through its bounds.
/// Derivatives are exact (a second-order forward-mode AD type on each block).
class Transcription {
 public:
  struct Config {
    VehicleGeometry geometry;
    int steps = 25;
    double step_s = 0.2;
    int substeps = 1;
    double control_offset_m = 0.0;
    double articulation_bound_rad = 1.0;
    bool curvature_corrected_errors = true;
    NmpcWeights weights;
  };
  explicit Transcription(const Config& c);

  const Config& config() const { return c_; }
  int steps() const { return c_.steps; }
  int n() const { return kBlock * c_.steps + kStates; }
  int m() const { return kStates * c_.steps; }
  int jacobian_nonzeros() const { return c_.steps * kStates * (kBlock + 1); }
  int hessian_nonzeros() const { return c_.steps * 21 + 15; }

  /// Per solve: the signed speed of each interval, the measured initial node
  /// and the N+1 references.
  void set_speed(double speed_mps) { speeds_.assign(speeds_.size(), speed_mps); }
  std::vector<double>& speeds() { return speeds_; }
  const std::vector<double>& speeds() const { return speeds_; }
  void set_initial_state(const std::array<double, kStates>& z0) { z0_ = z0; }
  const std::array<double, kStates>& initial_state() const { return z0_; }
  std::vector<ReferencePoint>& references() { return ref_; }
  const std::vector<ReferencePoint>& references() const { return ref_; }

  void bounds(double* x_lower, double* x_upper, double* g_lower, double* g_upper) const;
  double objective(const double* w) const;
  void constraints(const double* w, double* g) const;
  /// Row/column indices (0-based) of the constraint Jacobian and of the lower
  /// triangle of the Lagrangian's Hessian, in the order the values come.
  void jacobian_structure(int* rows, int* cols) const;
  void hessian_structure(int* rows, int* cols) const;
  /// First and second derivatives at w, all from one AD sweep; the *_values
  /// calls then read from it. Call again whenever w changes.
  void differentiate(const double* w);
  void objective_gradient(double* grad) const;
  void jacobian_values(double* values) const;
  void hessian_values(double obj_factor, const double* lambda, double* values) const;

  /// Shooting interval k: the state after step_s from z under rate u.
  void propagate(int k, const double* z, double u, double* z_next) const;
  /// The control point's errors (lateral, heading) of state z against reference k.
  std::array<double, 2> errors(const double* z, int k) const;

 private:
  Config c_;
  std::vector<double> speeds_;
  std::array<double, kStates> z0_{};
  std::vector<ReferencePoint> ref_;
  // From differentiate(): per interval, F's 5 values, gradients (6) and
  // Hessians (21, packed lower triangle); per node, the cost's gradient and Hessian.
  std::vector<double> dyn_grad_, dyn_hess_, cost_grad_, cost_hess_;
};

}  // namespace nmpc

/// The NMPC as a TrackingController: the base class does the measurement
/// checks, segment progression, gear changes and the speed profile; steer()
/// solves the optimal control problem and commands the plan's steering one
/// control period ahead.
class NmpcController final : public TrackingController {
 public:
  NmpcController(const VehicleGeometry& g, const Path& path, const NmpcParams& params);
  ~NmpcController() override;
  std::string_view name() const override { return "nmpc"; }
  const NmpcParams& params() const { return p_; }
  const NmpcStats& stats() const { return stats_; }
  /// The last accepted plan: node states (x1, y1, th1, phi, delta) and rates.
  const std::vector<double>& plan() const { return plan_w_; }

 protected:
  SteeringDecision steer(const Measurement& m, const PathProgress& progress, double motion_sign) noexcept override;
  void on_reset(const Measurement& m, const PathProgress& progress) override;

 private:
  struct Solver;  // the IPOPT application and TNLP adapter
  bool solve(bool cold, double shift_s, double& steer_out, double& phi_out);
  void build_references(const PathProgress& progress, double motion_sign, const Measurement& m);
  void cold_guess();
  void shifted_guess(double shift_s);
  double plan_steer_at(double t_s) const;

  NmpcParams p_;
  nmpc::Transcription tr_;
  std::unique_ptr<Solver> solver_;
  NmpcStats stats_;
  // The accepted plan (primal, bound and constraint multipliers) and when it was made.
  std::vector<double> plan_w_, plan_zl_, plan_zu_, plan_lambda_;
  bool have_plan_ = false;
  double plan_time_s_ = 0.0;
  double plan_sign_ = 0.0;  ///< direction of motion the plan was made for
  std::size_t plan_segment_ = 0;
  // The next solve's starting point.
  std::vector<double> guess_w_, guess_zl_, guess_zu_, guess_lambda_;
  std::vector<double> residual_;  ///< scratch: the constraint residual of an unconverged iterate
  double last_time_s_ = 0.0;
  double last_command_rad_ = 0.0;
  bool have_command_ = false;
  double period_s_ = 0.02;
  bool seen_measurement_ = false;
};

/// Factory for make_controller: name() "nmpc". Throws std::invalid_argument
/// (from NmpcParams::resolved) for bad parameters.
std::unique_ptr<TrackingController> make_nmpc_controller(const VehicleGeometry& g, const Path& path,
                                                         const NmpcParams& params);

}  // namespace hitchpilot
