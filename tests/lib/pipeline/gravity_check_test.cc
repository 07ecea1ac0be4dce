// The gravity check: the pair rule on numbers, one pair fitted with an honest and a lying
// gravity, and the choice of liars from constructed pair verdicts.
#include "lib/pipeline/gravity_check.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <vector>

#include "solvers/gravity.h"
#include "tests/support/synthetic.h"

namespace plumb::pipeline {
namespace {

PairGravityVerdict Verdict(int a, int b, bool inconsistent, double disagreement_deg = 3.0) {
  PairGravityVerdict v;
  v.image_a = a;
  v.image_b = b;
  v.checked = true;
  v.inconsistent = inconsistent;
  v.disagreement_deg = inconsistent ? disagreement_deg : 0.1;
  return v;
}

std::vector<int> Images(const std::vector<DistrustedGravity>& distrusted) {
  std::vector<int> images;
  for (const DistrustedGravity& d : distrusted) images.push_back(d.image);
  return images;
}

// A ring of n images, each paired with its two successors; pairs touching a liar disagree.
std::vector<PairGravityVerdict> Ring(int n, const std::vector<int>& liars) {
  std::vector<PairGravityVerdict> verdicts;
  const auto lies = [&](int i) { return std::find(liars.begin(), liars.end(), i) != liars.end(); };
  for (int i = 0; i < n; ++i) {
    for (const int step : {1, 2}) {
      const int j = (i + step) % n;
      verdicts.push_back(Verdict(std::min(i, j), std::max(i, j), lies(i) || lies(j), 2.0 + i));
    }
  }
  return verdicts;
}

TEST(GravityCheckTest, DisagreementIsTheAngleBetweenTheTurnedGravities) {
  const Mat3 R = Eigen::AngleAxisd(0.3, Vec3(0, 1, 0)).toRotationMatrix();
  const Vec3 g1(0.1, 1, 0.05);
  EXPECT_NEAR(GravityDisagreementDeg(R, g1, 3 * (R * g1)), 0, 1e-6);
  const Vec3 axis = (R * g1).cross(Vec3::UnitZ()).normalized();  // Perpendicular: turns by 2.
  const Vec3 tilted = Eigen::AngleAxisd(2.0 * M_PI / 180, axis) * (R * g1);
  EXPECT_NEAR(GravityDisagreementDeg(R, g1, tilted), 2.0, 1e-9);
  EXPECT_NEAR(GravityDisagreementDeg(Mat3::Identity(), Vec3(0, 1, 0), Vec3(0, -1, 0)), 180, 1e-9);
}

TEST(GravityCheckTest, APairIsInconsistentOnlyWhenItDisagreesAndFitsWorseWithGravity) {
  const GravityCheckOptions options;
  PairGravityVerdict v;
  v.checked = true;
  v.free_inliers = 200;
  v.constrained_inliers = 40;
  v.sigma_deg = 0.14;
  v.disagreement_deg = 2.0;
  EXPECT_TRUE(IsInconsistent(v, options));
  v.disagreement_deg = 0.9;  // Below 1 degree: sidecar noise.
  EXPECT_FALSE(IsInconsistent(v, options));
  v.disagreement_deg = 2.0;
  v.sigma_deg = 0.5;  // Sidecars that say they are coarse: 2 < 5 * 0.5.
  EXPECT_FALSE(IsInconsistent(v, options));
  v.sigma_deg = 0.14;
  v.constrained_inliers = 170;  // Gravity fits about as well: the disagreement costs nothing.
  EXPECT_FALSE(IsInconsistent(v, options));
  v.constrained_inliers = 40;
  v.checked = false;
  EXPECT_FALSE(IsInconsistent(v, options));
}

TEST(GravityCheckTest, AFittedPairFlagsALyingGravityAndPassesAnHonestOne) {
  std::mt19937_64 rng(5);
  testing::SyntheticPairOptions synth;
  synth.max_relative_yaw_deg = 30;
  synth.pixel_noise_px = 0.5;
  synth.gravity_noise_deg = 0.1;
  synth.alignment = testing::AlignmentKind::kMinimal;
  const testing::SyntheticPair pair = testing::MakeSyntheticPair(synth, rng);
  robust::PairData data;
  data.x1 = pair.x1;
  data.x2 = pair.x2;
  data.scales = {800, 800};  // max(1600, 1200) / 2.
  data.has_gravity = true;
  robust::PairOptions pair_options;
  pair_options.camera = robust::CameraModel::kFocal;
  const GravityCheckOptions options;
  for (const double lie_deg : {0.0, 2.0, 5.0}) {
    const Vec3 g2 = Eigen::AngleAxisd(lie_deg * M_PI / 180, Vec3(1, 0, 0)) * pair.gravity2;
    ASSERT_TRUE(AlignmentFromGravity(pair.gravity1, &data.R1_align));
    ASSERT_TRUE(AlignmentFromGravity(g2, &data.R2_align));
    const robust::PairGeometry yaw_only = robust::EstimatePairGeometry(data, pair_options);
    const PairGravityCheck check =
        CheckPairGravity(0, 1, data, yaw_only, pair_options, 0.1, 0.1, options);
    EXPECT_TRUE(check.verdict.checked) << lie_deg;
    EXPECT_EQ(check.verdict.inconsistent, lie_deg > 0) << lie_deg;
    if (lie_deg == 0) {
      EXPECT_FALSE(check.free_fit.has_value());  // Screened: the yaw-only fit agrees.
      EXPECT_LT(check.verdict.disagreement_deg, 0.5);
    } else {
      ASSERT_TRUE(check.free_fit.has_value());
      EXPECT_TRUE(check.free_fit->success);
      EXPECT_NEAR(check.verdict.disagreement_deg, lie_deg, 0.5);
      EXPECT_LT(check.verdict.constrained_inliers, 0.8 * check.verdict.free_inliers);
    }
  }
}

TEST(GravityCheckTest, AllHonestFlagsNothing) {
  EXPECT_TRUE(DistrustedImages(12, Ring(12, {}), GravityCheckOptions()).empty());
}

TEST(GravityCheckTest, OneLiarAmongHonestIsNamed) {
  const std::vector<DistrustedGravity> d =
      DistrustedImages(12, Ring(12, {5}), GravityCheckOptions());
  ASSERT_EQ(Images(d), (std::vector<int>{5}));
  EXPECT_EQ(d[0].inconsistent_pairs, 4);
  EXPECT_EQ(d[0].checked_pairs, 4);
  // Its pairs (3,5) (4,5) (5,6) (5,7) disagree by 2 + the first image: median of 5, 6, 7, 7.
  EXPECT_DOUBLE_EQ(d[0].disagreement_deg, 6.5);
  EXPECT_EQ(d[0].reason, "disagrees with 4 of 4 overlapping images by 6.5 deg");
}

TEST(GravityCheckTest, TwoLiarsAreNamedApartAndSideBySide) {
  EXPECT_EQ(Images(DistrustedImages(12, Ring(12, {2, 8}), GravityCheckOptions())),
            (std::vector<int>{2, 8}));
  // Neighbours: each of 4 and 5 disagrees with all its pairs, their neighbours with half.
  EXPECT_EQ(Images(DistrustedImages(12, Ring(12, {4, 5}), GravityCheckOptions())),
            (std::vector<int>{4, 5}));
}

TEST(GravityCheckTest, ALiarWithASinglePairIsNamedNotItsPartner) {
  std::vector<PairGravityVerdict> verdicts = Ring(6, {});
  verdicts.push_back(Verdict(2, 6, true));  // Image 6 overlaps image 2 only.
  EXPECT_EQ(Images(DistrustedImages(7, verdicts, GravityCheckOptions())), (std::vector<int>{6}));
}

TEST(GravityCheckTest, TiesThatPairsCannotBreakDistrustBoth) {
  // Two images, one pair that disagrees: either may lie.
  EXPECT_EQ(Images(DistrustedImages(2, {Verdict(0, 1, true)}, GravityCheckOptions())),
            (std::vector<int>{0, 1}));
  // Image 0's only pair disagrees; image 1, with one of two pairs, has no majority against it.
  EXPECT_EQ(Images(DistrustedImages(3, {Verdict(0, 1, true), Verdict(1, 2, false)},
                                    GravityCheckOptions())),
            (std::vector<int>{0}));
}

TEST(GravityCheckTest, UncheckedPairsAndBadIndicesAreNoEvidence) {
  PairGravityVerdict unchecked = Verdict(0, 1, true);
  unchecked.checked = false;
  EXPECT_TRUE(DistrustedImages(2, {unchecked, Verdict(0, 7, true), Verdict(-1, 0, true)},
                               GravityCheckOptions())
                  .empty());
}

TEST(GravityCheckTest, OptionsAreChecked) {
  EXPECT_EQ(GravityCheckOptions().Check(), "");
  GravityCheckOptions options;
  options.max_inlier_fraction = 0;
  EXPECT_NE(options.Check(), "");
  options = GravityCheckOptions();
  options.screen_disagreement_deg = 2;  // Above min_disagreement_deg: would miss lies.
  EXPECT_NE(options.Check(), "");
  options = GravityCheckOptions();
  options.min_inconsistent_share = 1;
  EXPECT_NE(options.Check(), "");
}

}  // namespace
}  // namespace plumb::pipeline
