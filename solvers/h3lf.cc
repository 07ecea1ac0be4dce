#include "solvers/h3lf.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "solvers/cayley_yaw.h"
#include "solvers/h2.h"
#include "solvers/h4.h"
#include "solvers/poly/polynomial.h"

namespace plumb {
namespace {

using poly::Poly;

constexpr int kDegree = 18;
// Dynamic up to 18: trailing coefficients at rounding level lower the degree (roots at infinity),
// and the fixed maximum keeps Eigen on the stack.
using Companion = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kDegree, kDegree>;

// Coefficients of the determinant below this fraction of the largest are dropped from the top
// (roots at infinity: no finite distortion).
constexpr double kDropTolerance = 1e-13;
// An eigenvalue with |imag| below this times max(1, |real|) is a real root (Newton polishes it).
constexpr double kMaxImaginary = 1e-6;
constexpr int kNewtonSteps = 4;
// Squared normalised radius below which a point is at the principal point (1e-6 of the sample).
constexpr double kMinRadius2 = 1e-12;
// cos(0.05 rad): every point's ray must map within this angle of its ray in image 2.
constexpr double kMinCos = 0.99875026039;

// One pair's squared-cosine equality, E(u, mu) = e0 + e1 u + e2 u^2 + e3 u^3 with e_k of degree 2k
// in mu.
struct PairEquation {
  Poly<0> e0;
  Poly<2> e1;
  Poly<4> e2;
  Poly<6> e3;

  // Value and partial derivatives at (u, mu).
  void Evaluate(double u, double mu, double* value, double* d_u, double* d_mu) const {
    const double c0 = e0(mu), c1 = e1(mu), c2 = e2(mu), c3 = e3(mu);
    const double d1 = poly::Derivative(e1)(mu), d2 = poly::Derivative(e2)(mu),
                 d3 = poly::Derivative(e3)(mu);
    *value = c0 + u * (c1 + u * (c2 + u * c3));
    *d_u = c1 + u * (2 * c2 + 3 * u * c3);
    *d_mu = u * (d1 + u * (d2 + u * d3));
  }
};

// Points i, j of image 1 (a) and image 2 (b), normalised.
PairEquation MakePairEquation(const Vec2& ai, const Vec2& aj, const Vec2& bi, const Vec2& bj) {
  const double P = ai.dot(aj), Q = bi.dot(bj);
  const double rho_i = ai.squaredNorm(), rho_j = aj.squaredNorm();
  const double sigma_i = bi.squaredNorm(), sigma_j = bj.squaredNorm();
  const Poly<1> wi{{1.0, rho_i}}, wj{{1.0, rho_j}}, vi{{1.0, sigma_i}}, vj{{1.0, sigma_j}};
  const Poly<2> alpha = wi * wj, beta = vi * vj;
  // (P + u alpha)^2 = P^2 + l1 u + alpha^2 u^2, image 2's norms n0 + n1 u + beta^2 u^2; the
  // right-hand side likewise with (Q, beta; m0, m1, alpha^2). The u^4 terms alpha^2 beta^2 cancel.
  const Poly<2> l1 = (2 * P) * alpha, r1 = (2 * Q) * beta;
  const Poly<4> alpha2 = alpha * alpha, beta2 = beta * beta;
  const Poly<2> n1 = sigma_i * (vj * vj) + sigma_j * (vi * vi);
  const Poly<2> m1 = rho_i * (wj * wj) + rho_j * (wi * wi);
  const double l0 = P * P, r0 = Q * Q, n0 = sigma_i * sigma_j, m0 = rho_i * rho_j;
  PairEquation e;
  e.e3 = alpha2 * (n1 - r1) + beta2 * (l1 - m1);
  e.e2 = (n0 - r0) * alpha2 + (l0 - m0) * beta2 + (l1 * n1 - r1 * m1);
  e.e1 = n0 * l1 + l0 * n1 - (m0 * r1 + r0 * m1);
  e.e0.c[0] = l0 * n0 - r0 * m0;
  return e;
}

// a_k b_l - a_l b_k of two cubics in u, as a polynomial in mu.
template <int K, int L>
Poly<2 * (K + L)> Bracket(const Poly<2 * K>& ak, const Poly<2 * L>& bl, const Poly<2 * L>& al,
                          const Poly<2 * K>& bk) {
  return ak * bl - al * bk;
}

struct Bezout {
  Poly<2> b00;
  Poly<4> b01;
  Poly<6> b02, b11;
  Poly<8> b12;
  Poly<10> b22;

