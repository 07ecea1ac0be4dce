#include "lib/robust/neighbourhood.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "tests/support/random_vectors.h"

namespace plumb::robust {
namespace {

struct Correspondences {
  std::vector<Eigen::Vector2d> x1, x2;
};

// x2 = a homography-like warp of x1 plus noise, with a share of random (outlier) x2.
Correspondences RandomCorrespondences(int n, double width, double height, double outlier_ratio,
                                      std::mt19937_64& rng) {
  std::uniform_real_distribution<double> ux(0, width), uy(0, height), u01(0, 1);
  std::normal_distribution<double> noise(0, 2);
  Correspondences c;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d p = testing::DrawVec2(ux, uy, rng);
    const double w = 1 + 1e-4 * p.x() - 5e-5 * p.y();
    Eigen::Vector2d q((0.95 * p.x() + 0.05 * p.y() + 30) / w, (-0.03 * p.x() + p.y() - 12) / w);
    if (u01(rng) < outlier_ratio) q = testing::DrawVec2(ux, uy, rng);
    c.x1.push_back(p);
    c.x2.push_back(q + testing::DrawVec2(noise, noise, rng));
  }
  return c;
}

double SquaredDistance4(const Correspondences& c, int i, int j) {
  return (c.x1[i] - c.x1[j]).squaredNorm() + (c.x2[i] - c.x2[j]).squaredNorm();
}

bool Finite(const Correspondences& c, int i) { return c.x1[i].allFinite() && c.x2[i].allFinite(); }

// O(n^2) reference: per node, the sorted indices within the radius.
std::vector<std::vector<int>> BruteForce(const Correspondences& c, double radius) {
  const int n = static_cast<int>(c.x1.size());
  std::vector<std::vector<int>> out(n);
  for (int i = 0; i < n; ++i) {
    if (!Finite(c, i)) continue;
    for (int j = 0; j < n; ++j) {
      if (j != i && Finite(c, j) && SquaredDistance4(c, i, j) < radius * radius) {
        out[i].push_back(j);
      }
    }
  }
  return out;
}

std::vector<std::vector<int>> Rows(const NeighbourGraph& g) {
  std::vector<std::vector<int>> out(g.size());
  for (int i = 0; i < g.size(); ++i) {
    out[i].assign(g.neighbours.begin() + g.offsets[i], g.neighbours.begin() + g.offsets[i + 1]);
  }
  return out;
}

// CSR well-formed, rows sorted and unique, no self loops, symmetric.
void ExpectValidGraph(const NeighbourGraph& g, int n) {
  ASSERT_EQ(g.size(), n);
  if (n == 0) return;
  ASSERT_EQ(g.offsets.size(), static_cast<size_t>(n + 1));
  EXPECT_EQ(g.offsets[0], 0);
  EXPECT_EQ(g.offsets[n], static_cast<int>(g.neighbours.size()));
  const auto rows = Rows(g);
  for (int i = 0; i < n; ++i) {
    ASSERT_LE(g.offsets[i], g.offsets[i + 1]);
    EXPECT_TRUE(std::is_sorted(rows[i].begin(), rows[i].end()));
    EXPECT_EQ(std::adjacent_find(rows[i].begin(), rows[i].end()), rows[i].end());
    for (int j : rows[i]) {
      ASSERT_GE(j, 0);
      ASSERT_LT(j, n);
      EXPECT_NE(j, i);
      EXPECT_TRUE(std::binary_search(rows[j].begin(), rows[j].end(), i))
          << "edge " << i << "-" << j << " not symmetric";
    }
  }
}

TEST(NeighbourGraph, MatchesBruteForceOnRandomCorrespondences) {
  std::mt19937_64 rng(20180618);
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 50 + 150 * trial;
    const double radius = 5.0 + 5.0 * (trial % 5);
    const Correspondences c = RandomCorrespondences(n, 640, 480, 0.3, rng);
    const NeighbourGraph g = BuildNeighbourGraph(c.x1, c.x2, radius);
    ExpectValidGraph(g, n);
    EXPECT_EQ(Rows(g), BruteForce(c, radius)) << "trial " << trial;
  }
}

TEST(NeighbourGraph, MatchesBruteForceOnClustersDuplicatesAndNegativeCoordinates) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> cluster(0, 6);
  Correspondences c;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector2d centre =
        (i % 2 == 0) ? Eigen::Vector2d(-100, -37) : Eigen::Vector2d(3, 4);
    c.x1.push_back(centre + testing::DrawVec2(cluster, cluster, rng));
    c.x2.push_back(c.x1.back() + testing::DrawVec2(cluster, cluster, rng));
  }
  // Exact duplicates and points on cell boundaries (multiples of the radius).
  for (int i = 0; i < 20; ++i) {
    c.x1.push_back(c.x1[i]);
    c.x2.push_back(c.x2[i]);
    c.x1.push_back(Eigen::Vector2d(10.0 * (i % 4), -10.0 * (i / 4)));
    c.x2.push_back(Eigen::Vector2d(10.0 * (i % 3), 0));
  }
  for (double radius : {1.0, 10.0, 25.0}) {
    const NeighbourGraph g = BuildNeighbourGraph(c.x1, c.x2, radius);
    ExpectValidGraph(g, static_cast<int>(c.x1.size()));
    EXPECT_EQ(Rows(g), BruteForce(c, radius)) << "radius " << radius;
  }
}

