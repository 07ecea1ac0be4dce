// One correspondence, one unknown t, depths affine in it: z1 = p1 + q1 t, z2 = p2 + q2 t (H1f(G):
// t = f; H1lambda(G): t = z1). A turn about gravity keeps a ray's elevation, so in the gravity
// frames u = R1 r1 and v = R2 r2 have u_y / |u| = v_y / |v| whatever the yaw; squared and
// cleared of the norms this is a quartic in t, and the yaw then turns u's horizontal part onto
// v's (YawBetween). No Cayley parameter, so no 180-degree fallback. See docs/solvers.md.
#pragma once

#include "solvers/cayley_yaw.h"
#include "solvers/poly/polynomial.h"
#include "solvers/types.h"

namespace plumb::elevation {

// z = p + q t.
struct Depth {
  double p, q;
  double At(double t) const { return p + q * t; }
};

// The elevation numerator u_y = R.row(1) [x, y, z] (linear in t) and the squared norm
// |x|^2 + z^2 (quadratic in t) of one ray.
struct RayTerms {
  poly::Poly<1> height;
  poly::Poly<2> norm2;
};
inline RayTerms Terms(const Mat3& R, const Vec2& x, const Depth& z) {
  RayTerms out;
  out.height.c = {R(1, 0) * x.x() + R(1, 1) * x.y() + R(1, 2) * z.p, R(1, 2) * z.q};
  out.norm2.c = {x.squaredNorm() + z.p * z.p, 2.0 * z.p * z.q, z.q * z.q};
  return out;
}

// (u_y)^2 |v|^2 - (v_y)^2 |u|^2 with u_y = R1.row(1) r1, |u| = |r1| (likewise camera 2), a
// quartic in t. Its roots with u_y v_y < 0 (opposite elevations) come from the squaring. Inline:
// with a constant Depth the products fold to a few dozen operations.
inline poly::Poly<4> Quartic(const GravityPair& g, const Vec2& x1, const Vec2& x2, const Depth& z1,
                             const Depth& z2) {
  const RayTerms a = Terms(g.R1_align, x1, z1), b = Terms(g.R2_align, x2, z2);
  return (a.height * a.height) * b.norm2 - (b.height * b.height) * a.norm2;
}

// The yaw turning R1 r1 onto the direction of R2 r2 for rays at a root of Quartic; false for a
// root of the squaring (opposite elevations).
inline bool YawAtRoot(const GravityPair& g, const Vec3& r1, const Vec3& r2, cayley::Yaw* yaw) {
  const Vec3 u = g.R1_align * r1, v = g.R2_align * r2;
  if (u.y() * v.y() < 0) return false;
  *yaw = cayley::YawBetween(u, v);
  return true;
}

}  // namespace plumb::elevation
