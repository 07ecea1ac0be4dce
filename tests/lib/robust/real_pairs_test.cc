// EstimatePairGeometry on real image pairs: views cut out of two equirectangular panoramas with
// exact ground truth (tests/support/real_pairs.h), SIFT matches as `plumb pair` makes them.
#include "tests/support/real_pairs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "lib/robust/pair_geometry.h"
#include "solvers/gravity.h"
#include "tests/support/synthetic.h"

namespace plumb::robust {
namespace {

using testing::EvaluateModel;
using testing::PairErrors;
using testing::RealPair;
using testing::RealPairOptions;
using testing::RealPairSpec;

constexpr double kYawsApartDeg[] = {10.0, 30.0, 50.0};
constexpr double kDistortedLambda = -0.2;

// The pairs of one condition (undistorted, or lambda = -0.2) from 2 panoramas x 3 yaw separations,
// made on first use: ctest runs each test in its own process, which then makes only what it needs.
const std::vector<RealPair>& Pairs(bool distorted) {
  static std::vector<RealPair> pairs[2];
  static std::string error[2];
  static bool made[2] = {false, false};
  std::vector<RealPair>& out = pairs[distorted];
  if (!made[distorted]) {
    made[distorted] = true;
    RealPairOptions options;
    options.max_keypoints = 4000;
    const char* panoramas[] = {"pannellum_examplepano.jpg", "lowres/petra.jpg"};
    for (int p = 0; p < 2; ++p) {
      std::vector<RealPairSpec> specs;
      for (int k = 0; k < 3; ++k) {
        const int index = 3 * distorted + k;  // Different scenery and draws for each pair.
        specs.push_back({67.0 * index, kYawsApartDeg[k], distorted ? kDistortedLambda : 0.0,
                         static_cast<std::uint64_t>(11 + 6 * p + index)});
      }
      std::vector<RealPair> made_pairs;
      if (!testing::MakeRealPairs(testing::EquirectPanorama(panoramas[p]), specs, options,
                                  &made_pairs, &error[distorted]))
        break;
      for (RealPair& pair : made_pairs) out.push_back(std::move(pair));
    }
  }
  EXPECT_EQ(error[distorted], "");
  EXPECT_EQ(out.size(), 6u);
  return out;
}

// The ground truth is self-consistent and explains the matches.
void ExpectSoundTruth(const RealPair& pair) {
  EXPECT_TRUE(pair.data.has_gravity);
  EXPECT_GE(pair.num_truth_inliers, 100);
  const PairErrors e = EvaluateModel(pair, pair.truth);
  EXPECT_NEAR(e.rotation_deg, 0.0, 1e-9);
  EXPECT_EQ(e.focal_rel, 0.0);
  EXPECT_EQ(e.lambda_abs, 0.0);
  EXPECT_LT(e.transfer_px, 1.0);  // SIFT localisation on rendered views.
  // The truth's yaw explains its rotation through the noisy alignments up to gravity noise.
  const Mat3 through_yaw =
      pair.data.R2_align.transpose() * RotationY(pair.truth.yaw_rad) * pair.data.R1_align;
  EXPECT_LT(testing::RotationErrorDeg(through_yaw, pair.truth.R_2_from_1), 0.5);
}

PairGeometry Estimate(const RealPair& pair, CameraModel camera, bool use_gravity) {
  PairOptions options;
  options.camera = camera;
  options.use_gravity = use_gravity;
  const PairGeometry g = EstimatePairGeometry(pair.data, options);
  const PairErrors e = EvaluateModel(pair, g.model);
  std::printf(
      "%-44s %-13s matches %4d truth inliers %4d | %s inliers %4d iterations %4d | rotation "
      "%.3f deg focal %.3f %% lambda %.4f transfer %.2f px\n",
      pair.label.c_str(), g.solver.c_str(), g.num_matches, pair.num_truth_inliers,
      g.success ? "ok  " : "FAIL", g.num_inliers, g.iterations, e.rotation_deg, 100 * e.focal_rel,
      e.lambda_abs, e.transfer_px);
  return g;
}

TEST(RealPairsTest, GravityFocalRecoversRotationAndFocal) {
  for (const RealPair& pair : Pairs(/*distorted=*/false)) {
    SCOPED_TRACE(pair.label);
    ExpectSoundTruth(pair);
    const PairGeometry g = Estimate(pair, CameraModel::kFocal, /*use_gravity=*/true);
    ASSERT_TRUE(g.success) << g.failure;
    EXPECT_TRUE(g.used_gravity);
    EXPECT_EQ(g.solver, "h1f_gravity");
    const PairErrors e = EvaluateModel(pair, g.model);
    EXPECT_LT(e.rotation_deg, 0.2);
    EXPECT_LT(e.focal_rel, 0.01);
  }
}

TEST(RealPairsTest, GravityFocalDistortionRecoversFocalAndLambda) {
  for (const RealPair& pair : Pairs(/*distorted=*/true)) {
    SCOPED_TRACE(pair.label);
    ExpectSoundTruth(pair);
    const PairGeometry g = Estimate(pair, CameraModel::kFocalDistortion, /*use_gravity=*/true);
    ASSERT_TRUE(g.success) << g.failure;
    EXPECT_EQ(g.solver, "h2lf_gravity");
    const PairErrors e = EvaluateModel(pair, g.model);
    EXPECT_LT(e.focal_rel, 0.02);
    EXPECT_LT(e.lambda_abs, 0.03);
    EXPECT_LT(e.rotation_deg, 0.2);
  }
}

TEST(RealPairsTest, WithoutGravityTheBaselinePathSucceeds) {
  for (const RealPair& pair : Pairs(/*distorted=*/false)) {
    if (pair.spec.yaw_apart_deg > 30) continue;
    SCOPED_TRACE(pair.label);
    const PairGeometry g = Estimate(pair, CameraModel::kFocal, /*use_gravity=*/false);
    ASSERT_TRUE(g.success) << g.failure;
    EXPECT_FALSE(g.used_gravity);
    EXPECT_EQ(g.solver, "h2f");
    const PairErrors e = EvaluateModel(pair, g.model);
    EXPECT_LT(e.rotation_deg, 0.2);
    EXPECT_LT(e.focal_rel, 0.01);
  }
}

// The pairs of specs[0] cut from pannellum_examplepano.jpg and of specs[1] from
// vrview_dolphins.jpg; empty, with *error set, when one cannot be made.
std::vector<RealPair> PannellumAndDolphinPairs(const std::vector<RealPairSpec> (&specs)[2],
                                               const RealPairOptions& options, std::string* error) {
  const char* panoramas[] = {"pannellum_examplepano.jpg", "vrview_dolphins.jpg"};
  std::vector<RealPair> pairs;
  for (int p = 0; p < 2; ++p) {
    std::vector<RealPair> made;
    if (!testing::MakeRealPairs(testing::EquirectPanorama(panoramas[p]), specs[p], options, &made,
                                error)) {
      return {};
    }
    for (RealPair& pair : made) pairs.push_back(std::move(pair));
  }
  return pairs;
}

// Exactly level views (a levelled tripod head, a drone gimbal at pitch 0): the gravity
// alignments are the identity, and a focal from one or a few points is poorly determined. These
// pairs each failed one of the two solvers before local optimisation iterated its least squares
// at a shrinking threshold (H1f(G), models 60-220 % off keeping 5-15 % of the matches) or before
// minimal models were held to a field of view (H3lambda12-f12(G), a branch near parallel
// projection with focals of 1e6 S and more).
TEST(RealPairsTest, LevelViewsRecoverTheFocalWithOneAndWithThreePointSamples) {
  RealPairOptions options;
  options.pitch_deg = options.roll_deg = options.gravity_noise_deg = 0.0;
  const std::vector<RealPairSpec> specs[] = {
      {{50, 50, 0.0, 1000043}, {60, 40, 0.0, 1000049}, {240, 40, 0.0, 1000175}},
      {{90, 50, 0.0, 1000323},
       {90, 60, 0.0, 1000324},
       {110, 60, 0.0, 1000338},
       {190, 60, 0.0, 1000394}}};
  std::string error;
  const std::vector<RealPair> pairs = PannellumAndDolphinPairs(specs, options, &error);
  ASSERT_FALSE(pairs.empty()) << error;
  for (const RealPair& pair : pairs) {
    SCOPED_TRACE(pair.label);
    ASSERT_LT((pair.data.R1_align - Mat3::Identity()).norm(), 1e-12);  // The level fast path.
    ASSERT_LT((pair.data.R2_align - Mat3::Identity()).norm(), 1e-12);
    for (const CameraModel camera : {CameraModel::kFocal, CameraModel::kVarying}) {
      SCOPED_TRACE(CameraModelName(camera));
      PairOptions estimate;
      estimate.camera = camera;
      estimate.ransac.seed = pair.spec.seed;  // As eval/pairs_table seeds it.
      const PairGeometry g = EstimatePairGeometry(pair.data, estimate);
      ASSERT_TRUE(g.success) << g.failure;
      const PairErrors e = EvaluateModel(pair, g.model);
      std::printf(
          "%-40s %-8s inliers %4d of %4d | rotation %.3f deg focal %.3f %% transfer %.2f px\n",
          pair.label.c_str(), CameraModelName(camera), g.num_inliers, pair.num_truth_inliers,
          e.rotation_deg, 100 * e.focal_rel, e.transfer_px);
      EXPECT_LT(e.transfer_px, 1.0);
      EXPECT_LT(e.rotation_deg, 0.5);  // Four intrinsics (kVarying) leave it 0.2 - 0.3 degrees.
      EXPECT_LT(e.focal_rel, 0.01);
      EXPECT_GE(g.num_inliers, 0.9 * pair.num_truth_inliers);
    }
  }
}

// Views levelled to within half a degree (a tripod head) with lambda = -0.2 and the focal known:
// H1lambda(G) takes lambda from one point, which such a pair's overlap leaves poorly determined.
// Some of its models, with lambdas 1.2 to 3.3 from the true one that fold the image, kept 1-5 %
// of the matches and won. Each of these pairs failed (eval/pairs_table, 504 near-level pairs: 7
// failures) before minimal models were held to |lambda| < 1 (PlausibleIntrinsics).
TEST(RealPairsTest, NearlyLevelViewsRecoverTheDistortionFromOnePointSamples) {
  RealPairOptions options;
  options.pitch_deg = options.roll_deg = 0.5;
  const std::vector<RealPairSpec> specs[] = {
      {{160, 60, kDistortedLambda, 1000121}, {230, 70, kDistortedLambda, 1000171}},
      {{80, 60, kDistortedLambda, 1000317},
       {100, 60, kDistortedLambda, 1000331},
       {110, 40, kDistortedLambda, 1000336},
       {160, 60, kDistortedLambda, 1000373}}};
  std::string error;
  const std::vector<RealPair> pairs = PannellumAndDolphinPairs(specs, options, &error);
  ASSERT_FALSE(pairs.empty()) << error;
  for (const RealPair& pair : pairs) {
    SCOPED_TRACE(pair.label);
    PairOptions estimate;
    estimate.camera = CameraModel::kDistortion;
    estimate.ransac.seed = pair.spec.seed;  // As eval/pairs_table seeds it.
    const PairGeometry g = EstimatePairGeometry(pair.data, estimate);
    ASSERT_TRUE(g.success) << g.failure;
    EXPECT_EQ(g.solver, "h1l_gravity");
    const PairErrors e = EvaluateModel(pair, g.model);
    std::printf("%-40s inliers %4d of %4d | rotation %.3f deg lambda %.4f transfer %.2f px\n",
                pair.label.c_str(), g.num_inliers, pair.num_truth_inliers, e.rotation_deg,
                e.lambda_abs, e.transfer_px);
    EXPECT_LT(e.transfer_px, 1.0);
    EXPECT_LT(e.rotation_deg, 0.2);
    EXPECT_LT(e.lambda_abs, 0.03);
    EXPECT_GE(g.num_inliers, 0.9 * pair.num_truth_inliers);
  }
}

}  // namespace
}  // namespace plumb::robust
