// SolveByCriticalPoints against polynomials of degree 2..6 built from known roots (expanded in
// long double), on fixed seeds, and against SolveSturm on the same inputs; SolveByCriticalPointsIn
// against the known roots inside given intervals.
#include <gtest/gtest.h>

#include <algorithm>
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
using plumb::testing::FindsPurePowerRoots;
using plumb::testing::FindsRealRootsBesideComplexPairs;
using plumb::testing::FindsSeparatedRealRoots;
using plumb::testing::RandomComplex;
using plumb::testing::RandomLead;
using plumb::testing::RootsMatch;
using plumb::testing::SeparatedRoots;

int Solve(const std::vector<double>& c, double* roots) {
  return SolveByCriticalPoints(c.data(), static_cast<int>(c.size()) - 1, roots);
}

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// SolveByCriticalPointsIn must find the same roots as SolveByCriticalPoints, only those Inside.
int SolveIn(const std::vector<double>& c, const std::vector<OpenInterval>& intervals,
            double* roots) {
  return SolveByCriticalPointsIn(c.data(), static_cast<int>(c.size()) - 1, intervals.data(),
                                 static_cast<int>(intervals.size()), roots);
}

std::vector<double> Inside(const std::vector<double>& roots,
                           const std::vector<OpenInterval>& intervals) {
  std::vector<double> inside;
  for (double r : roots) {
    for (const OpenInterval& in : intervals) {
      if (r > in.lo && r < in.hi) inside.push_back(r);
    }
  }
  return inside;
}

class CriticalPointsTest : public ::testing::TestWithParam<int> {};

TEST_P(CriticalPointsTest, RandomSeparatedRealRoots) {
  EXPECT_TRUE(FindsSeparatedRealRoots(&SolveByCriticalPoints, GetParam(), 2000, 100 + GetParam()));
}

TEST_P(CriticalPointsTest, RealRootsMixedWithComplexPairs) {
  EXPECT_TRUE(
      FindsRealRootsBesideComplexPairs(&SolveByCriticalPoints, GetParam(), 2000, 200 + GetParam()));
}

TEST_P(CriticalPointsTest, PurePowersKeepTheirHugeRoots) {
  EXPECT_TRUE(FindsPurePowerRoots(&SolveByCriticalPoints, GetParam()));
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
  // Restricted: the zero root only where an interval holds it; invalid interval lists.
  const std::vector<OpenInterval> around_zero = {{-0.5, 0.5}}, beside_zero = {{0.0, 0.5}};
  EXPECT_TRUE(RootsMatch(found, SolveIn(c, around_zero, found), {0.0}, 1e-12));
  EXPECT_EQ(SolveIn(c, beside_zero, found), 0);  // Open: 0 is not inside (0, 0.5).
  EXPECT_EQ(SolveIn(c, {}, found), 0);           // No intervals, no roots.
  const std::vector<OpenInterval> too_many(kMaxOpenIntervals + 1, OpenInterval{-1.0, 1.0});
  EXPECT_EQ(SolveIn(c, too_many, found), 0);
  EXPECT_EQ(SolveByCriticalPointsIn(c.data(), degree, nullptr, 1, found), 0);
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

// 1 to 4 ascending disjoint intervals with ends in [-5, 5], each end at least 0.05 from every root
// (so that which side a root is on is never in doubt); the first may start at -infinity and the
// last end at +infinity.
std::vector<OpenInterval> RandomIntervals(const std::vector<double>& roots, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> end(-5.0, 5.0);
  const int count = 1 + static_cast<int>(rng() % 4);
  std::vector<double> ends;
  while (static_cast<int>(ends.size()) < 2 * count) {
    const double x = end(rng);
    bool clear = true;
    for (double r : roots) clear = clear && std::abs(x - r) > 0.05;
    for (double e : ends) clear = clear && x != e;
    if (clear) ends.push_back(x);
  }
  std::sort(ends.begin(), ends.end());
  if (rng() % 3 == 0) ends.front() = -kInfinity;
  if (rng() % 3 == 0) ends.back() = kInfinity;
  std::vector<OpenInterval> intervals;
  for (int i = 0; i < count; ++i) intervals.push_back({ends[2 * i], ends[2 * i + 1]});
  return intervals;
}

TEST_P(CriticalPointsTest, OnlyTheRootsInsideTheIntervals) {
  const int degree = GetParam();
  std::mt19937_64 rng(600 + degree);
  int some_outside = 0, some_inside = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    // Half the trials with a complex pair among the roots.
    const int pairs = degree >= 3 && trial % 2 == 1 ? 1 : 0;
    const std::vector<double> roots = SeparatedRoots(degree - 2 * pairs, 4.0, 0.5, rng);
    std::vector<std::complex<double>> complex;
    if (pairs == 1) complex.push_back(RandomComplex(4.0, 0.2, rng));
    const std::vector<double> c = Expand(roots, complex, RandomLead(rng));
    const std::vector<OpenInterval> intervals = RandomIntervals(roots, rng);
    const std::vector<double> expected = Inside(roots, intervals);
    some_outside += expected.size() < roots.size();
    some_inside += !expected.empty();
    double found[kMaxCriticalPointDegree];
    ASSERT_TRUE(RootsMatch(found, SolveIn(c, intervals, found), expected, 1e-9))
        << "trial " << trial;
  }
  // The intervals both drop and keep roots in most trials.
  EXPECT_GT(some_outside, 1000);
  EXPECT_GT(some_inside, 1000);
}

