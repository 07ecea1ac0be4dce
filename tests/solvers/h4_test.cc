// The non-gravity baseline: h4, h4_least_squares and the intrinsics and rotation of a homography
// of a pure rotation, on the synthetic set-up of Ding et al. (ICCV 2021, Sec. 4.1).
#include "solvers/h4.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "tests/support/synthetic.h"

namespace plumb::testing {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Median(std::vector<double> v) {
  if (v.empty()) return kNaN;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * v.size()))];
}

double FractionBelow(const std::vector<double>& v, double threshold) {
  if (v.empty()) return 0;
  return static_cast<double>(
             std::count_if(v.begin(), v.end(), [&](double e) { return e < threshold; })) /
         v.size();
}

// Largest distance [px] between H x1 and x2 over the pair's points.
double MaxTransferError(const Mat3& H, const SyntheticPair& pair) {
  double worst = 0;
  for (size_t i = 0; i < pair.x1.size(); ++i) {
    const Vec3 y = H * pair.x1[i].homogeneous();
    worst = std::max(worst, (y.hnormalized() - pair.x2[i]).norm());
  }
  return worst;
}

double RelativeError(double estimate, double truth) { return std::abs(estimate - truth) / truth; }

// Focals log-uniform in [300, 3000] px: a common one, or one per camera.
SyntheticPairOptions RandomFocals(SyntheticPairOptions o, bool common, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> log_focal(std::log(300.0), std::log(3000.0));
  o.f1_px = std::exp(log_focal(rng));
  o.f2_px = common ? o.f1_px : std::exp(log_focal(rng));
  return o;
}

Mat3 RandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  // Last argument first, as GCC drew them when the bounds were set
  // (tests/support/random_vectors.h).
  const double z = normal(rng), y = normal(rng), x = normal(rng), w = normal(rng);
  return Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
}

Mat3 Intrinsics(double f) { return Vec3(f, f, 1.0).asDiagonal(); }

bool AllFinite(const Mat3& M) { return M.allFinite(); }

TEST(H4Test, MapsEveryPointOfNoiseFreeProblems) {
  std::mt19937_64 rng(41);
  std::vector<double> transfer;
  int solved = 0;
  for (int p = 0; p < 10000; ++p) {
    SyntheticPairOptions o = RandomFocals(SyntheticPairOptions{}, p % 2 == 0, rng);
    o.num_points = 10;  // Four for the solve, six more to check.
    const SyntheticPair pair = MakeSyntheticPair(o, rng);
    ASSERT_EQ(pair.x1.size(), 10u);
    Mat3 H;
    if (h4(pair.x1.data(), pair.x2.data(), &H) != 1) continue;
    ++solved;
    ASSERT_TRUE(AllFinite(H));
    EXPECT_NEAR(H.norm(), 1.0, 1e-12);
    transfer.push_back(MaxTransferError(H, pair));
  }
  SCOPED_TRACE(::testing::Message()
               << "median " << Median(transfer) << " px, 99.9% " << Quantile(transfer, 0.999)
               << " px, max " << Quantile(transfer, 1.0) << " px");
  EXPECT_EQ(solved, 10000);
  EXPECT_LT(Quantile(transfer, 1.0), 1e-6);
  EXPECT_LT(Median(transfer), 1e-10);
}

