#include "hitchpilot/path/quintic_hermite.hpp"

namespace hitchpilot {

QuinticHermite::QuinticHermite(const HermiteEnds& e) {
  // The Hermite basis expanded into powers of u.
  c_[0] = e.p0;
  c_[1] = e.d0;
  c_[2] = 0.5 * e.a0;
  c_[3] = -10.0 * e.p0 - 6.0 * e.d0 - 1.5 * e.a0 + 0.5 * e.a1 - 4.0 * e.d1 + 10.0 * e.p1;
  c_[4] = 15.0 * e.p0 + 8.0 * e.d0 + 1.5 * e.a0 - 1.0 * e.a1 + 7.0 * e.d1 - 15.0 * e.p1;
  c_[5] = -6.0 * e.p0 - 3.0 * e.d0 - 0.5 * e.a0 + 0.5 * e.a1 - 3.0 * e.d1 + 6.0 * e.p1;
}

Vec2 QuinticHermite::position(double u) const {
  Vec2 r = c_[5];
  for (int k = 4; k >= 0; --k) r = u * r + c_[k];
  return r;
}

Vec2 QuinticHermite::d1(double u) const {
  Vec2 r = 5.0 * c_[5];
  for (int k = 4; k >= 1; --k) r = u * r + static_cast<double>(k) * c_[k];
  return r;
}

Vec2 QuinticHermite::d2(double u) const {
  Vec2 r = 20.0 * c_[5];
  r = u * r + 12.0 * c_[4];
  r = u * r + 6.0 * c_[3];
  r = u * r + 2.0 * c_[2];
  return r;
}

}  // namespace hitchpilot
