// Closed-form quadratic, cubic and quartic root finders against polynomials built from known
// roots (expanded in long double), on fixed seeds.
#include "solvers/poly/closed_form.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <limits>
#include <new>
#include <random>
#include <vector>

#include "solvers/poly/sturm.h"
#include "tests/support/allocation_counter.h"
#include "tests/support/polynomial_roots.h"

namespace plumb::poly {
namespace {

using Complex = std::complex<double>;
using plumb::testing::Expand;
using plumb::testing::RandomComplex;
using plumb::testing::RandomLead;
using plumb::testing::SeparatedRoots;
using plumb::testing::Tolerance;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Every expected root is matched by a returned one and every returned root is near an expected
// one; with exact_count the number returned equals the number of distinct expected roots.
::testing::AssertionResult RootsMatch(const double* found, int n, std::vector<double> expected,
                                      double relative, bool exact_count = true) {
  std::sort(expected.begin(), expected.end());
  expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
  for (int i = 1; i < n; ++i) {
    if (found[i] < found[i - 1]) return ::testing::AssertionFailure() << "roots not sorted";
  }
  if (exact_count && n != static_cast<int>(expected.size())) {
    return ::testing::AssertionFailure() << "found " << n << " roots, expected " << expected.size();
  }
  for (double r : expected) {
    double best = kInf;
    for (int i = 0; i < n; ++i) best = std::min(best, std::abs(found[i] - r));
    if (!(best <= Tolerance(relative, r))) {
      return ::testing::AssertionFailure() << "root " << r << " missed by " << best;
    }
  }
  for (int i = 0; i < n; ++i) {
    double best = kInf;
    for (double r : expected) best = std::min(best, std::abs(found[i] - r));
    if (!(best <= Tolerance(relative, found[i]))) {
      return ::testing::AssertionFailure() << "extra root " << found[i];
    }
  }
  return ::testing::AssertionSuccess();
}

int Solve(const std::vector<double>& c, double* roots) {
  switch (c.size()) {
    case 3:
      return SolveQuadratic(c.data(), roots);
    case 4:
      return SolveCubic(c.data(), roots);
    case 5:
      return SolveQuartic(c.data(), roots);
  }
  ADD_FAILURE() << "bad degree";
  return 0;
}

// ------------------------------------------------------------------------------------------------
// Shared cases, parameterised on the degree.

class ClosedFormTest : public ::testing::TestWithParam<int> {};

TEST_P(ClosedFormTest, RandomSeparatedRealRoots) {
  const int degree = GetParam();
  std::mt19937_64 rng(100 + degree);
  std::uniform_real_distribution<double> log_scale(-3.0, 3.0);
  for (int trial = 0; trial < 5000; ++trial) {
    // Roots of magnitude up to 10 at a random scale in [1e-3, 1e3]; tolerances scale alike.
    const double scale = std::pow(10.0, log_scale(rng));
    std::vector<double> roots = SeparatedRoots(degree, 10.0, 0.3, rng);
    for (double& r : roots) r *= scale;
    const std::vector<double> c = Expand(roots, {}, RandomLead(rng));
    double found[4];
    const int n = Solve(c, found);
    std::vector<double> unit_found(found, found + n), unit_roots = roots;
    for (double& r : unit_found) r /= scale;
    for (double& r : unit_roots) r /= scale;
    ASSERT_TRUE(RootsMatch(unit_found.data(), n, unit_roots, 1e-9)) << "trial " << trial;
  }
}

TEST_P(ClosedFormTest, RealRootsMixedWithComplexPairs) {
  const int degree = GetParam();
  std::mt19937_64 rng(200 + degree);
  for (int trial = 0; trial < 5000; ++trial) {
    const int num_pairs = 1 + static_cast<int>(rng() % (degree / 2));
    const std::vector<double> roots = SeparatedRoots(degree - 2 * num_pairs, 10.0, 0.3, rng);
    std::vector<Complex> pairs;
    for (int i = 0; i < num_pairs; ++i) pairs.push_back(RandomComplex(10.0, 0.1, rng));
    double found[4];
    const int n = Solve(Expand(roots, pairs, RandomLead(rng)), found);
    ASSERT_TRUE(RootsMatch(found, n, roots, 1e-9)) << "trial " << trial;
  }
}

TEST_P(ClosedFormTest, CloseRoots) {
  const int degree = GetParam();
  // Dyadic roots: the expanded coefficients are exact, so any error is the solver's.
  const double delta = std::ldexp(1.0, -20);  // ~ 9.5e-7
  std::vector<double> roots = {1.0, 1.0 + delta, -2.5, 4.0};
  roots.resize(degree);
  double found[4];
  const int n = Solve(Expand(roots), found);
  EXPECT_TRUE(RootsMatch(found, n, roots, 1e-9));
  // And about 1e-6 apart, not dyadic.
  std::vector<double> near = {1.0, 1.0 + 1e-6, -2.5, 4.0};
  near.resize(degree);
  const int m = Solve(Expand(near), found);
  EXPECT_TRUE(RootsMatch(found, m, near, 1e-8));
}

TEST_P(ClosedFormTest, RootAtZero) {
  const int degree = GetParam();
  std::mt19937_64 rng(300 + degree);
  for (int trial = 0; trial < 1000; ++trial) {
    std::vector<double> roots = SeparatedRoots(degree - 1, 10.0, 0.3, rng);
    if (std::any_of(roots.begin(), roots.end(), [](double r) { return std::abs(r) < 0.3; })) {
      continue;
    }
    roots.push_back(0.0);
    std::vector<double> c = Expand(roots, {}, RandomLead(rng));
    c[0] = 0.0;  // Exactly.
    double found[4];
    const int n = Solve(c, found);
    ASSERT_TRUE(RootsMatch(found, n, roots, 1e-9)) << "trial " << trial;
  }
}

TEST_P(ClosedFormTest, LeadingCoefficientZeroDropsTheDegree) {
  const int degree = GetParam();
  std::vector<double> roots = {-1.5, 0.5, 3.0};
  roots.resize(degree - 1);
  for (double lead : {0.0, 1e-20, -1e-17}) {
    std::vector<double> c = Expand(roots, {}, 2.0);
    c.push_back(lead);
    double found[4];
    const int n = Solve(c, found);
    EXPECT_TRUE(RootsMatch(found, n, roots, 1e-12)) << "lead " << lead;
  }
}

TEST_P(ClosedFormTest, DegenerateCoefficientsGiveNoRoots) {
  const int degree = GetParam();
  double found[4];
  std::vector<double> zero(degree + 1, 0.0);
  EXPECT_EQ(Solve(zero, found), 0);
  for (double bad : {kNan, kInf, -kInf}) {
    for (int i = 0; i <= degree; ++i) {
      std::vector<double> c = Expand({1.0, -2.0, 3.0, -4.0});
      c.resize(degree + 1);
      c[i] = bad;
      EXPECT_EQ(Solve(c, found), 0) << "coefficient " << i << " = " << bad;
    }
  }
  // A non-zero constant.
  std::vector<double> constant(degree + 1, 0.0);
  constant[0] = 3.0;
  EXPECT_EQ(Solve(constant, found), 0);
}

TEST_P(ClosedFormTest, ScalingTheCoefficientsKeepsTheRoots) {
  const int degree = GetParam();
  std::mt19937_64 rng(400 + degree);
  for (int trial = 0; trial < 1000; ++trial) {
    const std::vector<double> roots = SeparatedRoots(degree, 10.0, 0.3, rng);
    const std::vector<double> c = Expand(roots);
    double reference[4];
    const int n = Solve(c, reference);
    ASSERT_TRUE(RootsMatch(reference, n, roots, 1e-9));
    // Decimal factors round every coefficient: the roots move by no more than that rounding
    // allows (conditioning), and stay within the tolerance of the truth.
    for (double factor : {1e-12, 1e12, -1e-280, 1e280}) {
      std::vector<double> scaled = c;
      for (double& v : scaled) v *= factor;
      double found[4];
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
      double found[4];
      ASSERT_EQ(Solve(scaled, found), n) << "factor " << factor;
      for (int i = 0; i < n; ++i) EXPECT_EQ(found[i], reference[i]) << factor;
    }
  }
}

TEST_P(ClosedFormTest, RootsOfEveryMagnitude) {
  // Roots scaled by 2^e for every e whose polynomial has normal coefficients (|r|^degree within
  // the double range), with and without complex pairs: the depressed forms, in up to sixth powers
  // of the roots, would leave the range beyond about 2^170 without a change of variable.
  const int degree = GetParam();
  std::mt19937_64 rng(500 + degree);
  const int max_exponent = 1000 / degree - 8;
  for (int e = -max_exponent; e <= max_exponent; e += 4) {
    for (int num_pairs = 0; 2 * num_pairs <= degree - 1; ++num_pairs) {
      std::vector<double> roots = SeparatedRoots(degree - 2 * num_pairs, 10.0, 0.3, rng);
      std::vector<Complex> pairs;
      for (int i = 0; i < num_pairs; ++i) pairs.push_back(RandomComplex(10.0, 0.1, rng));
      for (double& r : roots) r = std::ldexp(r, e);
      for (Complex& z : pairs) z = Complex(std::ldexp(z.real(), e), std::ldexp(z.imag(), e));
      double found[4];
      const int n = Solve(Expand(roots, pairs, RandomLead(rng)), found);
      for (int i = 0; i < n; ++i) found[i] = std::ldexp(found[i], -e);
      for (double& r : roots) r = std::ldexp(r, -e);
      ASSERT_TRUE(RootsMatch(found, n, roots, 1e-9)) << "2^" << e << ", " << num_pairs << " pairs";
    }
  }
}

TEST_P(ClosedFormTest, OneRootApartInMagnitude) {
  // One root 2^g above or below the others (the Newton polygon's split at index 1 or N - 1, most
  // splits in the solvers' polynomials), beside separated roots, a close pair or a complex pair,
  // from the narrowest split gap to 2^32 (a root about 2^46 above the others makes the leading
  // coefficient negligible, and the degree drops).
  const int degree = GetParam();
  std::mt19937_64 rng(600 + degree);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (double g : {4.5, 6.0, 9.0, 13.0, 20.0, 32.0}) {
    for (bool apart_above : {false, true}) {
      for (int kind = 0; kind < 3; ++kind) {  // The rest: separated, a close pair, a complex pair.
        if (kind > 0 && degree < 3) continue;
        for (int trial = 0; trial < 200; ++trial) {
          const double scale = std::exp2(8.0 * unit(rng) - 4.0);
          std::vector<double> roots;
          std::vector<Complex> pairs;
          if (kind == 0) {
            roots = SeparatedRoots(degree - 1, 1.0, 0.1, rng);
          } else if (kind == 1) {
            const double r = 0.5 + 0.5 * unit(rng);
            roots = {r, r * (1.0 + 1e-3 * (0.5 + unit(rng)))};
          } else {
            pairs = {Complex(unit(rng) - 0.5, 0.1 + 0.5 * unit(rng))};
          }
          if (degree == 4 && kind > 0) roots.push_back(unit(rng) - 0.5);
          const double apart = std::exp2(apart_above ? g : -g) * (unit(rng) < 0.5 ? -1.0 : 1.0);
          roots.push_back(apart);
          for (double& r : roots) r *= scale;
          for (Complex& z : pairs) z *= scale;
          double found[4];
          const int n = Solve(Expand(roots, pairs, RandomLead(rng)), found);
          ASSERT_TRUE(RootsMatch(found, n, roots, kind == 1 ? 1e-9 : 1e-12))
              << "gap 2^" << g << (apart_above ? " above" : " below") << ", kind " << kind
              << ", trial " << trial;
        }
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Degrees, ClosedFormTest, ::testing::Values(2, 3, 4),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return "Degree" + std::to_string(info.param);
                         });

// ------------------------------------------------------------------------------------------------
// Quadratic.

TEST(SolveQuadraticTest, DoubleRootIsReturnedOnce) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  for (int trial = 0; trial < 5000; ++trial) {
    const double r = uniform(rng);
    double found[2];
    const int n = SolveQuadratic(Expand({r, r}, {}, RandomLead(rng)).data(), found);
    ASSERT_EQ(n, 1) << r;
    EXPECT_NEAR(found[0], r, Tolerance(1e-7, r));
  }
  const double exact[3] = {9.0, -6.0, 1.0};  // (x - 3)^2
  double found[2];
  ASSERT_EQ(SolveQuadratic(exact, found), 1);
  EXPECT_EQ(found[0], 3.0);
}

TEST(SolveQuadraticTest, NoCancellationForWidelySpreadRoots) {
  // x^2 - (1e8 + 1e-8) x + 1: the textbook formula loses the small root entirely.
  const double c[3] = {1.0, -(1e8 + 1e-8), 1.0};
  double found[2];
  ASSERT_EQ(SolveQuadratic(c, found), 2);
  EXPECT_NEAR(found[0], 1e-8, 1e-8 * 1e-14);
  EXPECT_NEAR(found[1], 1e8, 1e8 * 1e-14);
}

TEST(SolveQuadraticTest, Linear) {
  const double c[3] = {3.0, -2.0, 0.0};
  double found[2];
  ASSERT_EQ(SolveQuadratic(c, found), 1);
  EXPECT_DOUBLE_EQ(found[0], 1.5);
}

// ------------------------------------------------------------------------------------------------
// Cubic and quartic: repeated roots.

TEST(SolveCubicTest, DoubleRoot) {
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 5000; ++trial) {
    const std::vector<double> r = SeparatedRoots(2, 10.0, 0.5, rng);
    double found[3];
    const int n = SolveCubic(Expand({r[0], r[0], r[1]}, {}, RandomLead(rng)).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {r[0], r[1]}, 1e-5, false)) << "trial " << trial;
  }
}

TEST(SolveCubicTest, TripleRoot) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(-10.0, 10.0);
  for (int trial = 0; trial < 5000; ++trial) {
    const double r = uniform(rng);
    double found[3];
    const int n = SolveCubic(Expand({r, r, r}, {}, RandomLead(rng)).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {r}, 1e-4, false)) << "trial " << trial << " r " << r;
  }
  const double exact[4] = {-8.0, 12.0, -6.0, 1.0};  // (x - 2)^3
  double found[3];
  const int n = SolveCubic(exact, found);
  EXPECT_TRUE(RootsMatch(found, n, {2.0}, 1e-15, false));
}

