#include "tests/support/synthetic.h"

#include <Eigen/Geometry>
#include <cmath>

#include "solvers/gravity.h"
#include "tests/support/random_vectors.h"

namespace plumb::testing {
namespace {

double Deg(double rad) { return rad * 180.0 / M_PI; }
double Rad(double deg) { return deg * M_PI / 180.0; }

Mat3 AlignmentOf(const Vec3& gravity, AlignmentKind kind, double random_yaw) {
  Mat3 R;
  double roll, pitch;
  switch (kind) {
    case AlignmentKind::kMinimal:
      AlignmentFromGravity(gravity, &R);
      return R;
    case AlignmentKind::kRollFirst: {
      // Rz(a) Rx(b) g = +y  <=>  g = [sin a, cos b cos a, -sin b cos a].
      const Vec3 g = gravity.normalized();
      const double a = std::asin(std::clamp(g.x(), -1.0, 1.0));
      const double b = std::atan2(-g.z(), g.y());
      return (Eigen::AngleAxisd(a, Vec3::UnitZ()) * Eigen::AngleAxisd(b, Vec3::UnitX()))
          .toRotationMatrix();
    }
    case AlignmentKind::kRollPitch:
    case AlignmentKind::kRandomYaw:
      RollPitchFromGravity(gravity, &roll, &pitch);
      R = AlignmentFromRollPitch(roll, pitch);
      return kind == AlignmentKind::kRandomYaw ? RotationY(random_yaw) * R : R;
  }
  return Mat3::Identity();
}

}  // namespace

Vec2 Distort(const Vec2& undistorted_px, double lambda, double scale_px) {
  const Vec2 qu = undistorted_px / scale_px;
  const double ru2 = qu.squaredNorm();
  const double disc = 1.0 - 4.0 * lambda * ru2;
  if (disc < 0) return Vec2::Constant(std::nan(""));
  return qu * (2.0 / (1.0 + std::sqrt(disc))) * scale_px;
}

double RotationErrorDeg(const Mat3& a, const Mat3& b) {
  return Deg(Eigen::AngleAxisd(a * b.transpose()).angle());
}

SyntheticPair MakeSyntheticPair(const SyntheticPairOptions& o, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::uniform_real_distribution<double> box_xy(-3.0, 3.0), box_z(4.0, 6.0);
  std::uniform_real_distribution<double> any_yaw(-M_PI, M_PI);
  // A standard normal scaled: the standard forbids a zero standard deviation (noise-free problems).
  std::normal_distribution<double> standard_normal(0.0, 1.0);
  const auto noise = [&](std::mt19937_64& g) { return o.pixel_noise_px * standard_normal(g); };

  const auto angle = [&](const std::optional<double>& fixed, double max_deg) {
    return Rad(fixed ? *fixed : max_deg * unit(rng));
  };
  const double roll1 = angle(o.roll1_deg, o.max_roll_deg),
               pitch1 = angle(o.pitch1_deg, o.max_pitch_deg);
  const double roll2 = angle(o.roll2_deg, o.max_roll_deg),
               pitch2 = angle(o.pitch2_deg, o.max_pitch_deg);
  std::uniform_real_distribution<double> yaw_magnitude(o.min_relative_yaw_deg,
                                                       o.max_relative_yaw_deg);
  const double psi = Rad(yaw_magnitude(rng)) * (unit(rng) < 0 ? -1.0 : 1.0);
  // World from camera: W1 = Rx Rz (yaw 0), W2 = Ry(psi) Rx Rz.
  const Mat3 W1 = AlignmentFromRollPitch(roll1, pitch1);
  const Mat3 W2 = RotationY(psi) * AlignmentFromRollPitch(roll2, pitch2);

  SyntheticPair pair;
  pair.R_2_from_1 = W2.transpose() * W1;
  pair.f1 = o.f1_px;
  pair.f2 = o.f2_px;
  pair.lambda1 = o.lambda1;
  pair.lambda2 = o.lambda2;
  pair.gravity1 = PerturbDirection(W1.row(1).transpose(), o.gravity_noise_deg, rng);
  pair.gravity2 = PerturbDirection(W2.row(1).transpose(), o.gravity_noise_deg, rng);

  const double yaw1 = any_yaw(rng), yaw2 = any_yaw(rng);
  GravityPair& g = pair.prior;
  g.R1_align = AlignmentOf(pair.gravity1, o.alignment, yaw1);
  g.R2_align = AlignmentOf(pair.gravity2, o.alignment, yaw2);
  if (o.solver_yaw_deg) {
    // Offset alignment 1 about +y so that R_2_from_1 = R2^T Ry(target) R1 (noise-free).
    const double now = YawBetweenAlignments(g.R1_align, g.R2_align, pair.R_2_from_1);
    g.R1_align = RotationY(now - Rad(*o.solver_yaw_deg)) * g.R1_align;
  }
  pair.solver_yaw_rad = YawBetweenAlignments(g.R1_align, g.R2_align, pair.R_2_from_1);
  g.focal1_px = o.f1_px;
  g.focal2_px = o.f2_px;
  g.distortion_scale_px = std::max(o.width, o.height) / 2.0;
  g.distortion_scale2_px = g.distortion_scale_px;

  const double S = g.distortion_scale_px;
  for (int attempt = 0;
       attempt < 100 * o.num_points && static_cast<int>(pair.x1.size()) < o.num_points; ++attempt) {
    const Vec3 X1 = DrawVec3(box_xy, box_xy, box_z, rng);
    const Vec3 X2 = pair.R_2_from_1 * X1;
    // In front of camera 2 and within 45 degrees of its axis in x and y, as box points are
    // within 37 degrees of camera 1's.
    if (!(X2.z() > 0) || std::abs(X2.x()) > X2.z() || std::abs(X2.y()) > X2.z()) continue;
    const Vec2 u1 = o.f1_px * X1.head<2>() / X1.z();
    const Vec2 u2 = o.f2_px * X2.head<2>() / X2.z();
    Vec2 d1 = Distort(u1, o.lambda1, S), d2 = Distort(u2, o.lambda2, S);
    if (!d1.allFinite() || !d2.allFinite()) continue;
    if (o.pixel_noise_px > 0) {
      d1 += DrawVec2(noise, noise, rng);
      d2 += DrawVec2(noise, noise, rng);
    }
    pair.x1.push_back(d1);
    pair.x2.push_back(d2);
  }
  return pair;
}

}  // namespace plumb::testing
