#include "solvers/h5l.h"

#include <Eigen/QR>
#include <cmath>

#include "solvers/cayley_yaw.h"
#include "solvers/poly/polynomial.h"
#include "solvers/poly/sturm.h"

namespace plumb {
namespace {

using poly::Poly;
using Mat58 = Eigen::Matrix<double, 5, 8>;
using Mat85 = Eigen::Matrix<double, 8, 5>;
using Mat83 = Eigen::Matrix<double, 8, 3>;

// The fifth R of the QR of M^T below this fraction of the first: M has rank below 5.
constexpr double kMinRank = 1e-10;
// sin(0.05 rad)^2: the redundant point must map within this angle of its ray.
constexpr double kMaxSin2 = 0.04997916927 * 0.04997916927;

// A vector whose entries are polynomials in mu.
template <int N>
struct PolyVec {
  Poly<N> x, y, z;
};

template <int N>
Poly<N> Dot(const Eigen::RowVector3d& r, const PolyVec<N>& v) {
  return r(0) * v.x + r(1) * v.y + r(2) * v.z;
}

// (u0 + mu u1) x (w0 + mu w1).
PolyVec<2> CrossLinear(const Vec3& u0, const Vec3& u1, const Vec3& w0, const Vec3& w1) {
  const Vec3 c0 = u0.cross(w0), c1 = u0.cross(w1) + u1.cross(w0), c2 = u1.cross(w1);
  PolyVec<2> out;
  out.x.c = {c0.x(), c1.x(), c2.x()};
  out.y.c = {c0.y(), c1.y(), c2.y()};
  out.z.c = {c0.z(), c1.z(), c2.z()};
  return out;
}

}  // namespace

bool AddDistortedHomographyModel(const Mat3& H_normalised, double k1, double k2, double lambda1,
                                 double lambda2, const Vec3* p1, const Vec3* p2, int n,
                                 bool require_all_forward, StitchModels* out) {
  double sum = 0;
  int forward = 0;
  for (int i = 0; i < n; ++i) {
    const double dot = (H_normalised * p1[i]).dot(p2[i]);
    sum += dot;
    forward += dot > 0;
  }
  if (require_all_forward && forward != 0 && forward != n) return false;
  Mat3 H = H_normalised;  // diag(k2, k2, 1) H diag(1 / k1, 1 / k1, 1).
  H.topRows<2>() *= k2;
  H.leftCols<2>() /= k1;
  const double norm = H.norm();
  if (!std::isfinite(norm) || !(norm > 0) || !std::isfinite(lambda1) || !std::isfinite(lambda2))
    return false;
  StitchModel* model = out->Add();
  if (model == nullptr) return false;
  model->H_2_from_1 = (sum < 0 ? -1.0 : 1.0) / norm * H;
  model->R_2_from_1.setIdentity();
  model->yaw_cos = 1.0;
  model->yaw_sin = 0.0;
  model->f1 = model->f2 = 0.0;
  model->lambda1 = lambda1;
  model->lambda2 = lambda2;
  return true;
}

int h5l(double distortion_scale_px, const Vec2 x1_px[5], const Vec2 x2_px[5], StitchModels* out) {
  out->Clear();
  if (!(distortion_scale_px > 0) || !std::isfinite(distortion_scale_px)) return 0;
  for (int i = 0; i < 5; ++i) {
    if (!x1_px[i].allFinite() || !x2_px[i].allFinite()) return 0;
  }
  const double k = cayley::SampleScale(x1_px, x2_px, 5);
  if (!(k > 0)) return 0;
  Vec2 a[5], b[5];
  double rho1[5], rho2[5];
  Mat58 M;
  for (int i = 0; i < 5; ++i) {
    a[i] = x1_px[i] / k;
    b[i] = x2_px[i] / k;
    rho1[i] = a[i].squaredNorm();
    rho2[i] = b[i].squaredNorm();
    const double x = a[i].x(), y = a[i].y(), u = b[i].x(), v = b[i].y();
    M.row(i) << -v * x, -v * y, -v, u * x, u * y, u, -v * rho1[i], u * rho1[i];
  }
  // Null space of M: the last three columns of Q in M^T = Q R.
  const Eigen::HouseholderQR<Mat85> qr(M.transpose());
  const Mat85& packed = qr.matrixQR();
  if (!(std::abs(packed(4, 4)) > kMinRank * std::abs(packed(0, 0)))) return 0;
  const Eigen::Matrix<double, 8, 8> Q = qr.householderQ();
  const Mat83 N = Q.rightCols<3>();

  // v7 = mu v3 and v8 = mu v6 (1-based), i.e. (N6 - mu N2) alpha = (N7 - mu N5) alpha = 0.
  const PolyVec<2> alpha = CrossLinear(N.row(6).transpose(), -N.row(2).transpose(),
                                       N.row(7).transpose(), -N.row(5).transpose());
  const PolyVec<2> h1{Dot(N.row(0), alpha), Dot(N.row(1), alpha), Dot(N.row(2), alpha)};
  const PolyVec<2> h2{Dot(N.row(3), alpha), Dot(N.row(4), alpha), Dot(N.row(5), alpha)};

  // Row i: t [x, y, 1 + mu rho1] . h3 + last(mu) = 0, with row one (t = y2) where |y2| >= |x2|,
  // else row two (t = -x2): the better conditioned of the two, which the third row makes
  // equivalent.
  double t[5];
  Poly<4> last[5];
  for (int i = 0; i < 5; ++i) {
    const Poly<1> w1{{1.0, rho1[i]}}, w2{{1.0, rho2[i]}};
    const Poly<3> g1 = a[i].x() * h1.x + a[i].y() * h1.y + w1 * h1.z;
    const Poly<3> g2 = a[i].x() * h2.x + a[i].y() * h2.y + w1 * h2.z;
    const bool row_one = std::abs(b[i].y()) >= std::abs(b[i].x());
    t[i] = row_one ? b[i].y() : -b[i].x();
    last[i] = row_one ? -1.0 * (w2 * g2) : w2 * g1;
  }
  // det of the 4x4 [t x, t y, t (1 + mu rho1), last] of points 0-3, along its last column.
  Poly<5> quintic;
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d constant, linear;
    for (int r = 0, row = 0; r < 4; ++r) {
      if (r == i) continue;
      constant.row(row) << t[r] * a[r].x(), t[r] * a[r].y(), t[r];
      linear.row(row) << t[r] * a[r].x(), t[r] * a[r].y(), t[r] * rho1[r];
      ++row;
    }
    const double sign = (i % 2 == 0) ? -1.0 : 1.0;  // (-1)^(i + 3).
    const Poly<1> minor{{constant.determinant(), linear.determinant()}};
    quintic = quintic + sign * (minor * last[i]);
  }
  double roots[poly::kMaxSturmDegree];
  const int count = poly::SolveSturm(quintic.c.data(), 5, roots);