TEST(H4Test, CommonFocalAndRotationOfNoiseFreeProblems) {
  std::mt19937_64 rng(42);
  std::vector<double> focal, rotation, rotation_true_focal;
  for (int p = 0; p < 10000; ++p) {
    const SyntheticPair pair =
        MakeSyntheticPair(RandomFocals(SyntheticPairOptions{}, /*common=*/true, rng), rng);
    Mat3 H, R;
    ASSERT_EQ(h4(pair.x1.data(), pair.x2.data(), &H), 1);
    double f = kNaN;
    if (!FocalFromRotationHomography(H, &f)) {
      focal.push_back(1e9);
      continue;
    }
    ASSERT_TRUE(std::isfinite(f));
    focal.push_back(RelativeError(f, pair.f1));
    ASSERT_TRUE(RotationFromHomography(H, f, f, &R));
    rotation.push_back(RotationErrorDeg(R, pair.R_2_from_1));
    ASSERT_TRUE(RotationFromHomography(H, pair.f1, pair.f2, &R));
    rotation_true_focal.push_back(RotationErrorDeg(R, pair.R_2_from_1));
  }
  SCOPED_TRACE(::testing::Message()
               << "focal median " << Median(focal) << ", 99% " << Quantile(focal, 0.99)
               << "; rotation median " << Median(rotation) << " deg, with the true focal "
               << Median(rotation_true_focal) << " deg");
  EXPECT_LT(Median(focal), 1e-8);
  EXPECT_GE(FractionBelow(focal, 1e-10), 0.99);
  EXPECT_LT(Median(rotation), 1e-8);
  EXPECT_LT(Median(rotation_true_focal), 1e-8);
  EXPECT_LT(Quantile(rotation_true_focal, 1.0), 1e-6);
}

TEST(H4Test, TwoFocalsAndRotationOfNoiseFreeProblems) {
  std::mt19937_64 rng(43);
  std::vector<double> focal1, focal2, rotation;
  for (int p = 0; p < 10000; ++p) {
    const SyntheticPair pair =
        MakeSyntheticPair(RandomFocals(SyntheticPairOptions{}, /*common=*/false, rng), rng);
    Mat3 H, R;
    ASSERT_EQ(h4(pair.x1.data(), pair.x2.data(), &H), 1);
    double f1 = kNaN, f2 = kNaN;
    if (!FocalsFromRotationHomography(H, &f1, &f2)) {
      focal1.push_back(1e9);
      focal2.push_back(1e9);
      continue;
    }
    ASSERT_TRUE(std::isfinite(f1) && std::isfinite(f2));
    focal1.push_back(RelativeError(f1, pair.f1));
    focal2.push_back(RelativeError(f2, pair.f2));
    ASSERT_TRUE(RotationFromHomography(H, f1, f2, &R));
    rotation.push_back(RotationErrorDeg(R, pair.R_2_from_1));
  }
  SCOPED_TRACE(::testing::Message()
               << "f1 median " << Median(focal1) << ", f2 median " << Median(focal2) << ", 99% "
               << Quantile(focal1, 0.99) << " / " << Quantile(focal2, 0.99) << "; rotation median "
               << Median(rotation) << " deg");
  EXPECT_LT(Median(focal1), 1e-7);
  EXPECT_LT(Median(focal2), 1e-7);
  EXPECT_GE(FractionBelow(focal1, 1e-10), 0.99);
  EXPECT_GE(FractionBelow(focal2, 1e-10), 0.99);
  EXPECT_LT(Median(rotation), 1e-8);
}

TEST(H4Test, FocalsOfExactRotationHomographies) {
  // Straight from K2 R K1^-1 with an arbitrary scale and sign: only the extraction's own error.
  std::mt19937_64 rng(44);
  std::uniform_real_distribution<double> log_focal(std::log(50.0), std::log(1e5));
  std::uniform_real_distribution<double> scale(-10.0, 10.0);
  std::vector<double> common, two, rotation;
  for (int p = 0; p < 10000; ++p) {
    const Mat3 R = RandomRotation(rng);
    const double f1 = std::exp(log_focal(rng)), f2 = std::exp(log_focal(rng));
    const double s = scale(rng);
    const Mat3 H_common = s * Intrinsics(f1) * R * Intrinsics(f1).inverse();
    const Mat3 H_two = s * Intrinsics(f2) * R * Intrinsics(f1).inverse();
    double f = kNaN, g1 = kNaN, g2 = kNaN;
    ASSERT_TRUE(FocalFromRotationHomography(H_common, &f));
    ASSERT_TRUE(FocalsFromRotationHomography(H_two, &g1, &g2));
    common.push_back(RelativeError(f, f1));
    two.push_back(std::max(RelativeError(g1, f1), RelativeError(g2, f2)));
    Mat3 R_estimate;
    ASSERT_TRUE(RotationFromHomography(H_two, f1, f2, &R_estimate));
    rotation.push_back(RotationErrorDeg(R_estimate, R));
  }
  SCOPED_TRACE(::testing::Message()
               << "common median " << Median(common) << ", two median " << Median(two)
               << ", rotation max " << Quantile(rotation, 1.0) << " deg");
  EXPECT_LT(Median(common), 1e-13);
  EXPECT_LT(Median(two), 1e-12);
  EXPECT_LT(Quantile(rotation, 1.0), 1e-10);
}

