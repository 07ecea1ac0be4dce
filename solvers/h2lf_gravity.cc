#include "solvers/h2lf_gravity.h"

#include "solvers/cayley_yaw.h"

namespace plumb {
namespace {

struct FocalTau {
  double f, tau;
};

// Sec. 3.5: with k_j = y1_j / y2_j each point gives (f + tau a_j)^2 - k_j^2 (f + tau b_j)^2 = c_j,
// two conics in (f, tau); eliminating the right-hand sides leaves one quadratic in t = tau / f.
int SolveIdentity(const Vec2* x1, const Vec2* x2, FocalTau out[2]) {
  double A[2], B[2], C[2], c[2];
  for (int j = 0; j < 2; ++j) {
    if (!(std::abs(x2[j].y()) > 1e-12)) return 0;
    const double k2 = (x1[j].y() / x2[j].y()) * (x1[j].y() / x2[j].y());
    const double a = x1[j].squaredNorm(), b = x2[j].squaredNorm();
    A[j] = 1.0 - k2;
    B[j] = a - k2 * b;
    C[j] = a * a - k2 * b * b;
    c[j] = k2 * x2[j].x() * x2[j].x() - x1[j].x() * x1[j].x();
  }
  const double coeffs[3] = {c[1] * A[0] - c[0] * A[1], 2.0 * (c[1] * B[0] - c[0] * B[1]),
                            c[1] * C[0] - c[0] * C[1]};
  double t[2];
  const int n = poly::SolveQuadratic(coeffs, t);
  int count = 0;
  for (int i = 0; i < n; ++i) {
    const double q0 = A[0] + 2.0 * B[0] * t[i] + C[0] * t[i] * t[i];
    const double q1 = A[1] + 2.0 * B[1] * t[i] + C[1] * t[i] * t[i];
    const double f_squared = std::abs(q0) >= std::abs(q1) ? c[0] / q0 : c[1] / q1;
    if (!(f_squared > 0) || !std::isfinite(f_squared)) continue;
    const double f = std::sqrt(f_squared);
    out[count++] = {f, t[i] * f};
  }
  return count;
}

// Gauss-Newton in (t, f, tau) over rows one and two of both points (a, b: squared radii).
void Refine(const cayley::YawFamily& family, const Vec2* x1, const Vec2* x2, const double* a,
            const double* b, cayley::Yaw* yaw, Mat3* M, double* f, double* tau) {
  for (int step_index = 0; step_index < cayley::kRefinementSteps; ++step_index) {
    const Mat3 dM = family.CayleyDerivativeAt(*yaw);
    cayley::GaussNewton<3> gn;
    for (int j = 0; j < 2; ++j) {
      const Vec3 r1(x1[j].x(), x1[j].y(), *f + *tau * a[j]);
      Mat3 dm;
      dm << dM * r1, M->col(2), a[j] * M->col(2);
      gn.Add(*M * r1, dm, x2[j], *f + *tau * b[j], Eigen::RowVector3d(0, 1, b[j]));
    }
    Vec3 step;
    if (!gn.Step(&step)) return;
    *yaw = cayley::Compose(*yaw, cayley::YawFromCayley(step[0]));
    *M = family.At(*yaw);
    *f += step[1];
    *tau += step[2];
  }
}

}  // namespace

int h2lf_gravity(const GravityPair& g, const Vec2 x1_px[2], const Vec2 x2_px[2],
                 StitchModels* out) {
  out->Clear();
  if (!(g.distortion_scale_px > 0) || !cayley::ValidInput(g, x1_px, x2_px, 2)) return 0;
  const double scale = cayley::SampleScale(x1_px, x2_px, 2);
  if (!(scale > 0)) return 0;
  const Vec2 x1[2] = {x1_px[0] / scale, x1_px[1] / scale};
  const Vec2 x2[2] = {x2_px[0] / scale, x2_px[1] / scale};
  const double a[2] = {x1[0].squaredNorm(), x1[1].squaredNorm()};
  const double b[2] = {x2[0].squaredNorm(), x2[1].squaredNorm()};
  // Equal radii in image 1 cannot separate f from tau (this includes identical points).
  if (!(std::abs(a[1] - a[0]) > 1e-9 * (a[0] + a[1]))) return 0;
  const double lambda_from_mu = g.distortion_scale_px * g.distortion_scale_px / (scale * scale);

  const cayley::YawFamily family = cayley::MakeYawFamily(g.R1_align, g.R2_align);
  const auto feasible = [&](const Mat3& M, double f, double tau) {
    if (!(f > 0)) return false;
    for (int j = 0; j < 2; ++j) {
      const Vec3 r1(x1[j].x(), x1[j].y(), f + tau * a[j]);
      const Vec3 r2(x2[j].x(), x2[j].y(), f + tau * b[j]);
      if (!cayley::RaysAgree(M, r1, r2)) return false;
    }
    return true;
  };
  // Only feasible roots are refined; the refined solution must stay feasible.
  const auto emit = [&](cayley::Yaw yaw, Mat3 M, double f, double tau) {
    if (!feasible(M, f, tau)) return;
    Refine(family, x1, x2, a, b, &yaw, &M, &f, &tau);
    if (!feasible(M, f, tau)) return;
    const double lambda = tau / f * lambda_from_mu;
    cayley::EmitModel(M, yaw, f * scale, f * scale, lambda, lambda, out);
  };

  if (cayley::IsIdentity(g.R1_align) && cayley::IsIdentity(g.R2_align)) {
    FocalTau solutions[2];
    const int n = SolveIdentity(x1, x2, solutions);
    for (int i = 0; i < n; ++i) {
      const double f = solutions[i].f, tau = solutions[i].tau;
      const Vec3 r1(x1[0].x(), x1[0].y(), f + tau * a[0]);
      const Vec3 r2(x2[0].x(), x2[0].y(), f + tau * b[0]);
      const cayley::Yaw yaw = cayley::IdentityYaw(r1, r2);
      emit(yaw, family.At(yaw), f, tau);
    }
    return out->size;
  }

  const auto build = [&](const cayley::YawFamily& f) {
    const cayley::QuadVec Q = f.CayleyTimesAxis();
    const cayley::ThirdRow p1 = cayley::MakeThirdRow(f, Q, x1[0], x2[0]);
    const cayley::ThirdRow p2 = cayley::MakeThirdRow(f, Q, x1[1], x2[1]);
    // f = F / Delta and tau = T / Delta with Delta = (a2 - a1) D1 D2; z2 of point 1 is
    // Z2 / Delta with Z2 = F + b1 T; z1 of point 1 is -N1 / D1.
    const auto D1D2 = p1.D * p2.D;
    const auto delta = (a[1] - a[0]) * D1D2;
    const auto Z2 = (a[0] - b[0]) * (p1.D * p2.N) + (b[0] - a[1]) * (p1.N * p2.D);
    // (P + z1 Q) D1 = P D1 - N1 Q vanishes at s = +-i (see OnePointQuartic): its quotient by
    // 1 + s^2 makes the sextic without the octic.
    const auto wz = poly::DivideByOnePlusSquare(p1.P.z * p1.D - p1.N * Q.z);
    if (std::abs(x2[0].y()) >= std::abs(x2[0].x())) {
      const auto wy = poly::DivideByOnePlusSquare(p1.P.y * p1.D - p1.N * Q.y);
      return x2[0].y() * (delta * wz) - Z2 * wy;
    }
    const auto wx = poly::DivideByOnePlusSquare(p1.P.x * p1.D - p1.N * Q.x);
    return Z2 * wx - x2[0].x() * (delta * wz);
  };
  cayley::Yaw yaws[cayley::kMaxYaws];
  const int count = cayley::CayleyYaws<6>(family, build, yaws);
  for (int i = 0; i < count; ++i) {
    // Roots with a ray behind camera 1 are rejected before the rotation is built.
    const Eigen::Matrix<double, 2, 3> top = family.TopRowsAt(yaws[i]);
    double z1[2];
    if (!cayley::DepthFromThirdRow(top, x1[0], x2[0], &z1[0]) ||
        !cayley::DepthFromThirdRow(top, x1[1], x2[1], &z1[1]) || !(z1[0] > 0) || !(z1[1] > 0)) {
      continue;
    }
    const double tau = (z1[1] - z1[0]) / (a[1] - a[0]);
    emit(yaws[i], family.At(yaws[i]), z1[0] - tau * a[0], tau);
  }
  return out->size;
}

}  // namespace plumb
