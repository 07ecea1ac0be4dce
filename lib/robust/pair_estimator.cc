#include "lib/robust/pair_estimator.h"

#include <Eigen/Dense>
#include <cmath>

#include "solvers/gravity.h"
#include "solvers/h1_gravity.h"
#include "solvers/h1f_gravity.h"
#include "solvers/h1l_gravity.h"
#include "solvers/h2.h"
#include "solvers/h2f.h"
#include "solvers/h2f12_gravity.h"
#include "solvers/h2lf_gravity.h"
#include "solvers/h3f12.h"
#include "solvers/h3l12f12_gravity.h"
#include "solvers/h3lf.h"
#include "solvers/h4.h"
#include "solvers/h5l.h"
#include "solvers/h6l12.h"

namespace plumb::robust {

PairEstimator::PairEstimator(const PairData& data, CameraModel camera, CameraModel minimal_camera,
                             bool use_gravity, const NeighbourGraph* graph, BaselineSolver baseline,
                             FovRange minimal_fov)
    : data_(data),
      camera_(camera),
      minimal_camera_(minimal_camera),
      use_gravity_(use_gravity && data.has_gravity),
      baseline_(baseline),
      graph_(graph),
      columns_(ToColumns(data.x1, data.x2)) {
  gravity_.R1_align = data.R1_align;
  gravity_.R2_align = data.R2_align;
  gravity_.focal1_px = data.known_focal1_px;
  gravity_.focal2_px = data.known_focal2_px;
  gravity_.distortion_scale_px = data.scales.s1;
  gravity_.distortion_scale2_px = data.scales.s2;
  const double scales[2] = {data.scales.s1, data.scales.s2};
  constexpr double kHalfDegree = M_PI / 360.0;  // Half of one degree, in radians.
  for (int k = 0; k < 2; ++k) {
    min_focal_px_[k] = scales[k] / std::tan(kHalfDegree * minimal_fov.max_deg);
    max_focal_px_[k] = scales[k] / std::tan(kHalfDegree * minimal_fov.min_deg);
  }
}

bool PairEstimator::PlausibleIntrinsics(const Model& model) const {
  if (!(std::abs(model.lambda1) < 1 && std::abs(model.lambda2) < 1)) return false;
  if (!HasUnknownFocal(camera_)) return true;
  return model.f1 >= min_focal_px_[0] && model.f1 <= max_focal_px_[0] &&
         model.f2 >= min_focal_px_[1] && model.f2 <= max_focal_px_[1];
}

PairEstimator::Baseline PairEstimator::NonGravitySolver() const {
  if (baseline_ == BaselineSolver::kH4) return Baseline::kH4;
  switch (minimal_camera_) {
    case CameraModel::kCalibrated:
      return data_.known_focal1_px > 0 ? Baseline::kH2 : Baseline::kH4;
    case CameraModel::kFocal:
      return Baseline::kH2f;
    case CameraModel::kVaryingFocal:
      return Baseline::kH3f12;
    case CameraModel::kDistortion:
      return Baseline::kH5l;
    case CameraModel::kFocalDistortion:
      return Baseline::kH3lf;
    case CameraModel::kVarying:
      return Baseline::kH6l12;
  }
  return Baseline::kH4;
}

int PairEstimator::SampleSize() const {
  if (!use_gravity_) {
    switch (NonGravitySolver()) {
      case Baseline::kH2:
      case Baseline::kH2f:
        return 2;
      case Baseline::kH3f12:
      case Baseline::kH3lf:
        return 3;
      case Baseline::kH5l:
        return 5;
      case Baseline::kH6l12:
        return 6;
      case Baseline::kH4:
        return 4;
    }
  }
  switch (minimal_camera_) {
    case CameraModel::kCalibrated:
    case CameraModel::kFocal:
    case CameraModel::kDistortion:
      return 1;
    case CameraModel::kFocalDistortion:
    case CameraModel::kVaryingFocal:
      return 2;
    case CameraModel::kVarying:
      return 3;
  }
  return 4;
}

const char* PairEstimator::SolverName() const {
  if (!use_gravity_) {
    switch (NonGravitySolver()) {
      case Baseline::kH2:
        return "h2";
      case Baseline::kH2f:
        return "h2f";
      case Baseline::kH3f12:
        return "h3f12";
      case Baseline::kH3lf:
        return "h3lf";
      case Baseline::kH5l:
        return "h5l";
      case Baseline::kH6l12:
        return "h6l12";
      case Baseline::kH4:
        return "h4";
    }
  }
  switch (minimal_camera_) {
    case CameraModel::kCalibrated:
      return "h1_gravity";
    case CameraModel::kFocal:
      return "h1f_gravity";
    case CameraModel::kDistortion:
      return "h1l_gravity";
    case CameraModel::kFocalDistortion:
      return "h2lf_gravity";
    case CameraModel::kVaryingFocal:
      return "h2f12_gravity";
    case CameraModel::kVarying:
      return "h3l12f12_gravity";
  }
  return "?";
}

bool PairEstimator::ModelFromHomography(const Mat3& H, double lambda1, double lambda2,
                                        Model* model) const {
  double f1 = data_.known_focal1_px;
  double f2 = data_.known_focal2_px > 0 ? data_.known_focal2_px : f1;
  if (HasUnknownFocal(minimal_camera_) || !(f1 > 0)) {
    if (IsVarying(minimal_camera_)) {
      if (!FocalsFromRotationHomography(H, &f1, &f2)) return false;
    } else {
      if (!FocalFromRotationHomography(H, &f1)) return false;
      f2 = f1;
    }
  }
  if (!(f1 > 0) || !(f2 > 0)) return false;
  if (!RotationFromHomography(H, f1, f2, &model->R_2_from_1)) return false;
  model->f1 = f1;
  model->f2 = f2;
  model->lambda1 = lambda1;
  model->lambda2 = lambda2;
  return true;
}

void PairEstimator::ToCameraModel(Model* model) const {
  if (!HasUnknownFocal(camera_) && data_.known_focal1_px > 0) {
    model->f1 = data_.known_focal1_px;
    model->f2 = data_.known_focal2_px > 0 ? data_.known_focal2_px : model->f1;
  } else if (!IsVarying(camera_)) {
    model->f1 = model->f2 = std::sqrt(model->f1 * model->f2);
  }
  if (!HasDistortion(camera_)) {
    model->lambda1 = model->lambda2 = 0;
  } else if (camera_ != CameraModel::kVarying) {
    model->lambda1 = model->lambda2 = 0.5 * (model->lambda1 + model->lambda2);
  }
}

int PairEstimator::SolveWithoutGravity(const Vec2* x1, const Vec2* x2, Model* models,
                                       int capacity) const {
  StitchModels solutions;
  const Baseline solver = NonGravitySolver();
  switch (solver) {
    case Baseline::kH2:
      h2(data_.known_focal1_px,
         data_.known_focal2_px > 0 ? data_.known_focal2_px : data_.known_focal1_px, x1, x2,
         &solutions);
      break;
    case Baseline::kH2f:
      h2f(x1, x2, &solutions);
      break;
    case Baseline::kH3f12:
      h3f12(x1, x2, &solutions);
      break;
    case Baseline::kH3lf:
      h3lf(data_.scales.s1, x1, x2, &solutions);
      break;
    case Baseline::kH5l:
      h5l(data_.scales.s1, x1, x2, &solutions);
      break;
    case Baseline::kH6l12:
      h6l12(data_.scales.s1, data_.scales.s2, x1, x2, 6, &solutions);
      break;
    case Baseline::kH4: {
      // The homography of the points, its focal(s) and nearest rotation.
      Mat3 H;
      if (h4(x1, x2, &H) != 1) return 0;
      StitchModel* s = solutions.Add();
      s->H_2_from_1 = H;
      break;
    }
  }
  // h5l, h6l12 and h4 estimate a general homography: the rotation and focals follow from it.
  const bool from_homography =
      solver == Baseline::kH5l || solver == Baseline::kH6l12 || solver == Baseline::kH4;
  int count = 0;
  for (int i = 0; i < solutions.size && count < capacity; ++i) {
    const StitchModel& s = solutions[i];
    Model& model = models[count];
    if (from_homography) {
      if (!ModelFromHomography(s.H_2_from_1, s.lambda1, s.lambda2, &model)) continue;
    } else {
      model.R_2_from_1 = s.R_2_from_1;
      model.f1 = s.f1;
      model.f2 = s.f2;
      model.lambda1 = s.lambda1;  // 0 but for h3lf.
      model.lambda2 = s.lambda2;
    }
    ToCameraModel(&model);
    if (!PlausibleIntrinsics(model)) continue;
    model.yaw_rad = YawBetweenAlignments(gravity_.R1_align, gravity_.R2_align, model.R_2_from_1);
    model.UpdateHomographies();
    ++count;
  }
  return count;
}

int PairEstimator::Solve(const int* sample, Model* models, int capacity) const {
  Vec2 x1[6], x2[6];
  const int m = SampleSize();
  for (int k = 0; k < m; ++k) {
    x1[k] = data_.x1[sample[k]];
    x2[k] = data_.x2[sample[k]];
  }
  if (!use_gravity_) return SolveWithoutGravity(x1, x2, models, capacity);
  StitchModels solutions;
  switch (minimal_camera_) {
    case CameraModel::kCalibrated:
      h1_gravity(gravity_, x1[0], x2[0], &solutions);
      break;
    case CameraModel::kFocal:
      h1f_gravity(gravity_, x1[0], x2[0], &solutions);
      break;
    case CameraModel::kDistortion:
      h1l_gravity(gravity_, x1[0], x2[0], &solutions);
      break;
    case CameraModel::kFocalDistortion:
      h2lf_gravity(gravity_, x1, x2, &solutions);
      break;
    case CameraModel::kVaryingFocal:
      h2f12_gravity(gravity_, x1, x2, &solutions);
      break;
    case CameraModel::kVarying:
      h3l12f12_gravity(gravity_, x1, x2, &solutions);
      break;
  }
  int count = 0;
  for (int i = 0; i < solutions.size && count < capacity; ++i) {
    const StitchModel& s = solutions[i];
    Model& model = models[count];
    model.R_2_from_1 = s.R_2_from_1;
    model.yaw_rad = s.YawRadians();
    model.f1 = s.f1;
    model.f2 = s.f2;
    model.lambda1 = s.lambda1;
    model.lambda2 = s.lambda2;
    if (!PlausibleIntrinsics(model)) continue;
    model.UpdateHomographies();
    ++count;
  }
  return count;
}

RefineProblem PairEstimator::Problem(const int* indices, int count, bool free_rotation) const {
  RefineProblem problem;
  problem.x1 = data_.x1.data();
  problem.x2 = data_.x2.data();
  problem.indices = indices;
  problem.count = count;
  problem.scales = data_.scales;
  problem.camera = camera_;
  problem.yaw_only = !free_rotation;
  problem.R1_align = gravity_.R1_align;
  problem.R2_align = gravity_.R2_align;
  return problem;
}

bool PairEstimator::LeastSquares(const int* indices, int count, bool free_rotation,
                                 Model* model) const {
  return RefinePairModel(Problem(indices, count, free_rotation), model);
}

bool PairEstimator::PolishStep(const int* indices, int count, Model* model) const {
  return GaussNewtonStep(Problem(indices, count, /*free_rotation=*/true), model);
}

}  // namespace plumb::robust
