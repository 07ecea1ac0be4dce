#include "solvers/h2f12_gravity.h"

#include "solvers/cayley_yaw.h"
#include "solvers/poly/hot_path.h"

namespace plumb {
namespace {

// Sec. 3.5: with k_j = y1_j / y2_j, x1_j^2 + f1^2 = k_j^2 (x2_j^2 + f2^2) is linear in f1^2, f2^2.
bool SolveIdentity(const Vec2* x1, const Vec2* x2, double* f1, double* f2) {
  double k2[2], c[2];
  for (int j = 0; j < 2; ++j) {
    if (!(std::abs(x2[j].y()) > 1e-12)) return false;
    k2[j] = (x1[j].y() / x2[j].y()) * (x1[j].y() / x2[j].y());
    c[j] = k2[j] * x2[j].x() * x2[j].x() - x1[j].x() * x1[j].x();
  }
  // f1^2 - k2_j f2^2 = c_j.
  const double det = k2[0] - k2[1];
  if (!(std::abs(det) > 1e-12 * (k2[0] + k2[1]))) return false;
  const double f2_squared = (c[1] - c[0]) / det;
  const double f1_squared = c[0] + k2[0] * f2_squared;
  if (!(f1_squared > 0) || !(f2_squared > 0)) return false;
  *f1 = std::sqrt(f1_squared);
  *f2 = std::sqrt(f2_squared);
  return true;
}

// Gauss-Newton in (t, f1, f2) over rows one and two of both points.
void Refine(const cayley::YawFamily& family, const Vec2* x1, const Vec2* x2, cayley::Yaw* yaw,
            Mat3* M, double* f1, double* f2) {
  for (int step_index = 0; step_index < cayley::kRefinementSteps; ++step_index) {
    const Mat3 dM = family.CayleyDerivativeAt(*yaw);
    cayley::GaussNewton<3> gn;
    for (int j = 0; j < 2; ++j) {
      const Vec3 r1(x1[j].x(), x1[j].y(), *f1);
      Mat3 dm;
      dm << dM * r1, M->col(2), Vec3::Zero();
      gn.Add(*M * r1, dm, x2[j], *f2, Eigen::RowVector3d(0, 0, 1));
    }
    Vec3 step;
    if (!gn.Step(&step)) return;
    *yaw = cayley::Compose(*yaw, cayley::YawFromCayley(step[0]));
    *M = family.At(*yaw);
    *f1 += step[1];
    *f2 += step[2];
  }
}

}  // namespace

PLUMB_HOT_PATH int h2f12_gravity(const GravityPair& g, const Vec2 x1_px[2], const Vec2 x2_px[2],
                                 StitchModels* out) {
  out->Clear();
  if (!cayley::ValidInput(g, x1_px, x2_px, 2)) return 0;
  const double scale = cayley::SampleScale(x1_px, x2_px, 2);
  if (!(scale > 0)) return 0;
  const Vec2 x1[2] = {x1_px[0] / scale, x1_px[1] / scale};
  const Vec2 x2[2] = {x2_px[0] / scale, x2_px[1] / scale};
  if (!((x1[1] - x1[0]).squaredNorm() > 1e-18)) return 0;

  const cayley::YawFamily family = cayley::MakeYawFamily(g.R1_align, g.R2_align);
  // The sample rays m_j = M r1_j, which camera 2's fit and the feasibility test both read.
  const auto rays = [&](const Mat3& M, double f1, Vec3 m[2]) {
    for (int j = 0; j < 2; ++j) m[j] = M * Vec3(x1[j].x(), x1[j].y(), f1);
  };
  // Positive focals and every m_j agreeing with r2_j; *exact says whether all agree to rounding.
  const auto agree = [&](const Vec3 m[2], double f1, double f2, bool* exact) {
    if (!(f1 > 0) || !(f2 > 0)) return false;
    *exact = true;
    for (int j = 0; j < 2; ++j) {
      if (!cayley::MappedRayAgrees(m[j], Vec3(x2[j].x(), x2[j].y(), f2), exact)) return false;
    }
    return true;
  };
  const auto feasible = [&](const Mat3& M, double f1, double f2, bool* exact) {
    Vec3 m[2];
    rays(M, f1, m);
    return agree(m, f1, f2, exact);
  };
  // A feasible root is refined unless it is exact already; the refined solution must stay
  // feasible.
  const auto emit = [&](cayley::Yaw yaw, Mat3 M, double f1, double f2, bool exact) {
    if (!exact) {
      Refine(family, x1, x2, &yaw, &M, &f1, &f2);
      if (!feasible(M, f1, f2, &exact)) return;
    }
    cayley::EmitModel(M, yaw, f1 * scale, f2 * scale, 0, 0, out);
  };

  if (cayley::IsIdentity(g.R1_align) && cayley::IsIdentity(g.R2_align)) {
    double f1, f2;
    if (SolveIdentity(x1, x2, &f1, &f2)) {
      const Vec3 r1(x1[0].x(), x1[0].y(), f1), r2(x2[0].x(), x2[0].y(), f2);
      const cayley::Yaw yaw = cayley::YawBetween(r1, r2);
      const Mat3 M = family.At(yaw);
      bool exact;
      if (feasible(M, f1, f2, &exact)) emit(yaw, M, f1, f2, exact);
    }
    return out->size;
  }

  const auto build = [&](const cayley::YawFamily& f) {
    const cayley::QuadVec Q = f.CayleyTimesAxis();
    const cayley::ThirdRow p1 = cayley::MakeThirdRow(f, Q, x1[0], x2[0]);
    const cayley::ThirdRow p2 = cayley::MakeThirdRow(f, Q, x1[1], x2[1]);
    return p1.N * p2.D - p2.N * p1.D;
  };
  cayley::Yaw yaws[cayley::kMaxYaws];
  const int count = cayley::CayleyYaws<4>(family, build, yaws);
  for (int i = 0; i < count; ++i) {
    // f1 by least squares over both third rows, which read only rows one and two of the rotation:
    // a root with f1 <= 0 is rejected before the third is built.
    const Eigen::Matrix<double, 2, 3> top = family.TopRowsAt(yaws[i]);
    double num = 0, den = 0;
    for (int j = 0; j < 2; ++j) {
      double N, D;
      cayley::ThirdRowAt(top, x1[j], x2[j], &N, &D);
      num -= N * D;
      den += D * D;
    }
    if (!(den > 1e-20)) continue;
    const double f1 = num / den;
    if (!(f1 > 0)) continue;
    // f2 over both points' rows one and two.
    const Mat3 M = family.At(yaws[i], top);
    Vec3 m[2];
    rays(M, f1, m);
    cayley::SecondCameraFit fit;
    for (int j = 0; j < 2; ++j) fit.Add(m[j], x2[j]);
    double f2;
    bool exact;
    if (fit.SolveF(&f2) && agree(m, f1, f2, &exact)) emit(yaws[i], M, f1, f2, exact);
  }
  return out->size;
}

}  // namespace plumb
