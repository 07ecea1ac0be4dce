// The non-gravity baselines H2, H2f, H3f12, H3lambdaf, H5lambda and H6lambda12 on the synthetic
// set-up of the paper's Sec. 4.1 (points in a box, pure rotation): exact recovery, noise,
// degeneracy.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "solvers/h2.h"
#include "solvers/h2f.h"
#include "solvers/h3f12.h"
#include "solvers/h3lf.h"
#include "solvers/h4.h"
#include "solvers/h5l.h"
#include "solvers/h6l12.h"
#include "tests/support/synthetic.h"

namespace plumb::testing {
namespace {

enum class Baseline { kH2, kH2f, kH3f12, kH3lf, kH5l, kH6l12 };

struct BaselineTraits {
  const char* name;
  int sample_size;
  bool estimates_focal;   // Otherwise the true focals turn H into a rotation.
  bool estimates_lambda;  // Homography solvers: the rotation comes from H.
  bool varying;           // Different unknowns per camera.
};

BaselineTraits TraitsOf(Baseline b) {
  switch (b) {
    case Baseline::kH2:
      return {"h2", 2, false, false, false};
    case Baseline::kH2f:
      return {"h2f", 2, true, false, false};
    case Baseline::kH3f12:
      return {"h3f12", 3, true, false, true};
    case Baseline::kH3lf:
      return {"h3lf", 3, true, true, false};
    case Baseline::kH5l:
      return {"h5l", 5, false, true, false};
    case Baseline::kH6l12:
      return {"h6l12", 6, false, true, true};
  }
  return {"?", 0, false, false, false};
}

bool IsHomographySolver(Baseline b) { return b == Baseline::kH5l || b == Baseline::kH6l12; }

int RunBaseline(Baseline b, const SyntheticPair& pair, StitchModels* out) {
  const Vec2* x1 = pair.x1.data();
  const Vec2* x2 = pair.x2.data();
  const double S = pair.prior.distortion_scale_px;
  switch (b) {
    case Baseline::kH2:
      return h2(pair.f1, pair.f2, x1, x2, out);
    case Baseline::kH2f:
      return h2f(x1, x2, out);
    case Baseline::kH3f12:
      return h3f12(x1, x2, out);
    case Baseline::kH3lf:
      return h3lf(S, x1, x2, out);
    case Baseline::kH5l:
      return h5l(S, x1, x2, out);
    case Baseline::kH6l12:
      return h6l12(S, S, x1, x2, static_cast<int>(pair.x1.size()), out);
  }
  return 0;
}

// Problem options per solver: distortion for the lambda solvers, a second focal (and distortion)
// for the varying ones; known-focal H2 gets different focals too.
SyntheticPairOptions OptionsFor(Baseline b, SyntheticPairOptions o, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> focal_ratio(0.6, 1.6), lambda(-0.5, -0.1);
  if (b == Baseline::kH2 || TraitsOf(b).varying) o.f2_px = o.f1_px * focal_ratio(rng);
  if (b == Baseline::kH5l || b == Baseline::kH3lf) o.lambda1 = o.lambda2 = -0.4;
  if (b == Baseline::kH6l12) {
    o.lambda1 = lambda(rng);
    o.lambda2 = lambda(rng);
  }
  o.num_points = TraitsOf(b).sample_size;
  return o;
}

bool ModelFinite(const StitchModel& m) {
  return m.R_2_from_1.allFinite() && m.H_2_from_1.allFinite() && std::isfinite(m.f1) &&
         std::isfinite(m.f2) && std::isfinite(m.lambda1) && std::isfinite(m.lambda2);
}

struct Errors {
  double rotation_deg = 1e9;
  double focal_relative = 0;
  double lambda_abs = 0;
  double Worst() const { return std::max({rotation_deg, focal_relative, lambda_abs}); }
};

// Errors of one model; homography solvers are read as rotations with the true focals (their
// focals are not estimated), so that H is checked as a whole.
Errors ErrorsOf(Baseline b, const StitchModel& m, const SyntheticPair& pair) {
  const BaselineTraits traits = TraitsOf(b);
  Errors e;
  Mat3 R = m.R_2_from_1;
  if (IsHomographySolver(b) && !RotationFromHomography(m.H_2_from_1, pair.f1, pair.f2, &R))
    return e;
  e.rotation_deg = RotationErrorDeg(R, pair.R_2_from_1);
  if (traits.estimates_focal) {
    e.focal_relative = std::abs(m.f1 - pair.f1) / pair.f1;
    e.focal_relative = std::max(e.focal_relative, std::abs(m.f2 - pair.f2) / pair.f2);
  }
  if (traits.estimates_lambda) {
    e.lambda_abs = std::max(std::abs(m.lambda1 - pair.lambda1), std::abs(m.lambda2 - pair.lambda2));
  }
  return e;
}

Errors BestErrors(Baseline b, const StitchModels& models, const SyntheticPair& pair) {
  Errors best;
  for (int i = 0; i < models.size; ++i) {
    const Errors e = ErrorsOf(b, models[i], pair);
    if (std::isfinite(e.Worst()) && e.Worst() < best.Worst()) best = e;
  }
  return best;
}

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

struct Stats {
  int problems = 0, with_solution = 0, nan_models = 0, max_solutions = 0;
  double success_rate = 0, focal_within_5pct = 0, lambda_within_0p05 = 0;
  double median_rotation_deg = 0, median_focal = 0, median_lambda = 0;
  std::string Summary() const {
    std::ostringstream s;
    s << "problems " << problems << ", with solution " << with_solution << ", success "
      << success_rate << ", median rotation " << median_rotation_deg << " deg, focal "
      << median_focal << ", lambda " << median_lambda << ", focal<5% " << focal_within_5pct
      << ", lambda<0.05 " << lambda_within_0p05 << ", max solutions " << max_solutions
      << ", nan models " << nan_models;
    return s.str();
  }
};

Stats RunProblems(Baseline b, const SyntheticPairOptions& base, int problems, std::uint64_t seed,
                  double success_threshold = 1e-6) {
  std::mt19937_64 rng(seed);
  const int sample = TraitsOf(b).sample_size;
  std::vector<double> rotation, focal, lambda;
  Stats s;
  int successes = 0, focal_ok = 0, lambda_ok = 0;
  StitchModels models;
  for (int p = 0; p < problems; ++p) {
    const SyntheticPair pair = MakeSyntheticPair(OptionsFor(b, base, rng), rng);
    if (static_cast<int>(pair.x1.size()) < sample) continue;
    ++s.problems;
    const int count = RunBaseline(b, pair, &models);
    EXPECT_EQ(count, models.size);
    s.max_solutions = std::max(s.max_solutions, count);
    for (int i = 0; i < models.size; ++i) s.nan_models += !ModelFinite(models[i]);
    s.with_solution += models.size > 0;
    const Errors e = BestErrors(b, models, pair);
    rotation.push_back(e.rotation_deg);
    focal.push_back(e.focal_relative);
    lambda.push_back(e.lambda_abs);
    successes += e.Worst() < success_threshold;
    focal_ok += e.rotation_deg < 1e8 && e.focal_relative < 0.05;
    lambda_ok += e.rotation_deg < 1e8 && e.lambda_abs < 0.05;
  }
  s.median_rotation_deg = Median(rotation);
  s.median_focal = Median(focal);
  s.median_lambda = Median(lambda);
  const double n = std::max(1, s.problems);
  s.success_rate = successes / n;
  s.focal_within_5pct = focal_ok / n;
  s.lambda_within_0p05 = lambda_ok / n;
  return s;
}

class BaselineTest : public ::testing::TestWithParam<Baseline> {
 protected:
  BaselineTraits traits() const { return TraitsOf(GetParam()); }
};

std::string BaselineName(const ::testing::TestParamInfo<Baseline>& info) {
  return TraitsOf(info.param).name;
}

TEST_P(BaselineTest, RecoversNoiseFreeProblemsToMachinePrecision) {
  const Stats s = RunProblems(GetParam(), SyntheticPairOptions{}, 10000, 21);
  SCOPED_TRACE(s.Summary());
  EXPECT_EQ(s.problems, 10000);
  EXPECT_EQ(s.nan_models, 0);
  EXPECT_GE(s.success_rate, 0.995);
  EXPECT_LT(s.median_rotation_deg, 1e-8);
  if (traits().estimates_focal) {
    EXPECT_LT(s.median_focal, 1e-10);
  }
  if (traits().estimates_lambda) {
    EXPECT_LT(s.median_lambda, 1e-9);
  }
}

// The limits are measured (4000 problems) with some margin. Minimal samples of more points with
// distortion unknown are far more sensitive to noise than the gravity solvers (the paper's Fig. 3b
// finds the same for H5lambda); robust estimation refines on all inliers (see the least squares
// test of h6l12 below).
struct NoiseLimits {
  double min_with_solution;
  double max_median_rotation_deg;
  double min_focal_within_5pct;   // Solvers estimating the focal.
  double min_lambda_within_0p05;  // Solvers estimating the distortion.
};

NoiseLimits NoiseLimitsOf(Baseline b) {
  switch (b) {
    case Baseline::kH2:
      return {1.0, 0.3, 0, 0};
    case Baseline::kH2f:
      return {0.97, 0.8, 0.75, 0};
    case Baseline::kH3f12:
      return {0.93, 1.2, 0.58, 0};
    case Baseline::kH3lf:  // Measured: 0.90, 3.3 deg, 0.36, 0.45 (the paper's Fig. 3b: very
      return {0.85, 4.5, 0.31, 0.40};  // sensitive to noise).
    case Baseline::kH5l:
      return {0.85, 5.0, 0, 0.45};
    case Baseline::kH6l12:
      return {0.9, 4.0, 0, 0.3};
  }
  return {};
}

TEST_P(BaselineTest, NoisyProblemsStayClose) {
  SyntheticPairOptions o;
  o.pixel_noise_px = 1.0;
  o.min_relative_yaw_deg = 10.0;  // As for the gravity solvers: the focal needs some rotation.
  const Stats s = RunProblems(GetParam(), o, 4000, 22);
  SCOPED_TRACE(s.Summary());
  const NoiseLimits limits = NoiseLimitsOf(GetParam());
  EXPECT_EQ(s.nan_models, 0);
  EXPECT_GE(static_cast<double>(s.with_solution) / s.problems, limits.min_with_solution);
  EXPECT_LT(s.median_rotation_deg, limits.max_median_rotation_deg);
  if (traits().estimates_focal) {
    EXPECT_GE(s.focal_within_5pct, limits.min_focal_within_5pct);
  }
  if (traits().estimates_lambda) {
    EXPECT_GE(s.lambda_within_0p05, limits.min_lambda_within_0p05);
  }
}

TEST_P(BaselineTest, DegenerateInputGivesNoSolution) {
  std::mt19937_64 rng(5);
  const SyntheticPair good = MakeSyntheticPair(OptionsFor(GetParam(), {}, rng), rng);
  StitchModels models;
  ASSERT_GT(RunBaseline(GetParam(), good, &models), 0);

  const auto expect_none = [&](const SyntheticPair& bad, const char* what) {
    SCOPED_TRACE(what);
    EXPECT_EQ(RunBaseline(GetParam(), bad, &models), 0);
    EXPECT_EQ(models.size, 0);
  };
  SyntheticPair bad = good;
  bad.x1[0] = Vec2(std::numeric_limits<double>::quiet_NaN(), 1.0);
  expect_none(bad, "NaN point");
  bad = good;
  bad.x2[1].y() = std::numeric_limits<double>::infinity();
  expect_none(bad, "infinite point");
  bad = good;
  for (int k = 1; k < traits().sample_size; ++k) {
    bad.x1[k] = bad.x1[0];
    bad.x2[k] = bad.x2[0];
  }
  expect_none(bad, "identical points");
  bad = good;
  for (Vec2& x : bad.x1) x.setZero();
  for (Vec2& x : bad.x2) x.setZero();
  expect_none(bad, "all points at the principal point");
}

TEST_P(BaselineTest, RotationAboutTheOpticalAxisStaysFinite) {
  // The focals are unobservable; whatever comes back must be finite.
  SyntheticPairOptions o;
  o.max_relative_yaw_deg = 0;
  o.roll1_deg = o.pitch1_deg = o.pitch2_deg = 0.0;
  o.roll2_deg = 20.0;
  const Stats s = RunProblems(GetParam(), o, 200, 23);
  SCOPED_TRACE(s.Summary());
  EXPECT_EQ(s.problems, 200);
  EXPECT_EQ(s.nan_models, 0);
}

INSTANTIATE_TEST_SUITE_P(AllBaselines, BaselineTest,
                         ::testing::Values(Baseline::kH2, Baseline::kH2f, Baseline::kH3f12,
                                           Baseline::kH3lf, Baseline::kH5l, Baseline::kH6l12),
                         BaselineName);

// Without distortion H3lambdaf must find lambda = 0 (the exact zero root of its resultant is not
// special-cased away).
TEST(H3lfTest, RecoversUndistortedProblems) {
  std::mt19937_64 rng(33);
  int successes = 0;
  constexpr int kProblems = 2000;
  StitchModels models;
  for (int p = 0; p < kProblems; ++p) {
    SyntheticPairOptions o;
    o.num_points = 3;
    const SyntheticPair pair = MakeSyntheticPair(o, rng);
    RunBaseline(Baseline::kH3lf, pair, &models);
    successes += BestErrors(Baseline::kH3lf, models, pair).Worst() < 1e-6;
  }
  EXPECT_GE(successes, 0.995 * kProblems);
}

// Degeneracies of its own: one point at the principal point (the resultant vanishes), no scale.
TEST(H3lfTest, PointAtThePrincipalPointOrNoScaleGivesNoSolution) {
  std::mt19937_64 rng(5);
  const SyntheticPair good = MakeSyntheticPair(OptionsFor(Baseline::kH3lf, {}, rng), rng);
  StitchModels models;
  ASSERT_GT(RunBaseline(Baseline::kH3lf, good, &models), 0);
  for (int i = 0; i < 3; ++i) {
    SyntheticPair bad = good;
    bad.x1[i].setZero();
    bad.x2[i].setZero();
    EXPECT_EQ(RunBaseline(Baseline::kH3lf, bad, &models), 0) << "point " << i;
  }
  SyntheticPair bad = good;
  bad.prior.distortion_scale_px = 0.0;
  EXPECT_EQ(RunBaseline(Baseline::kH3lf, bad, &models), 0);
}

TEST(H2Test, RejectsNonPositiveFocals) {
  const Vec2 x1[2] = {Vec2(10, 20), Vec2(-30, 5)}, x2[2] = {Vec2(12, 18), Vec2(-25, 9)};
  StitchModels models;
  EXPECT_EQ(h2(0.0, 1000.0, x1, x2, &models), 0);
  EXPECT_EQ(h2(1000.0, -1.0, x1, x2, &models), 0);
  EXPECT_EQ(h2(std::numeric_limits<double>::infinity(), 1000.0, x1, x2, &models), 0);
  EXPECT_EQ(models.size, 0);
  EXPECT_EQ(h2(1000.0, 1000.0, x1, x2, &models), 1);
}

TEST(H5lTest, FocalFromItsHomographyAsInThePaper) {
  // Sec. 4.1 extracts the focal of H5lambda's homography with Brown et al.'s method; ours is
  // FocalFromRotationHomography (h4.h).
  std::mt19937_64 rng(24);
  std::vector<double> focal;
  StitchModels models;
  for (int p = 0; p < 2000; ++p) {
    const SyntheticPair pair = MakeSyntheticPair(OptionsFor(Baseline::kH5l, {}, rng), rng);
    h5l(pair.prior.distortion_scale_px, pair.x1.data(), pair.x2.data(), &models);
    double best = 1e9;
    for (int i = 0; i < models.size; ++i) {
      double f;
      if (FocalFromRotationHomography(models[i].H_2_from_1, &f))
        best = std::min(best, std::abs(f - pair.f1) / pair.f1);
    }
    focal.push_back(best);
  }
  EXPECT_LT(Median(focal), 1e-8);
}

// H6lambda12 is also the non-minimal refinement of distorted pairs: on all 200 points of a problem.
TEST(H6l12Test, LeastSquaresOnManyPoints) {
  for (const double noise : {0.0, 1.0}) {
    SCOPED_TRACE(noise);
    std::mt19937_64 rng(25);
    std::vector<double> rotation, lambda;
    StitchModels models;
    for (int p = 0; p < 500; ++p) {
      SyntheticPairOptions o = OptionsFor(Baseline::kH6l12, {}, rng);
      o.num_points = 200;
      o.pixel_noise_px = noise;
      o.min_relative_yaw_deg = 10.0;
      const SyntheticPair pair = MakeSyntheticPair(o, rng);
      ASSERT_EQ(pair.x1.size(), 200u);
      h6l12(pair.prior.distortion_scale_px, pair.prior.Scale2(), pair.x1.data(), pair.x2.data(),
            200, &models);
      const Errors e = BestErrors(Baseline::kH6l12, models, pair);
      rotation.push_back(e.rotation_deg);
      lambda.push_back(e.lambda_abs);
    }
    const double median_rotation = Median(rotation), median_lambda = Median(lambda);
    SCOPED_TRACE(::testing::Message()
                 << "median rotation " << median_rotation << " deg, lambda " << median_lambda);
    if (noise == 0) {
      EXPECT_LT(median_rotation, 1e-8);
      EXPECT_LT(median_lambda, 1e-9);
      EXPECT_LT(*std::max_element(lambda.begin(), lambda.end()), 1e-6);
    } else {
      EXPECT_LT(median_rotation, 0.3);
      EXPECT_LT(median_lambda, 0.02);
    }
  }
}

}  // namespace
}  // namespace plumb::testing
