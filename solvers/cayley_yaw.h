// Shared machinery of the gravity solvers: equations in the Cayley yaw parameter s, the
// 180-degree fallback frame, feasibility tests and the construction of the output model.
//
// With alignments R1, R2, the relative rotation is M(yaw) = R2^T Ry(yaw) R1 = K0 + cos K1 + sin K2
// (a YawFamily, computed once per call). With rays r1 = [x1, y1, z1], r2 = [x2, y2, z2]
// (z = f (1 + mu |x|^2) for the division model), a correspondence satisfies r2 x (M r1) = 0. In
// the Cayley parameter s = tan(yaw / 2), M~(s) = (1 + s^2) M = C0 + C1 s + C2 s^2. Row three of the
// cross product, x2 (M r1)_y - y2 (M r1)_x, is free of z2 and linear in z1. See docs/solvers.md.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "solvers/poly/closed_form.h"
#include "solvers/poly/polynomial.h"
#include "solvers/poly/sturm.h"
#include "solvers/types.h"

namespace plumb::cayley {

using Quad = poly::Poly<2>;

// A 3-vector whose entries are quadratics in s.
struct QuadVec {
  Quad x, y, z;
};

// A yaw as its cosine and sine.
struct Yaw {
  double c = 1, s = 0;
};

// R2^T Ry(yaw) R1 = K0 + cos(yaw) K1 + sin(yaw) K2.
struct YawFamily {
  Mat3 K0, K1, K2;
  Mat3 At(const Yaw& yaw) const { return K0 + yaw.c * K1 + yaw.s * K2; }
  // Rows one and two of At(yaw): all the third equation reads.
  Eigen::Matrix<double, 2, 3> TopRowsAt(const Yaw& yaw) const {
    return K0.topRows<2>() + yaw.c * K1.topRows<2>() + yaw.s * K2.topRows<2>();
  }
  // At(yaw) completing its rows one and two, top = TopRowsAt(yaw), with the third.
  Mat3 At(const Yaw& yaw, const Eigen::Matrix<double, 2, 3>& top) const {
    Mat3 M;
    M.topRows<2>() = top;
    M.row(2) = K0.row(2) + yaw.c * K1.row(2) + yaw.s * K2.row(2);
    return M;
  }
  // The same rotations with the yaw measured 90 degrees later: At(yaw) of the result equals
  // At(yaw + 90) of this one.
  YawFamily Rotated90() const { return {K0, K2, -K1}; }
  // d/dt At(Compose(yaw, YawFromCayley(t))) at t = 0: the yaw advances by 2 t to first order.
  Mat3 CayleyDerivativeAt(const Yaw& yaw) const { return 2.0 * (yaw.c * K2 - yaw.s * K1); }
  // M~(s) v as quadratics in s: C0 = K0 + K1, C1 = 2 K2, C2 = K0 - K1.
  QuadVec CayleyTimes(const Vec3& v) const;
  // The same for v = [x, y, 0] and for v = e_z (the third columns), without the zero products.
  QuadVec CayleyTimesPoint(const Vec2& x) const;
  QuadVec CayleyTimesAxis() const;
};
// The quadratics with coefficients k0 + k1, 2 k2, k0 - k1 (k_i = K_i v).
inline QuadVec Cayley(const Vec3& k0, const Vec3& k1, const Vec3& k2) {
  QuadVec out;
  out.x.c = {k0.x() + k1.x(), 2.0 * k2.x(), k0.x() - k1.x()};
  out.y.c = {k0.y() + k1.y(), 2.0 * k2.y(), k0.y() - k1.y()};
  out.z.c = {k0.z() + k1.z(), 2.0 * k2.z(), k0.z() - k1.z()};
  return out;
}
inline QuadVec YawFamily::CayleyTimes(const Vec3& v) const {
  const Vec3 k0 = K0 * v, k1 = K1 * v, k2 = K2 * v;
  return Cayley(k0, k1, k2);
}
inline QuadVec YawFamily::CayleyTimesPoint(const Vec2& x) const {
  const Vec3 k0 = K0.col(0) * x.x() + K0.col(1) * x.y();
  const Vec3 k1 = K1.col(0) * x.x() + K1.col(1) * x.y();
  const Vec3 k2 = K2.col(0) * x.x() + K2.col(1) * x.y();
  return Cayley(k0, k1, k2);
}
inline QuadVec YawFamily::CayleyTimesAxis() const {
  return Cayley(K0.col(2), K1.col(2), K2.col(2));
}

inline YawFamily MakeYawFamily(const Mat3& R1, const Mat3& R2) {
  // Ry = E + cos (I - E) + sin J with E = e_y e_y^T and J = e_x e_z^T - e_z e_x^T, so with a_i the
  // rows of R2 and b_i those of R1 (as columns): K0 = a1 b1^T, K1 = a0 b0^T + a2 b2^T and
  // K2 = a0 b2^T - a2 b0^T; outer products, a third fewer products than R2^T (.) R1.
  const Vec3 a0 = R2.row(0).transpose(), a1 = R2.row(1).transpose(), a2 = R2.row(2).transpose();
  YawFamily family;
  for (int j = 0; j < 3; ++j) {
    family.K0.col(j) = a1 * R1(1, j);
    family.K1.col(j) = a0 * R1(0, j) + a2 * R1(2, j);
    family.K2.col(j) = a0 * R1(2, j) - a2 * R1(0, j);
  }
  return family;
}

// The z1-linear third equation N(s) + z1 D(s) = 0 of one correspondence, with M~(s) [x1, y1, 0].
struct ThirdRow {
  Quad N, D;
  QuadVec P;
};
inline ThirdRow MakeThirdRow(const YawFamily& family, const QuadVec& Q, const Vec2& x1,
                             const Vec2& x2) {
  ThirdRow row;
  row.P = family.CayleyTimesPoint(x1);
  row.N = x2.x() * row.P.y - x2.y() * row.P.x;
  row.D = x2.x() * Q.y - x2.y() * Q.x;
  return row;
}

// A valid alignment (unit gravity row, determinant 1): rejects the zero matrix a zero-length
// gravity leaves and anything non-finite (NaN fails both comparisons). Inline, as are the other
// checks every solver makes first, so that each solver's FMA copy holds them (poly/hot_path.h).
inline bool IsRotation(const Mat3& R) {
  constexpr double kTolerance = 1e-6;
  return std::abs(R.row(1).squaredNorm() - 1) < kTolerance &&
         std::abs(R.determinant() - 1) < kTolerance;
}
// Within 1e-12 of the identity: the paper's Sec. 3.5 special case. The diagonal first: any other
// alignment fails there, and the test stops.
inline bool IsIdentity(const Mat3& R) {
  constexpr double kTolerance = 1e-12;
  for (int i = 0; i < 3; ++i) {
    if (!(std::abs(R(i, i) - 1) < kTolerance)) return false;
  }
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      if (i != j && !(std::abs(R(i, j)) < kTolerance)) return false;
    }
  }
  return true;
}