TEST(H4Test, InvariantToPixelUnitsAndOffsets) {
  // Normalisation: scaling both images and shifting their origins (uncentred pixels, 5000 px off)
  // changes nothing but units.
  std::mt19937_64 rng(45);
  for (const double unit : {1e-4, 1.0, 1e4}) {
    for (const double offset_px : {0.0, 5000.0}) {
      SCOPED_TRACE(::testing::Message() << "unit " << unit << ", offset " << offset_px);
      double worst = 0;
      for (int p = 0; p < 200; ++p) {
        SyntheticPairOptions o;
        o.num_points = 8;
        SyntheticPair pair = MakeSyntheticPair(o, rng);
        for (Vec2& x : pair.x1) x = unit * (x + Vec2(offset_px, -offset_px));
        for (Vec2& x : pair.x2) x = unit * (x + Vec2(-offset_px, 2 * offset_px));
        Mat3 H;
        ASSERT_EQ(h4(pair.x1.data(), pair.x2.data(), &H), 1);
        worst = std::max(worst, MaxTransferError(H, pair) / unit);
      }
      EXPECT_LT(worst, 1e-6);  // Measured: up to 4e-8 px with the offset, 3e-9 px without.
    }
  }
}

TEST(H4LeastSquaresTest, RecoversNoiseFreeProblems) {
  std::mt19937_64 rng(46);
  std::vector<double> transfer, focal;
  for (int p = 0; p < 1000; ++p) {
    const SyntheticPair pair =
        MakeSyntheticPair(RandomFocals(SyntheticPairOptions{}, /*common=*/true, rng), rng);
    Mat3 H;
    ASSERT_TRUE(
        h4_least_squares(pair.x1.data(), pair.x2.data(), static_cast<int>(pair.x1.size()), &H));
    transfer.push_back(MaxTransferError(H, pair));
    double f = kNaN;
    focal.push_back(FocalFromRotationHomography(H, &f) ? RelativeError(f, pair.f1) : 1e9);
  }
  SCOPED_TRACE(::testing::Message() << "transfer max " << Quantile(transfer, 1.0)
                                    << " px, focal median " << Median(focal));
  EXPECT_LT(Quantile(transfer, 1.0), 1e-6);
  EXPECT_LT(Median(focal), 1e-8);
}

TEST(H4LeastSquaresTest, MinimalSampleMatchesH4) {
  std::mt19937_64 rng(47);
  for (int p = 0; p < 500; ++p) {
    SyntheticPairOptions o;
    o.num_points = 4;
    const SyntheticPair pair = MakeSyntheticPair(o, rng);
    Mat3 H_minimal, H_least_squares;
    ASSERT_EQ(h4(pair.x1.data(), pair.x2.data(), &H_minimal), 1);
    ASSERT_TRUE(h4_least_squares(pair.x1.data(), pair.x2.data(), 4, &H_least_squares));
    // Same scale and sign convention; the normal equations square the condition number (measured
    // up to 1.1e-9).
    EXPECT_LT((H_minimal - H_least_squares).norm(), 1e-8);
  }
}

