// Robust pairwise estimation on synthetic correspondences with known outlier fractions.
#include "lib/robust/pair_geometry.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "tests/support/pair_data.h"
#include "tests/support/random_vectors.h"
#include "tests/support/synthetic.h"

namespace plumb::robust {
namespace {

using testing::AlignmentKind;
using testing::MakeSyntheticPair;
using testing::RotationErrorDeg;
using testing::SyntheticPair;
using testing::SyntheticPairOptions;

// Inliers of a synthetic pair with 0.5 px noise, plus uniform outliers, shuffled; PROSAC order
// is random (no quality information).
PairData MakeData(const SyntheticPair& pair, double outlier_fraction, std::mt19937_64& rng) {
  const int inliers = static_cast<int>(pair.x1.size());
  const int outliers =
      static_cast<int>(std::round(inliers * outlier_fraction / (1.0 - outlier_fraction)));
  const PairData data = testing::PairDataWithOutliers(pair, outliers, rng);
  std::vector<int> order(data.x1.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  PairData shuffled = data;
  for (size_t k = 0; k < order.size(); ++k) {
    shuffled.x1[k] = data.x1[order[k]];
    shuffled.x2[k] = data.x2[order[k]];
  }
  return shuffled;
}

SyntheticPairOptions SceneOptions() {
  SyntheticPairOptions o;
  o.num_points = 300;
  o.pixel_noise_px = 0.5;
  o.gravity_noise_deg = 0.06;
  o.min_relative_yaw_deg = 10;
  o.max_roll_deg = 10;
  o.max_pitch_deg = 10;
  return o;
}

struct Outcome {
  int trials = 0, focal_within_1pct = 0, rotation_within_half_deg = 0;
};

Outcome RunTrials(double outlier_fraction, bool use_gravity, int trials, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Outcome out;
  for (int t = 0; t < trials; ++t) {
    const SyntheticPair pair = MakeSyntheticPair(SceneOptions(), rng);
    const PairData data = MakeData(pair, outlier_fraction, rng);
    PairOptions options;
    options.camera = CameraModel::kFocal;
    options.use_gravity = use_gravity;
    options.ransac.seed = seed + t;
    options.ransac.sampler = Sampler::kUniform;
    const PairGeometry g = EstimatePairGeometry(data, options);
    ++out.trials;
    if (!g.success) continue;
    EXPECT_EQ(g.used_gravity, use_gravity);
    out.focal_within_1pct += std::abs(g.model.f1 - pair.f1) < 0.01 * pair.f1;
    out.rotation_within_half_deg += RotationErrorDeg(g.model.R_2_from_1, pair.R_2_from_1) < 0.5;
  }
  return out;
}

TEST(PairGeometryTest, GravityFocalSolverSurvivesNinetyPercentOutliers) {
  for (double outliers : {0.0, 0.5, 0.8, 0.9}) {
    SCOPED_TRACE(outliers);
    const Outcome o = RunTrials(outliers, /*use_gravity=*/true, 20, 7);
    EXPECT_GE(o.focal_within_1pct, 19);
    EXPECT_GE(o.rotation_within_half_deg, 19);
  }
}

TEST(PairGeometryTest, NonGravityPathSurvivesFiftyPercentOutliers) {
  const Outcome o = RunTrials(0.5, /*use_gravity=*/false, 20, 8);
  EXPECT_GE(o.focal_within_1pct, 19);
  EXPECT_GE(o.rotation_within_half_deg, 19);
}

TEST(PairGeometryTest, EveryCameraModelRecoversItsUnknowns) {
  std::mt19937_64 rng(9);
  for (CameraModel camera :
       {CameraModel::kCalibrated, CameraModel::kFocal, CameraModel::kDistortion,
        CameraModel::kFocalDistortion, CameraModel::kVaryingFocal, CameraModel::kVarying}) {
    SCOPED_TRACE(CameraModelName(camera));
    SyntheticPairOptions o = SceneOptions();
    if (HasDistortion(camera)) o.lambda1 = o.lambda2 = -0.2;
    if (IsVarying(camera)) o.f2_px = 1300;
    if (camera == CameraModel::kVarying) o.lambda2 = -0.1;
    for (bool gravity : {true, false}) {
      SCOPED_TRACE(gravity ? "gravity" : "no gravity");
      const SyntheticPair pair = MakeSyntheticPair(o, rng);
      const PairData data = MakeData(pair, 0.3, rng);
      PairOptions options;
      options.camera = camera;
      options.use_gravity = gravity;
      const PairGeometry g = EstimatePairGeometry(data, options);
      ASSERT_TRUE(g.success) << g.failure;
      EXPECT_LT(RotationErrorDeg(g.model.R_2_from_1, pair.R_2_from_1), 0.2);
      EXPECT_NEAR(g.model.f1, pair.f1, 0.01 * pair.f1);
      EXPECT_NEAR(g.model.f2, pair.f2, 0.01 * pair.f2);
      if (HasDistortion(camera)) {
        EXPECT_NEAR(g.model.lambda1, pair.lambda1, 0.02);
        EXPECT_NEAR(g.model.lambda2, pair.lambda2, 0.02);
      }
      EXPECT_GE(g.num_inliers, 0.95 * pair.x1.size());
    }
  }
}

// The non-gravity path (issue 7): each camera model's baseline solver at 50 % outliers.
TEST(PairGeometryTest, NonGravityBaselinesRecoverRotationAndFocalAtFiftyPercentOutliers) {
  struct Expected {
    CameraModel camera;
    const char* solver;
  };
  const Expected cases[] = {
      {CameraModel::kCalibrated, "h2"},        {CameraModel::kFocal, "h2f"},
      {CameraModel::kVaryingFocal, "h3f12"},   {CameraModel::kDistortion, "h5l"},
      {CameraModel::kFocalDistortion, "h3lf"}, {CameraModel::kVarying, "h6l12"}};
  std::mt19937_64 rng(13);
  for (const Expected& c : cases) {
    SCOPED_TRACE(CameraModelName(c.camera));
    SyntheticPairOptions o = SceneOptions();
    if (HasDistortion(c.camera)) o.lambda1 = o.lambda2 = -0.2;
    if (IsVarying(c.camera)) o.f2_px = 1300;
    if (c.camera == CameraModel::kVarying) o.lambda2 = -0.1;
    constexpr int kTrials = 10;
    int good = 0;
    for (int t = 0; t < kTrials; ++t) {
      const SyntheticPair pair = MakeSyntheticPair(o, rng);
      const PairData data = MakeData(pair, 0.5, rng);
      PairOptions options;
      options.camera = c.camera;
      options.use_gravity = false;
      options.ransac.seed = 100 + t;
      options.ransac.sampler = Sampler::kUniform;
      const PairGeometry g = EstimatePairGeometry(data, options);
      EXPECT_FALSE(g.used_gravity);
      EXPECT_EQ(g.solver, c.solver);
      if (!g.success) continue;
      bool ok = RotationErrorDeg(g.model.R_2_from_1, pair.R_2_from_1) < 0.2 &&
                std::abs(g.model.f1 - pair.f1) < 0.01 * pair.f1 &&
                std::abs(g.model.f2 - pair.f2) < 0.01 * pair.f2 &&
                g.num_inliers >= 0.95 * pair.x1.size();
      if (HasDistortion(c.camera)) {
        ok = ok && std::abs(g.model.lambda1 - pair.lambda1) < 0.02 &&
             std::abs(g.model.lambda2 - pair.lambda2) < 0.02;
      }
      good += ok;
    }
    EXPECT_GE(good, kTrials - 1);
  }
}

TEST(PairGeometryTest, CalibratedWithoutAKnownFocalFallsBackToTheHomography) {
  // Twenty pairs, not one: the focal of the best 4-point sample's homography is 0.5 % off at the
  // median and up to 3 % (rotation up to 0.75 deg) on this noise, so one draw passes a loose bound
  // by luck. Refined on the inliers, 200 draws stay within 0.13 % and 0.031 deg; the bounds leave
  // a factor of 3 to 4.
  std::mt19937_64 rng(14);
  for (int t = 0; t < 20; ++t) {
    SCOPED_TRACE(t);
    const SyntheticPair pair = MakeSyntheticPair(SceneOptions(), rng);
    PairData data = MakeData(pair, 0.3, rng);
    data.known_focal1_px = data.known_focal2_px = 0;
    PairOptions options;
    options.camera = CameraModel::kCalibrated;
    options.use_gravity = false;
    options.ransac.seed = t;
    const PairGeometry g = EstimatePairGeometry(data, options);
    ASSERT_TRUE(g.success) << g.failure;
    EXPECT_EQ(g.solver, "h4");
    EXPECT_FALSE(g.used_gravity);
    EXPECT_LT(RotationErrorDeg(g.model.R_2_from_1, pair.R_2_from_1), 0.1);
    EXPECT_NEAR(g.model.f1, pair.f1, 0.005 * pair.f1);
    EXPECT_EQ(g.model.f2, g.model.f1);
  }
}

// The sample size callers budget iterations with is the one the estimation draws, whichever path
// and baseline the options pick.
TEST(PairGeometryTest, SampleSizeFollowsTheSolverTheOptionsPick) {
  std::mt19937_64 rng(15);
  const SyntheticPair pair = MakeSyntheticPair(SceneOptions(), rng);
  PairData data = MakeData(pair, 0.0, rng);
  PairOptions options;
  options.camera = CameraModel::kFocal;
  EXPECT_EQ(PairSampleSize(data, options), 1);  // H1f(G).
  options.use_gravity = false;
  EXPECT_EQ(PairSampleSize(data, options), 2);  // H2f.
  options.baseline = BaselineSolver::kH4;
  EXPECT_EQ(PairSampleSize(data, options), 4);
  options.baseline = BaselineSolver::kByCamera;
  options.camera = CameraModel::kCalibrated;
  data.known_focal1_px = data.known_focal2_px = 0;
  EXPECT_EQ(PairSampleSize(data, options), 4);  // No focal to be calibrated with: h4.
  options.camera = CameraModel::kFocalDistortion;
  EXPECT_EQ(PairSampleSize(data, options), 3);  // H3lambda-f.
}

TEST(PairGeometryTest, TooFewMatchesFailWithAReason) {
  std::mt19937_64 rng(10);
  SyntheticPairOptions o = SceneOptions();
  o.num_points = 5;
  const SyntheticPair pair = MakeSyntheticPair(o, rng);
  PairData data = MakeData(pair, 0.0, rng);
  PairOptions options;
  options.camera = CameraModel::kVarying;
  options.use_gravity = false;  // A 6-point sample (h6l12).
  const PairGeometry g = EstimatePairGeometry(data, options);
  EXPECT_FALSE(g.success);
  EXPECT_NE(g.failure.find("too few matches"), std::string::npos) << g.failure;
}

TEST(PairGeometryTest, MatchesOnOnePointFailAsDegenerate) {
  std::mt19937_64 rng(11);
  SyntheticPairOptions o = SceneOptions();
  o.num_points = 1;
  const SyntheticPair pair = MakeSyntheticPair(o, rng);
  PairData data = MakeData(pair, 0.0, rng);
  data.x1.assign(50, data.x1[0]);
  data.x2.assign(50, data.x2[0]);
  PairOptions options;
  options.camera = CameraModel::kFocal;
  const PairGeometry g = EstimatePairGeometry(data, options);
  EXPECT_FALSE(g.success);
  EXPECT_FALSE(g.failure.empty());
}

TEST(PairGeometryTest, PureOutliersFindNoConsensusOrAFewChanceInliers) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> x(-800, 800), y(-600, 600);
  PairData data;
  for (int k = 0; k < 300; ++k) {
    data.x1.push_back(testing::DrawVec2(x, y, rng));
    data.x2.push_back(testing::DrawVec2(x, y, rng));
  }
  data.scales = {800, 800};
  PairOptions options;
  options.camera = CameraModel::kFocal;
  const PairGeometry g = EstimatePairGeometry(data, options);
  EXPECT_FALSE(g.used_gravity);
  EXPECT_LT(g.num_inliers, 30);
}

}  // namespace
}  // namespace plumb::robust
