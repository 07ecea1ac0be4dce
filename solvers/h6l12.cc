#include "solvers/h6l12.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>

#include "solvers/h5l.h"
#include "solvers/poly/closed_form.h"

namespace plumb {
namespace {

using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat8 = Eigen::Matrix<double, 8, 8>;
using Mat82 = Eigen::Matrix<double, 8, 2>;
using Mat86 = Eigen::Matrix<double, 8, 6>;
using Mat4 = Eigen::Matrix4d;
using Vec4 = Eigen::Vector4d;

// The last R of the QR of the minimal system below this fraction of the first: rank below 6.
constexpr double kMinRank = 1e-10;
// The third smallest eigenvalue of the normal matrix must exceed this fraction of the largest.
constexpr double kMinEigenvalueRatio = 1e-14;

// The points of both images in their normalised scales, read in place (no copy of n points).
struct Sample {
  const Vec2* x1;
  const Vec2* x2;
  int n;
  double k1, k2;
  Vec2 a(int i) const { return x1[i] / k1; }
  Vec2 b(int i) const { return x2[i] / k2; }
};

// Row of the third equation in v = [h1, h2, mu1 h13, mu1 h23].
Vec8 ThirdRow(const Vec2& a, const Vec2& b) {
  const double x = a.x(), y = a.y(), u = b.x(), v = b.y(), rho = a.squaredNorm();
  Vec8 row;
  row << -v * x, -v * y, -v, u * x, u * y, u, -v * rho, u * rho;
  return row;
}

bool NullSpace(const Sample& s, Mat82* N) {
  if (s.n == 6) {  // Exact: the last two columns of Q in M^T = Q R.
    Mat86 Mt;
    for (int i = 0; i < 6; ++i) Mt.col(i) = ThirdRow(s.a(i), s.b(i));
    const Eigen::HouseholderQR<Mat86> qr(Mt);
    if (!(std::abs(qr.matrixQR()(5, 5)) > kMinRank * std::abs(qr.matrixQR()(0, 0)))) return false;
    const Mat8 Q = qr.householderQ();
    *N = Q.rightCols<2>();
    return true;
  }
  Mat8 normal = Mat8::Zero();
  for (int i = 0; i < s.n; ++i) {
    const Vec8 row = ThirdRow(s.a(i), s.b(i));
    normal.selfadjointView<Eigen::Lower>().rankUpdate(row);
  }
  const Eigen::SelfAdjointEigenSolver<Mat8> eigen(normal);  // Reads the lower triangle.
  if (eigen.info() != Eigen::Success) return false;
  if (!(eigen.eigenvalues()(2) > kMinEigenvalueRatio * eigen.eigenvalues()(7))) return false;
  *N = eigen.eigenvectors().leftCols<2>();
  return true;
}

// Rows one and two of every point, linear in [h31, h32, h33, mu2] once h1, h2, mu1 are known:
// y2 (h3 . p1) - (1 + mu2 rho2) (h2 . p1) = 0 and (1 + mu2 rho2) (h1 . p1) - x2 (h3 . p1) = 0.
bool SolveThirdRowAndMu2(const Sample& s, const Vec3& h1, const Vec3& h2, double mu1, Vec3* h3,
                         double* mu2) {
  Mat4 normal = Mat4::Zero();
  Vec4 rhs = Vec4::Zero();
  for (int i = 0; i < s.n; ++i) {
    const Vec2 a = s.a(i), b = s.b(i);
    const Vec3 p1(a.x(), a.y(), 1 + mu1 * a.squaredNorm());
    const double rho2 = b.squaredNorm(), g1 = h1.dot(p1), g2 = h2.dot(p1);
    // Rows spelled out: a 3-vector in a 4-vector's comma initializer, vectorised for AVX, reads as
    // a four-wide load to GCC's bounds warning (-march=native).
    Vec4 row(b.y() * p1.x(), b.y() * p1.y(), b.y() * p1.z(), -rho2 * g2);
    normal += row * row.transpose();
    rhs += g2 * row;
    row = Vec4(-b.x() * p1.x(), -b.x() * p1.y(), -b.x() * p1.z(), rho2 * g1);
    normal += row * row.transpose();
    rhs -= g1 * row;
  }
  const Eigen::ColPivHouseholderQR<Mat4> qr(normal);
  if (qr.rank() < 4) return false;
  const Vec4 x = qr.solve(rhs);
  if (!x.allFinite()) return false;
  *h3 = x.head<3>();
  *mu2 = x(3);
  return true;
}

}  // namespace

int h6l12(double scale1_px, double scale2_px, const Vec2* x1_px, const Vec2* x2_px, int n,
          StitchModels* out) {
  out->Clear();
  if (n < 6 || !(scale1_px > 0) || !(scale2_px > 0) || !std::isfinite(scale1_px) ||
      !std::isfinite(scale2_px))
    return 0;
  double k1 = 0, k2 = 0;
  for (int i = 0; i < n; ++i) {
    if (!x1_px[i].allFinite() || !x2_px[i].allFinite()) return 0;
    k1 = std::max(k1, x1_px[i].cwiseAbs().maxCoeff());
    k2 = std::max(k2, x2_px[i].cwiseAbs().maxCoeff());
  }
  if (!(k1 > 0) || !(k2 > 0)) return 0;
  const Sample sample{x1_px, x2_px, n, k1, k2};
  Mat82 N;
  if (!NullSpace(sample, &N)) return 0;

  // det [N6 - mu N2; N7 - mu N5] (0-based rows of N) = 0.
  const Eigen::RowVector2d u0 = N.row(6), u1 = -N.row(2), w0 = N.row(7), w1 = -N.row(5);
  const auto cross2 = [](const Eigen::RowVector2d& p, const Eigen::RowVector2d& q) {
    return p(0) * q(1) - p(1) * q(0);
  };
  const double quadratic[3] = {cross2(u0, w0), cross2(u0, w1) + cross2(u1, w0), cross2(u1, w1)};
  double roots[2];
  const int count = poly::SolveQuadratic(quadratic, roots);
  for (int r = 0; r < count; ++r) {
    const double mu1 = roots[r];
    const Eigen::RowVector2d first = u0 + mu1 * u1, second = w0 + mu1 * w1;
    const Eigen::RowVector2d& row = first.squaredNorm() >= second.squaredNorm() ? first : second;
    const Eigen::Vector2d alpha(-row(1), row(0));
    const Vec8 v = N * alpha;
    const Vec3 h1 = v.segment<3>(0), h2 = v.segment<3>(3);
    Vec3 h3;
    double mu2;
    if (!SolveThirdRowAndMu2(sample, h1, h2, mu1, &h3, &mu2)) continue;
    Mat3 H;
    H << h1.transpose(), h2.transpose(), h3.transpose();
    // The sign is fixed by the first (up to) six points; all of them for a minimal sample.
    Vec3 p1[6], p2[6];
    const int m = std::min(n, 6);
    bool in_front = true;
    for (int i = 0; i < m; ++i) {
      const Vec2 a = sample.a(i), b = sample.b(i);
      p1[i] = Vec3(a.x(), a.y(), 1 + mu1 * a.squaredNorm());
      p2[i] = Vec3(b.x(), b.y(), 1 + mu2 * b.squaredNorm());
      in_front = in_front && p1[i].z() > 0 && p2[i].z() > 0;
    }
    if (n == 6 && !in_front) continue;
    const double lambda1 = mu1 * (scale1_px / k1) * (scale1_px / k1);
    const double lambda2 = mu2 * (scale2_px / k2) * (scale2_px / k2);
    AddDistortedHomographyModel(H, k1, k2, lambda1, lambda2, p1, p2, m, n == 6, out);
  }
  return out->size;
}

}  // namespace plumb