TEST(NeighbourGraph, NonFiniteAndFarAwayPointsAreHandled) {
  std::mt19937_64 rng(11);
  Correspondences c = RandomCorrespondences(300, 200, 200, 0.0, rng);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  c.x1[3] = Eigen::Vector2d(nan, 5);
  c.x2[7] = Eigen::Vector2d(1, inf);
  // Beyond the clamped cell range: these share a cell, and only the exact test separates them.
  c.x1[9] = Eigen::Vector2d(1e300, -1e300);
  c.x2[9] = Eigen::Vector2d(0, 0);
  c.x1[10] = Eigen::Vector2d(1e300, -1e300);
  c.x2[10] = Eigen::Vector2d(1, 0);
  c.x1[11] = Eigen::Vector2d(5e299, -1e300);
  c.x2[11] = Eigen::Vector2d(0, 0);
  const NeighbourGraph g = BuildNeighbourGraph(c.x1, c.x2, 15.0);
  ExpectValidGraph(g, 300);
  const auto rows = Rows(g);
  EXPECT_TRUE(rows[3].empty());
  EXPECT_TRUE(rows[7].empty());
  EXPECT_EQ(rows[9], std::vector<int>{10});
  EXPECT_TRUE(rows[11].empty());
  EXPECT_EQ(rows, BruteForce(c, 15.0));
}

TEST(NeighbourGraph, DegenerateInputs) {
  EXPECT_EQ(BuildNeighbourGraph({}, {}, 10.0).size(), 0);
  const std::vector<Eigen::Vector2d> one = {Eigen::Vector2d(1, 2)};
  const NeighbourGraph single = BuildNeighbourGraph(one, one, 10.0);
  ExpectValidGraph(single, 1);
  EXPECT_TRUE(single.neighbours.empty());
  const std::vector<Eigen::Vector2d> same(5, Eigen::Vector2d(3, 3));
  for (double radius : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    const NeighbourGraph g = BuildNeighbourGraph(same, same, radius);
    ExpectValidGraph(g, 5);
    EXPECT_TRUE(g.neighbours.empty()) << radius;
  }
  // Coincident points are at distance 0 < radius: a clique.
  const NeighbourGraph clique = BuildNeighbourGraph(same, same, 1.0);
  ExpectValidGraph(clique, 5);
  EXPECT_EQ(clique.neighbours.size(), 20u);
}

TEST(NeighbourGraph, CapKeepsMutualNearestNeighbours) {
  std::mt19937_64 rng(99);
  std::normal_distribution<double> cluster(0, 8);
  Correspondences c;
  for (int i = 0; i < 600; ++i) {
    c.x1.push_back(testing::DrawVec2(cluster, cluster, rng) + Eigen::Vector2d(50.0 * (i % 3), 0));
    c.x2.push_back(c.x1.back() + testing::DrawVec2(cluster, cluster, rng));
  }
  const double radius = 12.0;
  const auto full = BruteForce(c, radius);
  for (int cap : {1, 4, 10}) {
    const NeighbourGraph g = BuildNeighbourGraph(c.x1, c.x2, radius, cap);
    ExpectValidGraph(g, 600);
    // Reference: each node's cap nearest by (distance, index), then the mutual pairs.
    std::vector<std::vector<int>> nearest(600);
    for (int i = 0; i < 600; ++i) {
      std::vector<std::pair<double, int>> d;
      for (int j : full[i]) d.emplace_back(SquaredDistance4(c, i, j), j);
      std::sort(d.begin(), d.end());
      for (int k = 0; k < std::min<int>(cap, d.size()); ++k) nearest[i].push_back(d[k].second);
      std::sort(nearest[i].begin(), nearest[i].end());
    }
    std::vector<std::vector<int>> expected(600);
    for (int i = 0; i < 600; ++i) {
      for (int j : nearest[i]) {
        if (std::binary_search(nearest[j].begin(), nearest[j].end(), i)) expected[i].push_back(j);
      }
    }
    const auto rows = Rows(g);
    EXPECT_EQ(rows, expected) << "cap " << cap;
    for (const auto& row : rows) EXPECT_LE(static_cast<int>(row.size()), cap);
  }
  // A cap at or above every degree changes nothing.
  const NeighbourGraph uncapped = BuildNeighbourGraph(c.x1, c.x2, radius);
  EXPECT_EQ(Rows(BuildNeighbourGraph(c.x1, c.x2, radius, 10000)), Rows(uncapped));
}

TEST(NeighbourGraph, Deterministic) {
  std::mt19937_64 rng(5);
  const Correspondences c = RandomCorrespondences(2000, 1024, 768, 0.5, rng);
  const NeighbourGraph a = BuildNeighbourGraph(c.x1, c.x2, 20.0);
  const NeighbourGraph b = BuildNeighbourGraph(c.x1, c.x2, 20.0);
  EXPECT_EQ(a.offsets, b.offsets);
  EXPECT_EQ(a.neighbours, b.neighbours);
  EXPECT_GT(a.neighbours.size(), 0u);
}

}  // namespace
}  // namespace plumb::robust
