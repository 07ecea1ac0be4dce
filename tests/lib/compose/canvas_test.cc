#include "lib/compose/canvas.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lib/synth/synth.h"
#include "solvers/gravity.h"
#include "tests/support/random_vectors.h"

namespace plumb::compose {
namespace {

constexpr double kPi = M_PI;
constexpr double kDeg = M_PI / 180.0;
constexpr Projection kAll[] = {Projection::kEquirectangular, Projection::kCylindrical,
                               Projection::kRectilinear, Projection::kStereographic};

camera::Camera View(double yaw_deg, double pitch_deg, double roll_deg, double fov_deg = 80,
                    int width = 1024, int height = 768, double lambda = 0) {
  return synth::MakeViewCamera(
      width, height, fov_deg, lambda,
      RotationY(yaw_deg * kDeg) * AlignmentFromRollPitch(roll_deg * kDeg, pitch_deg * kDeg));
}

std::vector<camera::Camera> Ring() {
  std::vector<camera::Camera> cameras;
  for (const synth::SynthView& view : synth::PlanViews(synth::SynthOptions())) {
    cameras.push_back(view.camera);
  }
  return cameras;
}

// Canvas pixels of every camera's border, and their bounding box.
struct Extent {
  double lo_x = 1e300, hi_x = -1e300, lo_y = 1e300, hi_y = -1e300;
  bool all_valid = true;
};
Extent BorderExtent(const std::vector<camera::Camera>& cameras, const Canvas& canvas) {
  Extent e;
  for (const camera::Camera& camera : cameras) {
    for (const Vec3& ray : BorderRaysInWorld(camera, 200)) {
      Vec2 p;
      if (!CanvasPixelFromWorldRay(canvas, ray, &p)) {
        e.all_valid = false;
        continue;
      }
      e.lo_x = std::min(e.lo_x, p.x());
      e.hi_x = std::max(e.hi_x, p.x());
      e.lo_y = std::min(e.lo_y, p.y());
      e.hi_y = std::max(e.hi_y, p.y());
    }
  }
  return e;
}

// The canvas snaps to the footprint: every border pixel inside (but for the curve between the
// samples ChooseCanvas takes, a small fraction of a pixel), each side touched within tol.
void ExpectSnapped(const std::vector<camera::Camera>& cameras, const Canvas& canvas,
                   double tol = 1.0) {
  const Extent e = BorderExtent(cameras, canvas);
  constexpr double kSampling = 0.05;
  EXPECT_TRUE(e.all_valid);
  EXPECT_GE(e.lo_y, -0.5 - kSampling);
  EXPECT_LE(e.hi_y, canvas.height - 0.5 + kSampling);
  EXPECT_LT(e.lo_y, -0.5 + tol);
  EXPECT_GT(e.hi_y, canvas.height - 0.5 - tol);
  if (!canvas.full_360) {
    EXPECT_GE(e.lo_x, -0.5 - kSampling);
    EXPECT_LE(e.hi_x, canvas.width - 0.5 + kSampling);
    EXPECT_LT(e.lo_x, -0.5 + tol);
    EXPECT_GT(e.hi_x, canvas.width - 0.5 - tol);
  }
}

TEST(CanvasTest, MappingsInvertEachOther) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(0, 1);
  for (Projection projection : kAll) {
    Canvas canvas;
    canvas.projection = projection;
    canvas.width = 3000;
    canvas.height = 1500;
    canvas.pixels_per_radian = 1000;  // Within (-pi, pi] of longitude.
    canvas.plane_origin = Vec2(-1.3, -0.9);
    canvas.centre_yaw_rad = 0.7;
    for (int i = 0; i < 1000; ++i) {
      const Vec2 pixel =
          testing::DrawVec2(uniform, uniform, rng).cwiseProduct(Vec2(canvas.width, canvas.height)) -
          Vec2(0.5, 0.5);
      const Vec3 ray = WorldRayFromCanvasPixel(canvas, pixel);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      Vec2 back;
      ASSERT_TRUE(CanvasPixelFromWorldRay(canvas, ray * 2.5, &back));
      EXPECT_LT((back - pixel).norm(), 1e-9) << ProjectionName(projection);
    }
    int tested = 0;
    for (int i = 0; i < 1000; ++i) {
      const Vec3 ray = testing::RandomUnitVector(rng);
      Vec2 pixel;
      if (!CanvasPixelFromWorldRay(canvas, ray, &pixel)) continue;
      if ((pixel / canvas.pixels_per_radian + canvas.plane_origin).norm() > 20) continue;
      ++tested;
      EXPECT_LT((WorldRayFromCanvasPixel(canvas, pixel) - ray).norm(), 1e-9)
          << ProjectionName(projection);
    }
    EXPECT_GT(tested, 400);
  }
}

TEST(CanvasTest, RectilinearIsUndefinedBehindItsCentre) {
  Canvas canvas;
  canvas.projection = Projection::kRectilinear;
  canvas.width = canvas.height = 100;
  canvas.pixels_per_radian = 50;
  canvas.centre_yaw_rad = 0.5 * kPi;  // Looks along world +x.
  Vec2 pixel;
  EXPECT_TRUE(CanvasPixelFromWorldRay(canvas, Vec3(1, 0.2, 0.3), &pixel));
  EXPECT_FALSE(CanvasPixelFromWorldRay(canvas, Vec3(-1, 0.2, 0.3), &pixel));
  EXPECT_FALSE(CanvasPixelFromWorldRay(canvas, Vec3(0, 0, 1), &pixel));
}

TEST(CanvasTest, FullSphereCanvasIsTheSynthGrid) {
  const int w = 2048, h = 1024;
  const Canvas canvas = FullSphereCanvas(w);
  EXPECT_EQ(canvas.width, w);
  EXPECT_EQ(canvas.height, h);
  EXPECT_TRUE(canvas.full_360);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 ray = testing::RandomUnitVector(rng);
    Vec2 pixel;
    ASSERT_TRUE(CanvasPixelFromWorldRay(canvas, ray, &pixel));
    EXPECT_LT((pixel - EquirectFromDirection(ray, w, h)).norm(), 1e-9);
    EXPECT_GT(pixel.x(), -0.5);
    EXPECT_LE(pixel.x(), w - 0.5);
    const Vec2 uv =
        testing::DrawVec2(uniform, uniform, rng).cwiseProduct(Vec2(w, h)) - Vec2(0.5, 0.5);
    EXPECT_LT((WorldRayFromCanvasPixel(canvas, uv) - DirectionFromEquirect(uv, w, h)).norm(),
              1e-12);
  }
}

