#include "lib/robust/pair_geometry.h"

#include <chrono>

namespace plumb::robust {

std::string PairOptions::Check() const {
  if (const std::string ransac_error = ransac.Check(); !ransac_error.empty()) return ransac_error;
  if (!(neighbourhood_radius_px > 0)) return "pair: neighbourhood_radius_px must be positive";
  if (!(minimal_fov.min_deg > 0 && minimal_fov.min_deg < minimal_fov.max_deg &&
        minimal_fov.max_deg < 180))
    return "pair: minimal_fov must satisfy 0 < min_deg < max_deg < 180";
  if (!(min_inlier_spread_thresholds >= 0))
    return "pair: min_inlier_spread_thresholds must be >= 0";
  return "";
}

namespace {

// The estimator both functions below describe. A calibrated pair without a known focal has it as
// an unknown after all (h4 extracts one from each sample's homography): the least squares must
// refine it, or the result keeps the best sample's focal (0.5 % off at the median, 3 % at worst,
// on 0.5 px noise) and a rotation fitted to it.
PairEstimator MakeEstimator(const PairData& data, const PairOptions& options,
                            const NeighbourGraph* graph) {
  const CameraModel camera =
      options.camera == CameraModel::kCalibrated && !(data.known_focal1_px > 0)
          ? CameraModel::kFocal
          : options.camera;
  return PairEstimator(data, camera, options.minimal_camera.value_or(options.camera),
                       options.use_gravity, graph, options.baseline, options.minimal_fov);
}

}  // namespace

int PairSampleSize(const PairData& data, const PairOptions& options) {
  return MakeEstimator(data, options, nullptr).SampleSize();
}

PairGeometry EstimatePairGeometry(const PairData& data, const PairOptions& options) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  PairGeometry out;
  out.num_matches = static_cast<int>(data.x1.size());
  NeighbourGraph graph;
  const bool graph_cut = options.ransac.local_optimization && options.ransac.spatial_coherence > 0;
  if (graph_cut) graph = BuildNeighbourGraph(data.x1, data.x2, options.neighbourhood_radius_px);
  out.neighbourhood_s = std::chrono::duration<double>(Clock::now() - start).count();

  const PairEstimator estimator = MakeEstimator(data, options, graph_cut ? &graph : nullptr);
  out.used_gravity = estimator.UsesGravity();
  out.solver = estimator.SolverName();
  const RansacResult<PairModel> result = EstimateRobust(estimator, options.ransac);
  out.iterations = result.iterations;
  out.local_optimizations = result.local_optimizations;
  out.timings = result.timings;
  out.model = result.model;
  out.inliers = result.inliers;
  out.num_inliers = result.num_inliers;
  out.success = result.success;
  out.failure = result.failure;
  if (out.success) {
    Vec2 centroid = Vec2::Zero();
    for (int i = 0; i < out.num_matches; ++i)
      if (out.inliers[i]) centroid += data.x1[i];
    centroid /= out.num_inliers;
    double spread2 = 0;
    for (int i = 0; i < out.num_matches; ++i)
      if (out.inliers[i]) spread2 += (data.x1[i] - centroid).squaredNorm();
    const double spread = std::sqrt(spread2 / out.num_inliers);
    if (spread < options.min_inlier_spread_thresholds * options.ransac.threshold_px) {
      out.success = false;
      out.failure = "degenerate: the " + std::to_string(out.num_inliers) + " inliers lie within " +
                    std::to_string(spread) + " px of one point";
    }
  }
  out.total_s = std::chrono::duration<double>(Clock::now() - start).count();
  return out;
}

}  // namespace plumb::robust
