// cayley::PositiveDepths against the signs of the depths themselves, sampled, on fixed seeds.
#include "solvers/cayley_yaw.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <vector>

namespace plumb::cayley {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

bool InsideAny(const poly::OpenInterval* intervals, int count, double s) {
  for (int i = 0; i < count; ++i) {
    if (s > intervals[i].lo && s < intervals[i].hi) return true;
  }
  return false;
}

// Checks the intervals (ascending, disjoint, non-empty) against every depth's sign at samples
// spread over the line and at the far ends, skipping samples within 1e-9 of a zero of a
// numerator or denominator (where the sign is the rounding's).
template <int K>
::testing::AssertionResult MatchesSigns(const Quad* N, const Quad* D) {
  poly::OpenInterval intervals[poly::kMaxOpenIntervals];
  const int count = PositiveDepths<K>(N, D, intervals);
  if (count < 0 || count > 2 * K + 1) return ::testing::AssertionFailure() << count << " intervals";
  for (int i = 0; i < count; ++i) {
    if (!(intervals[i].lo < intervals[i].hi) || (i > 0 && intervals[i].lo < intervals[i - 1].hi))
      return ::testing::AssertionFailure() << "interval " << i << " empty or out of order";
  }
  std::vector<double> samples = {-1e12, -1e6, 1e6, 1e12};
  for (int i = 0; i <= 4000; ++i) samples.push_back(-20.0 + 0.01 * i + 1e-7);
  for (const double s : samples) {
    bool positive = true, near_zero = false;
    for (int k = 0; k < K; ++k) {
      const double n = N[k](s), d = D[k](s);
      const bool constrains = !IsZero(N[k]) && !IsZero(D[k]);
      near_zero = near_zero || (constrains && (std::abs(n) < 1e-9 || std::abs(d) < 1e-9));
      positive = positive && (!constrains || n * d < 0);
    }
    if (near_zero) continue;
    if (positive != InsideAny(intervals, count, s))
      return ::testing::AssertionFailure()
             << "at s = " << s << " the depths are " << (positive ? "" : "not ") << "all positive";
  }
  return ::testing::AssertionSuccess();
}

Quad RandomQuad(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> coefficient(-2.0, 2.0);
  Quad q;
  for (double& c : q.c) c = coefficient(rng);
  return q;
}

TEST(PositiveDepthsTest, RandomQuadraticsMatchTheSignsOfTheDepths) {
  std::mt19937_64 rng(31);
  int empty = 0, several = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Quad N[3], D[3];
    for (int k = 0; k < 3; ++k) {
      N[k] = RandomQuad(rng);
      D[k] = RandomQuad(rng);
    }
    ASSERT_TRUE(MatchesSigns<3>(N, D)) << "trial " << trial;
    poly::OpenInterval intervals[poly::kMaxOpenIntervals];
    const int count = PositiveDepths<3>(N, D, intervals);
    empty += count == 0;
    several += count >= 2;
  }
  // Both outcomes are common: the test sees sets of every shape.
  EXPECT_GT(empty, 100);
  EXPECT_GT(several, 100);
}

// Degree drops and degenerate factors: a linear or constant N or D, a double root (no sign
// change), no real roots, and an N or D that vanishes identically (that depth constrains nothing).
TEST(PositiveDepthsTest, LinearConstantDoubleAndVanishingFactors) {
  const Quad linear{{1.0, -2.0, 0.0}}, constant{{-3.0, 0.0, 0.0}}, double_root{{1.0, -2.0, 1.0}};
  const Quad no_roots{{1.0, 0.0, 1.0}}, zero{{0.0, 0.0, 0.0}}, two_roots{{-1.0, 0.0, 1.0}};
  const std::vector<Quad> all = {linear, constant, double_root, no_roots, zero, two_roots};
  for (const Quad& a : all) {
    for (const Quad& b : all) {
      for (const Quad& c : all) {
        const Quad N[2] = {a, c}, D[2] = {b, two_roots};
        EXPECT_TRUE(MatchesSigns<2>(N, D));
      }
    }
  }
  // The depth -(1 - 2 s) / -3 is positive below s = 1/2 exactly.
  const Quad N[1] = {linear}, D[1] = {Quad{{-3.0, 0.0, 0.0}}};
  poly::OpenInterval intervals[poly::kMaxOpenIntervals];
  ASSERT_EQ(PositiveDepths<1>(N, D, intervals), 1);
  EXPECT_EQ(intervals[0].lo, -kInfinity);
  EXPECT_EQ(intervals[0].hi, 0.5);
  const Quad Z[1] = {zero};
  ASSERT_EQ(PositiveDepths<1>(Z, D, intervals), 1);  // Unconstrained: the whole line.
  EXPECT_EQ(intervals[0].lo, -kInfinity);
  EXPECT_EQ(intervals[0].hi, kInfinity);
  const Quad never[1] = {no_roots}, positive_d[1] = {no_roots};
  EXPECT_EQ(PositiveDepths<1>(never, positive_d, intervals), 0);  // -1 everywhere.
}

}  // namespace
}  // namespace plumb::cayley
