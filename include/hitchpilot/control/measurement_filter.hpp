#pragma once
// A constant-gain predictor-corrector on the measured state: the kinematic
// model carries the previous estimate forward with the measured speed and
// steering, and the measurement corrects it by a fixed share. Motion the
// model explains passes without lag; sensor noise is averaged over about
// 1/gain control periods; an unmodelled jump (a push, tyre slip) is followed
// with a time constant of about period/gain. Allocation-free and deterministic.

#include "hitchpilot/control/controller.hpp"
#include "hitchpilot/vehicle/geometry.hpp"

namespace hitchpilot {

class MeasurementFilter {
 public:
  /// gain in (0, 1]: the share of each measurement taken; 1 passes the
  /// measurement through unchanged.
  MeasurementFilter(const VehicleGeometry& g, double gain) : g_(g), gain_(gain) {}
  /// Starts again from this measurement.
  void reset(const Measurement& m);
  /// Forgets the estimate: the next update() starts from its measurement.
  void clear() { started_ = false; }
  /// The filtered measurement for m (speed and steering are passed through).
  /// A first call, a step back in time, a gap over 0.5 s or another pose at
  /// the previous call's time restarts from m; the previous call's time and
  /// pose again (same_sample) return the estimate unchanged, the same sample
  /// read twice. m must be finite.
  Measurement update(const Measurement& m);

 private:
  VehicleGeometry g_;
  double gain_;
  bool started_ = false;
  VehicleState estimate_;
  /// The last measurement taken: its speed and steering carry the estimate
  /// over the next period, and it tells a sample read twice.
  Measurement last_;
};

/// The same time and pose (position, heading, articulation): the same sample.
bool same_sample(const Measurement& a, const Measurement& b);

}  // namespace hitchpilot