inline bool AllFinite(const Vec2* points, int count) {
  for (int i = 0; i < count; ++i)
    if (!points[i].allFinite()) return false;
  return true;
}
// Valid alignments and finite points: what every solver checks first.
inline bool ValidInput(const GravityPair& g, const Vec2* x1, const Vec2* x2, int count) {
  return AllFinite(x1, count) && AllFinite(x2, count) && IsRotation(g.R1_align) &&
         IsRotation(g.R2_align);
}

// A polynomial whose leading coefficient is below this fraction of its largest coefficient has a
// root near s = infinity (yaw near 180 degrees): it is solved again in a pre-rotated frame.
constexpr double kIllConditionedLead = 1e-3;
// The most yaw candidates one solve can give (degree 6 plus the fallback frame's share).
constexpr int kMaxYaws = 12;

// A polynomial in s whose roots matter only inside some intervals (where a solver's depths are
// positive, see PositiveDepths): RealRoots solves it there only.
template <int N>
struct Restricted {
  poly::Poly<N> p;
  poly::OpenInterval where[poly::kMaxOpenIntervals];
  int count = 0;
};
template <int N>
const poly::Poly<N>& PolynomialOf(const poly::Poly<N>& p) {
  return p;
}
template <int N>
const poly::Poly<N>& PolynomialOf(const Restricted<N>& r) {
  return r.p;
}
template <int N>
int RealRoots(const Restricted<N>& r, double* roots) {
  static_assert(N <= poly::kMaxCriticalPointDegree);
  return poly::SolveByCriticalPointsIn(r.p.c.data(), N, r.where, r.count, roots);
}