TEST(SolveCubicTest, NearlyRealComplexPairIsNotARoot) {
  // (x - 3)((x - 1)^2 + 1e-6): a pair 1e-3 off the real axis is far beyond rounding.
  double found[3];
  const int n = SolveCubic(Expand({3.0}, {Complex(1.0, 1e-3)}).data(), found);
  EXPECT_TRUE(RootsMatch(found, n, {3.0}, 1e-12));
}

TEST(SolveCubicTest, OneRealRootAtEveryScale) {
  // (x - r)(x^2 + r x + r^2) = x^3 - r^3 and a pair of random width: the Cardano branch, whose
  // cube root is taken by bits and Newton steps, from 2^-160 to 2^160 (the discriminant is formed
  // in sixth powers of the roots, which stay normal there).
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> mantissa(1.0, 2.0), width(0.5, 3.0);
  for (int e = -160; e <= 160; ++e) {
    const double r = std::ldexp(mantissa(rng), e) * (e % 2 ? -1.0 : 1.0);
    double found[3];
    const double pure[4] = {-r * r * r, 0.0, 0.0, 1.0};
    int n = SolveCubic(pure, found);
    ASSERT_TRUE(RootsMatch(found, n, {r}, 1e-15 * std::min(1.0, std::abs(r))))
        << "x^3 - r^3, r " << r;
    n = SolveCubic(Expand({r}, {Complex(-0.5 * r, width(rng) * std::abs(r))}).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {r}, 1e-14 * std::min(1.0, std::abs(r)))) << "r " << r;
  }
}

