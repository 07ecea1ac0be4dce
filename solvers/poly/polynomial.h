// Fixed-degree univariate polynomials for building solver equations without allocation.
//
// Coefficients ascending: c[0] + c[1] x + ... + c[N] x^N. Products and sums have their degree in
// the type, so the whole elimination of a minimal solver is a chain of stack arithmetic.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

namespace plumb::poly {

template <int N>
struct Poly {
  static_assert(N >= 0);
  std::array<double, N + 1> c{};

  double operator()(double x) const {
    double value = c[N];
    for (int k = N - 1; k >= 0; --k) value = value * x + c[k];
    return value;
  }
  double MaxAbs() const {
    double m = 0.0;
    for (double v : c) m = std::max(m, std::abs(v));
    return m;
  }
};

template <int A, int B>
Poly<A + B> operator*(const Poly<A>& a, const Poly<B>& b) {
  Poly<A + B> out;
  for (int i = 0; i <= A; ++i)
    for (int j = 0; j <= B; ++j) out.c[i + j] += a.c[i] * b.c[j];
  return out;
}

template <int A, int B>
Poly<(A > B ? A : B)> operator+(const Poly<A>& a, const Poly<B>& b) {
  Poly<(A > B ? A : B)> out;
  for (int i = 0; i <= A; ++i) out.c[i] += a.c[i];
  for (int i = 0; i <= B; ++i) out.c[i] += b.c[i];
  return out;
}

template <int A, int B>
Poly<(A > B ? A : B)> operator-(const Poly<A>& a, const Poly<B>& b) {
  Poly<(A > B ? A : B)> out;
  for (int i = 0; i <= A; ++i) out.c[i] += a.c[i];
  for (int i = 0; i <= B; ++i) out.c[i] -= b.c[i];
  return out;
}

template <int N>
Poly<N> operator*(double k, const Poly<N>& p) {
  Poly<N> out;
  for (int i = 0; i <= N; ++i) out.c[i] = k * p.c[i];
  return out;
}

// d/dx of p, one degree lower.
template <int N>
Poly<N - 1> Derivative(const Poly<N>& p) {
  Poly<N - 1> out;
  for (int i = 1; i <= N; ++i) out.c[i - 1] = i * p.c[i];
  return out;
}

}  // namespace plumb::poly