// The points where q changes sign (its simple real roots), ascending, padded with +infinity.
struct SignChangePoints {
  double first, second;
};
inline SignChangePoints WhereSignChanges(const Quad& q) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  const double a = q.c[2], b = q.c[1], c = q.c[0];
  if (a == 0.0) return {b != 0.0 ? -c / b : kInfinity, kInfinity};
  const double disc = b * b - 4.0 * a * c;
  if (!(disc > 0.0)) return {kInfinity, kInfinity};  // No real roots, or a double one.
  const double t = -0.5 * (b + std::copysign(std::sqrt(disc), b));  // |t| >= sqrt(disc) / 2.
  const double r0 = t / a, r1 = c / t;
  return {std::min(r0, r1), std::max(r0, r1)};
}
// q(s) < 0 for all s below its roots.
inline bool NegativeBelowRoots(const Quad& q) {
  return q.c[2] != 0.0 ? q.c[2] < 0.0 : (q.c[1] != 0.0 ? q.c[1] > 0.0 : q.c[0] < 0.0);
}
inline bool IsZero(const Quad& q) { return q.c[0] == 0.0 && q.c[1] == 0.0 && q.c[2] == 0.0; }

// Where all K <= 3 depths -N[k](s) / D[k](s) are positive (N[k] D[k] < 0), as ascending disjoint
// open intervals of s; a depth whose N or D vanishes identically constrains nothing. The ends are
// roots of the N and D (depth zero or infinite); returns the number of intervals, at most 2 K + 1.
// Each depth is positive on at most three intervals between the four sign changes of N D; the set
// so far is intersected with them pairwise, which keeps it ascending (no sort, few branches).
template <int K>
int PositiveDepths(const Quad* N, const Quad* D, poly::OpenInterval* out) {
  static_assert(2 * K + 2 <= poly::kMaxOpenIntervals);  // 2 K + 1 and the spare write.
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  // The set after each depth, alternately in two buffers (one spare entry each for the
  // unconditional write below), the last in `out` unless that depth was skipped.
  poly::OpenInterval scratch[2][poly::kMaxOpenIntervals + 1];
  poly::OpenInterval* set = scratch[0];
  set[0] = {-kInfinity, kInfinity};
  int count = 1;
  for (int k = 0; k < K; ++k) {
    if (IsZero(N[k]) || IsZero(D[k])) continue;
    // Both pairs merged: c0 <= c1 <= c2 <= c3.
    const SignChangePoints n = WhereSignChanges(N[k]), d = WhereSignChanges(D[k]);
    const double inner_lo = std::max(n.first, d.first), inner_hi = std::min(n.second, d.second);
    const double c0 = std::min(n.first, d.first), c1 = std::min(inner_lo, inner_hi);
    const double c2 = std::max(inner_lo, inner_hi), c3 = std::max(n.second, d.second);
    poly::OpenInterval positive[3] = {{c0, c1}, {c2, c3}, {kInfinity, kInfinity}};
    if (NegativeBelowRoots(N[k]) != NegativeBelowRoots(D[k])) {
      positive[0] = {-kInfinity, c0};
      positive[1] = {c1, c2};
      positive[2] = {c3, kInfinity};
    }
    poly::OpenInterval* next = set == scratch[0] ? scratch[1] : scratch[0];
    if (k == K - 1) next = out;
    int m = 0;
    for (int i = 0; i < count; ++i) {
      for (const poly::OpenInterval& piece : positive) {
        next[m] = {std::max(set[i].lo, piece.lo), std::min(set[i].hi, piece.hi)};
        m += next[m].lo < next[m].hi;
      }
    }
    set = next;
    count = m;
  }
  if (set != out) std::copy(set, set + count, out);
  return count;
}

template <int N>
int RealRoots(const poly::Poly<N>& p, double* roots) {
  if constexpr (N == 2) {
    return poly::SolveQuadratic(p.c.data(), roots);
  } else if constexpr (N == 3) {
    return poly::SolveCubic(p.c.data(), roots);
  } else if constexpr (N == 4) {
    return poly::SolveQuartic(p.c.data(), roots);
  } else if constexpr (N <= poly::kMaxCriticalPointDegree) {
    return poly::SolveByCriticalPoints(p.c.data(), N, roots);
  } else {
    return poly::SolveSturm(p.c.data(), N, roots);
  }
}

