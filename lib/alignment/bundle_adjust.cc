#include "lib/alignment/bundle_adjust.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <thread>

#include "lib/alignment/bundle_costs.h"

namespace plumb::alignment {
namespace {

using robust::CameraModel;

constexpr int kGridCells = 8;  // Per side, for spreading a pair's subset over image a.

// One correspondence in the component's local image indices, centred pixels.
struct Observation {
  int a = 0, b = 0;
  Vec2 xa, xb;
};

struct ImageGeometry {
  Vec2 centre;
  double scale = 1;
};

// Parameter blocks; focal_of / lambda_of map a local image to its block.
struct Blocks {
  std::vector<std::array<double, 3>> phi;
  std::vector<double> focal, lambda;
  std::vector<int> focal_of, lambda_of;
  bool focal_variable = false, lambda_variable = false;
};

// Up to max_count of the points, taken round-robin from the cells of a grid over the image so
// that a subset covers the overlap; order within a cell is kept (deterministic).
std::vector<int> SpreadSubset(const std::vector<Vec2>& points_px, int width, int height,
                              int max_count) {
  const int n = static_cast<int>(points_px.size());
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  if (max_count <= 0 || n <= max_count) return all;
  std::vector<std::vector<int>> cells(kGridCells * kGridCells);
  for (int i = 0; i < n; ++i) {
    const int cx =
        std::clamp(static_cast<int>(points_px[i].x() * kGridCells / width), 0, kGridCells - 1);
    const int cy =
        std::clamp(static_cast<int>(points_px[i].y() * kGridCells / height), 0, kGridCells - 1);
    cells[cy * kGridCells + cx].push_back(i);
  }
  std::vector<int> chosen;
  for (size_t round = 0; static_cast<int>(chosen.size()) < max_count; ++round)
    for (const std::vector<int>& cell : cells)
      if (round < cell.size() && static_cast<int>(chosen.size()) < max_count)
        chosen.push_back(cell[round]);
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

Blocks MakeBlocks(CameraModel model, const ComponentCameras& cameras) {
  const int n = static_cast<int>(cameras.focal_px.size());
  Blocks blocks;
  blocks.phi.assign(n, {0, 0, 0});
  blocks.focal_of.assign(n, 0);
  blocks.lambda_of.assign(n, 0);
  const bool varying = robust::IsVarying(model);
  blocks.focal_variable = robust::HasUnknownFocal(model);
  blocks.lambda_variable = robust::HasDistortion(model);
  // Known focals: one constant block when they agree, else one each.
  const bool equal_focals = std::all_of(cameras.focal_px.begin(), cameras.focal_px.end(),
                                        [&](double f) { return f == cameras.focal_px[0]; });
  if (varying || (!blocks.focal_variable && !equal_focals)) {
    blocks.focal = cameras.focal_px;
    for (int i = 0; i < n; ++i) blocks.focal_of[i] = i;
  } else {
    blocks.focal = {cameras.focal_px[0]};
  }
  if (varying && blocks.lambda_variable) {
    blocks.lambda = cameras.lambda;
    for (int i = 0; i < n; ++i) blocks.lambda_of[i] = i;
  } else {
    blocks.lambda = {blocks.lambda_variable ? cameras.lambda[0] : 0.0};
  }
  return blocks;
}

TransferFunctor MakeTransfer(const Observation& o, bool reverse,
                             const std::vector<ImageGeometry>& geometry,
                             const std::vector<Mat3>& R0) {
  const int from = reverse ? o.b : o.a, to = reverse ? o.a : o.b;
  return TransferFunctor(reverse ? o.xb : o.xa, reverse ? o.xa : o.xb, geometry[from].scale,
                         geometry[to].scale, R0[from], R0[to]);
}

// Error length of one direction at the current blocks [px]; infinity where it has none.
double TransferError(const Observation& o, bool reverse, const std::vector<ImageGeometry>& geometry,
                     const std::vector<Mat3>& R0, const Blocks& blocks) {
  const int from = reverse ? o.b : o.a, to = reverse ? o.a : o.b;
  const TransferFunctor transfer = MakeTransfer(o, reverse, geometry, R0);
  double residual[2];
  if (!transfer.Transfer(blocks.phi[from].data(), blocks.phi[to].data(),
                         blocks.focal[blocks.focal_of[from]], blocks.focal[blocks.focal_of[to]],
                         blocks.lambda[blocks.lambda_of[from]], blocks.lambda[blocks.lambda_of[to]],
                         residual))
    return std::numeric_limits<double>::infinity();
  return std::hypot(residual[0], residual[1]);
}

// Per observation, the larger error of its two directions [px]; and the RMS over directions.
std::vector<double> ObservationErrors(const std::vector<Observation>& observations,
                                      const std::vector<ImageGeometry>& geometry,
                                      const std::vector<Mat3>& R0, const Blocks& blocks,
                                      double* rms_px) {
  std::vector<double> errors;
  double sum2 = 0;
  for (const Observation& o : observations) {
    const double forward = TransferError(o, false, geometry, R0, blocks);
    const double backward = TransferError(o, true, geometry, R0, blocks);
    errors.push_back(std::max(forward, backward));
    sum2 += forward * forward + backward * backward;
  }
  *rms_px = observations.empty() ? 0.0 : std::sqrt(sum2 / (2.0 * observations.size()));
  return errors;
}

void AddTransferResidual(const Observation& o, bool reverse,
                         const std::vector<ImageGeometry>& geometry, const std::vector<Mat3>& R0,
                         ceres::LossFunction* loss, Blocks* blocks, ceres::Problem* problem) {
  const int from = reverse ? o.b : o.a, to = reverse ? o.a : o.b;
  const TransferFunctor transfer = MakeTransfer(o, reverse, geometry, R0);
  double* phi1 = blocks->phi[from].data();
  double* phi2 = blocks->phi[to].data();
  double* f1 = &blocks->focal[blocks->focal_of[from]];
  double* f2 = &blocks->focal[blocks->focal_of[to]];
  double* lambda1 = &blocks->lambda[blocks->lambda_of[from]];
  double* lambda2 = &blocks->lambda[blocks->lambda_of[to]];
  // Ceres forbids a block twice in one residual: shared blocks get the functor without copies.
  if (f1 == f2)  // Per-image lambdas come only with per-image focals (MakeBlocks).
    problem->AddResidualBlock(SharedIntrinsicsCost::Create(transfer), loss, phi1, phi2, f1,
                              lambda1);
  else if (lambda1 == lambda2)
    problem->AddResidualBlock(PerImageFocalCost::Create(transfer), loss, phi1, phi2, f1, f2,
                              lambda1);
  else
    problem->AddResidualBlock(PerImageCost::Create(transfer), loss, phi1, phi2, f1, f2, lambda1,
                              lambda2);
}

void ChooseLinearSolver(ceres::Solver::Options* solver) {
  // The reduced camera system is sparse (a band plus loop closures): sparse Cholesky scales to
  // hundreds of images, dense QR is the fallback of a Ceres without sparse libraries.
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)) {
    solver->linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver->sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  } else if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::EIGEN_SPARSE)) {
    solver->linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver->sparse_linear_algebra_library_type = ceres::EIGEN_SPARSE;
  } else {
    solver->linear_solver_type = ceres::DENSE_QR;
  }
}

