// Sturm-sequence root finder against polynomials of degree 1..8 built from known roots
// (expanded in long double), on fixed seeds.
#include "solvers/poly/sturm.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "tests/support/allocation_counter.h"
#include "tests/support/polynomial_roots.h"

namespace plumb::poly {
namespace {

using plumb::testing::Expand;
using plumb::testing::FindsPurePowerRoots;
using plumb::testing::FindsRealRootsBesideComplexPairs;
using plumb::testing::FindsSeparatedRealRoots;
using plumb::testing::RandomLead;
using plumb::testing::RootsMatch;
using plumb::testing::SeparatedRoots;
using plumb::testing::Tolerance;

// The distinct expected roots, each matched by exactly one returned root (sorted, no extras).
constexpr double kEps = std::numeric_limits<double>::epsilon();

// sum_k |c_k| |r|^k / |p'(r)|: how far a relative perturbation eps of the coefficients moves the
// simple root r, divided by eps (in long double).
double Conditioning(const std::vector<double>& c, double r) {
  long double scale = 0.0L, derivative = 0.0L;
  const long double x = r;
  for (int k = static_cast<int>(c.size()) - 1; k >= 0; --k) {
    scale = scale * std::abs(x) + std::abs(static_cast<long double>(c[k]));
    if (k > 0) derivative = derivative * x + k * static_cast<long double>(c[k]);
  }
  return static_cast<double>(scale / std::abs(derivative));
}

// As RootsMatch, with an absolute tolerance per expected root on top of the relative one.
::testing::AssertionResult RootsMatchEach(const double* found, int n, std::vector<double> expected,
                                          std::vector<double> absolute, double relative) {
  std::vector<int> order(expected.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return expected[a] < expected[b]; });
  if (n != static_cast<int>(expected.size())) {
    auto failure = ::testing::AssertionFailure();
    failure << "found " << n << " roots, expected " << expected.size() << ":";
    for (int i = 0; i < n; ++i) failure << " " << found[i];
    return failure;
  }
  for (int i = 0; i < n; ++i) {
    const double r = expected[order[i]];
    const double error = std::abs(found[i] - r);
    if (!(error <= Tolerance(relative, r) + absolute[order[i]])) {
      return ::testing::AssertionFailure() << "root " << r << " found as " << found[i];
    }
  }
  return ::testing::AssertionSuccess();
}

int Solve(const std::vector<double>& c, double* roots) {
  return SolveSturm(c.data(), static_cast<int>(c.size()) - 1, roots);
}

class SturmDegreeTest : public ::testing::TestWithParam<int> {};

TEST_P(SturmDegreeTest, RandomSeparatedRealRoots) {
  EXPECT_TRUE(FindsSeparatedRealRoots(&SolveSturm, GetParam(), 2000, 1000 + GetParam()));
}

TEST_P(SturmDegreeTest, PurePowersKeepTheirHugeRoots) {
  if (GetParam() < 2) GTEST_SKIP() << "a linear polynomial has its own rule";
  EXPECT_TRUE(FindsPurePowerRoots(&SolveSturm, GetParam()));
}

TEST_P(SturmDegreeTest, RealRootsMixedWithComplexPairs) {
  if (GetParam() < 2) GTEST_SKIP() << "no room for a pair";
  EXPECT_TRUE(FindsRealRootsBesideComplexPairs(&SolveSturm, GetParam(), 2000, 2000 + GetParam()));
}

TEST_P(SturmDegreeTest, RootAtZero) {
  const int degree = GetParam();
  std::mt19937_64 rng(3000 + degree);
  for (int trial = 0; trial < 500; ++trial) {
    std::vector<double> roots = SeparatedRoots(degree - 1, 4.0, 0.5, rng);
    if (std::any_of(roots.begin(), roots.end(), [](double r) { return std::abs(r) < 0.5; })) {
      continue;
    }
    roots.push_back(0.0);
    std::vector<double> c = Expand(roots, {}, RandomLead(rng));
    c[0] = 0.0;
    double found[kMaxSturmDegree];
    const int n = Solve(c, found);
    ASSERT_TRUE(RootsMatch(found, n, roots, 1e-9)) << "trial " << trial;
  }
}

TEST_P(SturmDegreeTest, LeadingCoefficientZeroDropsTheDegree) {
  const int degree = GetParam();
  std::vector<double> roots = {-3.0, -1.5, -0.25, 0.5, 1.25, 2.0, 3.5, 3.75};
  roots.resize(degree - 1);
  for (double lead : {0.0, 1e-20, -1e-17}) {
    std::vector<double> c = Expand(roots, {}, 2.0);
    c.push_back(lead);
    double found[kMaxSturmDegree];
    const int n = Solve(c, found);
    // Degree zero only for an exact zero, as in the closed forms: 2 + lead x has no other root for
    // its one to be negligible against (x^3 - r^3 with huge r must keep its root alike).
    const std::vector<double> expected =
        degree == 1 && lead != 0.0 ? std::vector<double>{-2.0 / lead} : roots;
    EXPECT_TRUE(RootsMatch(found, n, expected, 1e-12)) << "lead " << lead;
  }
}

TEST_P(SturmDegreeTest, ScalingTheCoefficientsKeepsTheRoots) {
  const int degree = GetParam();
  std::mt19937_64 rng(4000 + degree);
  for (int trial = 0; trial < 500; ++trial) {
    const std::vector<double> roots = SeparatedRoots(degree, 4.0, 0.5, rng);
    const std::vector<double> c = Expand(roots);
    double reference[kMaxSturmDegree];
    const int n = Solve(c, reference);
    ASSERT_TRUE(RootsMatch(reference, n, roots, 1e-9));
    // Decimal factors round every coefficient: the roots move by no more than that rounding
    // allows (conditioning), and stay within the tolerance of the truth.
    for (double factor : {1e-12, 1e12, -1e-280, 1e280}) {
      std::vector<double> scaled = c;
      for (double& v : scaled) v *= factor;
      double found[kMaxSturmDegree];
      const int m = Solve(scaled, found);
      ASSERT_TRUE(RootsMatch(found, m, roots, 1e-9)) << "factor " << factor;
      for (int i = 0; i < n; ++i) {
        EXPECT_NEAR(found[i], reference[i], Tolerance(1e-10, reference[i])) << factor;
      }
    }
    // Power-of-two factors are exact: bit-identical roots.
    for (double factor : {0x1p-900, 0x1p-40, -0x1p40, 0x1p900}) {
      std::vector<double> scaled = c;
      for (double& v : scaled) v *= factor;
      double found[kMaxSturmDegree];
      ASSERT_EQ(Solve(scaled, found), n) << "factor " << factor;
      for (int i = 0; i < n; ++i) EXPECT_EQ(found[i], reference[i]) << factor;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Degrees, SturmDegreeTest, ::testing::Range(1, kMaxSturmDegree + 1),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return "Degree" + std::to_string(info.param);
                         });

TEST(SturmTest, RejectsUnsupportedDegrees) {
  const double c[10] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
  double found[9];
  EXPECT_EQ(SolveSturm(c, 9, found), 0);
  EXPECT_EQ(SolveSturm(c, -1, found), 0);
  EXPECT_EQ(SolveSturm(c, 0, found), 0);
}

TEST(SturmTest, CloseRoots) {
  double found[kMaxSturmDegree];
  // Dyadic, so the coefficients are exact.
  const double delta = std::ldexp(1.0, -20);
  const std::vector<double> dyadic = {-3.0, -1.0, 1.0, 1.0 + delta, 2.5, 3.5};
  int n = Solve(Expand(dyadic), found);
  EXPECT_TRUE(RootsMatch(found, n, dyadic, 1e-9));
  const std::vector<double> near = {-2.0, 1.0, 1.0 + 1e-6, 3.0};
  n = Solve(Expand(near), found);
  EXPECT_TRUE(RootsMatch(found, n, near, 1e-8));
  // Two close pairs in one polynomial of degree 8.
  const std::vector<double> pairs = {-3.0, -2.0, -1.0, -1.0 + delta, 0.5, 2.0, 2.0 + delta, 3.0};
  n = Solve(Expand(pairs), found);
  EXPECT_TRUE(RootsMatch(found, n, pairs, 1e-9));
  // Random close pairs, 1e-6 to 1e-3 apart, among roots 0.5 apart. Near the ends of the spread
  // (all other roots on one side) a pair 1e-6 apart can be beyond what double coefficients
  // resolve: the expanded polynomial may even have a complex pair there. Such cases (the pair's
  // sensitivity to coefficient rounding, kappa * eps, above a 256th of the gap) are skipped, and
  // each root is checked to its own conditioning.
  std::mt19937_64 rng(5000);
  std::uniform_real_distribution<double> log_gap(-6.0, -3.0);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int degree = 2 + static_cast<int>(rng() % 7);
    std::vector<double> roots = SeparatedRoots(degree - 1, 4.0, 0.5, rng);
    const double gap = std::pow(10.0, log_gap(rng));
    roots.push_back(roots[0] + gap);
    const std::vector<double> c = Expand(roots);
    std::vector<double> tolerance;
    for (double r : roots) tolerance.push_back(16 * kEps * Conditioning(c, r));
    if (std::max(tolerance[0], tolerance.back()) > gap / 16) continue;
    ++checked;
    n = Solve(c, found);
    ASSERT_TRUE(RootsMatchEach(found, n, roots, tolerance, 1e-9)) << "trial " << trial;
  }
  EXPECT_GT(checked, 1800);
}

TEST(SturmTest, IntegerRootsOneToEight) {
  std::vector<double> roots;
  for (int i = 1; i <= 8; ++i) roots.push_back(i);
  double found[kMaxSturmDegree];
  const int n = Solve(Expand(roots), found);  // Coefficients exact (|c| <= 8!).
  EXPECT_TRUE(RootsMatch(found, n, roots, 1e-11));
}

TEST(SturmTest, RepeatedRootsAreReturnedOnce) {
  std::mt19937_64 rng(6000);
  for (int trial = 0; trial < 2000; ++trial) {
    const int degree = 2 + static_cast<int>(rng() % 7);
    const int multiplicity = 2 + static_cast<int>(rng() % std::min(2, degree - 1));  // 2 or 3
    std::vector<double> distinct = SeparatedRoots(degree - multiplicity + 1, 4.0, 0.5, rng);
    std::vector<double> roots = distinct;
    for (int k = 1; k < multiplicity; ++k) roots.push_back(distinct[0]);
    double found[kMaxSturmDegree];
    const int n = Solve(Expand(roots, {}, RandomLead(rng)), found);
    ASSERT_TRUE(RootsMatch(found, n, distinct, multiplicity == 2 ? 1e-5 : 1e-4))
        << "trial " << trial << " degree " << degree << " multiplicity " << multiplicity << " root "
        << distinct[0];
  }
  // Exact cases: (x - 1)^2 (x - 2), (x + 1)^3 (x - 2)^2 (x - 3), (x - 0.5)^8.
  double found[kMaxSturmDegree];
  int n = Solve(Expand({1.0, 1.0, 2.0}), found);
  EXPECT_TRUE(RootsMatch(found, n, {1.0, 2.0}, 1e-12));
  n = Solve(Expand({-1.0, -1.0, -1.0, 2.0, 2.0, 3.0}), found);
  EXPECT_TRUE(RootsMatch(found, n, {-1.0, 2.0, 3.0}, 1e-12));
  n = Solve(Expand({0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5}), found);
  EXPECT_TRUE(RootsMatch(found, n, {0.5}, 1e-12));
}

TEST(SturmTest, RepeatedRootAtZero) {
  // x^3 (x - 1)(x + 2): zero returned once.
  double found[kMaxSturmDegree];
  const std::vector<double> c = {0.0, 0.0, 0.0, -2.0, 1.0, 1.0};
  const int n = Solve(c, found);
  EXPECT_TRUE(RootsMatch(found, n, {-2.0, 0.0, 1.0}, 1e-14));
}

TEST(SturmTest, RootsOfVeryDifferentMagnitudes) {
  const std::vector<double> roots = {-1e4, -1.0, 1e-4, 1e3};
  double found[kMaxSturmDegree];
  const int n = Solve(Expand(roots), found);
  ASSERT_EQ(n, 4);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(found[i], roots[i], 1e-12 * std::abs(roots[i]));
}

TEST(SturmTest, NearlyBinomialPolynomials) {
  // x^n - r^n with its complex roots turned off the n-th roots of r^n by up to 1e-9..1e-3 radians:
  // the middle coefficients are that small against the outer ones, and the chain meets remainders
  // whose roots lie far beyond the root bound. The real roots (r, and -r for even n) stay exact.
  std::mt19937_64 rng(7100);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  constexpr double kPi = 3.14159265358979323846;
  for (int n = 2; n <= kMaxSturmDegree; ++n) {
    for (double turn : {1e-9, 1e-6, 1e-3}) {
      for (int trial = 0; trial < 300; ++trial) {
        const double r = std::exp2(8.0 * unit(rng) - 4.0) * (unit(rng) < 0.5 ? -1.0 : 1.0);
        std::vector<double> real = {r};
        if (n % 2 == 0) real.push_back(-r);
        std::vector<std::complex<double>> pairs;
        for (int k = 1; 2 * k < n; ++k) {
          const double angle = 2.0 * kPi * k / n + turn * (2.0 * unit(rng) - 1.0);
          pairs.push_back(std::polar(std::abs(r), angle) * (r < 0 ? -1.0 : 1.0));
        }
        double found[kMaxSturmDegree];
        const int count = Solve(Expand(real, pairs, RandomLead(rng)), found);
        ASSERT_TRUE(RootsMatch(found, count, real, 1e-12))
            << "degree " << n << ", turn " << turn << ", r " << r << ", trial " << trial;
      }
    }
  }
}

TEST(SturmTest, NearlyTrinomialQuartics) {
  // x^4 + c1 x + c0 with both real roots inside the bound and tiny x^3, x^2 terms (the complex
  // pair moved off the exact trinomial by 1e-9..1e-4 relative): the second element of the chain
  // has a root far beyond the bound, the next quotient is huge, and the recurrence would compute
  // p_1 from it by cancellation.
  std::mt19937_64 rng(7200);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int tested = 0;
  for (double move : {1e-9, 1e-6, 1e-4}) {
    while (tested < 300) {
      const double r1 = 4.0 * unit(rng) - 2.0, r2 = 4.0 * unit(rng) - 2.0;
      // Roots r1, r2, u +- i v with 2 u + r1 + r2 = 0 and no x^2 term: v^2 as below.
      const double sum = r1 + r2, v2 = 0.75 * sum * sum - r1 * r2;
      if (std::abs(r1 - r2) < 0.1 || !(v2 > 0.01)) continue;
      const double u = -0.5 * sum * (1.0 + move * (2.0 * unit(rng) - 1.0));
      const double v = std::sqrt(v2) * (1.0 + move * (2.0 * unit(rng) - 1.0));
      double found[kMaxSturmDegree];
      const int n = Solve(Expand({r1, r2}, {{u, v}}, RandomLead(rng)), found);
      ASSERT_TRUE(RootsMatch(found, n, {r1, r2}, 1e-12))
          << "roots " << r1 << ", " << r2 << ", move " << move;
      ++tested;
    }
    tested = 0;
  }
}

TEST(SturmTest, NeverAllocates) {
  std::mt19937_64 rng(7000);
  std::normal_distribution<double> normal;
  std::vector<double> c(9 * 1000);
  for (double& v : c) v = normal(rng);
  double roots[kMaxSturmDegree];
  int total = 0;
  const long before = plumb::testing::AllocationCount();
  for (size_t i = 0; i < c.size(); i += 9) {
    for (int degree = 1; degree <= kMaxSturmDegree; ++degree) {
      total += SolveSturm(&c[i], degree, roots);
    }
  }
  EXPECT_EQ(plumb::testing::AllocationCount() - before, 0);
  EXPECT_GT(total, 0);
}

}  // namespace
}  // namespace plumb::poly
