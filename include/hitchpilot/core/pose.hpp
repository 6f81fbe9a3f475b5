#pragma once
// Small value types shared by every module. Units: metres, radians, seconds.
// World frame: x east, y north, angles counter-clockwise from +x.

#include <cmath>
#include <numbers>

namespace hitchpilot {

inline constexpr double kPi = std::numbers::pi;

/// Wraps an angle to (-pi, pi].
inline double wrap_angle(double angle_rad) {
  // Most angles already are in range; remainder() is the costly part of a projection.
  if (angle_rad > -kPi && angle_rad <= kPi) return angle_rad;
  double a = std::remainder(angle_rad, 2.0 * kPi);
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

inline Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
inline Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
inline Vec2 operator*(double k, Vec2 a) { return {k * a.x, k * a.y}; }
inline double dot(Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; }
/// z component of the 3-D cross product: positive when b is left of a.
inline double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
// Not std::hypot: its overflow guard costs more than the rest of a
// projection, and every caller works with coordinates validated to be far
// below 1e150.
inline double norm(Vec2 a) { return std::sqrt(a.x * a.x + a.y * a.y); }
inline Vec2 unit(double angle_rad) { return {std::cos(angle_rad), std::sin(angle_rad)}; }

/// A planar pose: position of a reference point and the heading of the body
/// it belongs to (where the body's front points), in the world frame.
struct Pose2 {
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;

  Vec2 position() const { return {x_m, y_m}; }
};

/// Driving direction of a path segment, a gear: the sign of the speed.
enum class Direction { kForward = 1, kBackward = -1 };

inline double sign_of(Direction d) { return d == Direction::kForward ? 1.0 : -1.0; }
inline const char* to_string(Direction d) { return d == Direction::kForward ? "forward" : "backward"; }

inline bool all_finite(double a) { return std::isfinite(a); }
template <typename... Ts>
bool all_finite(double a, Ts... rest) {
  return std::isfinite(a) && all_finite(rest...);
}

}  // namespace hitchpilot