  Mat3 At(double mu) const {
    Mat3 B;
    B << b00(mu), b01(mu), b02(mu), b01(mu), b11(mu), b12(mu), b02(mu), b12(mu), b22(mu);
    return B;
  }
};

// The Bezout matrix of A(u) and B(u): sum_ij B_ij x^i y^j = (A(x) B(y) - A(y) B(x)) / (x - y). At a
// common root u, B(mu) [1, u, u^2] = 0, and det B(mu) is their resultant.
Bezout MakeBezout(const PairEquation& a, const PairEquation& b) {
  Bezout z;
  z.b00 = Bracket<1, 0>(a.e1, b.e0, a.e0, b.e1);
  z.b01 = Bracket<2, 0>(a.e2, b.e0, a.e0, b.e2);
  z.b02 = Bracket<3, 0>(a.e3, b.e0, a.e0, b.e3);
  z.b11 = z.b02 + Bracket<2, 1>(a.e2, b.e1, a.e1, b.e2);
  z.b12 = Bracket<3, 1>(a.e3, b.e1, a.e1, b.e3);
  z.b22 = Bracket<3, 2>(a.e3, b.e2, a.e2, b.e3);
  return z;
}

// u of the null vector [1, u, u^2] of B (the largest cross product of two rows), fitted to
// [v1, v2] = u [v0, v1].
double CommonRoot(const Mat3& B) {
  Vec3 best = B.row(0).cross(B.row(1)).transpose();
  const Vec3 c02 = B.row(0).cross(B.row(2)).transpose(), c12 = B.row(1).cross(B.row(2)).transpose();
  if (c02.squaredNorm() > best.squaredNorm()) best = c02;
  if (c12.squaredNorm() > best.squaredNorm()) best = c12;
  return (best(0) * best(1) + best(1) * best(2)) / (best(0) * best(0) + best(1) * best(1));
}

// Newton on E01 = E02 = 0 in (u, mu). False when the Jacobian is singular or the iterate leaves
// the finite numbers.
bool Polish(const PairEquation& p01, const PairEquation& p02, double* u, double* mu) {
  for (int step = 0; step < kNewtonSteps; ++step) {
    double f1, f1u, f1m, f2, f2u, f2m;
    p01.Evaluate(*u, *mu, &f1, &f1u, &f1m);
    p02.Evaluate(*u, *mu, &f2, &f2u, &f2m);
    const double det = f1u * f2m - f1m * f2u;
    if (!(std::abs(det) > 0) || !std::isfinite(det)) return std::isfinite(*u + *mu);
    const double du = (f1 * f2m - f1m * f2) / det, dm = (f1u * f2 - f1 * f2u) / det;
    *u -= du;
    *mu -= dm;
    if (!std::isfinite(*u + *mu)) return false;
    if (std::abs(du) <= 1e-15 * std::abs(*u) && std::abs(dm) <= 1e-15 * (1 + std::abs(*mu))) break;
  }
  return true;
}

}  // namespace

int h3lf(double distortion_scale_px, const Vec2 x1_px[3], const Vec2 x2_px[3], StitchModels* out) {
  out->Clear();
  if (!(distortion_scale_px > 0) || !std::isfinite(distortion_scale_px)) return 0;
  for (int i = 0; i < 3; ++i) {
    if (!x1_px[i].allFinite() || !x2_px[i].allFinite()) return 0;
  }
  const double k = cayley::SampleScale(x1_px, x2_px, 3);
  if (!(k > 0)) return 0;
  // Point 0 is the hub of the two pairs: the one farthest from the centre in both images.
  int hub = 0;
  double hub_radius = -1;
  for (int i = 0; i < 3; ++i) {
    const double radius = std::min(x1_px[i].squaredNorm(), x2_px[i].squaredNorm());
    if (radius > hub_radius) {
      hub = i;
      hub_radius = radius;
    }
  }
  Vec2 a[3], b[3];
  for (int i = 0; i < 3; ++i) {
    a[i] = x1_px[(hub + i) % 3] / k;
    b[i] = x2_px[(hub + i) % 3] / k;
  }
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3;
    if (!((a[i] - a[j]).squaredNorm() > 1e-18) || !((b[i] - b[j]).squaredNorm() > 1e-18)) return 0;
    // A point at the centre makes its pair with the hub u^3 times a constraint on mu alone (the
    // angle to the optical axis does not depend on f): the resultant has only triple roots.
    if (!(a[i].squaredNorm() > kMinRadius2) || !(b[i].squaredNorm() > kMinRadius2)) return 0;
  }

