// Global alignment: from verified pairs to one consistent, level set of cameras per panorama.
// View graph (Brown & Lowe's inlier test, connected components), gravity-aware initialisation
// (one yaw per image, robust averaging on the circle), Ceres bundle adjustment.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lib/camera/camera.h"
#include "lib/robust/pair_model.h"
#include "solvers/types.h"

namespace plumb::alignment {

// What alignment knows about one input image.
struct AlignmentImage {
  int width = 0, height = 0;              // Full resolution [px].
  std::optional<Vec3> gravity_in_camera;  // Direction things fall; none: no gravity.
  double gravity_sigma_deg = 0.1;         // Accuracy of that direction [deg].
  double known_focal_px = 0;              // 0: unknown.
};

// One verified pair (lib/robust) with its inlier correspondences.
struct VerifiedPair {
  int image_a = 0, image_b = 0;  // Indices into the images; a < b.
  robust::PairModel model;       // "1" = a, "2" = b: R_2_from_1 = R_b_from_a.
  bool used_gravity = false;
  int num_matches = 0;  // Putative matches given to robust estimation.
  int num_inliers = 0;
  // Inlier correspondences, full-resolution pixels (not centred), same order in both.
  std::vector<Vec2> inliers_a_px, inliers_b_px;
};

struct UnregisteredImage {
  int image = 0;
  std::string reason;  // E.g. "no verified pair: best had 6 inliers of 40 matches".
};

struct BundleSummary {
  bool success = false;
  double initial_rms_px = 0, final_rms_px = 0;  // Reprojection RMS over the kept residuals.
  int iterations = 0;                           // Summed over all solves.
  int solves = 0;                               // Solves run (re-rejection solves included).
  int observations = 0;                         // Correspondences kept in the final solve.
  int outliers_removed = 0;
  std::string termination;  // Ceres' termination message of the last solve.
  double time_s = 0;
};

struct AlignedPanorama {
  std::vector<int> images;              // Indices into the input images, ascending.
  std::vector<camera::Camera> cameras;  // One per entry of images.
  bool used_gravity = false;  // False: no gravity, the world frame was levelled by a horizon guess.
  BundleSummary bundle;
};

struct AlignOptions {
  robust::CameraModel camera = robust::CameraModel::kFocal;  // Shared or per-image f and lambda.
  // View graph: a pair is accepted when inliers > min_inliers + inlier_ratio * matches.
  int min_inliers = 8;
  double inlier_ratio = 0.3;
  // Bundle adjustment.
  double loss_scale_px = 2.0;         // Robust loss scale (Cauchy) [px].
  double outlier_threshold_px = 4.0;  // Re-rejection after the first solve [px].
  int max_iterations = 100;           // Per solve.
  int threads = 0;                    // Ceres threads when not reproducible; 0 = all cores.
  bool reproducible = true;           // BundleOptions::reproducible.
  // Correspondences per pair in the adjustment, spread over image a [count]; 0 = all.
  int max_observations_per_pair = 150;

  std::string Check() const;  // Empty when valid.
};

struct Alignment {
  std::string error;  // Non-empty: invalid options or input (e.g. a pair's image index); no output.
  std::vector<AlignedPanorama> panoramas;       // Largest first.
  std::vector<UnregisteredImage> unregistered;  // Ascending image index.
};

// Each connected component of accepted pairs becomes a panorama. Its world frame has y along
// gravity (down); without gravity for every image of it, y is levelled by the horizon guess of
// wave correction (used_gravity = false). Yaw gauge: the panorama's first (lowest-index) image has
// yaw 0, R_world_from_camera = Ry(0) * AlignmentFromGravity(R^T [0, 1, 0]).
Alignment AlignCameras(const std::vector<AlignmentImage>& images,
                       const std::vector<VerifiedPair>& pairs, const AlignOptions& options);

}  // namespace plumb::alignment