// The within-1% fraction of the focal over noisy problems: 200 points with 1 px noise, the views
// at least 10 degrees apart (as the rotation vanishes the focal becomes unobservable).
TEST(H4LeastSquaresTest, NoisyFocalWithinOnePercent) {
  std::mt19937_64 rng(48);
  std::vector<double> common, two, rotation;
  for (int p = 0; p < 1000; ++p) {
    SyntheticPairOptions o;
    o.pixel_noise_px = 1.0;
    o.min_relative_yaw_deg = 10.0;
    const bool same = p % 2 == 0;
    const SyntheticPair pair = MakeSyntheticPair(RandomFocals(o, same, rng), rng);
    Mat3 H, R;
    ASSERT_TRUE(
        h4_least_squares(pair.x1.data(), pair.x2.data(), static_cast<int>(pair.x1.size()), &H));
    ASSERT_TRUE(AllFinite(H));
    if (same) {
      double f = kNaN;
      const bool ok = FocalFromRotationHomography(H, &f);
      common.push_back(ok ? RelativeError(f, pair.f1) : 1e9);
      if (ok && RotationFromHomography(H, f, f, &R))
        rotation.push_back(RotationErrorDeg(R, pair.R_2_from_1));
    } else {
      double f1 = kNaN, f2 = kNaN;
      const bool ok = FocalsFromRotationHomography(H, &f1, &f2);
      two.push_back(ok ? std::max(RelativeError(f1, pair.f1), RelativeError(f2, pair.f2)) : 1e9);
    }
  }
  SCOPED_TRACE(::testing::Message()
               << "common: median " << Median(common) << ", within 1% "
               << FractionBelow(common, 0.01) << "; two: median " << Median(two) << ", within 1% "
               << FractionBelow(two, 0.01) << "; rotation median " << Median(rotation) << " deg");
  // Measured: medians 0.08% and 0.12%, every problem within 1%, rotation median 0.03 degrees.
  EXPECT_LT(Median(common), 0.002);
  EXPECT_GE(FractionBelow(common, 0.01), 0.99);
  EXPECT_LT(Median(two), 0.002);
  EXPECT_GE(FractionBelow(two, 0.01), 0.98);
  EXPECT_LT(Median(rotation), 0.05);
}

TEST(H4Test, NoisyMinimalSamplesGiveFiniteOutputs) {
  // Noise makes some samples near-degenerate and some focal equations inconsistent: whatever is
  // returned must be finite, and the focal positive.
  std::mt19937_64 rng(55);
  int solved = 0, with_focal = 0;
  for (int p = 0; p < 10000; ++p) {
    SyntheticPairOptions o = RandomFocals(SyntheticPairOptions{}, p % 2 == 0, rng);
    o.num_points = 4;
    o.pixel_noise_px = 2.0;
    const SyntheticPair pair = MakeSyntheticPair(o, rng);
    Mat3 H, R;
    if (h4(pair.x1.data(), pair.x2.data(), &H) != 1) continue;
    ++solved;
    ASSERT_TRUE(AllFinite(H));
    double f = kNaN, f1 = kNaN, f2 = kNaN;
    if (FocalFromRotationHomography(H, &f)) {
      ++with_focal;
      ASSERT_TRUE(std::isfinite(f) && f > 0);
      ASSERT_TRUE(RotationFromHomography(H, f, f, &R));
      ASSERT_TRUE(AllFinite(R));
      EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    }
    if (FocalsFromRotationHomography(H, &f1, &f2)) {
      ASSERT_TRUE(std::isfinite(f1) && f1 > 0 && std::isfinite(f2) && f2 > 0);
    }
  }
  EXPECT_EQ(solved, 10000);
  EXPECT_GT(with_focal, 5000);
}

// A copy of the first four points of a noise-free problem, to be broken.
struct Sample {
  Vec2 x1[4], x2[4];
};
Sample NoiseFreeSample(std::mt19937_64& rng) {
  SyntheticPairOptions o;
  o.num_points = 4;
  const SyntheticPair pair = MakeSyntheticPair(o, rng);
  Sample s;
  for (int i = 0; i < 4; ++i) {
    s.x1[i] = pair.x1[i];
    s.x2[i] = pair.x2[i];
  }
  return s;
}