// An interval around close or double roots holds more than one, which Descartes' rule cannot
// split off in two halvings: the critical points take over there, beside intervals it does solve.
TEST_P(CriticalPointsTest, CloseAndDoubleRootsInsideAnInterval) {
  const int degree = GetParam();
  if (degree < 5) return;  // The closed forms answer below degree 5 (closed_form_test).
  std::mt19937_64 rng(700 + degree);
  for (int trial = 0; trial < 500; ++trial) {
    const std::vector<double> roots = SeparatedRoots(degree - 1, 4.0, 0.5, rng);
    // One interval around roots[0] and its companion, one around each other root.
    std::vector<double> sorted = roots;
    std::sort(sorted.begin(), sorted.end());
    std::vector<OpenInterval> intervals;
    for (double r : sorted) intervals.push_back({r - 0.2, r + 0.2});
    for (const double companion : {roots[0] + 1e-4, roots[0]}) {
      std::vector<double> all = roots;
      all.push_back(companion);
      double found[kMaxCriticalPointDegree];
      const int n = SolveIn(Expand(all, {}, RandomLead(rng)), intervals, found);
      ASSERT_TRUE(RootsMatch(found, n, all, 1e-6))
          << (companion == roots[0] ? "double" : "close") << ", trial " << trial;
    }
  }
}

TEST_P(CriticalPointsTest, WholeLineAgreesWithTheUnrestrictedSolver) {
  const int degree = GetParam();
  std::mt19937_64 rng(800 + degree);
  const std::vector<OpenInterval> whole = {{-kInfinity, kInfinity}};
  for (int trial = 0; trial < 500; ++trial) {
    const std::vector<double> roots = SeparatedRoots(degree, 4.0, 0.5, rng);
    const std::vector<double> c = Expand(roots, {}, RandomLead(rng));
    double found[kMaxCriticalPointDegree];
    ASSERT_TRUE(RootsMatch(found, SolveIn(c, whole, found), roots, 1e-9)) << "trial " << trial;
  }
}

// The roots solved by Descartes' rule alone (one in each interval, where p need not be monotone:
// the intervals are wide) come back to full precision, as in WellConditionedRootsToFullPrecision.
TEST(CriticalPointsPrecisionTest, RootsAloneInTheirIntervalsToFullPrecision) {
  const std::vector<double> roots = {-3.0, -1.5, -0.25, 0.5, 2.0, 3.5};
  const std::vector<OpenInterval> intervals = {
      {-kInfinity, -2.0}, {-1.75, -0.5}, {-0.125, 1.75}, {2.75, kInfinity}};
  const std::vector<double> expected = {-3.0, -1.5, 0.5, 3.5};
  std::mt19937_64 rng(1000);
  for (int trial = 0; trial < 20; ++trial) {
    const double scale = std::ldexp(1.0, static_cast<int>(rng() % 21) - 10);  // Exact.
    std::vector<double> scaled = roots;
    for (double& r : scaled) r *= scale;
    std::vector<OpenInterval> scaled_intervals = intervals;
    for (OpenInterval& in : scaled_intervals) in = {in.lo * scale, in.hi * scale};
    double found[kMaxCriticalPointDegree];
    const int n = SolveIn(Expand(scaled, {}, 1.0), scaled_intervals, found);
    ASSERT_EQ(n, static_cast<int>(expected.size()));
    for (int i = 0; i < n; ++i) {
      const double root = expected[i] * scale;
      EXPECT_LE(std::abs(found[i] - root), 8.0 * 0x1p-52 * std::abs(root))
          << "root " << root << " found " << found[i];
    }
  }
}

// A tiny root beside roots of order one (a yaw near zero beside others): the last step onto it is
// as long as the root is far from it, so that step's own rounding, relative to the step, must be
// below the error the stop promises relative to the root. To full precision, on the whole line
// and in intervals.
TEST(CriticalPointsPrecisionTest, ATinyRootBesideRootsOfOrderOneToFullPrecision) {
  const std::vector<std::vector<double>> others = {
      {-3.0, -1.5, 0.5, 2.0, 3.5}, {-2.0, 0.75, 1.25, 5.0}, {-1.25, -0.625, 1.5, 2.5, 4.0}};
  std::mt19937_64 rng(1100);
  for (const std::vector<double>& roots : others) {
    for (int trial = 0; trial < 40; ++trial) {
      const double tiny = std::ldexp(rng() % 2 ? 1.0 : -1.0, -20 - static_cast<int>(rng() % 110));
      std::vector<double> all = roots;
      all.push_back(tiny);
      const std::vector<double> c = Expand(all, {}, 1.0);
      const std::vector<OpenInterval> near_zero = {{-0.25, 0.25}};
      double found[kMaxCriticalPointDegree];
      for (int in_interval = 0; in_interval < 2; ++in_interval) {
        const int n = in_interval ? SolveIn(c, near_zero, found) : Solve(c, found);
        double best = kInfinity;
        for (int i = 0; i < n; ++i) best = std::min(best, std::abs(found[i] - tiny));
        EXPECT_LE(best, 8.0 * 0x1p-52 * std::abs(tiny))
            << "tiny root " << tiny << (in_interval ? " in (-0.25, 0.25)" : " on the whole line");
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Degrees, CriticalPointsTest, ::testing::Values(2, 3, 4, 5, 6));

}  // namespace
}  // namespace plumb::poly