TEST(CanvasTest, RingIsAFull360EquirectangularOnTheSourceGrid) {
  const std::vector<camera::Camera> cameras = Ring();
  const Canvas native = ChooseCanvas(cameras, CanvasOptions());
  const double f = cameras[0].focal_px;
  EXPECT_EQ(native.projection, Projection::kEquirectangular);
  EXPECT_TRUE(native.full_360);
  EXPECT_EQ(native.centre_yaw_rad, 0.0);
  EXPECT_EQ(native.width, 2 * static_cast<int>(std::lround(kPi * f)));
  EXPECT_NEAR(native.pixels_per_radian, f, 0.5 / kPi);
  // Latitudes cut to the footprint (views pitched at most 10 degrees): not the full sphere.
  EXPECT_LT(native.height, 0.6 * native.width / 2);
  ExpectSnapped(cameras, native);

  // At the width of a source panorama, canvas pixels are source pixels shifted by whole rows.
  CanvasOptions options;
  options.width = 2048;
  const Canvas canvas = ChooseCanvas(cameras, options);
  ASSERT_EQ(canvas.width, 2048);
  ExpectSnapped(cameras, canvas);
  const double first_row = (canvas.plane_origin.y() + 0.5 * kPi) * canvas.pixels_per_radian - 0.5;
  EXPECT_NEAR(first_row, std::round(first_row), 1e-9);
  EXPECT_GT(first_row, 100);
  std::mt19937_64 rng(5);
  for (int i = 0; i < 200; ++i) {
    const Vec3 ray = testing::RandomUnitVector(rng);
    Vec2 pixel;
    ASSERT_TRUE(CanvasPixelFromWorldRay(canvas, ray, &pixel));
    EXPECT_LT(
        (pixel + Vec2(0, std::round(first_row)) - EquirectFromDirection(ray, 2048, 1024)).norm(),
        1e-9);
  }
}

