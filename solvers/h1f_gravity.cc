#include "solvers/h1f_gravity.h"

#include "solvers/cayley_yaw.h"
#include "solvers/elevation.h"
#include "solvers/poly/closed_form.h"
#include "solvers/poly/hot_path.h"

namespace plumb {
namespace {

// Sec. 3.5: Ry r1 = k r2 gives k = y1 / y2 and x1^2 + f^2 = k^2 (x2^2 + f^2).
bool SolveIdentity(const Vec2& x1, const Vec2& x2, double* f) {
  if (!(std::abs(x2.y()) > 1e-12)) return false;
  const double k = x1.y() / x2.y();
  const double denominator = 1.0 - k * k;
  if (!(k > 0) || !(std::abs(denominator) > 1e-12)) return false;
  const double f_squared = (k * k * x2.x() * x2.x() - x1.x() * x1.x()) / denominator;
  if (!(f_squared > 0)) return false;
  *f = std::sqrt(f_squared);
  return true;
}

}  // namespace

PLUMB_HOT_PATH int h1f_gravity(const GravityPair& g, const Vec2& x1_px, const Vec2& x2_px,
                               StitchModels* out) {
  out->Clear();
  if (!cayley::ValidInput(g, &x1_px, &x2_px, 1)) return 0;
  const double scale = cayley::SampleScale(&x1_px, &x2_px, 1);
  if (!(scale > 0)) return 0;
  const double inverse_scale = 1.0 / scale;  // One division for all four coordinates.
  const Vec2 x1 = x1_px * inverse_scale, x2 = x2_px * inverse_scale;
  // Rays [x, y, f] of both cameras; f is their common depth.
  const auto emit = [&](const cayley::Yaw& yaw, const Vec3& r1, const Vec3& r2) {
    const Mat3 M = cayley::RelativeRotation(g, yaw);
    if (!cayley::RaysAgree(M, r1, r2)) return;
    const double f_px = r1.z() * scale;
    cayley::EmitModel(M, yaw, f_px, f_px, 0, 0, out);
  };

  if (cayley::IsIdentity(g.R1_align) && cayley::IsIdentity(g.R2_align)) {
    double f;
    if (SolveIdentity(x1, x2, &f)) {
      const Vec3 r1(x1.x(), x1.y(), f), r2(x2.x(), x2.y(), f);
      emit(cayley::YawBetween(r1, r2), r1, r2);
    }
    return out->size;
  }
  // Equal elevations in f; the yaw follows from the horizontal parts of the gravity-frame rays.
  const elevation::Depth depth{0.0, 1.0};
  const poly::Poly<4> quartic = elevation::Quartic(g, x1, x2, depth, depth);
  double roots[4];
  const int count = poly::SolveQuartic(quartic.c.data(), roots);
  for (int i = 0; i < count; ++i) {
    if (!(roots[i] > 0)) continue;
    const Vec3 r1(x1.x(), x1.y(), roots[i]), r2(x2.x(), x2.y(), roots[i]);
    cayley::Yaw yaw;
    if (elevation::YawAtRoot(g, r1, r2, &yaw)) emit(yaw, r1, r2);
  }
  return out->size;
}

}  // namespace plumb
