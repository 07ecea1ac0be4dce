// A root that stands apart in magnitude from the others, by Newton's iteration: shared by the
// closed forms' splitting (closed_form.cc) and the Sturm chain's deflation of far roots (sturm.cc).
#pragma once

#include <cmath>

namespace plumb::poly {

// The root of p (degree n >= 1, ascending coefficients) nearest zero, when the others are well
// beyond it: Newton's iteration from the root of p[0] + p[1] x (off by about the ratio of the two
// magnitudes) squares its error each step. q (degree n - 1, unless null) receives p / (x - root)
// by deflation from the top, the stable direction for the smallest root. False unless a step falls
// below 2^-30 of the root (the error left is its square) within 8 steps. The largest root of p is
// the reciprocal of the smallest of its reversal x^n p(1/x).
inline bool SmallestRootApart(const double* p, int n, double* root, double* q) {
  if (p[1] == 0.0) return false;
  double x = -p[0] / p[1];
  bool settled = false;
  for (int step = 0; step < 8 && !settled; ++step) {
    double f = p[n], df = 0.0;
    for (int i = n - 1; i >= 0; --i) {
      df = df * x + f;
      f = f * x + p[i];
    }
    if (f == 0.0) {
      settled = true;
      break;
    }
    const double delta = f / df;
    if (!std::isfinite(delta)) return false;
    x -= delta;
    settled = std::abs(delta) <= 0x1p-30 * std::abs(x);
  }
  if (!settled) return false;
  if (q != nullptr) {
    q[n - 1] = p[n];
    for (int i = n - 1; i > 0; --i) q[i - 1] = p[i] + x * q[i];
  }
  *root = x;
  return true;
}

}  // namespace plumb::poly