TEST(CanvasTest, ViewOfAPoleMakesTheCanvasReachIt) {
  std::vector<camera::Camera> cameras = Ring();
  cameras.push_back(View(40, 85, 0));  // Sees the zenith.
  const Canvas canvas = ChooseCanvas(cameras, CanvasOptions());
  EXPECT_TRUE(canvas.full_360);
  EXPECT_NEAR(canvas.plane_origin.y(), -0.5 * kPi + 0.5 / canvas.pixels_per_radian, 1e-12);
  EXPECT_LT(canvas.height, canvas.width / 2);  // The nadir is not covered.
  // A single view of the zenith covers every yaw as well.
  EXPECT_TRUE(ChooseCanvas({View(0, 90, 0)}, CanvasOptions()).full_360);
}

TEST(CanvasTest, PartialFanIsCylindricalAroundItsMiddle) {
  std::vector<camera::Camera> cameras = {View(100, 5, 2), View(130, -4, -3), View(160, 3, 1)};
  cameras[0].focal_px *= 0.95;
  cameras[2].focal_px *= 1.1;  // Median focal: camera 1's.
  const Canvas canvas = ChooseCanvas(cameras, CanvasOptions());
  EXPECT_EQ(canvas.projection, Projection::kCylindrical);
  EXPECT_FALSE(canvas.full_360);
  // Centred on the covered yaws (wider on the left, where the focal is shorter).
  EXPECT_NEAR(canvas.centre_yaw_rad, 128 * kDeg, 1 * kDeg);
  const double left = canvas.plane_origin.x() - 0.5 / canvas.pixels_per_radian;
  EXPECT_NEAR(left + canvas.width / canvas.pixels_per_radian, -left, 0.25 * kDeg);
  EXPECT_NEAR(canvas.pixels_per_radian, cameras[1].focal_px, 1e-6 * cameras[1].focal_px + 1.0);
  ExpectSnapped(cameras, canvas);

  // The same fan turned across yaw 180 degrees.
  const std::vector<camera::Camera> across = {View(160, 5, 2), View(190, -4, -3), View(220, 3, 1)};
  const Canvas wrapped = ChooseCanvas(across, CanvasOptions());
  EXPECT_EQ(wrapped.projection, Projection::kCylindrical);
  EXPECT_NEAR(std::remainder(wrapped.centre_yaw_rad - 190 * kDeg, 2 * kPi), 0.0, 1 * kDeg);
  ExpectSnapped(across, wrapped);

  // An explicit width scales the same extent.
  CanvasOptions options;
  options.width = canvas.width / 2;
  const Canvas half = ChooseCanvas(cameras, options);
  EXPECT_EQ(half.width, canvas.width / 2);
  EXPECT_NEAR(half.pixels_per_radian, 0.5 * canvas.pixels_per_radian,
              0.01 * canvas.pixels_per_radian);
  ExpectSnapped(cameras, half);
}

