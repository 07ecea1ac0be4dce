#include "solvers/h1l_gravity.h"

#include "solvers/cayley_yaw.h"
#include "solvers/poly/hot_path.h"

namespace plumb {
namespace {

// Sec. 3.5: with k = y1 / y2, x1^2 + z1^2 = k^2 (x2^2 + z2^2) is a quadratic in mu, where
// z1 = 1 + mu a and z2 = phi (1 + mu b) (focals normalised by focal1, phi = focal2 / focal1).
int SolveIdentity(const Vec2& x1, const Vec2& x2, double phi, double mu[2]) {
  if (!(std::abs(x2.y()) > 1e-12)) return 0;
  const double k = x1.y() / x2.y();
  if (!(k > 0)) return 0;
  const double a = x1.squaredNorm(), b = x2.squaredNorm(), kp2 = k * k * phi * phi;
  const double c = k * k * x2.x() * x2.x() - x1.x() * x1.x();
  const double coeffs[3] = {1.0 - kp2 - c, 2.0 * (a - kp2 * b), a * a - kp2 * b * b};
  return poly::SolveQuadratic(coeffs, mu);
}

}  // namespace

PLUMB_HOT_PATH int h1l_gravity(const GravityPair& g, const Vec2& x1_px, const Vec2& x2_px,
                               StitchModels* out) {
  out->Clear();
  const double f1 = g.focal1_px, f2 = g.Focal2();
  if (!(f1 > 0) || !(f2 > 0) || !(g.distortion_scale_px > 0)) return 0;
  if (!cayley::ValidInput(g, &x1_px, &x2_px, 1)) return 0;
  // One division: every later quantity depends on the normalised points.
  const double inverse_f1 = 1.0 / f1;
  const Vec2 x1 = x1_px * inverse_f1, x2 = x2_px * inverse_f1;
  const double phi = f2 * inverse_f1;
  const double a = x1.squaredNorm(), b = x2.squaredNorm();
  // A point at the principal point of image 1 carries no distortion information.
  if (!(a > 1e-12)) return 0;
  const double lambda_from_mu =
      g.distortion_scale_px * g.distortion_scale_px * (inverse_f1 * inverse_f1);
  const cayley::YawFamily family = cayley::MakeYawFamily(g.R1_align, g.R2_align);
  const auto rays = [&](double mu, Vec3* r1, Vec3* r2) {
    *r1 = Vec3(x1.x(), x1.y(), 1.0 + mu * a);
    *r2 = Vec3(x2.x(), x2.y(), phi * (1.0 + mu * b));
  };
  const auto emit = [&](const cayley::Yaw& yaw, const Mat3& M, double mu) {
    Vec3 r1, r2;
    rays(mu, &r1, &r2);
    if (!cayley::RaysAgree(M, r1, r2)) return;
    cayley::EmitModel(M, yaw, f1, f2, mu * lambda_from_mu, mu * lambda_from_mu, out);
  };

  if (cayley::IsIdentity(g.R1_align) && cayley::IsIdentity(g.R2_align)) {
    double mu[2];
    const int n = SolveIdentity(x1, x2, phi, mu);
    for (int i = 0; i < n; ++i) {
      Vec3 r1, r2;
      rays(mu[i], &r1, &r2);
      const cayley::Yaw yaw = cayley::IdentityYaw(r1, r2);
      emit(yaw, family.At(yaw), mu[i]);
    }
    return out->size;
  }
  // z1 = 1 + mu a and z2 = phi (1 + mu b) give z2 = phi (1 - b / a) + phi (b / a) z1.
  const double inverse_a = 1.0 / a;
  const double beta = phi * b * inverse_a, alpha = phi - beta;
  const auto build = [&](const cayley::YawFamily& f) {
    return cayley::OnePointQuartic(f, x1, x2, alpha, beta);
  };
  cayley::Yaw yaws[cayley::kMaxYaws];
  const int count = cayley::CayleyYaws<4>(family, build, yaws);
  for (int i = 0; i < count; ++i) {
    // Most roots put a ray behind a camera: z1 and z2 reject them before the rotation is built.
    double z1;
    if (!cayley::DepthFromThirdRow(family.TopRowsAt(yaws[i]), x1, x2, &z1)) continue;
    if (!(z1 > 0) || !(alpha + beta * z1 > 0)) continue;
    emit(yaws[i], family.At(yaws[i]), (z1 - 1.0) * inverse_a);
  }
  return out->size;
}

}  // namespace plumb
