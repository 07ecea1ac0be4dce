#include "solvers/cayley_yaw.h"

namespace plumb::cayley {

YawFamily MakeYawFamily(const Mat3& R1, const Mat3& R2) {
  // Ry = E + cos (I - E) + sin J with E = e_y e_y^T and J = e_x e_z^T - e_z e_x^T, so with a_i the
  // rows of R2 and b_i those of R1 (as columns): K0 = a1 b1^T, K1 = a0 b0^T + a2 b2^T and
  // K2 = a0 b2^T - a2 b0^T; outer products, a third fewer products than R2^T (.) R1.
  YawFamily family;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      family.K0(i, j) = R2(1, i) * R1(1, j);
      family.K1(i, j) = R2(0, i) * R1(0, j) + R2(2, i) * R1(2, j);
      family.K2(i, j) = R2(0, i) * R1(2, j) - R2(2, i) * R1(0, j);
    }
  }
  return family;
}

QuadVec YawFamily::CayleyTimes(const Vec3& v) const {
  const Vec3 k0 = K0 * v, k1 = K1 * v, k2 = K2 * v;
  return Cayley(k0, k1, k2);
}

QuadVec YawFamily::CayleyTimesPoint(const Vec2& x) const {
  const Vec3 k0 = K0.col(0) * x.x() + K0.col(1) * x.y();
  const Vec3 k1 = K1.col(0) * x.x() + K1.col(1) * x.y();
  const Vec3 k2 = K2.col(0) * x.x() + K2.col(1) * x.y();
  return Cayley(k0, k1, k2);
}

QuadVec YawFamily::CayleyTimesAxis() const { return Cayley(K0.col(2), K1.col(2), K2.col(2)); }

ThirdRow MakeThirdRow(const YawFamily& family, const QuadVec& Q, const Vec2& x1, const Vec2& x2) {
  ThirdRow row;
  row.P = family.CayleyTimesPoint(x1);
  row.N = x2.x() * row.P.y - x2.y() * row.P.x;
  row.D = x2.x() * Q.y - x2.y() * Q.x;
  return row;
}

void SecondCameraFit::Add(const Mat3& M, const Vec3& r1, const Vec2& x2) {
  const Vec3 m = M * r1;
  const double b = x2.squaredNorm();
  const double w = m.x() * m.x() + m.y() * m.y();
  const double rhs = m.z() * (x2.x() * m.x() + x2.y() * m.y());
  ata[0] += w;
  ata[1] += w * b;
  ata[2] += w * b * b;
  atb[0] += rhs;
  atb[1] += rhs * b;
}

bool SecondCameraFit::SolveF(double* f2) const {
  if (!(ata[0] > 0)) return false;
  *f2 = atb[0] / ata[0];
  return std::isfinite(*f2);
}

bool SecondCameraFit::SolveFTau(double* f2, double* tau2) const {
  const double det = ata[0] * ata[2] - ata[1] * ata[1];
  if (!(std::abs(det) > 1e-12 * ata[0] * ata[2])) return false;
  *f2 = (ata[2] * atb[0] - ata[1] * atb[1]) / det;
  *tau2 = (ata[0] * atb[1] - ata[1] * atb[0]) / det;
  return std::isfinite(*f2) && std::isfinite(*tau2);
}

}  // namespace plumb::cayley