// One Ceres solve from R (which becomes each block's R0); R and the blocks are updated.
ceres::Solver::Summary Solve(const std::vector<AlignmentImage>& images,
                             const ViewComponent& component,
                             const std::vector<Observation>& observations,
                             const std::vector<ImageGeometry>& geometry, bool use_gravity,
                             const BundleOptions& options, std::vector<Mat3>* R, Blocks* blocks) {
  const int n = static_cast<int>(R->size());
  const std::vector<Mat3> R0 = *R;
  for (auto& phi : blocks->phi) phi = {0, 0, 0};
  ceres::CauchyLoss loss(options.loss_scale_px);
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (const Observation& o : observations)
    for (bool reverse : {false, true})
      AddTransferResidual(o, reverse, geometry, R0, &loss, blocks, &problem);
  for (int i = 0; i < n; ++i) {
    double* phi = blocks->phi[i].data();
    if (!problem.HasParameterBlock(phi)) problem.AddParameterBlock(phi, 3);
    if (!use_gravity) continue;
    const AlignmentImage& image = images[component.images[i]];
    problem.AddResidualBlock(GravityPriorCost::Create(*image.gravity_in_camera, R0[i],
                                                      image.gravity_sigma_deg * M_PI / 180.0),
                             nullptr, phi);
  }
  if (use_gravity)
    problem.SetManifold(blocks->phi[0].data(), new ceres::SubsetManifold(3, {1}));
  else
    problem.SetParameterBlockConstant(blocks->phi[0].data());
  for (double& f : blocks->focal) {
    if (!problem.HasParameterBlock(&f)) continue;
    if (blocks->focal_variable)
      problem.SetParameterLowerBound(&f, 0, 0.1 * f);
    else
      problem.SetParameterBlockConstant(&f);
  }
  for (double& lambda : blocks->lambda)
    if (problem.HasParameterBlock(&lambda) && !blocks->lambda_variable)
      problem.SetParameterBlockConstant(&lambda);

  ceres::Solver::Options solver;
  ChooseLinearSolver(&solver);
  solver.max_num_iterations = options.max_iterations;
  // More threads than cores make Ceres log a warning on stderr, which --quiet must not show.
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  solver.num_threads = options.reproducible  ? 1
                       : options.threads > 0 ? std::min(options.threads, cores)
                                             : cores;
  solver.function_tolerance = 1e-8;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(solver, &problem, &summary);
  for (int i = 0; i < n; ++i) {
    Mat3 correction;
    ceres::AngleAxisToRotationMatrix(blocks->phi[i].data(), correction.data());  // Column-major.
    (*R)[i] = correction * R0[i];
    blocks->phi[i] = {0, 0, 0};
  }
  return summary;
}

}  // namespace