// h4 and h4_least_squares (on the same four points) both refuse, leaving the output as it was.
void ExpectRefused(const Sample& s) {
  const Mat3 sentinel = 7 * Mat3::Identity();
  Mat3 H = sentinel;
  EXPECT_EQ(h4(s.x1, s.x2, &H), 0);
  EXPECT_EQ(H, sentinel);
  EXPECT_FALSE(h4_least_squares(s.x1, s.x2, 4, &H));
  EXPECT_EQ(H, sentinel);
}

TEST(H4DegenerateTest, ThreeCollinearPointsInEitherImage) {
  std::mt19937_64 rng(49);
  for (int p = 0; p < 100; ++p) {
    for (int image = 0; image < 2; ++image) {
      for (int moved = 0; moved < 4; ++moved) {
        Sample s = NoiseFreeSample(rng);
        Vec2* x = image == 0 ? s.x1 : s.x2;
        // Point `moved` onto the line through the next two.
        const Vec2& a = x[(moved + 1) % 4];
        const Vec2& b = x[(moved + 2) % 4];
        x[moved] = a + 0.37 * (b - a);
        Mat3 H = Mat3::Identity();
        EXPECT_EQ(h4(s.x1, s.x2, &H), 0);
        EXPECT_TRUE(AllFinite(H));
      }
    }
  }
}

TEST(H4DegenerateTest, AllPointsCollinear) {
  Sample s;
  for (int i = 0; i < 4; ++i) {
    s.x1[i] = Vec2(10.0 * i, 3.0 * i - 5.0);
    s.x2[i] = Vec2(-2.0 * i + 1.0, 7.0 * i);
  }
  ExpectRefused(s);
  // Many collinear points for the least squares.
  std::vector<Vec2> x1, x2;
  for (int i = 0; i < 50; ++i) {
    x1.emplace_back(0.5 * i - 4.0, 2.0 * i + 1.0);
    x2.emplace_back(-1.5 * i, 0.25 * i + 3.0);
  }
  Mat3 H = Mat3::Identity();
  EXPECT_FALSE(h4_least_squares(x1.data(), x2.data(), 50, &H));
  EXPECT_EQ(H, Mat3::Identity());
}

TEST(H4DegenerateTest, RepeatedPoints) {
  std::mt19937_64 rng(50);
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      Sample s = NoiseFreeSample(rng);
      s.x1[j] = s.x1[i];
      ExpectRefused(s);
      Sample t = NoiseFreeSample(rng);
      t.x1[j] = t.x1[i];
      t.x2[j] = t.x2[i];  // The same correspondence twice.
      ExpectRefused(t);
    }
  }
  Sample all;
  for (int i = 0; i < 4; ++i) all.x1[i] = all.x2[i] = Vec2(3.0, 4.0);
  ExpectRefused(all);
}

TEST(H4DegenerateTest, NonFinitePoints) {
  std::mt19937_64 rng(51);
  for (const double bad : {kNaN, std::numeric_limits<double>::infinity()}) {
    for (int i = 0; i < 8; ++i) {
      Sample s = NoiseFreeSample(rng);
      (i < 4 ? s.x1[i] : s.x2[i - 4]).y() = bad;
      ExpectRefused(s);
    }
  }
}

TEST(H4DegenerateTest, TooFewPointsForLeastSquares) {
  std::mt19937_64 rng(52);
  const Sample s = NoiseFreeSample(rng);
  Mat3 H = Mat3::Identity();
  for (int n = 0; n < 4; ++n) EXPECT_FALSE(h4_least_squares(s.x1, s.x2, n, &H));
  EXPECT_EQ(H, Mat3::Identity());
}

