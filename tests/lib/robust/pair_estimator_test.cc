// The pair estimator's choice of minimal solver, in particular the forced 4-point homography
// (BaselineSolver::kH4, the paper's H4 row) on pairs with a known focal.
#include "lib/robust/pair_estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lib/robust/pair_geometry.h"
#include "tests/support/pair_data.h"
#include "tests/support/synthetic.h"

namespace plumb::robust {
namespace {

using testing::MakeSyntheticPair;
using testing::PairDataWithOutliers;
using testing::RotationErrorDeg;
using testing::SyntheticPair;
using testing::SyntheticPairOptions;

SyntheticPairOptions Scene(double pixel_noise_px, double lambda) {
  SyntheticPairOptions o;
  o.num_points = 200;
  o.pixel_noise_px = pixel_noise_px;
  o.gravity_noise_deg = 0.06;
  o.min_relative_yaw_deg = 10;
  o.max_roll_deg = 10;
  o.max_pitch_deg = 10;
  o.lambda1 = o.lambda2 = lambda;
  return o;
}

TEST(PairEstimatorTest, ForcedH4SolvesAnExactSampleOfAKnownFocalPair) {
  std::mt19937_64 rng(21);
  const SyntheticPair pair = MakeSyntheticPair(Scene(0.0, 0.0), rng);
  const PairData data = PairDataWithOutliers(pair, 0, rng);

  // Without the option a known focal picks the 2-point rotation solver.
  const PairEstimator by_camera(data, CameraModel::kCalibrated, CameraModel::kCalibrated,
                                /*use_gravity=*/false, nullptr);
  EXPECT_STREQ(by_camera.SolverName(), "h2");
  EXPECT_EQ(by_camera.SampleSize(), 2);

  const PairEstimator h4(data, CameraModel::kCalibrated, CameraModel::kCalibrated,
                         /*use_gravity=*/false, nullptr, BaselineSolver::kH4);
  EXPECT_STREQ(h4.SolverName(), "h4");
  EXPECT_EQ(h4.SampleSize(), 4);
  EXPECT_FALSE(h4.UsesGravity());
  const int sample[4] = {0, 50, 100, 150};
  PairModel models[4];
  ASSERT_EQ(h4.Solve(sample, models, 4), 1);
  EXPECT_LT(RotationErrorDeg(models[0].R_2_from_1, pair.R_2_from_1), 1e-6);
  EXPECT_EQ(models[0].f1, pair.f1);  // The known focal, not one extracted from H.
  EXPECT_EQ(models[0].f2, pair.f2);
  EXPECT_EQ(models[0].lambda1, 0.0);
}

TEST(PairEstimatorTest, GravityPathIgnoresTheBaselineChoice) {
  std::mt19937_64 rng(22);
  const PairData data = PairDataWithOutliers(MakeSyntheticPair(Scene(0.0, 0.0), rng), 0, rng);
  const PairEstimator estimator(data, CameraModel::kCalibrated, CameraModel::kCalibrated,
                                /*use_gravity=*/true, nullptr, BaselineSolver::kH4);
  EXPECT_TRUE(estimator.UsesGravity());
  EXPECT_STREQ(estimator.SolverName(), "h1_gravity");
  EXPECT_EQ(estimator.SampleSize(), 1);
}

// The field of view across the longer side that a model's focal gives in image 1 [deg].
double FovDeg(const PairData& data, double focal_px) {
  return 2.0 * std::atan(data.scales.s1 / focal_px) * 180.0 / M_PI;
}

// A minimal model with an unknown focal is kept only inside minimal_fov, on the gravity path
// (H1f(G)) and the baseline one (H2f) alike; a known focal is never dropped.
TEST(PairEstimatorTest, MinimalFocalsOutsideTheFieldOfViewRangeAreDropped) {
  std::mt19937_64 rng(24);
  SyntheticPairOptions exact = Scene(0.0, 0.0);
  exact.gravity_noise_deg = 0.0;  // So that H1f(G) returns the true focal too.
  const SyntheticPair pair = MakeSyntheticPair(exact, rng);
  const PairData data = PairDataWithOutliers(pair, 0, rng);
  const double fov_deg = FovDeg(data, pair.f1);
  const FovRange around{fov_deg - 1.0, fov_deg + 1.0}, narrower{fov_deg + 1.0, fov_deg + 2.0};
  const int sample[2] = {3, 120};
  PairModel models[16];
  for (const bool gravity : {true, false}) {
    SCOPED_TRACE(gravity ? "gravity" : "baseline");
    const auto true_focal_among = [&](const FovRange& range, int* count) {
      const PairEstimator estimator(data, CameraModel::kFocal, CameraModel::kFocal, gravity,
                                    nullptr, BaselineSolver::kByCamera, range);
      *count = estimator.Solve(sample, models, 16);
      bool found = false;
      for (int i = 0; i < *count; ++i) {
        EXPECT_GE(FovDeg(data, models[i].f1), range.min_deg);
        EXPECT_LE(FovDeg(data, models[i].f1), range.max_deg);
        found = found || std::abs(models[i].f1 - pair.f1) < 1e-6 * pair.f1;
      }
      return found;
    };
    int kept, left;
    EXPECT_TRUE(true_focal_among(around, &kept));
    EXPECT_FALSE(true_focal_among(narrower, &left));
    EXPECT_LT(left, kept);
  }
  const PairEstimator known(data, CameraModel::kCalibrated, CameraModel::kCalibrated,
                            /*use_gravity=*/true, nullptr, BaselineSolver::kByCamera, narrower);
  ASSERT_EQ(known.Solve(sample, models, 16), 1);
  EXPECT_EQ(models[0].f1, pair.f1);
}

// A minimal model whose lambda folds the image (|lambda| >= 1, PlausibleIntrinsics) is dropped on
// the gravity path (H1lambda(G)) and the baseline one (H5lambda) alike: exact samples of a camera
// just inside the bound give its lambda, of one just outside none at all.
TEST(PairEstimatorTest, MinimalDistortionsThatFoldTheImageAreDropped) {
  for (const double lambda : {-0.95, -1.05}) {
    SCOPED_TRACE(lambda);
    std::mt19937_64 rng(25);
    SyntheticPairOptions exact = Scene(0.0, lambda);
    exact.gravity_noise_deg = 0.0;  // So that H1lambda(G) returns the true lambda too.
    const SyntheticPair pair = MakeSyntheticPair(exact, rng);
    const PairData data = PairDataWithOutliers(pair, 0, rng);
    const int sample[5] = {3, 40, 80, 120, 160};
    PairModel models[16];
    for (const bool gravity : {true, false}) {
      SCOPED_TRACE(gravity ? "gravity" : "baseline");
      const PairEstimator estimator(data, CameraModel::kDistortion, CameraModel::kDistortion,
                                    gravity, nullptr);
      const int count = estimator.Solve(sample, models, 16);
      bool found = false;
      for (int i = 0; i < count; ++i) {
        EXPECT_LT(std::abs(models[i].lambda1), 1.0);
        EXPECT_LT(std::abs(models[i].lambda2), 1.0);
        found = found || std::abs(models[i].lambda1 - lambda) < 1e-6;
      }
      EXPECT_EQ(found, lambda > -1.0);
    }
  }
}

// Forced H4 inside the robust loop at 50 % outliers: undistorted with a known focal (H4), with a
// distortion fitted by the least squares (H4 + lambda LS, the driver's distorted case) and with an
// unknown focal extracted from H. The distortion is mild: a 4-point homography of distorted points
// spread over the image is far from a rotation, and at lambda -0.2 its nearest rotation with the
// known focal rarely keeps enough inliers for the least squares to start from.
TEST(PairEstimatorTest, ForcedH4RecoversTheRotationAtFiftyPercentOutliers) {
  struct Case {
    CameraModel camera, minimal_camera;
    double lambda;
  };
  const Case cases[] = {{CameraModel::kCalibrated, CameraModel::kCalibrated, 0.0},
                        {CameraModel::kDistortion, CameraModel::kCalibrated, -0.05},
                        {CameraModel::kFocal, CameraModel::kFocal, 0.0}};
  std::mt19937_64 rng(23);
  for (const Case& c : cases) {
    SCOPED_TRACE(CameraModelName(c.camera));
    constexpr int kTrials = 5;
    for (int t = 0; t < kTrials; ++t) {
      SCOPED_TRACE(t);
      const SyntheticPair pair = MakeSyntheticPair(Scene(0.5, c.lambda), rng);
      const PairData data = PairDataWithOutliers(pair, static_cast<int>(pair.x1.size()), rng);
      PairOptions options;
      options.camera = c.camera;
      options.minimal_camera = c.minimal_camera;
      options.use_gravity = false;
      options.baseline = BaselineSolver::kH4;
      options.ransac.seed = 300 + t;
      options.ransac.sampler = Sampler::kUniform;
      const PairGeometry g = EstimatePairGeometry(data, options);
      EXPECT_EQ(g.solver, "h4");
      EXPECT_FALSE(g.used_gravity);
      ASSERT_TRUE(g.success) << g.failure;
      EXPECT_LT(RotationErrorDeg(g.model.R_2_from_1, pair.R_2_from_1), 0.2);
      EXPECT_NEAR(g.model.f1, pair.f1, 0.01 * pair.f1);
      EXPECT_NEAR(g.model.lambda1, pair.lambda1, 0.02);
      EXPECT_GE(g.num_inliers, 0.95 * pair.x1.size());
    }
  }
}

}  // namespace
}  // namespace plumb::robust
