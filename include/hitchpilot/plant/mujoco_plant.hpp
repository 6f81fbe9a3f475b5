#pragma once
// The vehicle in MuJoCo (docs/plants.md): MJCF built from the geometry and
// the dynamic plant's parameters (masses, axles, payload, friction), wheels
// as rolling cylinders with contact friction on a plane, Ackermann steering
// joints driven by position actuators, drive torque on the rear wheels from
// the same pedal-level speed loop, the hitch as a hinge, 1 to 3 trailer axles.

#include <string>
#include <vector>

#include "hitchpilot/plant/dynamic_plant.hpp"
#include "hitchpilot/plant/plant.hpp"

struct mjModel_;
struct mjData_;

namespace hitchpilot {

/// The MJCF text for a vehicle (exposed for tests and inspection).
std::string mujoco_vehicle_xml(const VehicleGeometry& g, const DynamicParams& p, double timestep_s);

/// MuJoCo's longest timestep: beyond it the stiff suspension and contacts
/// of this model go wrong (at 10 ms a semi-trailer's articulation in a slow
/// turn was half the 2 ms one; at 20 ms it folded over).
inline constexpr double kMaxMujocoStepS = 0.005;

class MujocoPlant final : public Plant {
 public:
  /// Uses the dynamic plant's settings for masses, axles and tyres; its
  /// `step_s` is MuJoCo's timestep, at most kMaxMujocoStepS (else
  /// std::invalid_argument naming plant.step). Throws std::runtime_error
  /// when MuJoCo refuses the model.
  MujocoPlant(const VehicleGeometry& g, const DynamicPlantSettings& settings);
  ~MujocoPlant() override;
  MujocoPlant(const MujocoPlant&) = delete;
  MujocoPlant& operator=(const MujocoPlant&) = delete;

  std::string_view name() const override { return "mujoco"; }
  void reset(const VehicleState& s, double steer_rad, double speed_mps) override;
  /// Steps MuJoCo through exactly dt_s: whole timesteps when dt_s is a
  /// multiple of it, else the fewest equal steps no longer than it.
  void advance(const PlantCommand& cmd, double dt_s) override;
  VehicleState state() const override { return state_; }
  double speed_mps() const override { return speed_; }
  double steer_rad() const override { return steer_; }
  void disturb(double lateral_push_m, double heading_kick_rad) override;

 private:
  void read_back();
  void apply_rolling_resistance();

  VehicleGeometry g_;
  DynamicPlantSettings settings_;
  DynamicParams p_;
  mjModel_* m_ = nullptr;
  mjData_* d_ = nullptr;
  int qadr_free_ = 0, qadr_hitch_ = 0, dadr_free_ = 0, dadr_hitch_ = 0;
  int act_steer_l_ = 0, act_steer_r_ = 0, act_drive_l_ = 0, act_drive_r_ = 0;
  int body_tractor_ = 0, body_trailer_ = 0;
  /// One per wheel: its spin dof, its static load (N) and whether it rolls
  /// with the trailer, for the rolling resistance applied at each wheel.
  struct RollingWheel {
    int dof = 0;
    double load_n = 0.0;
    bool on_trailer = false;
  };
  std::vector<RollingWheel> rolling_;
  VehicleState state_;
  double speed_ = 0.0, steer_ = 0.0, v_ref_ = 0.0, integ_ = 0.0;
  double wheel_radius_ = 0.35, track_ = 1.7;
  double step_s_ = 0.002;  ///< the timestep asked for; advance() may use a shorter one
};

}  // namespace hitchpilot
