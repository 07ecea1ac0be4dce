#include "solvers/h1_gravity.h"

#include "solvers/cayley_yaw.h"
#include "solvers/poly/hot_path.h"

namespace plumb {

PLUMB_HOT_PATH int h1_gravity(const GravityPair& g, const Vec2& x1, const Vec2& x2,
                              StitchModels* out) {
  using cayley::Quad;
  out->Clear();
  const double f1 = g.focal1_px, f2 = g.Focal2();
  if (!(f1 > 0) || !(f2 > 0) || !cayley::ValidInput(g, &x1, &x2, 1)) return 0;
  const Vec3 r1(x1.x() / f1, x1.y() / f1, 1.0);
  const Vec3 r2(x2.x() / f1, x2.y() / f1, f2 / f1);
  const cayley::YawFamily family = cayley::MakeYawFamily(g.R1_align, g.R2_align);

  cayley::Yaw yaws[cayley::kMaxYaws];
  int count = 0;
  if (cayley::IsIdentity(g.R1_align) && cayley::IsIdentity(g.R2_align)) {
    yaws[count++] = cayley::YawBetween(r1, r2);  // Sec. 3.5: the minimiser in closed form.
  } else {
    const auto build = [&](const cayley::YawFamily& f) {
      const cayley::QuadVec m = f.CayleyTimes(r1);
      const Quad e1 = r2.y() * m.z - r2.z() * m.y;
      const Quad e2 = r2.z() * m.x - r2.x() * m.z;
      const Quad e3 = r2.x() * m.y - r2.y() * m.x;
      return e1 * poly::Derivative(e1) + e2 * poly::Derivative(e2) + e3 * poly::Derivative(e3);
    };
    count = cayley::CayleyYaws<3>(family, build, yaws);
  }
  // Of the stationary points, the minimum with the point in front of both cameras.
  double best_agreement = -1;
  int best = -1;
  Mat3 best_M;
  for (int i = 0; i < count; ++i) {
    const Mat3 M = family.At(yaws[i]);
    const double agreement = cayley::RayAgreement(M, r1, r2);
    if (agreement > best_agreement) {
      best_agreement = agreement;
      best = i;
      best_M = M;
    }
  }
  if (best >= 0) cayley::EmitModel(best_M, yaws[best], f1, f2, 0, 0, out);
  return out->size;
}

}  // namespace plumb