inline Yaw YawFromCayley(double s) {
  const double w = 1.0 / (1.0 + s * s);
  return {(1.0 - s * s) * w, 2.0 * s * w};
}
// The yaw a followed by b (angles add).
inline Yaw Compose(const Yaw& a, const Yaw& b) {
  return {a.c * b.c - a.s * b.s, a.s * b.c + a.c * b.s};
}

// Yaws of the real roots of build(frame) -> poly::Poly<N> (or Restricted<N>), for a frame (a
// YawFamily or a solver's own) whose Rotated90() measures the yaw 90 degrees later. When that
// polynomial has a root near infinity (yaw near 180 degrees), the one built in the rotated frame is
// solved instead; only when both are ill-conditioned are both solved: the first keeps its yaws in
// [-135, 135) degrees (|s| < tan 67.5), the second supplies those in [135, 225). Every yaw in
// [-180, 180] thus comes from a well-conditioned polynomial.
template <int N, class Frame, class Build>
int CayleyYaws(const Frame& frame, const Build& build, Yaw* yaws) {
  constexpr double kTan67 = 2.414213562373095, kTan22 = 0.414213562373095;
  const auto ill = [](const auto& built) {
    const poly::Poly<N>& p = PolynomialOf(built);
    return std::abs(p.c[N]) < kIllConditionedLead * p.MaxAbs();
  };
  const auto p = build(frame);
  double roots[N];
  int count = 0;
  if (!ill(p)) {
    const int n = RealRoots(p, roots);
    for (int i = 0; i < n; ++i) yaws[count++] = YawFromCayley(roots[i]);
    return count;
  }
  const auto q = build(frame.Rotated90());
  const bool both_ill = ill(q);
  if (both_ill) {
    const int n = RealRoots(p, roots);
    for (int i = 0; i < n; ++i) {
      if (std::abs(roots[i]) < kTan67) yaws[count++] = YawFromCayley(roots[i]);
    }
  }
  const int m = RealRoots(q, roots);
  for (int i = 0; i < m && count < kMaxYaws; ++i) {
    if (!both_ill || (roots[i] >= kTan22 && roots[i] < kTan67)) {
      const Yaw rotated = YawFromCayley(roots[i]);
      yaws[count++] = {-rotated.s, rotated.c};  // yaw = rotated + 90 degrees.
    }
  }
  return count;
}

// The third equation N + z1 D = 0 evaluated at a known rotation M; it reads only M's first two
// rows, so M may be those rows alone (a 2 x 3 matrix).
template <class Matrix>
inline void ThirdRowAt(const Matrix& M, const Vec2& x1, const Vec2& x2, double* N, double* D) {
  const double m_x = M(0, 0) * x1.x() + M(0, 1) * x1.y();
  const double m_y = M(1, 0) * x1.x() + M(1, 1) * x1.y();
  *N = x2.x() * m_y - x2.y() * m_x;
  *D = x2.x() * M(1, 2) - x2.y() * M(0, 2);
}
// The z1 that the third equation gives for a known rotation M (or its first two rows); false
// where it does not fix z1.
template <class Matrix>
inline bool DepthFromThirdRow(const Matrix& M, const Vec2& x1, const Vec2& x2, double* z1) {
  double N, D;
  ThirdRowAt(M, x1, x2, &N, &D);
  // D is the third equation's sensitivity to z1; near zero the row says nothing about z1.
  if (!(std::abs(D) > 1e-10 * (std::abs(x2.x()) + std::abs(x2.y())))) return false;
  *z1 = -N / D;
  return std::isfinite(*z1);
}

// Yaw about +y turning the horizontal part of u onto that of v (rays in the gravity frames, or
// camera rays when both alignments are the identity): the arguments of z + i x differ by it. The
// norm of (c, s) is a product of ray lengths, far from overflow: sqrt, not hypot.
inline Yaw YawBetween(const Vec3& u, const Vec3& v) {
  const double c = v.z() * u.z() + v.x() * u.x();
  const double s = v.x() * u.z() - v.z() * u.x();
  const double norm2 = c * c + s * s;
  if (!(norm2 > 0)) return {};
  const double inverse_norm = 1.0 / std::sqrt(norm2);
  return {c * inverse_norm, s * inverse_norm};
}