TEST(SolveQuarticTest, LargeRootsWithoutMiddleCoefficients) {
  // x^4 - r^4: the leading coefficient is below 1e-14 of the constant, and there are no small
  // roots for it to be negligible against.
  for (double r : {1e3, 1e4, 1e5, 1e7}) {
    const double c[5] = {-r * r * r * r, 0.0, 0.0, 0.0, 1.0};
    double found[4];
    const int n = SolveQuartic(c, found);
    EXPECT_TRUE(RootsMatch(found, n, {-r, r}, 1e-15)) << "r " << r;
  }
}

TEST(SolveQuarticTest, CloseRootsBesideSpreadRoots) {
  // Roots 1, 1 + d, 2^g1, -2^g2 (times a random scale) spread over up to 2^18 with no 12-bit gap
  // between neighbours: depressing around the mean, dominated by -2^g2, lost up to a third of
  // the close pairs before such quartics were split at their widest gap.
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (double g2 : {8.0, 10.0, 12.0, 14.0, 16.0, 18.0}) {
    for (double d : {1e-1, 1e-2, 1e-3}) {
      for (int trial = 0; trial < 500; ++trial) {
        const double scale = std::exp2(4.0 * unit(rng) - 2.0), g1 = g2 * unit(rng);
        const std::vector<double> r = {scale, scale * (1.0 + d * (0.5 + unit(rng))),
                                       scale * std::exp2(g1), -scale * std::exp2(g2)};
        double found[4];
        const int n = SolveQuartic(Expand(r).data(), found);
        ASSERT_TRUE(RootsMatch(found, n, r, 1e-8, false))
            << "g2 " << g2 << " d " << d << " trial " << trial;
      }
    }
  }
}

