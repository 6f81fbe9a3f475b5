#pragma once
// One quintic Hermite piece in the plane: position, first and second
// derivative fixed at both ends, parameter u in [0, 1].

#include <array>

#include "hitchpilot/core/pose.hpp"

namespace hitchpilot {

/// End conditions of a piece: P(0)=p0, P'(0)=d0, P''(0)=a0, and likewise at u = 1.
struct HermiteEnds {
  Vec2 p0, d0, a0, p1, d1, a1;
};

class QuinticHermite {
 public:
  QuinticHermite() = default;
  explicit QuinticHermite(const HermiteEnds& ends);

  Vec2 position(double u) const;
  Vec2 d1(double u) const;  ///< dP/du
  Vec2 d2(double u) const;  ///< d2P/du2

 private:
  // Monomial coefficients, c[k] multiplies u^k; evaluated by Horner's rule.
  std::array<Vec2, 6> c_{};
};

}  // namespace hitchpilot