// Ry(yaw) v.
inline Vec3 TurnY(const Yaw& yaw, const Vec3& v) {
  return Vec3(yaw.c * v.x() + yaw.s * v.z(), v.y(), yaw.c * v.z() - yaw.s * v.x());
}
// R2^T Ry(yaw) R1, a column at a time.
inline Mat3 RelativeRotation(const GravityPair& g, const Yaw& yaw) {
  Mat3 M;
  for (int j = 0; j < 3; ++j) {
    M.col(j).noalias() = g.R2_align.transpose() * TurnY(yaw, g.R1_align.col(j));
  }
  return M;
}

// A solution whose sample rays disagree by more than this angle (radians) fails the redundant
// equation of the over-determined minimal problems and is geometrically infeasible.
constexpr double kMaxSampleAngle = 0.05;

// cos^2 of the angle between M r1 and r2, or -1 when a ray points backwards (z <= 0) or M r1 and
// r2 point opposite ways. Monotone in the angle, without a square root or arctangent.
inline double RayAgreement(const Mat3& M, const Vec3& r1, const Vec3& r2) {
  if (!(r1.z() > 0) || !(r2.z() > 0)) return -1;
  const Vec3 m = M * r1;
  const double dot = m.dot(r2);
  if (!(dot > 0)) return -1;
  return dot * dot / (m.squaredNorm() * r2.squaredNorm());
}
// m and r2 (rays in one frame, m = M r1) at most kMaxSampleAngle apart: RayAgreement without its
// depth tests and its division.
inline bool DirectionsAgree(const Vec3& m, const Vec3& r2) {
  static constexpr double kMinCos = 0.99875052072;  // cos(0.05)
  const double dot = m.dot(r2);
  return dot > 0 && dot * dot >= kMinCos * kMinCos * (m.squaredNorm() * r2.squaredNorm());
}
// RayAgreement at least cos^2(kMaxSampleAngle).
inline bool RaysAgree(const Mat3& M, const Vec3& r1, const Vec3& r2) {
  return r1.z() > 0 && r2.z() > 0 && DirectionsAgree(M * r1, r2);
}

// Sample rays that agree to this sine of their angle are an exact solution (a noise-free sample):
// a Gauss-Newton step would move it by about as much, below the solver's own rounding, so the
// over-determined solvers skip it.
constexpr double kExactSine = 1e-14;
inline bool DirectionsCoincide(const Vec3& m, const Vec3& r2) {
  return m.cross(r2).squaredNorm() <=
         kExactSine * kExactSine * (m.squaredNorm() * r2.squaredNorm());
}
// With m = M r1 already at hand (r1 in front): r2 in front and agreeing with m; also clears *exact
// unless the two coincide.
inline bool MappedRayAgrees(const Vec3& m, const Vec3& r2, bool* exact) {
  if (!(r2.z() > 0) || !DirectionsAgree(m, r2)) return false;
  *exact = *exact && DirectionsCoincide(m, r2);
  return true;
}

// The second equations, read with rotation M and known r1, are linear in z2: each correspondence
// gives z2 m_y = y2 m_z and z2 m_x = x2 m_z with m = M r1. These accumulate their least squares
// in (f2, tau2) where z2 = f2 + tau2 b (b = |x2|^2).
struct SecondCameraFit {
  double ata[3] = {0, 0, 0};  // Normal matrix entries (00, 01, 11).
  double atb[2] = {0, 0};
  // One correspondence, m = M r1.
  void Add(const Vec3& m, const Vec2& x2) {
    const double b = x2.squaredNorm();
    const double w = m.x() * m.x() + m.y() * m.y();
    const double rhs = m.z() * (x2.x() * m.x() + x2.y() * m.y());
    ata[0] += w;
    ata[1] += w * b;
    ata[2] += w * b * b;
    atb[0] += rhs;
    atb[1] += rhs * b;
  }
  // tau2 = 0.
  bool SolveF(double* f2) const {
    if (!(ata[0] > 0)) return false;
    *f2 = atb[0] / ata[0];
    return std::isfinite(*f2);
  }
  // Both.
  bool SolveFTau(double* f2, double* tau2) const {
    const double det = ata[0] * ata[2] - ata[1] * ata[1];
    if (!(std::abs(det) > 1e-12 * ata[0] * ata[2])) return false;
    *f2 = (ata[2] * atb[0] - ata[1] * atb[1]) / det;
    *tau2 = (ata[0] * atb[1] - ata[1] * atb[0]) / det;
    return std::isfinite(*f2) && std::isfinite(*tau2);
  }
};

