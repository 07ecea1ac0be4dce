#include "lib/pipeline/gravity_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "solvers/gravity.h"

namespace plumb::pipeline {

std::string GravityCheckOptions::Check() const {
  if (!(min_disagreement_deg > 0)) return "gravity check: min_disagreement_deg must be positive";
  if (!(sigma_factor >= 0)) return "gravity check: sigma_factor must be >= 0";
  if (!(max_inlier_fraction > 0 && max_inlier_fraction <= 1))
    return "gravity check: max_inlier_fraction must be in (0, 1]";
  if (!(screen_disagreement_deg >= 0 && screen_disagreement_deg <= min_disagreement_deg))
    return "gravity check: screen_disagreement_deg must be in [0, min_disagreement_deg]";
  if (!(min_free_inlier_ratio > 0 && min_free_inlier_ratio <= 1))
    return "gravity check: min_free_inlier_ratio must be in (0, 1]";
  if (!(min_inconsistent_share >= 0 && min_inconsistent_share < 1))
    return "gravity check: min_inconsistent_share must be in [0, 1)";
  return "";
}

double GravityDisagreementDeg(const Mat3& R_2_from_1, const Vec3& gravity1_in_camera,
                              const Vec3& gravity2_in_camera) {
  const Vec3 a = R_2_from_1 * gravity1_in_camera.normalized();
  const Vec3 b = gravity2_in_camera.normalized();
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

bool IsInconsistent(const PairGravityVerdict& verdict, const GravityCheckOptions& options) {
  const double threshold_deg =
      std::max(options.min_disagreement_deg, options.sigma_factor * verdict.sigma_deg);
  return verdict.checked && verdict.free_inliers > 0 && verdict.disagreement_deg > threshold_deg &&
         verdict.constrained_inliers < options.max_inlier_fraction * verdict.free_inliers;
}

namespace {

// Inliers of model once its rotation is the nearest one both gravities allow: the same yaw about
// gravity, R_2_from_1 = R2_align^T Ry(yaw) R1_align.
int ConstrainedInliers(const robust::PairData& data, robust::PairModel model, double threshold_px) {
  model.yaw_rad = YawBetweenAlignments(data.R1_align, data.R2_align, model.R_2_from_1);
  model.R_2_from_1 = data.R2_align.transpose() * RotationY(model.yaw_rad) * data.R1_align;
  model.UpdateHomographies();
  int inliers = 0;
  for (size_t k = 0; k < data.x1.size(); ++k) {
    inliers += robust::SymmetricTransferError2(model, data.scales, data.x1[k], data.x2[k]) <
               threshold_px * threshold_px;
  }
  return inliers;
}

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  const double upper = values[mid];
  if (values.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + mid));
}

}  // namespace

PairGravityCheck CheckPairGravity(int image_a, int image_b, const robust::PairData& data,
                                  const robust::PairGeometry& yaw_only,
                                  const robust::PairOptions& pair_options, double sigma_a_deg,
                                  double sigma_b_deg, const GravityCheckOptions& options) {
  PairGravityCheck out;
  PairGravityVerdict& v = out.verdict;
  v.image_a = image_a;
  v.image_b = image_b;
  v.sigma_deg = std::hypot(sigma_a_deg, sigma_b_deg);
  const Vec3 g1 = GravityFromAlignment(data.R1_align);
  const Vec3 g2 = GravityFromAlignment(data.R2_align);
  if (yaw_only.success) {
    v.disagreement_deg = GravityDisagreementDeg(yaw_only.model.R_2_from_1, g1, g2);
    if (v.disagreement_deg <= options.screen_disagreement_deg) {
      v.checked = true;  // Agrees: consistent without a second fit.
      return out;
    }
  }
  robust::PairOptions free_options = pair_options;
  free_options.use_gravity = false;
  const int sample_size = robust::PairSampleSize(data, free_options);
  free_options.ransac.max_iterations = robust::RequiredIterations(
      options.min_free_inlier_ratio, sample_size, free_options.ransac.confidence,
      free_options.ransac.max_iterations);
  free_options.ransac.min_iterations =
      std::min(free_options.ransac.min_iterations, free_options.ransac.max_iterations);
  out.free_fit = robust::EstimatePairGeometry(data, free_options);
  if (!out.free_fit->success) {
    v.checked = false;
    return out;
  }
  v.checked = true;
  v.disagreement_deg = GravityDisagreementDeg(out.free_fit->model.R_2_from_1, g1, g2);
  v.free_inliers = out.free_fit->num_inliers;
  v.constrained_inliers =
      ConstrainedInliers(data, out.free_fit->model, pair_options.ransac.threshold_px);
  v.inconsistent = IsInconsistent(v, options);
  return out;
}

std::vector<DistrustedGravity> DistrustedImages(int num_images,
                                                const std::vector<PairGravityVerdict>& verdicts,
                                                const GravityCheckOptions& options) {
  std::vector<DistrustedGravity> out;
  std::vector<char> removed(num_images, 0);
  const auto valid = [&](const PairGravityVerdict& v) {
    return v.checked && v.image_a != v.image_b && v.image_a >= 0 && v.image_b >= 0 &&
           v.image_a < num_images && v.image_b < num_images && !removed[v.image_a] &&
           !removed[v.image_b];
  };
  while (true) {
    std::vector<int> checked(num_images, 0), inconsistent(num_images, 0);
    for (const PairGravityVerdict& v : verdicts) {
      if (!valid(v)) continue;
      for (const int image : {v.image_a, v.image_b}) {
        ++checked[image];
        inconsistent[image] += v.inconsistent;
      }
    }
    // Shares compared exactly as integer cross products: ties are ties.
    const auto better = [&](int i, int j) {  // Image i ranks above image j.
      const long lhs = static_cast<long>(inconsistent[i]) * checked[j];
      const long rhs = static_cast<long>(inconsistent[j]) * checked[i];
      return lhs != rhs ? lhs > rhs : inconsistent[i] > inconsistent[j];
    };
    int best = -1;
    for (int i = 0; i < num_images; ++i) {
      if (checked[i] > 0 && (best < 0 || better(i, best))) best = i;
    }
    if (best < 0 || !(inconsistent[best] > options.min_inconsistent_share * checked[best])) break;
    std::vector<int> chosen;
    for (int i = 0; i < num_images; ++i) {
      if (checked[i] > 0 && !better(best, i) && !better(i, best)) chosen.push_back(i);
    }
    for (const int image : chosen) {
      DistrustedGravity d;
      d.image = image;
      d.checked_pairs = checked[image];
      d.inconsistent_pairs = inconsistent[image];
      std::vector<double> angles;
      for (const PairGravityVerdict& v : verdicts) {
        if (valid(v) && v.inconsistent && (v.image_a == image || v.image_b == image))
          angles.push_back(v.disagreement_deg);
      }
      d.disagreement_deg = Median(angles);
      char text[160];
      std::snprintf(text, sizeof(text), "disagrees with %d of %d overlapping images by %.1f deg",
                    d.inconsistent_pairs, d.checked_pairs, d.disagreement_deg);
      d.reason = text;
      out.push_back(std::move(d));
    }
    for (const int image : chosen) removed[image] = 1;
  }
  std::sort(out.begin(), out.end(), [](const DistrustedGravity& a, const DistrustedGravity& b) {
    return a.image < b.image;
  });
  return out;
}

}  // namespace plumb::pipeline
