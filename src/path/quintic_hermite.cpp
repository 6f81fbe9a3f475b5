#include "hitchpilot/path/quintic_hermite.hpp"

namespace hitchpilot {

QuinticHermite::QuinticHermite(const HermiteEnds& e) {
  // The Hermite basis expanded into powers of u.
  std::array<Vec2, 6> c;
  c[0] = e.p0;
  c[1] = e.d0;
  c[2] = 0.5 * e.a0;
  c[3] = -10.0 * e.p0 - 6.0 * e.d0 - 1.5 * e.a0 + 0.5 * e.a1 - 4.0 * e.d1 + 10.0 * e.p1;
  c[4] = 15.0 * e.p0 + 8.0 * e.d0 + 1.5 * e.a0 - 1.0 * e.a1 + 7.0 * e.d1 - 15.0 * e.p1;
  c[5] = -6.0 * e.p0 - 3.0 * e.d0 - 0.5 * e.a0 + 0.5 * e.a1 - 3.0 * e.d1 + 6.0 * e.p1;
  for (std::size_t k = 0; k < 6; ++k) c_[k] = to_pair(c[k]);
  for (std::size_t k = 1; k < 6; ++k) d1_[k - 1] = to_pair(static_cast<double>(k) * c[k]);
  for (std::size_t k = 2; k < 6; ++k) d2_[k - 2] = to_pair(static_cast<double>(k * (k - 1)) * c[k]);
}

// position(), d1() and d2() are inline in the header.

}  // namespace hitchpilot
