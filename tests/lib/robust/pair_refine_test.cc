// The analytic Jacobian of the transfer residuals against central differences, and the
// refinement's recovery of perturbed models.
#include "lib/robust/pair_refine.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>

#include "solvers/gravity.h"
#include "tests/support/synthetic.h"

namespace plumb::robust {
namespace {

struct Fixture {
  testing::SyntheticPair pair;
  std::vector<int> indices;
  RefineProblem problem;
  PairModel truth;
};

Fixture MakeFixture(CameraModel camera, bool yaw_only, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  testing::SyntheticPairOptions o;
  o.num_points = 60;
  o.min_relative_yaw_deg = 10;
  o.pixel_noise_px = 0.3;
  if (HasDistortion(camera)) o.lambda1 = o.lambda2 = -0.25;
  if (IsVarying(camera)) o.f2_px = 1250;
  if (camera == CameraModel::kVarying) o.lambda2 = -0.1;
  Fixture f{testing::MakeSyntheticPair(o, rng), {}, {}, {}};
  f.indices.resize(f.pair.x1.size());
  std::iota(f.indices.begin(), f.indices.end(), 0);
  RefineProblem& p = f.problem;
  p.x1 = f.pair.x1.data();
  p.x2 = f.pair.x2.data();
  p.indices = f.indices.data();
  p.count = static_cast<int>(f.indices.size());
  p.scales = {f.pair.prior.distortion_scale_px, f.pair.prior.distortion_scale_px};
  p.camera = camera;
  p.yaw_only = yaw_only;
  p.R1_align = f.pair.prior.R1_align;
  p.R2_align = f.pair.prior.R2_align;
  f.truth.R_2_from_1 = f.pair.R_2_from_1;
  f.truth.yaw_rad = YawBetweenAlignments(p.R1_align, p.R2_align, f.truth.R_2_from_1);
  f.truth.f1 = f.pair.f1;
  f.truth.f2 = f.pair.f2;
  f.truth.lambda1 = f.pair.lambda1;
  f.truth.lambda2 = f.pair.lambda2;
  f.truth.UpdateHomographies();
  return f;
}

const CameraModel kModels[] = {CameraModel::kCalibrated,   CameraModel::kFocal,
                               CameraModel::kDistortion,   CameraModel::kFocalDistortion,
                               CameraModel::kVaryingFocal, CameraModel::kVarying};

TEST(PairRefineTest, AnalyticJacobianMatchesCentralDifferences) {
  for (CameraModel camera : kModels) {
    for (bool yaw_only : {true, false}) {
      SCOPED_TRACE(std::string(CameraModelName(camera)) + (yaw_only ? " yaw" : " free"));
      Fixture f = MakeFixture(camera, yaw_only, 3);
      Eigen::VectorXd r;
      Eigen::MatrixXd J;
      TransferResiduals(f.problem, f.truth, &r, &J);
      const int n = RefineParameterCount(f.problem);
      ASSERT_EQ(J.cols(), n);
      for (int j = 0; j < n; ++j) {
        Eigen::VectorXd step = Eigen::VectorXd::Zero(n), rp, rm;
        const double h = 1e-6;
        step[j] = h;
        TransferResiduals(f.problem, StepModel(f.problem, f.truth, step), &rp, nullptr);
        step[j] = -h;
        TransferResiduals(f.problem, StepModel(f.problem, f.truth, step), &rm, nullptr);
        const Eigen::VectorXd numeric = (rp - rm) / (2 * h);
        EXPECT_LT((numeric - J.col(j)).norm(), 1e-5 * (1.0 + numeric.norm())) << "column " << j;
      }
    }
  }
}

// Standard deviations of a fit the fixture's pixel noise predicts, from the Gauss-Newton covariance
// s^2 (J^T J)^-1 at model; a parameter the camera model fixes has 0. A transfer residual carries
// the noise of both points (variance 2 sigma^2), and the forward and backward residuals count each
// correspondence twice (another factor 2): s = 2 sigma.
struct PredictedSigmas {
  double rotation_deg = 0;  // sqrt of the trace of the rotation block.
  double log_f1 = 0, log_f2 = 0, lambda1 = 0, lambda2 = 0;
};

PredictedSigmas PredictSigmas(const RefineProblem& problem, const PairModel& model,
                              double pixel_noise_px) {
  Eigen::VectorXd r;
  Eigen::MatrixXd J;
  TransferResiduals(problem, model, &r, &J);
  const Eigen::MatrixXd covariance =
      std::pow(2 * pixel_noise_px, 2) * (J.transpose() * J).inverse();
  const auto sigma = [&](int column) { return std::sqrt(covariance(column, column)); };
  PredictedSigmas out;
  out.rotation_deg = std::sqrt(covariance.topLeftCorner(3, 3).trace()) * 180 / M_PI;
  // Columns after the rotation (pair_refine.h): log focal(s), then lambda(s).
  int next = 3;
  if (HasUnknownFocal(problem.camera)) {
    out.log_f1 = sigma(next++);
    out.log_f2 = IsVarying(problem.camera) ? sigma(next++) : out.log_f1;
  }
  if (HasDistortion(problem.camera)) {
    out.lambda1 = sigma(next++);
    out.lambda2 = problem.camera == CameraModel::kVarying ? sigma(next++) : out.lambda1;
  }
  return out;
}

TEST(PairRefineTest, RecoversPerturbedModels) {
  for (CameraModel camera : kModels) {
    SCOPED_TRACE(CameraModelName(camera));
    Fixture f = MakeFixture(camera, /*yaw_only=*/false, 4);
    // The least-squares optimum of these noisy points, where refinement must arrive from a start
    // in its basin.
    PairModel fit = f.truth;
    ASSERT_TRUE(RefinePairModel(f.problem, &fit));
    Eigen::VectorXd step = Eigen::VectorXd::Zero(RefineParameterCount(f.problem));
    step.head<3>() = Vec3(0.01, -0.02, 0.015);
    for (int j = 3; j < step.size(); ++j) step[j] = 0.03;
    PairModel model = StepModel(f.problem, f.truth, step);
    ASSERT_TRUE(RefinePairModel(f.problem, &model));
    EXPECT_LT(testing::RotationErrorDeg(model.R_2_from_1, fit.R_2_from_1), 1e-4);
    EXPECT_NEAR(model.f1, fit.f1, 1e-5 * fit.f1);
    EXPECT_NEAR(model.f2, fit.f2, 1e-5 * fit.f2);
    EXPECT_NEAR(model.lambda1, fit.lambda1, 1e-5);
    EXPECT_NEAR(model.lambda2, fit.lambda2, 1e-5);
    // The optimum's distance from the truth is one draw of the noise (a draw that differs between
    // compilers: tests/support/synthetic.cc), so it is bounded by five predicted standard
    // deviations rather than by numbers read off one draw (seed 4's focal+distortion rotation is
    // 0.052 deg, 1.3 sigma, under clang).
    const PredictedSigmas sigmas = PredictSigmas(f.problem, fit, 0.3);
    EXPECT_LT(testing::RotationErrorDeg(fit.R_2_from_1, f.truth.R_2_from_1),
              5 * sigmas.rotation_deg);
    EXPECT_LE(std::abs(std::log(fit.f1 / f.truth.f1)), 5 * sigmas.log_f1);
    EXPECT_LE(std::abs(std::log(fit.f2 / f.truth.f2)), 5 * sigmas.log_f2);
    EXPECT_LE(std::abs(fit.lambda1 - f.truth.lambda1), 5 * sigmas.lambda1);
    EXPECT_LE(std::abs(fit.lambda2 - f.truth.lambda2), 5 * sigmas.lambda2);
  }
}

TEST(PairRefineTest, OneGaussNewtonStepFromNearbyReachesTheFit) {
  for (CameraModel camera : kModels) {
    SCOPED_TRACE(CameraModelName(camera));
    Fixture f = MakeFixture(camera, /*yaw_only=*/false, 5);
    PairModel fit = f.truth;
    ASSERT_TRUE(RefinePairModel(f.problem, &fit));
    // A start as far from the fit as a subsample's fit is (well within the noise).
    Eigen::VectorXd step = Eigen::VectorXd::Zero(RefineParameterCount(f.problem));
    step.head<3>() = Vec3(1e-4, -2e-4, 1.5e-4);
    for (int j = 3; j < step.size(); ++j) step[j] = 1e-3;
    PairModel model = StepModel(f.problem, fit, step);
    ASSERT_TRUE(GaussNewtonStep(f.problem, &model));
    EXPECT_LT(testing::RotationErrorDeg(model.R_2_from_1, fit.R_2_from_1), 1e-4);
    EXPECT_NEAR(model.f1, fit.f1, 1e-5 * fit.f1);
    EXPECT_NEAR(model.f2, fit.f2, 1e-5 * fit.f2);
    EXPECT_NEAR(model.lambda1, fit.lambda1, 1e-5);
    EXPECT_NEAR(model.lambda2, fit.lambda2, 1e-5);
  }
}

}  // namespace
}  // namespace plumb::robust
