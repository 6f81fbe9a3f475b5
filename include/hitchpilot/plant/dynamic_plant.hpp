#pragma once
// A planar two-body dynamic plant (docs/plants.md): tractor and trailer as
// rigid bodies with masses and yaw inertias joined at the hitch, lateral tyre
// forces (Fiala, load-dependent stiffness) on every axle, 1 to 3 trailer
// axles, drive/brake force from a pedal-level speed controller, rolling
// resistance, and a steering actuator with lag, rate limit and saturation.

#include <optional>
#include <string>
#include <vector>

#include "hitchpilot/plant/plant.hpp"
#include "hitchpilot/plant/tire.hpp"

namespace hitchpilot {

/// Scenario-level settings: a preset and optional overrides of its values.
/// Empty optionals take the preset's value (docs/plants.md lists them).
struct DynamicPlantSettings {
  std::string preset = "pickup";   ///< "pickup", "semi-trailer" or "farm-trailer".
  double step_s = 0.001;           ///< Integration step (RK4).
  double max_accel_mps2 = 1.0;     ///< Slope limit of the speed reference the pedal loop follows.
  std::optional<int> trailer_axles;          ///< 1..3
  std::optional<double> axle_spread_m;       ///< Distance between neighbouring trailer axles.
  std::optional<double> tractor_mass_kg, tractor_inertia_kgm2;
  std::optional<double> tractor_cg_m;        ///< CG ahead of the tractor rear axle.
  std::optional<double> trailer_mass_kg, trailer_inertia_kgm2;  ///< Empty trailer.
  std::optional<double> trailer_cg_m;        ///< Empty trailer CG ahead of the axle-group centre.
  std::optional<double> payload_mass_kg;
  std::optional<double> payload_cg_m;        ///< Payload CG ahead of the axle-group centre.
  std::optional<double> friction, cornering_coefficient;
  std::optional<double> steer_lag_s;         ///< First-order steering lag time constant.
  std::optional<double> pedal_limit_g;       ///< |pedal force| / (total weight).
  std::optional<double> rolling_resistance;  ///< Coefficient c_rr.
};

/// Every number the model uses, after the preset and overrides are applied.
struct DynamicParams {
  double m1 = 0, iz1 = 0, a1 = 0;   ///< Tractor mass, yaw inertia, CG ahead of rear axle.
  double m2 = 0, iz2 = 0, c2 = 0;   ///< Trailer+payload mass, yaw inertia about its CG, CG ahead of axle centre.
  int trailer_axles = 1;
  double axle_spread_m = 0;
  int tyres_front = 2, tyres_rear = 2, tyres_trailer = 2;  ///< Per axle.
  TireParams tire;
  double steer_lag_s = 0.05;
  double pedal_limit_g = 0.3;
  double rolling_resistance = 0.01;
  double kp_per_s = 4.0, ki_per_s2 = 4.0;  ///< Speed loop gains (per unit mass).
  double hold_gain_per_s = 10.0;           ///< Brake hold at zero target.
  // Static loads (N), derived.
  double fz_front = 0, fz_rear = 0, fz_trailer_axle = 0, fz_hitch = 0;
};

/// Resolves the settings against the geometry. Throws std::invalid_argument
/// "field: reason" (field as in the scenario's plant object) when invalid.
DynamicParams resolve_dynamic_params(const VehicleGeometry& g, const DynamicPlantSettings& s);

class DynamicPlant final : public Plant {
 public:
  DynamicPlant(const VehicleGeometry& g, const DynamicPlantSettings& settings);
  std::string_view name() const override { return "dynamic"; }
  void reset(const VehicleState& s, double steer_rad, double speed_mps) override;
  void advance(const PlantCommand& cmd, double dt_s) override;
  VehicleState state() const override;
  double speed_mps() const override;
  double steer_rad() const override { return steer_; }
  void disturb(double lateral_push_m, double heading_kick_rad) override;

  const DynamicParams& params() const { return p_; }
  /// Diagnostics of the last substep.
  double pedal_force_n() const { return pedal_force_; }
  /// Largest |slip angle| (rad) over the axles at the last substep.
  double max_slip_angle_rad() const { return max_slip_; }
  /// Slip angle (rad, atan of the blended slip) of each axle at the last
  /// substep: front, rear, then the trailer axles front to rear.
  const std::vector<double>& axle_slip_angles_rad() const { return slips_; }
  /// Force the trailer exerts on the tractor at the hitch (world frame, N).
  Vec2 hitch_force_n() const { return hitch_force_; }

  /// Generalised coordinates: hitch position, tractor and trailer headings, and their rates.
  struct Q {
    double hx = 0, hy = 0, p1 = 0, p2 = 0, dhx = 0, dhy = 0, dp1 = 0, dp2 = 0;
  };

 private:
  struct Axle {
    int body;       ///< 0 tractor, 1 trailer
    double x;       ///< Along the body axis from the hitch, forward positive.
    bool steered;
    double c;       ///< Cornering stiffness, N/rad.
    double mu_fz;   ///< Friction force available, N.
    double fz;      ///< Static load, N.
  };
  Q rate(const Q& q, double steer, double drive_force, bool record);

  VehicleGeometry g_;
  DynamicPlantSettings settings_;
  DynamicParams p_;
  std::vector<Axle> axles_;
  Q q_;
  double steer_ = 0.0;
  double v_ref_ = 0.0;      ///< Slope-limited speed reference.
  double integ_ = 0.0;      ///< Speed loop integral (N).
  double pedal_force_ = 0.0, max_slip_ = 0.0;
  Vec2 hitch_force_;
  std::vector<double> slips_;
};

}  // namespace hitchpilot