TEST(SolveQuarticTest, DoubleRoots) {
  std::mt19937_64 rng(8);
  for (int trial = 0; trial < 5000; ++trial) {
    const std::vector<double> r = SeparatedRoots(3, 10.0, 0.5, rng);
    const double lead = RandomLead(rng);
    double found[4];
    int n = SolveQuartic(Expand({r[0], r[0], r[1], r[2]}, {}, lead).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {r[0], r[1], r[2]}, 1e-5, false)) << "trial " << trial;
    n = SolveQuartic(Expand({r[0], r[0], r[1], r[1]}, {}, lead).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {r[0], r[1]}, 1e-5, false)) << "two doubles " << trial;
    n = SolveQuartic(Expand({r[0], r[0]}, {RandomComplex(10.0, 0.1, rng)}, lead).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {r[0]}, 1e-5, false)) << "double and pair " << trial;
  }
}

TEST(SolveQuarticTest, TripleAndQuadrupleRoots) {
  std::mt19937_64 rng(9);
  for (int trial = 0; trial < 5000; ++trial) {
    const std::vector<double> r = SeparatedRoots(2, 10.0, 0.5, rng);
    double found[4];
    int n = SolveQuartic(Expand({r[0], r[0], r[0], r[1]}, {}, RandomLead(rng)).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {r[0], r[1]}, 1e-4, false)) << "trial " << trial;
    n = SolveQuartic(Expand({r[0], r[0], r[0], r[0]}).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {r[0]}, 1e-3, false)) << "quadruple " << trial;
  }
  const double exact[5] = {1.0, -4.0, 6.0, -4.0, 1.0};  // (x - 1)^4
  double found[4];
  const int n = SolveQuartic(exact, found);
  EXPECT_TRUE(RootsMatch(found, n, {1.0}, 1e-15, false));
}