  const PairEquation p01 = MakePairEquation(a[0], a[1], b[0], b[1]);
  const PairEquation p02 = MakePairEquation(a[0], a[2], b[0], b[2]);
  const Bezout bezout = MakeBezout(p01, p02);
  const Poly<kDegree> resultant = bezout.b00 * (bezout.b11 * bezout.b22 - bezout.b12 * bezout.b12) -
                                  bezout.b01 * (bezout.b01 * bezout.b22 - bezout.b12 * bezout.b02) +
                                  bezout.b02 * (bezout.b01 * bezout.b12 - bezout.b11 * bezout.b02);

  // Roots of the resultant: eigenvalues of its companion matrix, with mu = scale t and scale the
  // power of two nearest the geometric mean of the roots' magnitudes.
  const double max_abs = resultant.MaxAbs();
  if (!std::isfinite(max_abs) || !(max_abs > 0)) return 0;
  int degree = kDegree;
  while (degree > 0 && !(std::abs(resultant.c[degree]) > kDropTolerance * max_abs)) --degree;
  int low = 0;  // Exact zero roots mu = 0 (no distortion) are factored out and added back.
  while (low < degree && resultant.c[low] == 0.0) ++low;
  const int n = degree - low;
  double mu_roots[kDegree];
  int num_roots = 0;
  if (low > 0) mu_roots[num_roots++] = 0.0;
  if (n > 0) {
    const double ratio = std::abs(resultant.c[low] / resultant.c[degree]);
    const double scale = std::exp2(std::round(std::log2(ratio) / n));
    double c[kDegree + 1];
    double power = 1.0;
    for (int i = 0; i <= n; ++i, power *= scale) c[i] = resultant.c[low + i] * power;
    Companion C = Companion::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      if (i > 0) C(i, i - 1) = 1.0;
      C(i, n - 1) = -c[i] / c[n];
    }
    if (!C.allFinite()) return 0;
    const Eigen::EigenSolver<Companion> eigen(C, false);
    if (eigen.info() != Eigen::Success) return 0;
    for (int i = 0; i < n; ++i) {
      const std::complex<double> t = eigen.eigenvalues()(i);
      if (std::abs(t.imag()) <= kMaxImaginary * std::max(1.0, std::abs(t.real())))
        mu_roots[num_roots++] = t.real() * scale;
    }
  }

  const double S = distortion_scale_px;
  for (int r = 0; r < num_roots; ++r) {
    double mu = mu_roots[r];
    double u = CommonRoot(bezout.At(mu));
    if (!(u > 0) || !Polish(p01, p02, &u, &mu) || !(u > 0)) continue;
    // Rays in front of both cameras (the undistorted point exists), as unit bearings.
    const double g = std::sqrt(u);
    Vec3 r1[3], r2[3];
    bool in_front = true;
    for (int i = 0; i < 3; ++i) {
      const double w1 = 1 + mu * a[i].squaredNorm(), w2 = 1 + mu * b[i].squaredNorm();
      in_front = in_front && w1 > 0 && w2 > 0;
      r1[i] = Vec3(a[i].x(), a[i].y(), g * w1).normalized();
      r2[i] = Vec3(b[i].x(), b[i].y(), g * w2).normalized();
    }
    if (!in_front) continue;
    // Kabsch on the three bearings; every ray must then map onto its partner (this rejects the
    // sign-flipped cosines of the squared equations and roots that fail the third pair).
    const Mat3 R = NearestRotation(r2[0] * r1[0].transpose() + r2[1] * r1[1].transpose() +
                                   r2[2] * r1[2].transpose());
    bool maps = R.allFinite();
    for (int i = 0; i < 3 && maps; ++i) maps = (R * r1[i]).dot(r2[i]) >= kMinCos;
    if (!maps) continue;
    const double f = g * k, lambda = mu * (S / k) * (S / k);
    if (!std::isfinite(f) || !std::isfinite(lambda)) continue;
    bool duplicate = false;  // Two roots (a near-double one) polished onto one solution.
    for (int m = 0; m < out->size && !duplicate; ++m) {
      duplicate = std::abs(out->models[m].f1 - f) <= 1e-9 * f &&
                  std::abs(out->models[m].lambda1 - lambda) <= 1e-9 * (1 + std::abs(lambda));
    }
    if (!duplicate) AddRotationModel(R, f, f, lambda, lambda, out);
  }
  return out->size;
}

}  // namespace plumb