TEST(H4DegenerateTest, FocalOfUnobservableOrBrokenHomographies) {
  const Mat3 Rz = Eigen::AngleAxisd(0.3, Vec3::UnitZ()).toRotationMatrix();
  const Mat3 K = Intrinsics(800.0);
  Mat3 NaN_H = K * Eigen::AngleAxisd(0.3, Vec3::UnitY()).toRotationMatrix() * K.inverse();
  NaN_H(1, 2) = kNaN;
  Mat3 Inf_H = Mat3::Identity();
  Inf_H(2, 0) = std::numeric_limits<double>::infinity();
  for (const Mat3& H : {Mat3(K * Rz * K.inverse()), Mat3(Mat3::Identity()), Mat3(Mat3::Zero()),
                        Mat3(2.5 * Mat3::Identity()), NaN_H, Inf_H}) {
    double f = 123, f1 = 456, f2 = 789;
    EXPECT_FALSE(FocalFromRotationHomography(H, &f));
    EXPECT_FALSE(FocalsFromRotationHomography(H, &f1, &f2));
    EXPECT_EQ(f, 123);
    EXPECT_EQ(f1, 456);
    EXPECT_EQ(f2, 789);
  }
}

TEST(H4DegenerateTest, RotationOfBrokenInputs) {
  const Mat3 K = Intrinsics(800.0);
  const Mat3 H = K * Eigen::AngleAxisd(0.3, Vec3::UnitY()).toRotationMatrix() * K.inverse();
  Mat3 singular = H;
  singular.row(2) = singular.row(0);
  Mat3 not_finite = H;
  not_finite(0, 0) = kNaN;
  Mat3 R = Mat3::Zero();
  EXPECT_FALSE(RotationFromHomography(H, 0.0, 800.0, &R));
  EXPECT_FALSE(RotationFromHomography(H, 800.0, -1.0, &R));
  EXPECT_FALSE(RotationFromHomography(H, kNaN, 800.0, &R));
  EXPECT_FALSE(RotationFromHomography(Mat3::Zero(), 800.0, 800.0, &R));
  EXPECT_FALSE(RotationFromHomography(singular, 800.0, 800.0, &R));
  EXPECT_FALSE(RotationFromHomography(not_finite, 800.0, 800.0, &R));
  EXPECT_EQ(R, Mat3::Zero());
}

TEST(H4RotationTest, SignAndScaleOfTheHomographyDoNotMatter) {
  std::mt19937_64 rng(53);
  for (int p = 0; p < 1000; ++p) {
    const Mat3 R = RandomRotation(rng);
    const Mat3 H = Intrinsics(1500.0) * R * Intrinsics(700.0).inverse();
    for (const double s : {1.0, -1.0, 1e-6, -3e5}) {
      Mat3 R_estimate;
      ASSERT_TRUE(RotationFromHomography(s * H, 700.0, 1500.0, &R_estimate));
      EXPECT_LT(RotationErrorDeg(R_estimate, R), 1e-10);
      EXPECT_NEAR(R_estimate.determinant(), 1.0, 1e-12);
    }
  }
}

TEST(H4RotationTest, NearestRotationIsOrthonormalWithPositiveDeterminant) {
  std::mt19937_64 rng(54);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int p = 0; p < 1000; ++p) {
    const Mat3 R = RandomRotation(rng);
    EXPECT_LT((NearestRotation(R) - R).norm(), 1e-14);
    EXPECT_LT((NearestRotation(4.0 * R) - R).norm(), 1e-14);
    Mat3 M;
    for (int i = 0; i < 9; ++i) M(i) = normal(rng);  // Either determinant sign.
    const Mat3 Q = NearestRotation(M);
    EXPECT_LT((Q.transpose() * Q - Mat3::Identity()).norm(), 1e-13);
    EXPECT_NEAR(Q.determinant(), 1.0, 1e-13);
    // Small perturbations of a rotation come back to it to first order.
    const Mat3 noisy = R + 1e-6 * M;
    EXPECT_LT(RotationErrorDeg(NearestRotation(noisy), R), 1e-3);
  }
}

}  // namespace
}  // namespace plumb::testing
