// The battery every gravity solver must pass, on the synthetic set-up of the paper's Sec. 4.1.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "solvers/h1_gravity.h"
#include "tests/support/solver_battery.h"

namespace plumb::testing {
namespace {

class GravitySolverTest : public ::testing::TestWithParam<GravitySolver> {
 protected:
  SolverTraits traits() const { return TraitsOf(GetParam()); }
  // The accuracy a noise-free problem set must reach.
  void ExpectExact(const BatteryStats& s, double min_success = 0.995) const {
    SCOPED_TRACE(s.Summary());
    EXPECT_EQ(s.nan_models, 0);
    EXPECT_GE(s.success_rate, min_success);
    EXPECT_LT(s.median_rotation_deg, 1e-8);
    if (traits().estimates_focal) {
      EXPECT_LT(s.median_focal_relative, 1e-10);
    }
    if (traits().estimates_lambda) {
      EXPECT_LT(s.median_lambda_abs, 1e-9);
    }
  }
};

std::string SolverName(const ::testing::TestParamInfo<GravitySolver>& info) {
  return TraitsOf(info.param).name;
}

TEST_P(GravitySolverTest, RecoversNoiseFreeProblemsToMachinePrecision) {
  // Yaw uniform in [-180, 180] (random alignment yaw), roll and pitch up to 30 degrees.
  const BatteryStats s = RunBattery(GetParam(), SyntheticPairOptions{}, 10000, 11);
  EXPECT_EQ(s.problems, 10000);
  ExpectExact(s);
}

TEST_P(GravitySolverTest, NoisyProblemsStayClose) {
  // As the relative rotation vanishes the focal becomes unobservable for any solver; the views of
  // real captures are at least 10 degrees apart (the SUN360 protocol's step).
  SyntheticPairOptions o;
  o.pixel_noise_px = 1.0;
  o.min_relative_yaw_deg = 10.0;
  const BatteryStats s = RunBattery(GetParam(), o, 4000, 12);
  std::printf("%s: %s\n", traits().name, s.Summary().c_str());
  SCOPED_TRACE(s.Summary());
  EXPECT_EQ(s.nan_models, 0);
  EXPECT_GE(static_cast<double>(s.with_solution) / s.problems, 0.90);
  // H1f(G) is exactly determined and meets 90% (0.956 here, as the maximum-likelihood estimate
  // from the same sample). The over-determined solvers refine each feasible root by one
  // Gauss-Newton step over all sample equations: H2f12(G) 0.945 (0.886 without it), H2lambda-f(G)
  // 0.908 (0.833) and H3lambda12-f12(G) 0.844 (0.743). The maximum-likelihood estimate from the
  // same 3-point sample reaches only 0.888 for H3lambda12-f12(G), so 90% is out of reach for any
  // estimate from that sample (docs/solvers.md): its bound holds today's figure.
  const double min_focal_within_5pct = GetParam() == GravitySolver::kH3l12f12 ? 0.83 : 0.90;
  if (traits().estimates_focal) {
    EXPECT_GE(s.focal_within_5pct, min_focal_within_5pct);
  }
  EXPECT_LT(s.median_rotation_deg, 1.0);
}

TEST_P(GravitySolverTest, LevelFastPathIsAsCloseAsTheGeneralPathUnderNoise) {
  // Level cameras (a gimbal, a levelled tripod) have identity alignments and take the Sec. 3.5
  // fast path; a 1e-6 degree tilt of both sends the same points and noise (the seed draws no
  // angle) through the general path. Levelled views determine the focal poorly from a sample, so
  // the fractions are low for both; the fast path must not do worse.
  SyntheticPairOptions level;
  level.pixel_noise_px = 1.0;
  level.min_relative_yaw_deg = 10.0;
  level.alignment = AlignmentKind::kMinimal;
  level.roll1_deg = level.pitch1_deg = level.roll2_deg = level.pitch2_deg = 0.0;
  SyntheticPairOptions tilted = level;
  tilted.roll1_deg = tilted.pitch1_deg = tilted.roll2_deg = tilted.pitch2_deg = 1e-6;
  const BatteryStats fast = RunBattery(GetParam(), level, 4000, 13);
  const BatteryStats general = RunBattery(GetParam(), tilted, 4000, 13);
  std::printf("%s level: %s\n%s tilted: %s\n", traits().name, fast.Summary().c_str(), traits().name,
              general.Summary().c_str());
  EXPECT_EQ(fast.problems, general.problems);
  EXPECT_EQ(fast.nan_models, 0);
  EXPECT_LE(fast.median_rotation_deg, 1.05 * general.median_rotation_deg);
  if (traits().estimates_focal) {
    EXPECT_GE(fast.focal_within_5pct, general.focal_within_5pct - 0.01);
  }
  if (traits().estimates_lambda) {
    EXPECT_LE(fast.median_lambda_abs, 1.05 * general.median_lambda_abs);
  }
}

// Cases where published gravity-solver code was seen to fail; each must be as exact as the rest.
struct SpecialCase {
  std::string name;
  std::function<void(SyntheticPairOptions*)> apply;
};

std::vector<SpecialCase> SpecialCases() {
  using K = AlignmentKind;
  std::vector<SpecialCase> cases = {
      {"roll1_zero",
       [](auto* o) {
         o->roll1_deg = 0.0;
         o->alignment = K::kRollPitch;
       }},
      {"pitch1_zero",
       [](auto* o) {
         o->pitch1_deg = 0.0;
         o->alignment = K::kRollPitch;
       }},
      {"roll2_zero",
       [](auto* o) {
         o->roll2_deg = 0.0;
         o->alignment = K::kRollPitch;
       }},
      {"pitch2_zero",
       [](auto* o) {
         o->pitch2_deg = 0.0;
         o->alignment = K::kRollPitch;
       }},
      {"roll_pitch_zero_both_rp",
       [](auto* o) {
         o->roll1_deg = o->pitch2_deg = 0.0;
         o->alignment = K::kRollPitch;
       }},
      {"identity_gravity_1",
       [](auto* o) {
         o->roll1_deg = o->pitch1_deg = 0.0;
         o->alignment = K::kMinimal;
       }},
      {"identity_gravity_2",
       [](auto* o) {
         o->roll2_deg = o->pitch2_deg = 0.0;
         o->alignment = K::kMinimal;
       }},
      {"identity_gravity_both_fast_path",
       [](auto* o) {
         o->roll1_deg = o->pitch1_deg = o->roll2_deg = o->pitch2_deg = 0.0;
         o->alignment = K::kMinimal;
       }},
      // Equal gravity in both cameras: the equal-elevation quartic of H1f(G) and H1lambda(G)
      // loses its leading term (f or z1 at infinity) exactly, or nearly.
      {"same_gravity_both",
       [](auto* o) {
         o->roll1_deg = o->roll2_deg = 7.0;
         o->pitch1_deg = o->pitch2_deg = 12.0;
       }},
      {"pitch_differs_by_1e-7_deg",
       [](auto* o) {
         o->roll1_deg = o->roll2_deg = -4.0;
         o->pitch1_deg = 20.0;
         o->pitch2_deg = 20.0 + 1e-7;
       }},
      {"euler_roll_pitch", [](auto* o) { o->alignment = K::kRollPitch; }},
      {"euler_roll_first", [](auto* o) { o->alignment = K::kRollFirst; }},
      {"minimal_rotation", [](auto* o) { o->alignment = K::kMinimal; }},
      {"small_image_640x480",
       [](auto* o) {
         o->width = 640;
         o->height = 480;
       }},
      {"large_image_6000x4000",
       [](auto* o) {
         o->width = 6000;
         o->height = 4000;
       }},
      {"focal_200px", [](auto* o) { o->f1_px = o->f2_px = 200.0; }},
      {"focal_20000px", [](auto* o) { o->f1_px = o->f2_px = 20000.0; }},
  };
  for (double yaw :
       {90.0, 100.0, 135.0, 150.0, 170.0, 179.0, 179.999, 180.0, -180.0, -179.9, -135.0, -91.0}) {
    cases.push_back(
        {"solver_yaw_" + std::to_string(yaw), [yaw](auto* o) { o->solver_yaw_deg = yaw; }});
  }
  return cases;
}

TEST_P(GravitySolverTest, SpecialCasesAreExact) {
  std::uint64_t seed = 100;
  for (const SpecialCase& c : SpecialCases()) {
    SCOPED_TRACE(c.name);
    SyntheticPairOptions o;
    c.apply(&o);
    const BatteryStats s = RunBattery(GetParam(), o, 1000, ++seed);
    EXPECT_EQ(s.problems, 1000);
    ExpectExact(s, 0.99);
  }
}

TEST_P(GravitySolverTest, DegenerateInputGivesNoSolution) {
  std::mt19937_64 rng(5);
  SyntheticPairOptions o = ProblemOptionsFor(GetParam(), SyntheticPairOptions{}, rng);
  o.num_points = 3;
  const SyntheticPair good = MakeSyntheticPair(o, rng);
  StitchModels models;
  ASSERT_GT(RunGravitySolver(GetParam(), good, 0, &models), 0);

  const auto expect_none = [&](const SyntheticPair& bad, const char* what) {
    SCOPED_TRACE(what);
    EXPECT_EQ(RunGravitySolver(GetParam(), bad, 0, &models), 0);
    EXPECT_EQ(models.size, 0);
  };
  SyntheticPair bad = good;
  bad.prior.R1_align = Mat3::Zero();  // What a zero-length gravity leaves behind.
  expect_none(bad, "zero gravity 1");
  bad = good;
  bad.prior.R2_align = Mat3::Zero();
  expect_none(bad, "zero gravity 2");
  bad = good;
  bad.x1[0] = Vec2(std::numeric_limits<double>::quiet_NaN(), 1.0);
  expect_none(bad, "NaN point");
  bad = good;
  bad.x2[0].x() = std::numeric_limits<double>::infinity();
  expect_none(bad, "infinite point");
  bad = good;
  bad.x1[0] = bad.x2[0] = Vec2::Zero();
  // With the focal or the distortion unknown, the principal point carries no information about it
  // (a calibrated H1(G) still gets its least-squares yaw there).
  if (traits().sample_size == 1 && GetParam() != GravitySolver::kH1) {
    expect_none(bad, "point at the principal point");
  }
  if (traits().sample_size > 1) {
    bad = good;
    for (int k = 1; k < traits().sample_size; ++k) {
      bad.x1[k] = bad.x1[0];
      bad.x2[k] = bad.x2[0];
    }
    expect_none(bad, "identical points");
  }
}

INSTANTIATE_TEST_SUITE_P(AllGravitySolvers, GravitySolverTest,
                         ::testing::Values(GravitySolver::kH1, GravitySolver::kH1f,
                                           GravitySolver::kH1l, GravitySolver::kH2lf,
                                           GravitySolver::kH2f12, GravitySolver::kH3l12f12),
                         SolverName);

// Published H1(G) code solves one quadratic row and returns NaN or nothing in 6.5% of 1 px
// problems; the least-squares cubic always has a real stationary point.
TEST(H1GravityTest, AlwaysAnswersOnNoisyPoints) {
  std::mt19937_64 rng(21);
  SyntheticPairOptions o;
  o.pixel_noise_px = 1.0;
  o.num_points = 1;
  int answered = 0, problems = 0;
  double worst_deg = 0;
  StitchModels models;
  for (int p = 0; p < 10000; ++p) {
    const SyntheticPair pair = MakeSyntheticPair(o, rng);
    if (pair.x1.empty()) continue;
    ++problems;
    if (h1_gravity(pair.prior, pair.x1[0], pair.x2[0], &models) == 1 &&
        models[0].R_2_from_1.allFinite()) {
      ++answered;
      worst_deg = std::max(worst_deg, RotationErrorDeg(models[0].R_2_from_1, pair.R_2_from_1));
    }
  }
  EXPECT_EQ(answered, problems);
  EXPECT_LT(worst_deg, 2.0);  // One pixel at f = 1000 moves the yaw by well under a degree.
}

TEST(H1GravityTest, FastPathMatchesGeneralPathUnderNoise) {
  // Identity alignments take the closed form; a 1e-9 rad tilt forces the cubic. Both minimise
  // the same least squares, so with noise they agree to far below the noise.
  std::mt19937_64 rng(22);
  SyntheticPairOptions o;
  o.pixel_noise_px = 1.0;
  o.num_points = 1;
  o.roll1_deg = o.pitch1_deg = o.roll2_deg = o.pitch2_deg = 0.0;
  o.alignment = AlignmentKind::kMinimal;
  StitchModels fast, general;
  for (int p = 0; p < 200; ++p) {
    SyntheticPair pair = MakeSyntheticPair(o, rng);
    ASSERT_EQ(h1_gravity(pair.prior, pair.x1[0], pair.x2[0], &fast), 1);
    pair.prior.R1_align = Eigen::AngleAxisd(1e-9, Vec3::UnitX()).toRotationMatrix();
    ASSERT_EQ(h1_gravity(pair.prior, pair.x1[0], pair.x2[0], &general), 1);
    EXPECT_LT(RotationErrorDeg(fast[0].R_2_from_1, general[0].R_2_from_1), 1e-3);
  }
}

}  // namespace
}  // namespace plumb::testing