std::string BundleOptions::Check() const {
  if (!(loss_scale_px > 0)) return "loss_scale_px must be > 0";
  if (!(outlier_threshold_px > 0)) return "outlier_threshold_px must be > 0";
  if (max_iterations < 1) return "max_iterations must be >= 1";
  if (threads < 0) return "threads must be >= 0";
  if (max_observations_per_pair < 0) return "max_observations_per_pair must be >= 0";
  return "";
}

BundleSummary BundleAdjust(const std::vector<AlignmentImage>& images,
                           const std::vector<VerifiedPair>& pairs, const ViewComponent& component,
                           bool use_gravity, const BundleOptions& options,
                           ComponentCameras* cameras) {
  const auto start = std::chrono::steady_clock::now();
  const int n = static_cast<int>(component.images.size());
  std::vector<int> local_of_image(images.size(), -1);
  std::vector<ImageGeometry> geometry(n);
  for (int i = 0; i < n; ++i) {
    const AlignmentImage& image = images[component.images[i]];
    local_of_image[component.images[i]] = i;
    geometry[i].centre = Vec2((image.width - 1) / 2.0, (image.height - 1) / 2.0);
    geometry[i].scale = std::max(image.width, image.height) / 2.0;
  }
  std::vector<Observation> observations;
  for (int p : component.pairs) {
    const VerifiedPair& pair = pairs[p];
    const int a = local_of_image[pair.image_a], b = local_of_image[pair.image_b];
    const AlignmentImage& image_a = images[pair.image_a];
    for (int k : SpreadSubset(pair.inliers_a_px, image_a.width, image_a.height,
                              options.max_observations_per_pair))
      observations.push_back({a, b, pair.inliers_a_px[k] - geometry[a].centre,
                              pair.inliers_b_px[k] - geometry[b].centre});
  }

  BundleSummary summary;
  Blocks blocks = MakeBlocks(options.camera, *cameras);
  std::vector<Mat3>& R = cameras->R_world_from_camera;
  // Correspondences with no transfer at the start (behind a camera) would stall the solver.
  double rms = 0;
  std::vector<double> errors = ObservationErrors(observations, geometry, R, blocks, &rms);
  std::vector<Observation> kept;
  for (size_t k = 0; k < observations.size(); ++k)
    if (std::isfinite(errors[k])) kept.push_back(observations[k]);
  summary.outliers_removed = static_cast<int>(observations.size() - kept.size());
  ObservationErrors(kept, geometry, R, blocks, &summary.initial_rms_px);

  ceres::Solver::Summary last;
  for (int solve = 0; solve < 2 && !kept.empty(); ++solve) {
    last = Solve(images, component, kept, geometry, use_gravity, options, &R, &blocks);
    summary.iterations += static_cast<int>(last.iterations.size());
    ++summary.solves;
    if (solve > 0 || !last.IsSolutionUsable()) break;
    errors = ObservationErrors(kept, geometry, R, blocks, &rms);
    std::vector<Observation> inliers;
    for (size_t k = 0; k < kept.size(); ++k)
      if (errors[k] <= options.outlier_threshold_px) inliers.push_back(kept[k]);
    if (inliers.size() == kept.size()) break;
    summary.outliers_removed += static_cast<int>(kept.size() - inliers.size());
    kept = std::move(inliers);
  }
  ObservationErrors(kept, geometry, R, blocks, &summary.final_rms_px);
  summary.success = summary.solves > 0 && last.IsSolutionUsable();
  summary.termination = summary.solves > 0 ? last.message : "no correspondences";
  summary.observations = static_cast<int>(kept.size());
  for (int i = 0; i < n; ++i) {
    cameras->focal_px[i] = blocks.focal[blocks.focal_of[i]];
    cameras->lambda[i] = blocks.lambda[blocks.lambda_of[i]];
  }
  summary.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace plumb::alignment
