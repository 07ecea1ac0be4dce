#include "lib/compose/projection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tests/support/random_vectors.h"

namespace plumb::compose {
namespace {

constexpr double kPi = M_PI;
constexpr Projection kAll[] = {Projection::kEquirectangular, Projection::kCylindrical,
                               Projection::kRectilinear, Projection::kStereographic};

TEST(ProjectionTest, NamesRoundTrip) {
  EXPECT_STREQ(ProjectionName(Projection::kEquirectangular), "equirectangular");
  EXPECT_STREQ(ProjectionName(Projection::kCylindrical), "cylindrical");
  EXPECT_STREQ(ProjectionName(Projection::kRectilinear), "rectilinear");
  EXPECT_STREQ(ProjectionName(Projection::kStereographic), "stereographic");
  for (Projection p : kAll) {
    Projection parsed = Projection::kEquirectangular;
    ASSERT_TRUE(ParseProjection(ProjectionName(p), &parsed));
    EXPECT_EQ(parsed, p);
  }
  Projection untouched = Projection::kCylindrical;
  EXPECT_FALSE(ParseProjection("mercator", &untouched));
  EXPECT_FALSE(ParseProjection("", &untouched));
  EXPECT_EQ(untouched, Projection::kCylindrical);
}

TEST(ProjectionTest, FormulasAtKnownPoints) {
  Vec2 plane;
  // Unit scale at the centre, level horizon (b = 0 for y = 0), b grows downwards.
  for (Projection p : kAll) {
    ASSERT_TRUE(PlaneFromDirection(p, Vec3(0, 0, 1), &plane));
    EXPECT_LT(plane.norm(), 1e-15) << ProjectionName(p);
    ASSERT_TRUE(PlaneFromDirection(p, Vec3(1e-6, 0, 1), &plane));
    EXPECT_NEAR(plane.x(), 1e-6, 1e-15);
    EXPECT_EQ(plane.y(), 0.0);
    ASSERT_TRUE(PlaneFromDirection(p, Vec3(0, 2e-6, 2), &plane));
    EXPECT_NEAR(plane.y(), 1e-6, 1e-15);
  }
  const Vec3 d = Vec3(1, 0.5, 2).normalized();
  ASSERT_TRUE(PlaneFromDirection(Projection::kRectilinear, d, &plane));
  EXPECT_LT((plane - Vec2(0.5, 0.25)).norm(), 1e-15);
  ASSERT_TRUE(PlaneFromDirection(Projection::kEquirectangular, d, &plane));
  EXPECT_NEAR(plane.x(), std::atan2(1, 2), 1e-15);
  EXPECT_NEAR(plane.y(), std::asin(d.y()), 1e-15);
  ASSERT_TRUE(PlaneFromDirection(Projection::kCylindrical, d, &plane));
  EXPECT_NEAR(plane.y(), 0.5 / std::sqrt(5.0), 1e-15);
  ASSERT_TRUE(PlaneFromDirection(Projection::kStereographic, Vec3(1, 0, 0), &plane));
  EXPECT_LT((plane - Vec2(2, 0)).norm(), 1e-15);  // 2 tan(45 deg).
  // Where each is undefined.
  EXPECT_FALSE(PlaneFromDirection(Projection::kRectilinear, Vec3(1, 0, 0), &plane));
  EXPECT_FALSE(PlaneFromDirection(Projection::kRectilinear, Vec3(0, 0, -1), &plane));
  EXPECT_FALSE(PlaneFromDirection(Projection::kCylindrical, Vec3(0, -1, 0), &plane));
  EXPECT_FALSE(PlaneFromDirection(Projection::kStereographic, Vec3(0, 0, -3), &plane));
  EXPECT_TRUE(PlaneFromDirection(Projection::kEquirectangular, Vec3(0, 1, 0), &plane));
  EXPECT_NEAR(plane.y(), 0.5 * kPi, 1e-15);
}

TEST(ProjectionTest, PlaneAndDirectionInvertEachOther) {
  std::mt19937_64 rng(11);
  for (Projection p : kAll) {
    int tested = 0;
    for (int i = 0; i < 2000; ++i) {
      const Vec3 d = testing::RandomUnitVector(rng);
      Vec2 plane;
      if (!PlaneFromDirection(p, d, &plane)) continue;
      if (plane.norm() > 50) continue;  // Far out on the plane the direction is ill-conditioned.
      ++tested;
      EXPECT_LT((DirectionFromPlane(p, plane) - d).norm(), 1e-9) << ProjectionName(p);
      EXPECT_NEAR(DirectionFromPlane(p, plane).norm(), 1.0, 1e-12);
      Vec2 again;
      ASSERT_TRUE(PlaneFromDirection(p, DirectionFromPlane(p, plane) * 3.0, &again));
      EXPECT_LT((again - plane).norm(), 1e-9 * std::max(1.0, plane.norm())) << ProjectionName(p);
    }
    EXPECT_GT(tested, 900) << ProjectionName(p);
  }
}

TEST(ProjectionTest, EquirectFollowsTheSynthConvention) {
  const int w = 2048, h = 1024;
  // Level camera at yaw 0 -> centre column; +x (yaw 90) three quarters across; up -> top edge.
  EXPECT_LT(
      (EquirectFromDirection(Vec3(0, 0, 1), w, h) - Vec2(w / 2.0 - 0.5, h / 2.0 - 0.5)).norm(),
      1e-12);
  EXPECT_LT(
      (EquirectFromDirection(Vec3(2, 0, 0), w, h) - Vec2(0.75 * w - 0.5, h / 2.0 - 0.5)).norm(),
      1e-12);
  EXPECT_NEAR(EquirectFromDirection(Vec3(0, -1, 0), w, h).y(), -0.5, 1e-12);
  EXPECT_NEAR(EquirectFromDirection(Vec3(0, 1, 0), w, h).y(), h - 0.5, 1e-12);
  // The formulas of the header, written out independently.
  std::mt19937_64 rng(5);
  for (int i = 0; i < 500; ++i) {
    const Vec3 d = testing::RandomUnitVector(rng);
    const double lon = std::atan2(d.x(), d.z()), lat = std::asin(-d.y());
    const Vec2 expected((lon + kPi) / (2 * kPi) * w - 0.5, (kPi / 2 - lat) / kPi * h - 0.5);
    EXPECT_LT((EquirectFromDirection(d * 7.0, w, h) - expected).norm(), 1e-9);
    EXPECT_LT((DirectionFromEquirect(expected, w, h) - d).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace plumb::compose
