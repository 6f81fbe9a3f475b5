#pragma once
// One quintic Hermite piece in the plane: position, first and second
// derivative fixed at both ends, parameter u in [0, 1].

#include <array>
#include <cstddef>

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

  // Inline, and cheap: a projection evaluates all three at every Newton
  // iteration, which made them the bulk of a controller call.
  Vec2 position(double u) const { return to_vec2(horner(c_, u)); }
  Vec2 d1(double u) const { return to_vec2(horner(d1_, u)); }  ///< dP/du
  Vec2 d2(double u) const { return to_vec2(horner(d2_, u)); }  ///< d2P/du2

 private:
  // x and y side by side in one SSE register (a GCC/Clang vector extension):
  // each lane is rounded exactly as the scalar x and y would be, in half the
  // instructions. Other compilers get the same arithmetic on a plain pair.
#if defined(__GNUC__)
  using Pair = double __attribute__((vector_size(16)));
#else
  struct Pair {
    double v[2];
    double operator[](std::size_t i) const { return v[i]; }
    friend Pair operator*(double a, const Pair& b) { return {{a * b.v[0], a * b.v[1]}}; }
    friend Pair operator+(const Pair& a, const Pair& b) { return {{a.v[0] + b.v[0], a.v[1] + b.v[1]}}; }
  };
#endif
  static Pair to_pair(Vec2 v) { return Pair{v.x, v.y}; }
  static Vec2 to_vec2(Pair p) { return {p[0], p[1]}; }
  template <std::size_t N>
  static Pair horner(const std::array<Pair, N>& c, double u) {
    Pair r = c[N - 1];
    for (std::size_t k = N - 1; k-- > 0;) r = u * r + c[k];
    return r;
  }

  // Monomial coefficients, c[k] multiplies u^k, evaluated by Horner's rule;
  // those of the derivatives, k c[k] and k (k - 1) c[k], are computed once
  // here rather than at every evaluation (the same products, so the same
  // values).
  std::array<Pair, 6> c_{};
  std::array<Pair, 5> d1_{};
  std::array<Pair, 4> d2_{};
};

}  // namespace hitchpilot
