#include "solvers/h3l12f12_gravity.h"

#include "solvers/cayley_yaw.h"
#include "solvers/poly/hot_path.h"

namespace plumb {
namespace {

// The unknowns after the yaw: z1 = f1 + tau1 a, z2 = f2 + tau2 b.
struct Intrinsics {
  double f1, tau1, f2, tau2;
};

// Gauss-Newton in (t, f1, tau1, f2, tau2) over rows one and two of the three points.
void Refine(const cayley::YawFamily& family, const Vec2* x1, const Vec2* x2, const double* a,
            const double* b, cayley::Yaw* yaw, Mat3* M, Intrinsics* p) {
  using Row = cayley::GaussNewton<5>::Row;
  for (int step_index = 0; step_index < cayley::kRefinementSteps; ++step_index) {
    const Mat3 dM = family.CayleyDerivativeAt(*yaw);
    cayley::GaussNewton<5> gn;
    for (int k = 0; k < 3; ++k) {
      const Vec3 r1(x1[k].x(), x1[k].y(), p->f1 + p->tau1 * a[k]);
      Eigen::Matrix<double, 3, 5> dm;
      dm << dM * r1, M->col(2), a[k] * M->col(2), Vec3::Zero(), Vec3::Zero();
      Row dz2;
      dz2 << 0, 0, 0, 1, b[k];
      gn.Add(*M * r1, dm, x2[k], p->f2 + p->tau2 * b[k], dz2);
    }
    cayley::GaussNewton<5>::Vec step;
    if (!gn.Step(&step)) return;
    *yaw = cayley::Compose(*yaw, cayley::YawFromCayley(step[0]));
    *M = family.At(*yaw);
    p->f1 += step[1];
    p->tau1 += step[2];
    p->f2 += step[3];
    p->tau2 += step[4];
  }
}

}  // namespace

PLUMB_HOT_PATH int h3l12f12_gravity(const GravityPair& g, const Vec2 x1_px[3], const Vec2 x2_px[3],
                                    StitchModels* out) {
  out->Clear();
  if (!(g.distortion_scale_px > 0) || !(g.Scale2() > 0)) return 0;
  if (!cayley::ValidInput(g, x1_px, x2_px, 3)) return 0;
  const double scale = cayley::SampleScale(x1_px, x2_px, 3);
  if (!(scale > 0)) return 0;
  Vec2 x1[3], x2[3];
  double a[3], b[3];
  for (int k = 0; k < 3; ++k) {
    x1[k] = x1_px[k] / scale;
    x2[k] = x2_px[k] / scale;
    a[k] = x1[k].squaredNorm();
    b[k] = x2[k].squaredNorm();
  }
  const bool identity = cayley::IsIdentity(g.R1_align) && cayley::IsIdentity(g.R2_align);
  const cayley::YawFamily family = cayley::MakeYawFamily(g.R1_align, g.R2_align);

  // The collinearity determinant of (a_k, -N_k / D_k), times D1 D2 D3, sought only where the
  // three depths z1_k = -N_k / D_k are positive, as every solution's are.
  const auto sextic = [&](const cayley::YawFamily& f) {
    const cayley::QuadVec Q = f.CayleyTimesAxis();
    cayley::ThirdRow p[3];
    for (int k = 0; k < 3; ++k) p[k] = cayley::MakeThirdRow(f, Q, x1[k], x2[k]);
    cayley::Restricted<6> out;
    out.p = (a[2] - a[1]) * (p[0].N * (p[1].D * p[2].D)) +
            (a[0] - a[2]) * (p[1].N * (p[0].D * p[2].D)) +
            (a[1] - a[0]) * (p[2].N * (p[0].D * p[1].D));
    const cayley::Quad N[3] = {p[0].N, p[1].N, p[2].N}, D[3] = {p[0].D, p[1].D, p[2].D};
    out.count = cayley::PositiveDepths<3>(N, D, out.where);
    return out;
  };
  cayley::Yaw yaws[cayley::kMaxYaws];
  int count = -1;
  if (identity) {
    // Sec. 3.5: every D_k is -2 s y2_k, so s^2 divides the sextic and a quartic remains.
    const poly::Poly<6> full = sextic(family).p;
    poly::Poly<4> quartic;
    for (int k = 0; k <= 4; ++k) quartic.c[k] = full.c[k + 2];
    if (std::abs(quartic.c[4]) >= cayley::kIllConditionedLead * quartic.MaxAbs()) {
      double roots[4];
      count = poly::SolveQuartic(quartic.c.data(), roots);
      for (int i = 0; i < count; ++i) yaws[i] = cayley::YawFromCayley(roots[i]);
    }
  }
  if (count < 0) count = cayley::CayleyYaws<6>(family, sextic, yaws);

  const double lambda1_from_mu = g.distortion_scale_px * g.distortion_scale_px / (scale * scale);
  const double lambda2_from_mu = g.Scale2() * g.Scale2() / (scale * scale);
  // The sample rays m_k = M r1_k, which camera 2's fit and the feasibility test both read.
  const auto rays = [&](const Mat3& M, const Intrinsics& p, Vec3 m[3]) {
    for (int k = 0; k < 3; ++k) m[k] = M * Vec3(x1[k].x(), x1[k].y(), p.f1 + p.tau1 * a[k]);
  };
  // Positive focals and depths, every m_k agreeing with r2_k; *exact says whether all agree to
  // rounding.
  const auto agree = [&](const Vec3 m[3], const Intrinsics& p, bool* exact) {
    if (!(p.f1 > 0) || !(p.f2 > 0)) return false;
    *exact = true;
    for (int k = 0; k < 3; ++k) {
      const Vec3 r2(x2[k].x(), x2[k].y(), p.f2 + p.tau2 * b[k]);
      if (!(p.f1 + p.tau1 * a[k] > 0) || !cayley::MappedRayAgrees(m[k], r2, exact)) return false;
    }
    return true;
  };
  const auto feasible = [&](const Mat3& M, const Intrinsics& p, bool* exact) {
    Vec3 m[3];
    rays(M, p, m);
    return agree(m, p, exact);
  };
  for (int i = 0; i < count; ++i) {
    // f1, tau1: the line z1 = f1 + tau1 a through the three (a_k, z1_k), by least squares. Roots
    // with a ray behind camera 1 are rejected before the rotation is built.
    const Eigen::Matrix<double, 2, 3> top = family.TopRowsAt(yaws[i]);
    double z1[3];
    bool ok = true;
    for (int k = 0; k < 3 && ok; ++k) {
      ok = cayley::DepthFromThirdRow(top, x1[k], x2[k], &z1[k]) && z1[k] > 0;
    }
    if (!ok) continue;
    const Mat3 M = family.At(yaws[i], top);
    const double mean_a = (a[0] + a[1] + a[2]) / 3, mean_z = (z1[0] + z1[1] + z1[2]) / 3;
    double saa = 0, saz = 0;
    for (int k = 0; k < 3; ++k) {
      saa += (a[k] - mean_a) * (a[k] - mean_a);
      saz += (a[k] - mean_a) * (z1[k] - mean_z);
    }
    if (!(saa > 1e-18)) continue;
    const double tau1 = saz / saa, f1 = mean_z - tau1 * mean_a;
    if (!(f1 > 0)) continue;
    // f2, tau2 over the three points' rows one and two.
    Intrinsics p{f1, tau1, 0, 0};
    Vec3 m[3];
    rays(M, p, m);
    cayley::SecondCameraFit fit;
    for (int k = 0; k < 3; ++k) fit.Add(m[k], x2[k]);
    bool exact;
    if (!fit.SolveFTau(&p.f2, &p.tau2) || !agree(m, p, &exact)) continue;
    // Only feasible roots that are not exact already are refined; the refined solution must stay
    // feasible.
    cayley::Yaw yaw = yaws[i];
    Mat3 M_refined = M;
    if (!exact) {
      Refine(family, x1, x2, a, b, &yaw, &M_refined, &p);
      if (!feasible(M_refined, p, &exact)) continue;
    }
    cayley::EmitModel(M_refined, yaw, p.f1 * scale, p.f2 * scale, p.tau1 / p.f1 * lambda1_from_mu,
                      p.tau2 / p.f2 * lambda2_from_mu, out);
  }
  return out->size;
}

}  // namespace plumb