TEST(CanvasTest, ProjectionFollowsTheExtent) {
  // Two views 20 degrees apart: within 65 degrees of the centre everywhere.
  const std::vector<camera::Camera> pair = {View(-10, 0, 0), View(10, 0, 0)};
  const Canvas rectilinear = ChooseCanvas(pair, CanvasOptions());
  EXPECT_EQ(rectilinear.projection, Projection::kRectilinear);
  EXPECT_NEAR(rectilinear.centre_yaw_rad, 0.0, 0.2 * kDeg);
  ExpectSnapped(pair, rectilinear);
  // A column from the horizon to near the zenith: tall, not wrapping.
  const std::vector<camera::Camera> column = {View(0, 0, 0), View(0, 25, 0), View(0, 45, 0)};
  const Canvas tall = ChooseCanvas(column, CanvasOptions());
  EXPECT_EQ(tall.projection, Projection::kStereographic);
  EXPECT_FALSE(tall.full_360);
  ExpectSnapped(column, tall);
  // A wide and tall partial panorama: equirectangular.
  std::vector<camera::Camera> wide_tall;
  for (int yaw = 0; yaw <= 200; yaw += 40) {
    for (int pitch : {-45, 0, 45}) wide_tall.push_back(View(yaw, pitch, 0));
  }
  const Canvas equirect = ChooseCanvas(wide_tall, CanvasOptions());
  EXPECT_EQ(equirect.projection, Projection::kEquirectangular);
  EXPECT_FALSE(equirect.full_360);
  ExpectSnapped(wide_tall, equirect);
  // A forced projection is used as given.
  CanvasOptions options;
  options.projection = Projection::kStereographic;
  const Canvas forced = ChooseCanvas(pair, options);
  EXPECT_EQ(forced.projection, Projection::kStereographic);
  ExpectSnapped(pair, forced);
}

TEST(CanvasTest, ForcedNarrowProjectionOnARingIsClipped) {
  CanvasOptions options;
  options.projection = Projection::kRectilinear;
  const Canvas canvas = ChooseCanvas(Ring(), options);
  EXPECT_EQ(canvas.projection, Projection::kRectilinear);
  EXPECT_FALSE(canvas.full_360);
  EXPECT_GT(canvas.width, 0);
  // At most tan(80 deg) either side of the centre.
  EXPECT_LE(canvas.width / canvas.pixels_per_radian, 2 * std::tan(80 * kDeg) + 1e-6);
  // Cylindrical keeps the wrap.
  options.projection = Projection::kCylindrical;
  const Canvas cylinder = ChooseCanvas(Ring(), options);
  EXPECT_TRUE(cylinder.full_360);
  ExpectSnapped(Ring(), cylinder);
}

TEST(CanvasTest, BadInputGivesAnEmptyCanvas) {
  EXPECT_EQ(ChooseCanvas({}, CanvasOptions()).width, 0);
  CanvasOptions options;
  options.width = -5;
  EXPECT_NE(options.Check(), "");
  EXPECT_EQ(ChooseCanvas(Ring(), options).width, 0);
  options.width = 0;
  options.border_samples = 1;
  EXPECT_NE(options.Check(), "");
  EXPECT_EQ(CanvasOptions().Check(), "");
}

TEST(CanvasTest, ScaledCanvasFollowsTheResizeConvention) {
  for (const Canvas& canvas :
       {ChooseCanvas(Ring(), CanvasOptions()),
        ChooseCanvas({View(100, 5, 2), View(130, -4, -3), View(160, 3, 1)}, CanvasOptions())}) {
    const Canvas scaled = ScaleCanvas(canvas, 0.25);
    EXPECT_EQ(scaled.width, static_cast<int>(std::lround(canvas.width * 0.25)));
    const double f = static_cast<double>(scaled.width) / canvas.width;
    EXPECT_EQ(scaled.height, static_cast<int>(std::lround(canvas.height * f)));
    EXPECT_EQ(scaled.full_360, canvas.full_360);
    std::mt19937_64 rng(9);
    for (int i = 0; i < 200; ++i) {
      const Vec3 ray = testing::RandomUnitVector(rng);
      Vec2 p, q;
      if (!CanvasPixelFromWorldRay(canvas, ray, &p)) continue;
      ASSERT_TRUE(CanvasPixelFromWorldRay(scaled, ray, &q));
      if (canvas.full_360 && (p.x() < 1 || p.x() > canvas.width - 2)) continue;  // The wrap.
      EXPECT_LT((q - ((p + Vec2(0.5, 0.5)) * f - Vec2(0.5, 0.5))).norm(), 1e-9);
    }
  }
}

}  // namespace
}  // namespace plumb::compose