// Gauss-Newton on every equation of a sample, in a solver's own K unknowns (the first is the Cayley
// increment t of the yaw, see YawFamily::CayleyDerivativeAt). The over-determined minimal solvers
// satisfy only some equations exactly, so with noise their solution is not the least-squares one.
// Residuals are rows one and two of r2 x m divided by m_z (m = M r1): y2 - z2 m_y / m_z and
// z2 m_x / m_z - x2, the transfer error in image 2 in the sample's normalised pixels. Row three is
// implied by them where z2 != 0 (x2 e1 + y2 e2 + z2 e3 = 0), so it adds nothing.
template <int K>
struct GaussNewton {
  using Row = Eigen::Matrix<double, 1, K>;
  using Vec = Eigen::Matrix<double, K, 1>;
  Eigen::Matrix<double, K, K> JtJ = Eigen::Matrix<double, K, K>::Zero();
  Vec Jtr = Vec::Zero();
  // One correspondence: m = M r1 and its derivatives dm (3 x K); z2 and its derivatives dz2.
  void Add(const Vec3& m, const Eigen::Matrix<double, 3, K>& dm, const Vec2& x2, double z2,
           const Row& dz2) {
    const double inverse_z = 1.0 / m.z();
    const double u = m.x() * inverse_z, v = m.y() * inverse_z;
    const Row du = (dm.row(0) - u * dm.row(2)) * inverse_z;
    const Row dv = (dm.row(1) - v * dm.row(2)) * inverse_z;
    const double e1 = x2.y() - z2 * v, e2 = z2 * u - x2.x();
    const Row j1 = -(v * dz2 + z2 * dv), j2 = u * dz2 + z2 * du;
    JtJ.noalias() += j1.transpose() * j1 + j2.transpose() * j2;
    Jtr.noalias() += j1.transpose() * e1 + j2.transpose() * e2;
  }
  // The step minimising the linearised residuals; false when the system is singular.
  bool Step(Vec* step) const {
    if constexpr (K <= 4) {
      // Eigen's closed-form fixed-size inverse: one division, no square roots.
      Eigen::Matrix<double, K, K> inverse;
      bool invertible = false;
      JtJ.computeInverseWithCheck(inverse, invertible, 1e-300);
      if (!invertible) return false;
      *step = -(inverse * Jtr);
    } else {
      const Eigen::LLT<Eigen::Matrix<double, K, K>> llt(JtJ);
      if (llt.info() != Eigen::Success) return false;
      *step = -llt.solve(Jtr);
    }
    return step->allFinite();
  }
};
// Gauss-Newton iterations per feasible root: the minimal solution is within the noise of the
// least-squares one, and one step takes it most of the way (a second one gains 0.2-1% in the
// noisy battery's 5% fractions).
constexpr int kRefinementSteps = 1;

// Appends the model with relative rotation M: intrinsics in pixels, lambdas in the CONVENTIONS
// scale.
inline void EmitModel(const Mat3& M, const Yaw& yaw, double f1, double f2, double lambda1,
                      double lambda2, StitchModels* out) {
  StitchModel* model = out->Add();
  if (model == nullptr) return;
  model->yaw_cos = yaw.c;
  model->yaw_sin = yaw.s;
  model->R_2_from_1 = M;
  model->f1 = f1;
  model->f2 = f2;
  model->lambda1 = lambda1;
  model->lambda2 = lambda2;
  // H = K2 R K1^-1 with K = diag(f, f, 1).
  const double inverse_f1 = 1.0 / f1;
  model->H_2_from_1 = M;
  model->H_2_from_1.row(0) *= f2;
  model->H_2_from_1.row(1) *= f2;
  model->H_2_from_1.col(0) *= inverse_f1;
  model->H_2_from_1.col(1) *= inverse_f1;
}

// Largest absolute coordinate of the sample, the normalisation of the unknown-focal solvers.
inline double SampleScale(const Vec2* x1, const Vec2* x2, int count) {
  double scale = 0.0;
  for (int i = 0; i < count; ++i) {
    scale = std::max({scale, x1[i].cwiseAbs().maxCoeff(), x2[i].cwiseAbs().maxCoeff()});
  }
  return scale;
}

}  // namespace plumb::cayley
