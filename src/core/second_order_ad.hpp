#pragma once
// Private to the library's solvers (the NMPC transcription and the
// articulation plan): a small forward-mode AD value that carries a value, its
// gradient and its packed symmetric Hessian with respect to N variables, so
// that IPOPT gets exact first and second derivatives of small blocks.

#include <array>
#include <cmath>

namespace hitchpilot::ad {

/// Packed lower triangle, row-major: (0,0) (1,0) (1,1) (2,0) ... The leading
/// k*(k+1)/2 entries are the lower triangle of the leading k x k block.
constexpr int tri(int i, int j) { return i * (i + 1) / 2 + j; }

template <int N>
struct Dual2 {
  static constexpr int kHess = N * (N + 1) / 2;
  double v = 0.0;
  std::array<double, N> g{};
  std::array<double, kHess> h{};
  Dual2() = default;
  Dual2(double c) : v(c) {}  // NOLINT: constants mix freely with variables
  static Dual2 variable(double x, int i) {
    Dual2 a(x);
    a.g[i] = 1.0;
    return a;
  }
};

template <int N>
inline Dual2<N> operator+(const Dual2<N>& a, const Dual2<N>& b) {
  Dual2<N> r;
  r.v = a.v + b.v;
  for (int i = 0; i < N; ++i) r.g[i] = a.g[i] + b.g[i];
  for (int t = 0; t < Dual2<N>::kHess; ++t) r.h[t] = a.h[t] + b.h[t];
  return r;
}
template <int N>
inline Dual2<N> operator-(const Dual2<N>& a, const Dual2<N>& b) {
  Dual2<N> r;
  r.v = a.v - b.v;
  for (int i = 0; i < N; ++i) r.g[i] = a.g[i] - b.g[i];
  for (int t = 0; t < Dual2<N>::kHess; ++t) r.h[t] = a.h[t] - b.h[t];
  return r;
}
template <int N>
inline Dual2<N> operator-(const Dual2<N>& a) {
  return Dual2<N>(0.0) - a;
}
template <int N>
inline Dual2<N> operator*(double k, const Dual2<N>& a) {
  Dual2<N> r;
  r.v = k * a.v;
  for (int i = 0; i < N; ++i) r.g[i] = k * a.g[i];
  for (int t = 0; t < Dual2<N>::kHess; ++t) r.h[t] = k * a.h[t];
  return r;
}
template <int N>
inline Dual2<N> operator*(const Dual2<N>& a, double k) {
  return k * a;
}
template <int N>
inline Dual2<N> operator+(const Dual2<N>& a, double k) {
  Dual2<N> r = a;
  r.v += k;
  return r;
}
template <int N>
inline Dual2<N> operator+(double k, const Dual2<N>& a) {
  return a + k;
}
template <int N>
inline Dual2<N> operator-(const Dual2<N>& a, double k) {
  return a + (-k);
}
template <int N>
inline Dual2<N> operator-(double k, const Dual2<N>& a) {
  return (-a) + k;
}
template <int N>
inline Dual2<N> operator*(const Dual2<N>& a, const Dual2<N>& b) {
  Dual2<N> r;
  r.v = a.v * b.v;
  for (int i = 0; i < N; ++i) r.g[i] = a.v * b.g[i] + b.v * a.g[i];
  for (int i = 0; i < N; ++i)
    for (int j = 0; j <= i; ++j) {
      const int t = tri(i, j);
      r.h[t] = a.v * b.h[t] + b.v * a.h[t] + a.g[i] * b.g[j] + a.g[j] * b.g[i];
    }
  return r;
}
/// f(a) from f, f' and f'' at a.v.
template <int N>
inline Dual2<N> chain(const Dual2<N>& a, double f, double df, double ddf) {
  Dual2<N> r;
  r.v = f;
  for (int i = 0; i < N; ++i) r.g[i] = df * a.g[i];
  for (int i = 0; i < N; ++i)
    for (int j = 0; j <= i; ++j) {
      const int t = tri(i, j);
      r.h[t] = df * a.h[t] + ddf * a.g[i] * a.g[j];
    }
  return r;
}
template <int N>
inline Dual2<N> sin(const Dual2<N>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return chain(a, s, c, -s);
}
template <int N>
inline Dual2<N> cos(const Dual2<N>& a) {
  const double s = std::sin(a.v), c = std::cos(a.v);
  return chain(a, c, -s, -c);
}
template <int N>
inline Dual2<N> tan(const Dual2<N>& a) {
  const double t = std::tan(a.v), d = 1.0 + t * t;
  return chain(a, t, d, 2.0 * t * d);
}
/// 1 / a.
template <int N>
inline Dual2<N> reciprocal(const Dual2<N>& a) {
  const double r = 1.0 / a.v;
  return chain(a, r, -r * r, 2.0 * r * r * r);
}

}  // namespace hitchpilot::ad