TEST(SolveQuarticTest, BiquadraticAndNearlyBiquadratic) {
  double found[4];
  int n = SolveQuartic(Expand({-2.0, -1.0, 1.0, 2.0}).data(), found);  // x^4 - 5x^2 + 4
  EXPECT_TRUE(RootsMatch(found, n, {-2.0, -1.0, 1.0, 2.0}, 1e-14));
  const double minus_one[5] = {-1.0, 0.0, 0.0, 0.0, 1.0};  // x^4 - 1
  n = SolveQuartic(minus_one, found);
  EXPECT_TRUE(RootsMatch(found, n, {-1.0, 1.0}, 1e-14));
  const double plus_one[5] = {1.0, 0.0, 0.0, 0.0, 1.0};  // x^4 + 1
  EXPECT_EQ(SolveQuartic(plus_one, found), 0);
  // Roots symmetric about a random centre: the depressed quartic is biquadratic up to rounding.
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> uniform(-10.0, 10.0), half_width(0.2, 5.0);
  for (int trial = 0; trial < 5000; ++trial) {
    const double centre = uniform(rng), w1 = half_width(rng), w2 = half_width(rng);
    if (std::abs(w1 - w2) < 0.2) continue;
    n = SolveQuartic(Expand({centre - w1, centre + w1, centre - w2, centre + w2}).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {centre - w1, centre + w1, centre - w2, centre + w2}, 1e-9))
        << "trial " << trial;
    // A real pair and a complex pair with the same centre.
    n = SolveQuartic(Expand({centre - w1, centre + w1}, {Complex(centre, w2)}).data(), found);
    ASSERT_TRUE(RootsMatch(found, n, {centre - w1, centre + w1}, 1e-9)) << "pair " << trial;
  }
}

