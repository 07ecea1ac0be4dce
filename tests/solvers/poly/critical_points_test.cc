// SolveByCriticalPoints against polynomials of degree 2..6 built from known roots (expanded in
// long double), on fixed seeds, and against SolveSturm on the same inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <limits>
#include <random>
#include <vector>

#include "solvers/poly/sturm.h"
#include "tests/support/polynomial_roots.h"

namespace plumb::poly {
namespace {

using plumb::testing::Expand;
using plumb::testing::FindsRealRootsBesideComplexPairs;
using plumb::testing::FindsSeparatedRealRoots;
using plumb::testing::RandomLead;
using plumb::testing::RootsMatch;
using plumb::testing::SeparatedRoots;

int Solve(const std::vector<double>& c, double* roots) {
  return SolveByCriticalPoints(c.data(), static_cast<int>(c.size()) - 1, roots);
}

class CriticalPointsTest : public ::testing::TestWithParam<int> {};

TEST_P(CriticalPointsTest, RandomSeparatedRealRoots) {
  EXPECT_TRUE(FindsSeparatedRealRoots(&SolveByCriticalPoints, GetParam(), 2000, 100 + GetParam()));
}

TEST_P(CriticalPointsTest, RealRootsMixedWithComplexPairs) {
  EXPECT_TRUE(
      FindsRealRootsBesideComplexPairs(&SolveByCriticalPoints, GetParam(), 2000, 200 + GetParam()));
}

TEST_P(CriticalPointsTest, CloseAndDoubleRoots) {
  const int degree = GetParam();
  std::mt19937_64 rng(300 + degree);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<double> roots = SeparatedRoots(degree - 1, 4.0, 0.5, rng);
    // A pair 1e-4 apart (both found), then an exact double root (found once).
    std::vector<double> close = roots;
    close.push_back(roots[0] + 1e-4);
    double found[kMaxCriticalPointDegree];
    int n = Solve(Expand(close, {}, RandomLead(rng)), found);
    ASSERT_TRUE(RootsMatch(found, n, close, 1e-6)) << "close, trial " << trial;
    // The closed forms (degree <= 4) promise a repeated root at least once: closed_form_test.
    if (degree < 5) continue;
    std::vector<double> twice = roots;
    twice.push_back(roots[0]);
    n = Solve(Expand(twice, {}, RandomLead(rng)), found);
    ASSERT_TRUE(RootsMatch(found, n, twice, 1e-6)) << "double, trial " << trial;
  }
}

TEST_P(CriticalPointsTest, RootAtZeroAndInvalidInput) {
  const int degree = GetParam();
  std::mt19937_64 rng(400 + degree);
  std::vector<double> roots = SeparatedRoots(degree - 1, 4.0, 0.5, rng);
  for (double& r : roots) r += r > 0 ? 1.0 : -1.0;  // Away from zero.
  roots.push_back(0.0);
  std::vector<double> c = Expand(roots, {}, 1.0);
  c[0] = 0.0;
  double found[kMaxCriticalPointDegree];
  EXPECT_TRUE(RootsMatch(found, Solve(c, found), roots, 1e-9));
  c[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(Solve(c, found), 0);
  EXPECT_EQ(SolveByCriticalPoints(c.data(), 7, found), 0);  // Beyond the supported degree.
}

// The iteration stops on an estimate of the error left (no last evaluation): the roots must still
// come back to full precision. Exact coefficients (small dyadic roots), so the true roots are the
// ones given, well conditioned; a few ulps allowed.
TEST(CriticalPointsPrecisionTest, WellConditionedRootsToFullPrecision) {
  const std::vector<std::vector<double>> cases = {
      {-3.0, -1.5, -0.25, 0.5, 2.0, 3.5}, {-2.0, -1.0, 0.75, 1.25, 5.0}, {-6.0, 0.125, 1.0, 4.0}};
  std::mt19937_64 rng(500);
  for (const std::vector<double>& roots : cases) {
    for (int trial = 0; trial < 20; ++trial) {
      const double scale = std::ldexp(1.0, static_cast<int>(rng() % 21) - 10);  // Exact.
      std::vector<double> scaled = roots;
      for (double& r : scaled) r *= scale;
      // Complex pairs fill the degree up to 6 (a quintic or sextic in every case).
      std::vector<std::complex<double>> pairs;
      if (scaled.size() <= 4) pairs.push_back({0.5 * scale, 2.0 * scale});
      const std::vector<double> c = Expand(scaled, pairs, 1.0);
      double found[kMaxCriticalPointDegree];
      const int n = Solve(c, found);
      ASSERT_EQ(n, static_cast<int>(scaled.size()));
      for (int i = 0; i < n; ++i) {
        EXPECT_LE(std::abs(found[i] - scaled[i]), 8.0 * 0x1p-52 * std::abs(scaled[i]))
            << "root " << scaled[i] << " found " << found[i];
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Degrees, CriticalPointsTest, ::testing::Values(2, 3, 4, 5, 6));

}  // namespace
}  // namespace plumb::poly
