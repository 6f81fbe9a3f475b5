#pragma once
// Lateral tyre force: Fiala's brush model with saturation at mu*Fz, a
// load-dependent cornering stiffness (Pacejka's sin(2 atan) form), and the
// low-speed blend that keeps the slip defined at standstill (docs/plants.md).

namespace hitchpilot {

struct TireParams {
  double friction = 0.9;               ///< mu, peak friction coefficient.
  double cornering_coefficient = 8.0;  ///< C/Fz at light load, 1/rad.
  /// Per-tyre load at which cornering stiffness peaks (N); stiffness per tyre
  /// C(fz) = cc * fz_peak / 2 * sin(2 atan(fz / fz_peak)), ~ cc * fz when light.
  double peak_load_n = 12000.0;
  /// Speed below which the slip is blended: tan(alpha) = v_lat / sqrt(v_lon^2 + v_blend^2).
  double blend_speed_mps = 0.5;
};

/// Cornering stiffness (N/rad) of an axle carrying fz_axle_n over n_tyres tyres.
double axle_cornering_stiffness(const TireParams& p, double fz_axle_n, int n_tyres);

/// Slip used by the force law: tan(alpha) with the low-speed blend.
double blended_slip(const TireParams& p, double v_lon_mps, double v_lat_mps);

/// Fiala lateral force (N) for slip s = tan(alpha), stiffness c (N/rad) and the
/// available friction force mu_fz (N). Opposes the slip; |F| <= mu_fz, equal
/// to mu_fz beyond the full-sliding slip tan(alpha_sl) = 3 mu_fz / c.
double fiala_lateral_force(double slip, double c, double mu_fz);

}  // namespace hitchpilot
