// Robust geometry of one image pair: the public entry point of lib/robust.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lib/robust/pair_estimator.h"
#include "lib/robust/pair_model.h"
#include "lib/robust/ransac.h"

namespace plumb::robust {

struct PairOptions {
  CameraModel camera = CameraModel::kFocal;  // What the least squares estimate.
  // The minimal solver's model when it differs from camera (e.g. kFocal samples for a
  // kFocalDistortion fit: one-point samples, distortion from the refinement).
  std::optional<CameraModel> minimal_camera;
  bool use_gravity = true;  // Gravity solvers when both images have gravity.
  // The non-gravity path's minimal solver (use_gravity false, or a pair without gravity).
  BaselineSolver baseline = BaselineSolver::kByCamera;
  FovRange minimal_fov;  // Minimal models with an unknown focal outside it are dropped.
  RansacOptions ransac;
  double neighbourhood_radius_px = 20.0;  // GC-RANSAC's neighbourhood in (x1, x2) [px].
  // The inliers' spread about their centroid in image 1 must exceed this many thresholds; below
  // it, the matches sit on one spot and fix nothing.
  double min_inlier_spread_thresholds = 5.0;

  std::string Check() const;
};

struct PairGeometry {
  bool success = false;
  std::string failure;        // Why, when !success: too few matches, no consensus, degenerate.
  bool used_gravity = false;  // False: the non-gravity path (no gravity for this pair).
  std::string solver;         // Minimal solver function name.
  PairModel model;
  std::vector<char> inliers;  // Per match.
  int num_matches = 0;
  int num_inliers = 0;
  int iterations = 0;
  int local_optimizations = 0;
  double neighbourhood_s = 0;  // Building the neighbourhood graph.
  RansacTimings timings;
  double total_s = 0;
};

PairGeometry EstimatePairGeometry(const PairData& data, const PairOptions& options);

// The size of the minimal samples EstimatePairGeometry(data, options) draws.
int PairSampleSize(const PairData& data, const PairOptions& options);

}  // namespace plumb::robust
