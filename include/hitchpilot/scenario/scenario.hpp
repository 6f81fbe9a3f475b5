#pragma once
// A scenario as the library sees it: plain values, already validated by
// whoever read it (the I/O layer reads JSON files; embedders may fill it in code).

#include <optional>
#include <string>
#include <vector>

#include "hitchpilot/control/baselines.hpp"
#include "hitchpilot/control/nmpc_controller.hpp"
#include "hitchpilot/control/predictive_trailer_controller.hpp"
#include "hitchpilot/path/path.hpp"
#include "hitchpilot/plant/dynamic_plant.hpp"
#include "hitchpilot/plant/plant.hpp"
#include "hitchpilot/sim/measurement.hpp"
#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot {

struct StartSpec {
  enum class Reference { kTrailer, kTractor };
  Reference reference = Reference::kTrailer;
  Pose2 pose;                    ///< Trailer axle centre or tractor rear-axle centre, with its heading.
  double articulation_rad = 0.0;
  double steer_rad = 0.0;        ///< Optional: initial road-wheel angle.
  /// Optional: the path segment the run starts on (Controller::reset(m,
  /// segment)), as a stack re-engaging mid-mission starts; 0, the first, by default.
  std::size_t segment = 0;
};

/// A sudden disturbance of the true vehicle at time t_s (a gust, a bump, a
/// slip): the whole rig is moved sideways by lateral_push_m (positive to the
/// left of the trailer's body heading) and turned by heading_kick_rad about
/// the trailer axle centre, articulation unchanged. The controller sees it
/// only through its next measurement.
struct Disturbance {
  double t_s = 0.0;
  double lateral_push_m = 0.0;
  double heading_kick_rad = 0.0;
};

/// Limits of the scenario format (docs/scenario-format-extensions.md,
/// Limits): the reader refuses a longer duration or path, and a sweep keeps
/// its samples within them so that every replay file reads back.
inline constexpr double kMaxScenarioDurationS = 1e5;
inline constexpr double kMaxScenarioPathLengthM = kMaxControllerPathLengthM;

struct Scenario {
  std::string name;
  VehicleGeometry vehicle;
  std::vector<SegmentSpec> path;
  StartSpec start;
  double speed_mps = 1.0;      ///< Cruise speed magnitude.
  double duration_s = 100.0;   ///< Simulated time limit.

  // Optional fields of the project (scenario-format.md allows extensions).
  std::string controller = "lombard2026";
  std::string plant = "kinematic";
  double control_period_s = 0.02;
  /// Overrides for the paper's method; its `tracking` part (control point,
  /// speed limits) serves every controller.
  PredictiveParams predictive;
  BaselineParams baseline;              ///< Overrides for the classical peers.
  NmpcParams nmpc;                      ///< Overrides for the NMPC peer.
  KinematicPlant::Settings kinematic;   ///< Kinematic plant settings.
  DynamicPlantSettings dynamic;         ///< Dynamic plant settings (docs/plants.md).
  MeasurementSettings measurement;      ///< Noise and delays; none by default.
  std::vector<Disturbance> disturbances; ///< Applied in time order; none by default.
};

/// The state the vehicle starts in.
VehicleState initial_state(const Scenario& sc);

}  // namespace hitchpilot