TEST(SolveQuarticTest, AgreesWithSturmOnRandomCoefficients) {
  // Gaussian coefficients, as a minimal solver produces them: same real roots as the Sturm
  // solver, each with a backward error at rounding level.
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  int disagreements = 0;
  for (int trial = 0; trial < 100000; ++trial) {
    double c[5];
    for (double& v : c) v = normal(rng);
    double found[4], sturm[8];
    const int n = SolveQuartic(c, found);
    const int m = SolveSturm(c, 4, sturm);
    for (int i = 0; i < n; ++i) {
      const double x = found[i];
      double value = 0.0, scale = 0.0;
      for (int k = 4; k >= 0; --k) {
        value = value * x + c[k];
        scale = scale * std::abs(x) + std::abs(c[k]);
      }
      ASSERT_LE(std::abs(value), 1e-13 * scale) << "trial " << trial << " root " << x;
    }
    if (n != m) {
      ++disagreements;
      continue;
    }
    for (int i = 0; i < n; ++i) ASSERT_NEAR(found[i], sturm[i], Tolerance(1e-9, sturm[i]));
  }
  // Counts differ only for polynomials within rounding of a double root.
  EXPECT_LE(disagreements, 5);
}

TEST(ClosedFormAllocationTest, NeverAllocates) {
  std::mt19937_64 rng(12);
  std::normal_distribution<double> normal;
  std::vector<double> c(5 * 1000);
  for (double& v : c) v = normal(rng);
  double roots[4];
  int total = 0;
  const long before = plumb::testing::AllocationCount();
  for (size_t i = 0; i < c.size(); i += 5) {
    total += SolveQuadratic(&c[i], roots) + SolveCubic(&c[i], roots) + SolveQuartic(&c[i], roots);
  }
  EXPECT_EQ(plumb::testing::AllocationCount() - before, 0);
  EXPECT_GT(total, 0);
}

}  // namespace
}  // namespace plumb::poly
