// Bundle adjustment of one component's rotations, focals and distortions with Ceres.
//
// Residuals: the reprojection error [px] of each kept inlier correspondence in both directions
// (bundle_costs.h), under a Cauchy loss; with gravity, a prior per image on its gravity direction
// weighted by 1 / gravity_sigma_deg. Focal and lambda blocks are shared or per image as the camera
// model says (known focals held constant, principal points fixed at the centres). Gauge: with
// gravity, the first image's rotation about world y is held (roll and pitch stay free); without,
// the first image's rotation is constant. After the first solve, correspondences whose error in
// either direction exceeds outlier_threshold_px are dropped and the problem is solved again.
#pragma once

#include <string>
#include <vector>

#include "lib/alignment/alignment.h"
#include "lib/alignment/initialize.h"
#include "lib/alignment/view_graph.h"

namespace plumb::alignment {

struct BundleOptions {
  robust::CameraModel camera = robust::CameraModel::kFocal;
  double loss_scale_px = 2.0;         // Cauchy scale [px].
  double outlier_threshold_px = 4.0;  // Re-rejection after the first solve [px].
  int max_iterations = 100;           // Per solve.
  int threads = 0;                    // Ceres threads when not reproducible; 0 = all cores.
  // One Ceres thread, so that the result is the same to the last bit for any thread count and
  // run: Ceres's threads sum the cost and gradient over residual blocks claimed as each thread
  // becomes free, so the summation order, hence the cost's last bits, change from run to run:
  // the report's termination message shows it with 2 and 4 threads (tests/app/determinism_test.cc)
  // and a stop one iteration earlier or later would move the cameras. The price is the
  // adjustment's parallelism: 11 s of a 189 s stitch of 300 images on 2 cores (load.sh).
  bool reproducible = true;
  // Correspondences used per pair, spread over an 8 x 8 grid of image a [count]; 0 = all.
  int max_observations_per_pair = 150;

  std::string Check() const;  // Empty when valid.
};

// Adjusts cameras (in the order of component.images) in place; use_gravity adds the gravity
// priors (every image of the component must then have gravity). The summary's RMS is over the
// kept directions of the correspondences: sqrt(mean |error|^2) [px].
BundleSummary BundleAdjust(const std::vector<AlignmentImage>& images,
                           const std::vector<VerifiedPair>& pairs, const ViewComponent& component,
                           bool use_gravity, const BundleOptions& options,
                           ComponentCameras* cameras);

}  // namespace plumb::alignment
