// SolveByCriticalPoints against polynomials of degree 2..6 built from known roots (expanded in
// long double), on fixed seeds, and against SolveSturm on the same inputs.
#include <gtest/gtest.h>

#include <cmath>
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

INSTANTIATE_TEST_SUITE_P(Degrees, CriticalPointsTest, ::testing::Values(2, 3, 4, 5, 6));

}  // namespace
}  // namespace plumb::poly
