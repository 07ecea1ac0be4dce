// The estimator that EstimateRobust (lib/robust/ransac.h) runs on one image pair: gravity minimal
// solvers chosen by the camera model, or when a pair has no gravity the baselines of issue 7
// (calibrated: h2, focal: h2f, varying focal: h3f12, distortion: h5l, focal + distortion: h3lf,
// varying: h6l12; h4 with focal extraction for a calibrated pair without a known focal, or for
// any pair when BaselineSolver::kH4 asks for the paper's H4 row), the symmetric transfer error
// through the division model, and Levenberg-Marquardt refinement in the model's own parameters:
// inside local optimisation the yaw (gravity fixed) or, without gravity, a rotation, plus the
// unknown f's and lambdas; the final polish frees the whole rotation, since a sidecar's gravity is
// good to about 0.1 degree, which is pixels at typical focals.
#pragma once

#include <vector>

#include "lib/robust/neighbourhood.h"
#include "lib/robust/pair_model.h"
#include "lib/robust/pair_refine.h"
#include "solvers/types.h"

namespace plumb::robust {

// Matched points of one pair, ordered best first for PROSAC.
struct PairData {
  std::vector<Vec2> x1, x2;  // Distorted pixels relative to each image's principal point.
  DistortionScales scales;   // S of each image [px].
  bool has_gravity = false;
  Mat3 R1_align = Mat3::Identity();  // Gravity alignments (solvers/gravity.h).
  Mat3 R2_align = Mat3::Identity();
  double known_focal1_px = 0;  // Used by the models with a known focal.
  double known_focal2_px = 0;  // 0: same as image 1.
};

// The minimal solver of the non-gravity path.
enum class BaselineSolver {
  kByCamera,  // The minimal camera model's own baseline (above).
  // The 4-point homography (normalised DLT) whatever the camera model, with the known focals or
  // those extracted from it: the paper's H4, its known-focal baseline beside H2.
  kH4,
};

// The fields of view across an image's longer side, 2 atan(S / f) [deg], that a minimal model's
// focal may give where the focal is an unknown. A model outside them is dropped before it is
// scored: level views admit a branch near parallel projection (focals of 1e6 S and more) that
// keeps part of the matches.
struct FovRange {
  double min_deg = 0.5;
  double max_deg = 170.0;
};

class PairEstimator {
 public:
  using Model = PairModel;

  // data and graph must outlive the estimator; graph may be nullptr. The minimal solver follows
  // minimal_camera, the least squares follow camera (e.g. 1-point H1f(G) samples refined with a
  // distortion, as the paper's real-data experiments do with a non-minimal distortion fit).
  // baseline picks the minimal solver when the non-gravity path runs; minimal_fov bounds the
  // minimal models' focals when camera has them as unknowns.
  PairEstimator(const PairData& data, CameraModel camera, CameraModel minimal_camera,
                bool use_gravity, const NeighbourGraph* graph,
                BaselineSolver baseline = BaselineSolver::kByCamera, FovRange minimal_fov = {});

  int NumData() const { return static_cast<int>(data_.x1.size()); }
  int SampleSize() const;
  int Solve(const int* sample, Model* models, int capacity) const;
  void SquaredErrors(const Model& model, int begin, int count, double* errors) const {
    SymmetricTransferErrors2(model, data_.scales, columns_, begin, count, errors);
  }
  bool Refine(const int* indices, int count, Model* model) const {
    return LeastSquares(indices, count, /*free_rotation=*/!use_gravity_, model);
  }
  bool Polish(const int* indices, int count, Model* model) const {
    return LeastSquares(indices, count, /*free_rotation=*/true, model);
  }
  bool PolishStep(const int* indices, int count, Model* model) const;
  const NeighbourGraph* Neighbours() const { return graph_; }

  bool UsesGravity() const { return use_gravity_; }
  const char* SolverName() const;  // The minimal solver's function name.

 private:
  enum class Baseline { kH2, kH2f, kH3f12, kH3lf, kH5l, kH6l12, kH4 };
  Baseline NonGravitySolver() const;
  int SolveWithoutGravity(const Vec2* x1, const Vec2* x2, Model* models, int capacity) const;
  // The model of a rotation homography H (undistorted centred pixels) with its focals (known, or
  // extracted as the minimal camera model says); false when they or the rotation fail.
  bool ModelFromHomography(const Mat3& H, double lambda1, double lambda2, Model* model) const;
  // Projects a minimal model with more unknowns than camera_ onto it: a common focal or lambda
  // where camera_ shares them, no lambda where camera_ has none.
  void ToCameraModel(Model* model) const;
  // Both focals within minimal_fov, or known, and both lambdas in (-1, 1): the division model's
  // undistorted radius r / (1 + lambda r^2) then grows without a pole out to r = 1, half the
  // longer side from the centre in the CONVENTIONS scale (lambda = -1 puts that radius 90 degrees
  // off the axis). Beyond, the model folds the image; one point of a level view can give such a
  // lambda and keep a few percent of the matches.
  bool PlausibleIntrinsics(const Model& model) const;
  RefineProblem Problem(const int* indices, int count, bool free_rotation) const;
  bool LeastSquares(const int* indices, int count, bool free_rotation, Model* model) const;

  const PairData& data_;
  CameraModel camera_;
  CameraModel minimal_camera_;
  bool use_gravity_;
  BaselineSolver baseline_;
  const NeighbourGraph* graph_;
  // Focal bounds of each image from minimal_fov [px]; checked only for unknown focals.
  double min_focal_px_[2], max_focal_px_[2];
  GravityPair gravity_;
  MatchColumns columns_;
};

}  // namespace plumb::robust
