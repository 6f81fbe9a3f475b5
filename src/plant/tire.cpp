#include "hitchpilot/plant/tire.hpp"

#include <cmath>

namespace hitchpilot {

double axle_cornering_stiffness(const TireParams& p, double fz_axle_n, int n_tyres) {
  if (fz_axle_n <= 0.0 || n_tyres <= 0) return 0.0;
  const double fz = fz_axle_n / n_tyres;
  return n_tyres * p.cornering_coefficient * p.peak_load_n * 0.5 *
         std::sin(2.0 * std::atan(fz / p.peak_load_n));
}

double blended_slip(const TireParams& p, double v_lon, double v_lat) {
  return v_lat / std::sqrt(v_lon * v_lon + p.blend_speed_mps * p.blend_speed_mps);
}

double fiala_lateral_force(double s, double c, double mu_fz) {
  if (mu_fz <= 0.0 || c <= 0.0) return 0.0;
  const double s_sl = 3.0 * mu_fz / c;
  if (std::abs(s) >= s_sl) return s > 0 ? -mu_fz : mu_fz;
  const double a = std::abs(s);
  const double f = c * a - c * c * a * a / (3.0 * mu_fz) + c * c * c * a * a * a / (27.0 * mu_fz * mu_fz);
  return s > 0 ? -f : f;
}

}  // namespace hitchpilot
