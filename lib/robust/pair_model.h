// The two-view model of a pure rotation and the camera-model choices of a pair.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "solvers/types.h"

namespace plumb::robust {

// What is unknown about the two cameras; decides the minimal solver.
enum class CameraModel {
  kCalibrated,       // Known focal, no distortion: H1(G).
  kFocal,            // Common unknown focal: H1f(G).
  kDistortion,       // Known focal, common unknown distortion: H1lambda(G).
  kFocalDistortion,  // Common unknown focal and distortion: H2lambda-f(G).
  kVaryingFocal,     // Two unknown focals: H2f12(G).
  kVarying,          // Two focals and two distortions: H3lambda12-f12(G).
};

const char* CameraModelName(CameraModel model);  // "calibrated", "focal", ... as on the CLI.
bool ParseCameraModel(const std::string& name, CameraModel* model);
bool HasUnknownFocal(CameraModel model);
bool HasDistortion(CameraModel model);
bool IsVarying(CameraModel model);

// Pure rotation between two cameras with division-model distortion (CONVENTIONS scale).
struct PairModel {
  Mat3 R_2_from_1 = Mat3::Identity();
  double yaw_rad = 0;  // With gravity: R_2_from_1 = R2_align^T Ry(yaw) R1_align.
  double f1 = 0, f2 = 0;
  double lambda1 = 0, lambda2 = 0;
  // Derived, for fast transfer: undistorted centred pixels of 1 to 2 and back.
  Mat3 H_2_from_1 = Mat3::Identity();
  Mat3 H_1_from_2 = Mat3::Identity();

  void UpdateHomographies();
};

// Distortion scales S = max(w, h) / 2 of the two images [px].
struct DistortionScales {
  double s1 = 1, s2 = 1;
};

// The matches of a pair as columns (structure of arrays), so that scoring runs over many matches
// at once in SIMD registers: centred distorted pixels and their squared norms.
struct MatchColumns {
  Eigen::ArrayXd x1, y1, r1;  // Image 1 [px], [px^2].
  Eigen::ArrayXd x2, y2, r2;  // Image 2.
};

MatchColumns ToColumns(const std::vector<Vec2>& x1, const std::vector<Vec2>& x2);

namespace internal {

constexpr double kBehindError2 = 1e12;  // Squared error of a point transferred behind a camera.

// x_from (distorted) through H into the other image, distorted there, with mu = lambda / S^2 of
// each side; false when behind the target camera or beyond the distortion's range. In
// homogeneous form the source's undistortion 1 / (1 + mu |x|^2) becomes the third coordinate, and
// the target's perspective division and closed-form distortion share one division:
//   m = H [x; 1 + mu_from |x|^2],  x_to = m_xy * 2 / (m_z + sqrt(m_z^2 - 4 mu_to |m_xy|^2)).
// Inline: scoring calls it for every datum and model, and the model's terms then hoist.
inline bool TransferPoint(const Mat3& H, const Vec2& x, double mu_from, double mu_to, Vec2* x_to) {
  const double w = 1.0 + mu_from * x.squaredNorm();
  const Vec3 m = H.col(0) * x.x() + H.col(1) * x.y() + H.col(2) * w;
  if (!(m.z() * w > 0)) return false;  // The undistorted ray points behind the target.
  if (mu_to == 0) {
    *x_to = m.head<2>() * (1.0 / m.z());
    return true;
  }
  const double d = m.z() * m.z() - 4.0 * mu_to * m.head<2>().squaredNorm();
  if (!(d >= 0)) return false;
  *x_to = m.head<2>() * (2.0 / (m.z() + std::copysign(std::sqrt(d), m.z())));
  return true;
}

}  // namespace internal

// Symmetric transfer error, the mean of the squared forward and backward distances [px^2].
// A point mapped behind a camera gets a large error.
inline double SymmetricTransferError2(const PairModel& model, const DistortionScales& scales,
                                      const Vec2& x1, const Vec2& x2) {
  const double mu1 = model.lambda1 / (scales.s1 * scales.s1);
  const double mu2 = model.lambda2 / (scales.s2 * scales.s2);
  Vec2 forward, backward;
  if (!internal::TransferPoint(model.H_2_from_1, x1, mu1, mu2, &forward) ||
      !internal::TransferPoint(model.H_1_from_2, x2, mu2, mu1, &backward)) {
    return internal::kBehindError2;
  }
  return 0.5 * ((forward - x2).squaredNorm() + (backward - x1).squaredNorm());
}

// SymmetricTransferError2 of matches [begin, begin + count) into errors[0 .. count), evaluated a
// block of matches at a time (equal to the per-match function up to rounding).
void SymmetricTransferErrors2(const PairModel& model, const DistortionScales& scales,
                              const MatchColumns& matches, int begin, int count, double* errors);

}  // namespace plumb::robust
