#include "hitchpilot/vehicle/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hitchpilot {

std::string VehicleGeometry::validate() const {
  auto bad = [](double v) { return !std::isfinite(v); };
  if (bad(tractor_wheelbase_m) || tractor_wheelbase_m <= 0.0)
    return "tractor_wheelbase: must be a finite number > 0";
  if (bad(trailer_wheelbase_m) || trailer_wheelbase_m <= 0.0)
    return "trailer_wheelbase: must be a finite number > 0";
  if (bad(hitch_offset_m)) return "hitch_offset: must be a finite number";
  if (std::abs(hitch_offset_m) >= trailer_wheelbase_m)
    return "hitch_offset: |hitch_offset| must be smaller than trailer_wheelbase";
  if (bad(max_steer_rad) || max_steer_rad <= 0.0 || max_steer_rad >= 0.5 * kPi)
    return "max_steer: must be a finite number in (0, pi/2)";
  if (bad(max_steer_rate_radps) || max_steer_rate_radps <= 0.0)
    return "max_steer_rate: must be a finite number > 0";
  if (max_articulation_rad &&
      (bad(*max_articulation_rad) || *max_articulation_rad <= 0.0 || *max_articulation_rad >= kPi))
    return "max_articulation: must be a finite number in (0, pi)";
  return {};
}

const VehicleGeometry& VehicleGeometry::checked() const {
  if (const std::string why = validate(); !why.empty()) throw std::invalid_argument(why);
  return *this;
}

double VehicleGeometry::max_curvature_per_m() const {
  return std::tan(max_steer_rad) / tractor_wheelbase_m;
}

double VehicleGeometry::max_articulation() const {
  return max_articulation_rad ? *max_articulation_rad : default_max_articulation(*this);
}

double reverse_recoverable_articulation(const VehicleGeometry& g) {
  const double k = g.max_curvature_per_m();
  const double L2 = g.trailer_wheelbase_m, M = g.hitch_offset_m;
  // margin(phi) > 0 means full steering still turns phi back toward zero in reverse.
  auto margin = [&](double phi) { return k * (L2 + M * std::cos(phi)) - std::sin(phi); };
  double lo = 0.0, hi = 0.5 * kPi;
  if (margin(hi) > 0.0) return hi;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (margin(mid) > 0.0 ? lo : hi) = mid;
  }
  return lo;
}

double default_max_articulation(const VehicleGeometry& g) {
  constexpr double kBodyContactRad = 80.0 * kPi / 180.0;
  return std::min(reverse_recoverable_articulation(g), kBodyContactRad);
}

double steady_state_articulation(const VehicleGeometry& g, double trailer_curvature_per_m) {
  // sin(phi) - a cos(phi) = b  <=>  sqrt(1 + a^2) sin(phi - atan a) = b.
  const double a = trailer_curvature_per_m * g.trailer_wheelbase_m;
  const double b = trailer_curvature_per_m * g.hitch_offset_m;
  const double r = std::clamp(b / std::sqrt(1.0 + a * a), -1.0, 1.0);
  return std::atan(a) + std::asin(r);
}

double equilibrium_tractor_curvature(const VehicleGeometry& g, double articulation_rad) {
  return std::sin(articulation_rad) /
         (g.trailer_wheelbase_m + g.hitch_offset_m * std::cos(articulation_rad));
}

double steady_state_trailer_curvature(const VehicleGeometry& g, double articulation_rad) {
  return std::sin(articulation_rad) /
         (g.trailer_wheelbase_m * std::cos(articulation_rad) + g.hitch_offset_m);
}

}  // namespace hitchpilot
