// H3lambdaf on the synthetic set-up of the paper's Sec. 4.1 (points in [-3,3]^2 x [4,6], pure
// rotation, f = 1000 px, lambda = -0.4): exact recovery, noise, degeneracy, no allocation.
#include "solvers/h3lf.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/allocation_counter.h"
#include "tests/support/synthetic.h"

namespace plumb::testing {
namespace {

constexpr double kLambda = -0.4;

SyntheticPairOptions PaperOptions() {
  SyntheticPairOptions o;
  o.lambda1 = o.lambda2 = kLambda;
  return o;
}

int Solve(const SyntheticPair& pair, StitchModels* out) {
  return h3lf(pair.prior.distortion_scale_px, pair.x1.data(), pair.x2.data(), out);
}

bool ModelFinite(const StitchModel& m) {
  return m.R_2_from_1.allFinite() && m.H_2_from_1.allFinite() && std::isfinite(m.f1) &&
         std::isfinite(m.f2) && std::isfinite(m.lambda1) && std::isfinite(m.lambda2);
}

struct Errors {
  double rotation_deg = 1e9;
  double focal_relative = 1e9;
  double lambda_abs = 1e9;
  double Worst() const { return std::max({rotation_deg, focal_relative, lambda_abs}); }
};

// Errors of the returned model closest to the truth (all 1e9 when none returned).
Errors BestErrors(const StitchModels& models, const SyntheticPair& pair) {
  Errors best;
  for (int i = 0; i < models.size; ++i) {
    const StitchModel& m = models[i];
    Errors e;
    e.rotation_deg = RotationErrorDeg(m.R_2_from_1, pair.R_2_from_1);
    e.focal_relative = std::max(std::abs(m.f1 - pair.f1), std::abs(m.f2 - pair.f2)) / pair.f1;
    e.lambda_abs = std::max(std::abs(m.lambda1 - pair.lambda1), std::abs(m.lambda2 - pair.lambda2));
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
  int problems = 0, with_solution = 0, nan_models = 0, max_solutions = 0, solutions = 0;
  double success_rate = 0, focal_within_5pct = 0, lambda_within_0p05 = 0;
  double median_rotation_deg = 0, median_focal = 0, median_lambda = 0;
  std::string Summary() const {
    std::ostringstream s;
    s << "problems " << problems << ", with solution " << with_solution << ", success "
      << success_rate << ", median rotation " << median_rotation_deg << " deg, focal "
      << median_focal << ", lambda " << median_lambda << ", focal<5% " << focal_within_5pct
      << ", lambda<0.05 " << lambda_within_0p05 << ", solutions per problem "
      << static_cast<double>(solutions) / std::max(1, problems) << ", max solutions "
      << max_solutions << ", nan models " << nan_models;
    return s.str();
  }
};

Stats RunProblems(const SyntheticPairOptions& base, int problems, std::uint64_t seed,
                  double success_threshold = 1e-6) {
  std::mt19937_64 rng(seed);
  SyntheticPairOptions o = base;
  o.num_points = 3;
  std::vector<double> rotation, focal, lambda;
  Stats s;
  int successes = 0, focal_ok = 0, lambda_ok = 0;
  StitchModels models;
  for (int p = 0; p < problems; ++p) {
    const SyntheticPair pair = MakeSyntheticPair(o, rng);
    if (pair.x1.size() < 3) continue;
    ++s.problems;
    const int count = Solve(pair, &models);
    EXPECT_EQ(count, models.size);
    s.max_solutions = std::max(s.max_solutions, count);
    s.solutions += count;
    for (int i = 0; i < models.size; ++i) s.nan_models += !ModelFinite(models[i]);
    s.with_solution += models.size > 0;
    const Errors e = BestErrors(models, pair);
    rotation.push_back(e.rotation_deg);
    focal.push_back(e.focal_relative);
    lambda.push_back(e.lambda_abs);
    successes += e.Worst() < success_threshold;
    focal_ok += e.focal_relative < 0.05;
    lambda_ok += e.lambda_abs < 0.05;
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

// 10,000 problems take about a second in Release.
TEST(H3lfTest, RecoversNoiseFreeProblemsToMachinePrecision) {
  const Stats s = RunProblems(PaperOptions(), 10000, 31);
  SCOPED_TRACE(s.Summary());
  EXPECT_EQ(s.problems, 10000);
  EXPECT_EQ(s.nan_models, 0);
  EXPECT_GE(s.success_rate, 0.995);
  EXPECT_LT(s.median_rotation_deg, 1e-8);
  EXPECT_LT(s.median_focal, 1e-10);
  EXPECT_LT(s.median_lambda, 1e-9);
  EXPECT_LE(s.max_solutions, StitchModels::kCapacity);
}

// Without distortion the solver must find lambda = 0 (the exact zero root of the resultant is
// not special-cased away).
TEST(H3lfTest, RecoversUndistortedProblems) {
  SyntheticPairOptions o = PaperOptions();
  o.lambda1 = o.lambda2 = 0.0;
  const Stats s = RunProblems(o, 2000, 33);
  SCOPED_TRACE(s.Summary());
  EXPECT_EQ(s.nan_models, 0);
  EXPECT_GE(s.success_rate, 0.995);
  EXPECT_LT(s.median_lambda, 1e-9);
}

// Measured on 4000 problems (with solution 0.90, median rotation 3.3 deg, median focal error
// 8.9%, focal within 5% 0.36, lambda within 0.05 0.45); the limits leave some margin. Three
// points with focal and distortion unknown are very sensitive to noise, as the paper's Fig. 3b
// finds for H3lambdaf; robust estimation refines on all inliers.
TEST(H3lfTest, NoisyProblemsStayClose) {
  SyntheticPairOptions o = PaperOptions();
  o.pixel_noise_px = 1.0;
  o.min_relative_yaw_deg = 10.0;  // As for the other focal solvers: the focal needs some rotation.
  const Stats s = RunProblems(o, 4000, 32);
  SCOPED_TRACE(s.Summary());
  EXPECT_EQ(s.nan_models, 0);
  EXPECT_GE(static_cast<double>(s.with_solution) / s.problems, 0.85);
  EXPECT_LT(s.median_rotation_deg, 4.5);
  EXPECT_LT(s.median_focal, 0.12);
  EXPECT_GE(s.focal_within_5pct, 0.31);
  EXPECT_GE(s.lambda_within_0p05, 0.40);
}

TEST(H3lfTest, DegenerateInputGivesNoSolution) {
  std::mt19937_64 rng(5);
  SyntheticPairOptions o = PaperOptions();
  o.num_points = 3;
  const SyntheticPair good = MakeSyntheticPair(o, rng);
  StitchModels models;
  ASSERT_GT(Solve(good, &models), 0);

  const auto expect_none = [&](const SyntheticPair& bad, const char* what) {
    SCOPED_TRACE(what);
    EXPECT_EQ(Solve(bad, &models), 0);
    EXPECT_EQ(models.size, 0);
  };
  SyntheticPair bad = good;
  bad.x1[0] = Vec2(std::numeric_limits<double>::quiet_NaN(), 1.0);
  expect_none(bad, "NaN point");
  bad = good;
  bad.x2[1].y() = std::numeric_limits<double>::infinity();
  expect_none(bad, "infinite point");
  bad = good;
  bad.x1[2] = bad.x1[1];
  bad.x2[2] = bad.x2[1];
  expect_none(bad, "two identical points");
  bad = good;
  bad.x1[1] = bad.x1[2] = bad.x1[0];
  bad.x2[1] = bad.x2[2] = bad.x2[0];
  expect_none(bad, "three identical points");
  for (int i = 0; i < 3; ++i) {
    bad = good;
    bad.x1[i].setZero();
    bad.x2[i].setZero();
    expect_none(bad, "a point at the principal point");
  }
  bad = good;
  for (Vec2& x : bad.x1) x.setZero();
  for (Vec2& x : bad.x2) x.setZero();
  expect_none(bad, "all points at the principal point");
  bad = good;
  bad.prior.distortion_scale_px = 0.0;
  expect_none(bad, "no distortion scale");
}

TEST(H3lfTest, RotationAboutTheOpticalAxisStaysFinite) {
  // The focal is unobservable; whatever comes back must be finite.
  SyntheticPairOptions o = PaperOptions();
  o.max_relative_yaw_deg = 0;
  o.roll1_deg = o.pitch1_deg = o.pitch2_deg = 0.0;
  o.roll2_deg = 20.0;
  const Stats s = RunProblems(o, 500, 34);
  SCOPED_TRACE(s.Summary());
  EXPECT_EQ(s.problems, 500);
  EXPECT_EQ(s.nan_models, 0);
}

// RANSAC calls the solver millions of times: it must not touch the heap.
TEST(H3lfTest, NeverAllocates) {
  std::mt19937_64 rng(7);
  std::vector<SyntheticPair> problems;
  for (int p = 0; p < 300; ++p) {
    SyntheticPairOptions o = PaperOptions();
    o.lambda1 = o.lambda2 = p % 3 ? kLambda : 0.0;
    o.pixel_noise_px = p % 4 ? 1.0 : 0.0;
    o.num_points = 3;
    problems.push_back(MakeSyntheticPair(o, rng));
  }
  int solutions = 0;
  StitchModels models;
  const long before = AllocationCount();
  for (const SyntheticPair& pair : problems) solutions += Solve(pair, &models);
  EXPECT_EQ(AllocationCount() - before, 0);
  EXPECT_GT(solutions, 0);  // The calls did run.
}

}  // namespace
}  // namespace plumb::testing
