#include "solvers/h1l_gravity.h"

#include "solvers/cayley_yaw.h"
#include "solvers/elevation.h"
#include "solvers/poly/closed_form.h"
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
  const auto emit = [&](const cayley::Yaw& yaw, double mu, const Vec3& r1, const Vec3& r2) {
    const Mat3 M = cayley::RelativeRotation(g, yaw);
    if (!cayley::RaysAgree(M, r1, r2)) return;
    cayley::EmitModel(M, yaw, f1, f2, mu * lambda_from_mu, mu * lambda_from_mu, out);
  };

  if (cayley::IsIdentity(g.R1_align) && cayley::IsIdentity(g.R2_align)) {
    double mu[2];
    const int n = SolveIdentity(x1, x2, phi, mu);
    for (int i = 0; i < n; ++i) {
      const Vec3 r1(x1.x(), x1.y(), 1.0 + mu[i] * a), r2(x2.x(), x2.y(), phi * (1.0 + mu[i] * b));
      emit(cayley::YawBetween(r1, r2), mu[i], r1, r2);
    }
    return out->size;
  }
  // Equal elevations in z1 (1 without distortion), with z2 = phi (1 - b / a) + phi (b / a) z1:
  // in mu, four times as many quartics have roots spread over 2^8, which poly::SolveQuartic must
  // split. The yaw follows from the horizontal parts of the gravity-frame rays.
  const double inverse_a = 1.0 / a;
  const double beta = phi * b * inverse_a;
  const elevation::Depth free_depth1{0.0, 1.0}, depth2_from_z1{phi - beta, beta};
  const poly::Poly<4> quartic = elevation::Quartic(g, x1, x2, free_depth1, depth2_from_z1);
  double z1[4];
  const int count = poly::SolveQuartic(quartic.c.data(), z1);
  for (int i = 0; i < count; ++i) {
    // Most roots put a ray behind a camera: the depths reject them before the rotation is built.
    const double z2 = depth2_from_z1.At(z1[i]);
    if (!(z1[i] > 0) || !(z2 > 0)) continue;
    const Vec3 r1(x1.x(), x1.y(), z1[i]), r2(x2.x(), x2.y(), z2);
    cayley::Yaw yaw;
    if (elevation::YawAtRoot(g, r1, r2, &yaw)) emit(yaw, (z1[i] - 1.0) * inverse_a, r1, r2);
  }
  return out->size;
}

}  // namespace plumb