  const double S = distortion_scale_px;
  for (int s = 0; s < count; ++s) {
    const double mu = roots[s];
    Vec3 p1[5], p2[5];
    bool in_front = true;
    for (int i = 0; i < 5; ++i) {
      p1[i] = Vec3(a[i].x(), a[i].y(), 1 + mu * rho1[i]);
      p2[i] = Vec3(b[i].x(), b[i].y(), 1 + mu * rho2[i]);
      in_front = in_front && p1[i].z() > 0 && p2[i].z() > 0;
    }
    if (!in_front) continue;
    Mat3 H;
    H.row(0) << h1.x(mu), h1.y(mu), h1.z(mu);
    H.row(1) << h2.x(mu), h2.y(mu), h2.z(mu);
    // h3 from the four rows of the determinant (consistent at a root).
    Eigen::Matrix<double, 4, 3> A;
    Eigen::Vector4d rhs;
    for (int i = 0; i < 4; ++i) {
      A.row(i) = t[i] * p1[i].transpose();
      rhs(i) = -last[i](mu);
    }
    H.row(2) = A.colPivHouseholderQr().solve(rhs).transpose();
    if (!H.allFinite()) continue;
    const Vec3 m = H * p1[4];
    if (!(m.cross(p2[4]).squaredNorm() <= kMaxSin2 * m.squaredNorm() * p2[4].squaredNorm()))
      continue;
    const double lambda = mu * (S / k) * (S / k);
    AddDistortedHomographyModel(H, k, k, lambda, lambda, p1, p2, 5, true, out);
  }
  return out->size;
}

}  // namespace plumb
