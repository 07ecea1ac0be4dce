#include "solvers/h3f12.h"

#include <cmath>

#include "solvers/cayley_yaw.h"
#include "solvers/h2.h"
#include "solvers/poly/polynomial.h"
#include "solvers/poly/sturm.h"

namespace plumb {
namespace {

using poly::Poly;

// cos(0.05 rad)^2: the redundant point's ray must agree this well.
constexpr double kMinCos2 = 0.99875052072 * 0.99875052072;

// E_j of h3f12.h as a v2 (c = v2 ct) + b v1 + a v1^2, coefficients polynomials in v2.
struct PairEquation {
  Poly<1> a, ct;
  Poly<2> b;
};

PairEquation MakePairEquation(const Vec2& a0, const Vec2& aj, const Vec2& b0, const Vec2& bj) {
  const double A0 = a0.squaredNorm(), C0 = b0.squaredNorm();
  const double P = a0.dot(aj) - A0, Aj = aj.squaredNorm() - A0;
  const double Q = b0.dot(bj) - C0, Cj = bj.squaredNorm() - C0;
  PairEquation e;
  // v2 (Cj + v2) - (Q + v2)^2.
  e.a.c = {-Q * Q, Cj - 2 * Q};
  // 2 P v2 (Cj + v2) - (Q + v2)^2 Aj.
  e.b.c = {-Q * Q * Aj, 2 * P * Cj - 2 * Q * Aj, 2 * P - Aj};
  // P^2 (Cj + v2).
  e.ct.c = {P * P * Cj, P * P};
  return e;
}

double Evaluate(const PairEquation& e, double v1, double v2) {
  return (e.a(v2) * v1 + e.b(v2)) * v1 + v2 * e.ct(v2);
}

bool RayAgrees(const Mat3& R, const Vec3& r1, const Vec3& r2) {
  const Vec3 m = R * r1;
  const double dot = m.dot(r2);
  return dot > 0 && dot * dot >= kMinCos2 * m.squaredNorm() * r2.squaredNorm();
}

}  // namespace

int h3f12(const Vec2 x1_px[3], const Vec2 x2_px[3], StitchModels* out) {
  out->Clear();
  for (int k = 0; k < 3; ++k) {
    if (!x1_px[k].allFinite() || !x2_px[k].allFinite()) return 0;
  }
  const double scale = cayley::SampleScale(x1_px, x2_px, 3);
  if (!(scale > 0)) return 0;
  Vec2 a[3], b[3];
  for (int k = 0; k < 3; ++k) {
    a[k] = x1_px[k] / scale;
    b[k] = x2_px[k] / scale;
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      if (!((a[i] - a[j]).squaredNorm() > 1e-18) || !((b[i] - b[j]).squaredNorm() > 1e-18))
        return 0;
    }
  }

  const PairEquation e1 = MakePairEquation(a[0], a[1], b[0], b[1]);
  const PairEquation e2 = MakePairEquation(a[0], a[2], b[0], b[2]);
  // Resultant / v2 = v2 (a1 ct2 - a2 ct1)^2 - (a1 b2 - a2 b1)(b1 ct2 - b2 ct1).
  const Poly<2> ac = e1.a * e2.ct - e2.a * e1.ct;
  const Poly<3> ab = e1.a * e2.b - e2.a * e1.b;
  const Poly<3> bc = e1.b * e2.ct - e2.b * e1.ct;
  const Poly<1> v2_poly{{0.0, 1.0}};
  const Poly<6> sextic = v2_poly * (ac * ac) - ab * bc;
  double roots[poly::kMaxSturmDegree];
  const int count = poly::SolveSturm(sextic.c.data(), 6, roots);

  const double A0 = a[0].squaredNorm(), C0 = b[0].squaredNorm();
  for (int i = 0; i < count; ++i) {
    const double v2 = roots[i];
    const double u2 = v2 - C0;
    if (!(u2 > 0)) continue;
    // a1 E2 - a2 E1 = ab v1 + v2 ac, unless ab vanishes: then the root of E1 that fits E2.
    double v1;
    const double ab_at = ab(v2), ac_at = ac(v2);
    if (std::abs(ab_at) > 1e-9 * (std::abs(v2 * ac_at) + ab.MaxAbs())) {
      v1 = -v2 * ac_at / ab_at;
    } else {
      const double qa = e1.a(v2), qb = e1.b(v2), qc = v2 * e1.ct(v2);
      const double disc = qb * qb - 4 * qa * qc;
      if (!(disc >= 0) || !(std::abs(qa) > 0)) continue;
      const double r0 = (-qb + std::sqrt(disc)) / (2 * qa), r1 = (-qb - std::sqrt(disc)) / (2 * qa);
      v1 = std::abs(Evaluate(e2, r0, v2)) < std::abs(Evaluate(e2, r1, v2)) ? r0 : r1;
    }
    const double u1 = v1 - A0;
    if (!(u1 > 0) || !std::isfinite(u1)) continue;
    const double f1 = std::sqrt(u1), f2 = std::sqrt(u2);
    Vec3 r1[3], r2[3];
    for (int k = 0; k < 3; ++k) {
      r1[k] = Vec3(a[k].x(), a[k].y(), f1);
      r2[k] = Vec3(b[k].x(), b[k].y(), f2);
    }
    // Equal cosines, not only equal squares (the sign is lost in E_j).
    if (!(r1[0].dot(r1[1]) * r2[0].dot(r2[1]) > 0) || !(r1[0].dot(r1[2]) * r2[0].dot(r2[2]) > 0))
      continue;
    Mat3 R;
    if (!RotationFromTwoRays(r1[0], r1[1], r2[0], r2[1], &R)) continue;
    if (!RayAgrees(R, r1[2], r2[2])) continue;
    AddRotationModel(R, f1 * scale, f2 * scale, 0, 0, out);
  }
  return out->size;
}

}  // namespace plumb
