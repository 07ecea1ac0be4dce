#include "lib/synth/synth.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <opencv2/imgproc.hpp>
#include <random>

#include "lib/compose/projection.h"
#include "lib/io/ground_truth.h"
#include "lib/io/image.h"
#include "lib/io/sidecar.h"
#include "solvers/gravity.h"
#include "tests/support/random_vectors.h"

namespace plumb::synth {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = M_PI;
constexpr double kDeg = M_PI / 180.0;

// ---- An independent statement of the conventions (CONVENTIONS.md and synth.h), so that the
// ---- library is checked against the contract rather than against itself.

// Equirect pixel (u, v) -> unit world direction: lon = atan2(x, z), lat = asin(-y).
Vec3 EquirectDirection(double u, double v, int width, int height) {
  const double lon = (u + 0.5) / width * 2 * kPi - kPi;
  const double lat = kPi / 2 - (v + 0.5) / height * kPi;
  return Vec3(std::cos(lat) * std::sin(lon), -std::sin(lat), std::cos(lat) * std::cos(lon));
}

// World direction -> distorted pixel through a ground-truth camera (closed-form inverse of the
// division model). False behind the camera.
bool Project(const io::GroundTruthImage& camera, const Vec3& direction_in_world, Vec2* pixel) {
  const Vec3 ray = camera.R_world_from_camera.transpose() * direction_in_world;
  if (ray.z() <= 0) return false;
  const double s = camera.distortion_scale_px;
  const Vec2 q_u = Vec2(ray.x() / ray.z(), ray.y() / ray.z()) * camera.focal_px / s;
  const double disc = 1 - 4 * camera.lambda * q_u.squaredNorm();
  if (disc < 0) return false;
  *pixel = camera.principal_point + q_u * (2 / (1 + std::sqrt(disc))) * s;
  return true;
}

// Distorted pixel -> unit world direction (the forward division model).
Vec3 PixelDirection(const io::GroundTruthImage& camera, const Vec2& pixel) {
  const double s = camera.distortion_scale_px;
  const Vec2 q = (pixel - camera.principal_point) / s;
  const Vec2 q_u = q / (1 + camera.lambda * q.squaredNorm());
  return (camera.R_world_from_camera *
          Vec3(q_u.x() * s / camera.focal_px, q_u.y() * s / camera.focal_px, 1))
      .normalized();
}

// A panorama whose colour is the direction: rgb = (d + 1) / 2, smooth everywhere on the sphere.
cv::Mat DirectionPanorama(int width, int height) {
  cv::Mat pano(height, width, CV_32FC3);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Vec3 d = EquirectDirection(u, v, width, height);
      pano.at<cv::Vec3f>(v, u) = cv::Vec3f(0.5 * (d.x() + 1), 0.5 * (d.y() + 1), 0.5 * (d.z() + 1));
    }
  }
  return pano;
}

Vec3 DecodeDirection(const cv::Vec3f& rgb) {
  return Vec3(2.0 * rgb[0] - 1, 2.0 * rgb[1] - 1, 2.0 * rgb[2] - 1).normalized();
}

cv::Vec3f Bilinear(const cv::Mat& image, const Vec2& p) {
  const int x0 = static_cast<int>(std::floor(p.x())), y0 = static_cast<int>(std::floor(p.y()));
  const float ax = static_cast<float>(p.x() - x0), ay = static_cast<float>(p.y() - y0);
  const auto at = [&](int x, int y) {
    return image.at<cv::Vec3f>(std::clamp(y, 0, image.rows - 1), std::clamp(x, 0, image.cols - 1));
  };
  return (1 - ay) * ((1 - ax) * at(x0, y0) + ax * at(x0 + 1, y0)) +
         ay * ((1 - ax) * at(x0, y0 + 1) + ax * at(x0 + 1, y0 + 1));
}

double AngleDeg(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) / kDeg;
}

// Error statistics of view pixels against the directions they should show [px].
struct PixelErrors {
  double mean = 0, max = 0;
  int count = 0;
};

// Projects random world directions seen by the camera and compares the view's colour there with
// the direction (the colour of the direction panorama).
PixelErrors DirectionErrors(const cv::Mat& view, const io::GroundTruthImage& camera, int samples,
                            std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-1, 1);
  PixelErrors errors;
  while (errors.count < samples) {
    // Separate statements: the order of evaluation of a constructor's arguments differs between
    // compilers, and with it the seed's directions.
    const double ray_x = uniform(rng);
    const double ray_y = uniform(rng) * 0.8;
    const Vec3 ray_in_camera(ray_x, ray_y, 1.0);
    const Vec3 direction = (camera.R_world_from_camera * ray_in_camera).normalized();
    Vec2 pixel;
    if (!Project(camera, direction, &pixel) || pixel.x() < 2 || pixel.y() < 2 ||
        pixel.x() > camera.width - 3 || pixel.y() > camera.height - 3) {
      continue;
    }
    const double error_px =
        AngleDeg(DecodeDirection(Bilinear(view, pixel)), direction) * kDeg * camera.focal_px;
    errors.mean += error_px;
    errors.max = std::max(errors.max, error_px);
    ++errors.count;
  }
  errors.mean /= errors.count;
  return errors;
}

class SynthTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("plumb_synth_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST(SynthEquirectTest, MappingFollowsTheDocumentedConvention) {
  const int w = 2048, h = 1024;
  // A level camera at yaw 0 looks at the centre column; +x (yaw 90) is three quarters across;
  // straight up is the top edge.
  EXPECT_TRUE(compose::EquirectFromDirection(Vec3(0, 0, 1), w, h)
                  .isApprox(Vec2(w / 2.0 - 0.5, h / 2.0 - 0.5)));
  EXPECT_TRUE(compose::EquirectFromDirection(Vec3(2, 0, 0), w, h)
                  .isApprox(Vec2(0.75 * w - 0.5, h / 2.0 - 0.5)));
  EXPECT_NEAR(compose::EquirectFromDirection(Vec3(0, -1, 0), w, h).y(), -0.5, 1e-12);
  EXPECT_NEAR(compose::EquirectFromDirection(Vec3(0, 1, 0), w, h).y(), h - 0.5, 1e-12);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uniform(0, 1);
  for (int i = 0; i < 100; ++i) {
    const Vec2 uv =
        testing::DrawVec2(uniform, uniform, rng).cwiseProduct(Vec2(w, h)) - Vec2(0.5, 0.5);
    const Vec3 d = compose::DirectionFromEquirect(uv, w, h);
    EXPECT_LT((d - EquirectDirection(uv.x(), uv.y(), w, h)).norm(), 1e-12);
    EXPECT_LT((compose::EquirectFromDirection(d, w, h) - uv).norm(), 1e-8);
  }
}

TEST(SynthCameraTest, ProjectionInvertsTheDivisionModel) {
  for (double lambda : {-0.4, -0.1, 0.0, 0.15}) {
    const camera::Camera camera =
        MakeViewCamera(1024, 768, 80, lambda, RotationY(0.3) * AlignmentFromRollPitch(0.1, -0.2));
    EXPECT_NEAR(camera.focal_px, 512 / std::tan(40 * kDeg), 1e-9);
    EXPECT_EQ(camera.principal_point, Vec2(511.5, 383.5));
    EXPECT_EQ(camera.distortion_scale_px, 512);
    const io::GroundTruthImage truth = io::GroundTruthImageFromCamera(camera, "x.jpg", "sidecar");
    for (const Vec2& p : {Vec2(0, 0), Vec2(1023, 767), Vec2(100, 600), Vec2(511.5, 383.5)}) {
      const Vec3 ray = camera::RayInCameraFromPixel(camera, p);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      EXPECT_LT((camera.R_world_from_camera * ray - PixelDirection(truth, p)).norm(), 1e-12);
      Vec2 back;
      ASSERT_TRUE(camera::PixelFromRayInCamera(camera, ray, &back));
      EXPECT_LT((back - p).norm(), 1e-8) << "lambda " << lambda;
    }
    Vec2 unused;
    EXPECT_FALSE(camera::PixelFromRayInCamera(camera, Vec3(0, 0, -1), &unused));
  }
}

// A camera as the generator makes them: Ry(yaw) Rx(pitch) Rz(roll).
camera::Camera Camera(int width, int height, double fov_deg, double lambda, double yaw_deg,
                      double pitch_deg, double roll_deg) {
  return MakeViewCamera(
      width, height, fov_deg, lambda,
      RotationY(yaw_deg * kDeg) * AlignmentFromRollPitch(roll_deg * kDeg, pitch_deg * kDeg));
}

TEST(SynthRenderTest, EveryPixelShowsItsGroundTruthDirection) {
  const EquirectPyramid pyramid = BuildEquirectPyramid(DirectionPanorama(2048, 1024));
  struct Case {
    double lambda, yaw, pitch, roll, fov;
    int width, height;
  };
  // The yaw 170 view crosses the longitude seam and sees the zenith, the pitch -75 one the nadir:
  // near a pole a few pixels go wrong if the sampling does not follow the sphere there.
  int views_of_a_pole = 0;
  for (const Case& c :
       {Case{0.0, 0, 0, 0, 80, 640, 480}, Case{-0.25, 30, 8, -4, 80, 640, 480},
        Case{0.1, -120, -9, 3, 60, 400, 600}, Case{-0.1, 170, 50, 20, 90, 512, 384},
        Case{-0.2, 75, 10, 5, 80, 1024, 768}, Case{0.0, -40, -75, 10, 80, 640, 480}}) {
    SCOPED_TRACE("lambda " + std::to_string(c.lambda) + " yaw " + std::to_string(c.yaw) +
                 " pitch " + std::to_string(c.pitch));
    const camera::Camera camera =
        Camera(c.width, c.height, c.fov, c.lambda, c.yaw, c.pitch, c.roll);
    const cv::Mat view = RenderView(pyramid, camera, RenderOptions());
    ASSERT_EQ(view.type(), CV_32FC3);
    ASSERT_EQ(view.cols, c.width);
    ASSERT_EQ(view.rows, c.height);
    const io::GroundTruthImage truth = io::GroundTruthImageFromCamera(camera, "v", "sidecar");
    for (const Vec3& pole : {Vec3(0, -1, 0), Vec3(0, 1, 0)}) {
      Vec2 pixel;
      views_of_a_pole += Project(truth, pole, &pixel) && pixel.x() >= 0 && pixel.y() >= 0 &&
                         pixel.x() <= c.width - 1 && pixel.y() <= c.height - 1;
    }
    // Every pixel centre, so that no pixel escapes (random samples hit the few pixels around a
    // pole only by luck).
    double sum_px = 0, max_px = 0;
    for (int y = 0; y < view.rows; ++y) {
      for (int x = 0; x < view.cols; ++x) {
        const Vec2 pixel(x, y);
        const double error_px =
            AngleDeg(DecodeDirection(view.at<cv::Vec3f>(y, x)), PixelDirection(truth, pixel)) *
            kDeg * truth.focal_px;
        sum_px += error_px;
        max_px = std::max(max_px, error_px);
      }
    }
    EXPECT_LT(sum_px / view.total(), 0.01);
    EXPECT_LT(max_px, 0.05);
  }
  EXPECT_EQ(views_of_a_pole, 2);
}

// Diagonal stripes of the given period [panorama px].
cv::Mat Stripes(int width, int height, double period) {
  cv::Mat stripes(height, width, CV_32FC1);
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      stripes.at<float>(v, u) =
          static_cast<float>(0.5 + 0.5 * std::sin(2 * kPi * (u + v) / period));
    }
  }
  return stripes;
}

TEST(SynthRenderTest, DetailFinerThanAPixelIsFilteredCoarserIsKept) {
  // Views of 256 px across 80 degrees of a 4096 px panorama: about 4 panorama pixels per view
  // pixel at the centre. Stripes of 2.5 panorama pixels are far above the views' Nyquist limit:
  // point sampling turns them into full-contrast moire, filtering into flat grey. Stripes of 64
  // panorama pixels (16 view pixels) must keep their contrast.
  const int w = 4096, h = 2048;
  const EquirectPyramid fine = BuildEquirectPyramid(Stripes(w, h, 2.5));
  const EquirectPyramid coarse = BuildEquirectPyramid(Stripes(w, h, 64));
  for (double pitch : {0.0, 45.0, 80.0}) {
    const camera::Camera camera = Camera(256, 192, 80, -0.1, 20, pitch, 3);
    const cv::Mat view = RenderView(fine, camera, RenderOptions());
    ASSERT_EQ(view.type(), CV_32FC1);
    cv::Scalar mean, stddev;
    cv::meanStdDev(view, mean, stddev);
    EXPECT_NEAR(mean[0], 0.5, 0.01) << "pitch " << pitch;
    EXPECT_LT(stddev[0], 0.02) << "pitch " << pitch;
  }
  cv::Scalar mean, stddev;
  cv::meanStdDev(RenderView(coarse, Camera(256, 192, 80, -0.1, 20, 0, 3), RenderOptions()), mean,
                 stddev);
  EXPECT_GT(stddev[0], 0.3);  // A full-contrast sine has 0.354.
  // The control: without the coarser levels (bilinear point sampling) the fine stripes alias.
  EquirectPyramid unfiltered;
  unfiltered.levels = {fine.levels[0]};
  cv::meanStdDev(RenderView(unfiltered, Camera(256, 192, 80, -0.1, 20, 0, 3), RenderOptions()),
                 mean, stddev);
  EXPECT_GT(stddev[0], 0.08);
}

TEST(SynthPlanTest, SeededViewsFollowTheProtocol) {
  SynthOptions options;
  options.views = 2000;
  options.step_deg = 10;
  options.yaw0_deg = -20;
  options.gravity_noise_deg = 1.0;
  const std::vector<SynthView> views = PlanViews(options);
  ASSERT_EQ(views.size(), 2000u);
  EXPECT_EQ(views[0].image_file, "view_0000.jpg");
  EXPECT_EQ(views[1999].sidecar_file, "view_1999.json");
  double sum_sq = 0, max_pitch = 0, max_roll = 0;
  for (int i = 0; i < 2000; ++i) {
    const SynthView& view = views[i];
    EXPECT_DOUBLE_EQ(view.yaw_deg, -20 + 10.0 * i);
    max_pitch = std::max(max_pitch, std::abs(view.pitch_deg));
    max_roll = std::max(max_roll, std::abs(view.roll_deg));
    const Mat3 R = RotationY(view.yaw_deg * kDeg) *
                   AlignmentFromRollPitch(view.roll_deg * kDeg, view.pitch_deg * kDeg);
    EXPECT_LT((R - view.camera.R_world_from_camera).norm(), 1e-12);
    EXPECT_LT((view.gravity_true_in_camera - R.transpose() * Vec3(0, 1, 0)).norm(), 1e-12);
    sum_sq += std::pow(AngleDeg(view.gravity_true_in_camera, view.gravity_sidecar_in_camera), 2);
  }
  EXPECT_LE(max_pitch, 10.0);
  EXPECT_GT(max_pitch, 9.9);
  EXPECT_LE(max_roll, 5.0);
  EXPECT_GT(max_roll, 4.9);
  EXPECT_NEAR(std::sqrt(sum_sq / 2000), 1.0, 0.05);  // The angle is |N(0, G)|: RMS G.
  // Same seed, same views; another seed, other views.
  EXPECT_EQ(PlanViews(options)[7].pitch_deg, views[7].pitch_deg);
  options.seed = 2;
  EXPECT_NE(PlanViews(options)[7].pitch_deg, views[7].pitch_deg);
}

TEST(SynthPlanTest, Pitch0CentresARowAboveOrBelowTheHorizon) {
  SynthOptions options;
  options.views = 200;
  options.pitch0_deg = 50;
  options.pitch_deg = 5;
  for (const SynthView& view : PlanViews(options)) {
    EXPECT_GE(view.pitch_deg, 45.0);
    EXPECT_LE(view.pitch_deg, 55.0);
  }
  options.pitch0_deg = -86;  // |pitch0| + pitch beyond straight down.
  EXPECT_NE(options.Check().find("pitch0_deg"), std::string::npos);
}

TEST(SynthOptionsTest, CheckNamesTheBadField) {
  EXPECT_EQ(SynthOptions().Check(), "");
  const std::pair<std::function<void(SynthOptions&)>, const char*> cases[] = {
      {[](SynthOptions& o) { o.views = 0; }, "views"},
      {[](SynthOptions& o) { o.step_deg = NAN; }, "step_deg"},
      {[](SynthOptions& o) { o.fov_deg = 180; }, "fov_deg"},
      {[](SynthOptions& o) { o.width = 4; }, "width"},
      {[](SynthOptions& o) { o.height = 0; }, "height"},
      {[](SynthOptions& o) { o.pitch_deg = -1; }, "pitch_deg"},
      {[](SynthOptions& o) { o.pitch0_deg = 85; }, "pitch0_deg"},
      {[](SynthOptions& o) { o.roll_deg = 200; }, "roll_deg"},
      {[](SynthOptions& o) { o.lambda = -1.0; }, "lambda"},
      {[](SynthOptions& o) { o.lambda = 0.7; }, "lambda"},
      {[](SynthOptions& o) { o.gravity_noise_deg = -0.1; }, "gravity_noise_deg"},
      {[](SynthOptions& o) { o.extension = "bmp"; }, "extension"},
      {[](SynthOptions& o) { o.jpeg_quality = 101; }, "jpeg_quality"},
      {[](SynthOptions& o) { o.render.max_anisotropy = 0; }, "max_anisotropy"},
  };
  for (const auto& [change, field] : cases) {
    SynthOptions options;
    change(options);
    const std::string problem = options.Check();
    EXPECT_NE(problem.find(field), std::string::npos) << field << ": " << problem;
  }
}

// Writes the direction panorama as a 16-bit TIFF (precise enough for sub-pixel checks).
fs::path WriteDirectionPanorama(const fs::path& dir) {
  const fs::path path = dir / "directions.tif";
  EXPECT_TRUE(io::WriteImage(path, DirectionPanorama(2048, 1024), io::WriteOptions()).ok);
  return path;
}

// Checks the files of a generated set: sidecars within the noise of the truth, ground truth as
// planned, and (for a direction panorama) each view's geometry; returns the worst mean error [px].
double CheckGeneratedSet(const fs::path& out, const SynthOptions& options,
                         const SynthResult& result, bool direction_panorama) {
  io::GroundTruth truth;
  const io::IoStatus status = io::ReadGroundTruth(out / "ground_truth.json", &truth);
  EXPECT_TRUE(status.ok) << status.error;
  EXPECT_EQ(truth.images.size(), static_cast<size_t>(options.views));
  if (truth.images.size() != static_cast<size_t>(options.views)) return 1e9;
  double worst_mean_px = 0;
  for (int i = 0; i < options.views; ++i) {
    const io::GroundTruthImage& camera = truth.images[i];
    EXPECT_TRUE(fs::exists(out / camera.file)) << camera.file;
    EXPECT_EQ(camera.file, result.views[i].image_file);
    EXPECT_EQ(camera.width, options.width);
    EXPECT_EQ(camera.height, options.height);
    EXPECT_NEAR(camera.focal_px, options.width / 2.0 / std::tan(options.fov_deg / 2 * kDeg), 1e-9);
    EXPECT_EQ(camera.lambda, options.lambda);
    EXPECT_EQ(camera.gravity, "sidecar");
    // Gravity: the sidecar is the truth R^T e_y turned by |N(0, G)| (6 G: never by chance).
    std::optional<io::GravityReading> reading;
    EXPECT_TRUE(io::ReadGravitySidecar(out / camera.file, &reading).ok);
    EXPECT_TRUE(reading.has_value());
    if (!reading) continue;
    const Vec3 truth_gravity = camera.R_world_from_camera.transpose() * Vec3(0, 1, 0);
    const double error_deg = AngleDeg(reading->gravity_in_camera, truth_gravity);
    EXPECT_LT(error_deg, 6 * options.gravity_noise_deg + 1e-9) << camera.file;
    if (options.gravity_noise_deg > 0) {
      EXPECT_GT(error_deg, 0.0) << camera.file;
    }
    EXPECT_DOUBLE_EQ(reading->sigma_deg, std::max(options.gravity_noise_deg, 1e-3));
    if (direction_panorama) {
      io::LoadedImage view;
      EXPECT_TRUE(io::LoadImage(out / camera.file, io::LoadOptions(), &view).ok);
      EXPECT_EQ(view.pixels.cols, options.width);
      EXPECT_EQ(view.pixels.rows, options.height);
      const PixelErrors errors = DirectionErrors(view.pixels, camera, 1000, 5 + i);
      worst_mean_px = std::max(worst_mean_px, errors.mean);
    }
  }
  return worst_mean_px;
}

TEST_F(SynthTest, WritesViewsSidecarsAndGroundTruthThatAgree) {
  const fs::path pano = WriteDirectionPanorama(dir_);
  SynthOptions options;
  options.views = 4;
  options.step_deg = 40;
  options.yaw0_deg = -60;
  options.width = 640;
  options.height = 480;
  options.pitch_deg = 12;
  options.roll_deg = 6;
  options.lambda = -0.2;
  options.seed = 7;
  options.extension = "tif";
  const SynthResult result = Synthesize(pano, dir_ / "set", options);
  ASSERT_TRUE(result.ok()) << result.error;
  EXPECT_EQ(result.panorama_width, 2048);
  EXPECT_EQ(result.panorama_scale, 1.0);
  const double worst_px = CheckGeneratedSet(dir_ / "set", options, result, true);
  EXPECT_LT(worst_px, 0.02);
  // The JPEG default: the same geometry, within 8-bit quantisation of the direction colours.
  options.extension = "jpg";
  options.gravity_noise_deg = 0;
  const SynthResult jpeg = Synthesize(pano, dir_ / "jpeg", options);
  ASSERT_TRUE(jpeg.ok()) << jpeg.error;
  EXPECT_LT(CheckGeneratedSet(dir_ / "jpeg", options, jpeg, true), 3.0);
}

TEST_F(SynthTest, LargePanoramasAreLoadedAtTheNeededScale) {
  // 4096 wide panorama, small views: loaded at about the views' resolution, geometry unchanged.
  const fs::path pano = dir_ / "big.tif";
  ASSERT_TRUE(io::WriteImage(pano, DirectionPanorama(4096, 2048), io::WriteOptions()).ok);
  SynthOptions options;
  options.views = 2;
  options.width = 320;
  options.height = 240;
  options.extension = "tif";
  const SynthResult result = Synthesize(pano, dir_ / "set", options);
  ASSERT_TRUE(result.ok()) << result.error;
  EXPECT_LT(result.panorama_scale, 0.75);
  EXPECT_GT(result.panorama_scale, 0.25);
  EXPECT_LT(CheckGeneratedSet(dir_ / "set", options, result, true), 0.1);
}

TEST_F(SynthTest, ViewsOfRealPanoramasMatchThePanoramaThroughTheGroundTruth) {
  const fs::path lowres = "../shared/data/equirect/lowres";
  if (!fs::is_directory(lowres)) GTEST_SKIP() << lowres << " not found (run from the project root)";
  std::vector<fs::path> panoramas;
  for (const auto& entry : fs::directory_iterator(lowres)) {
    if (entry.path().extension() == ".jpg") panoramas.push_back(entry.path());
  }
  std::sort(panoramas.begin(), panoramas.end());
  ASSERT_GE(panoramas.size(), 1u);
  for (const fs::path& pano_path : panoramas) {
    SCOPED_TRACE(pano_path.string());
    SynthOptions options;
    options.views = 3;
    options.step_deg = 35;
    options.width = 512;
    options.height = 384;
    options.lambda = -0.1;
    const fs::path out = dir_ / pano_path.stem();
    const SynthResult result = Synthesize(pano_path, out, options);
    ASSERT_TRUE(result.ok()) << result.error;
    CheckGeneratedSet(out, options, result, false);
    // Photometric geometry check: resample the panorama through the ground truth with the test's
    // own camera model; the view must match it, and clearly better than through a camera turned
    // by half a pixel (so the geometry is right to well under half a pixel on real content).
    io::LoadedImage pano;
    ASSERT_TRUE(io::LoadImage(pano_path, io::LoadOptions(), &pano).ok);
    io::GroundTruth truth;
    ASSERT_TRUE(io::ReadGroundTruth(out / "ground_truth.json", &truth).ok);
    for (const io::GroundTruthImage& camera : truth.images) {
      io::LoadedImage view;
      ASSERT_TRUE(io::LoadImage(out / camera.file, io::LoadOptions(), &view).ok);
      auto difference = [&](double yaw_offset_px) {
        io::GroundTruthImage turned = camera;
        turned.R_world_from_camera =
            camera.R_world_from_camera *
            Eigen::AngleAxisd(yaw_offset_px / camera.focal_px, Vec3::UnitY()).toRotationMatrix();
        cv::Mat map(camera.height, camera.width, CV_32FC2);
        for (int y = 0; y < camera.height; ++y) {
          for (int x = 0; x < camera.width; ++x) {
            const Vec3 d = PixelDirection(turned, Vec2(x, y));
            const double lon = std::atan2(d.x(), d.z()), lat = std::asin(-d.y());
            map.at<cv::Vec2f>(y, x) = cv::Vec2f((lon + kPi) / (2 * kPi) * pano.pixels.cols - 0.5,
                                                (kPi / 2 - lat) / kPi * pano.pixels.rows - 0.5);
          }
        }
        cv::Mat expected;
        cv::remap(pano.pixels, expected, map, cv::noArray(), cv::INTER_LINEAR, cv::BORDER_WRAP);
        const cv::Scalar mean = cv::mean(cv::abs(expected - view.pixels));
        return (mean[0] + mean[1] + mean[2]) / 3;
      };
      const double aligned = difference(0), half = difference(0.5), turned = difference(2);
      EXPECT_LT(aligned, 0.012) << camera.file;
      EXPECT_LT(aligned, 0.4 * turned)
          << camera.file << " aligned " << aligned << " turned " << turned;
      EXPECT_LT(aligned, 0.75 * half) << camera.file << " aligned " << aligned << " half " << half;
    }
  }
}

TEST_F(SynthTest, RefusesToReplaceOutputsWithoutOverwrite) {
  const fs::path pano = WriteDirectionPanorama(dir_);
  SynthOptions options;
  options.views = 2;
  options.width = 64;
  options.height = 48;
  fs::create_directories(dir_ / "set");
  std::ofstream(dir_ / "set" / "view_001.json") << "keep me";
  const SynthResult refused = Synthesize(pano, dir_ / "set", options);
  EXPECT_EQ(refused.failure, SynthResult::Failure::kOutputExists);
  EXPECT_NE(refused.error.find("view_001.json"), std::string::npos) << refused.error;
  EXPECT_FALSE(fs::exists(dir_ / "set" / "view_000.jpg"));  // Nothing written.
  options.overwrite = true;
  const SynthResult forced = Synthesize(pano, dir_ / "set", options);
  ASSERT_TRUE(forced.ok()) << forced.error;
  std::optional<io::GravityReading> reading;
  EXPECT_TRUE(io::ReadGravitySidecar(dir_ / "set" / "view_001.jpg", &reading).ok);
  EXPECT_TRUE(reading.has_value());
  // A second forced run over a complete set works too.
  EXPECT_TRUE(Synthesize(pano, dir_ / "set", options).ok());
}

TEST_F(SynthTest, BadInputsAreReportedNamingTheFile) {
  SynthOptions options;
  options.views = 1;
  const SynthResult missing = Synthesize(dir_ / "missing.jpg", dir_ / "a", options);
  EXPECT_EQ(missing.failure, SynthResult::Failure::kBadInput);
  EXPECT_NE(missing.error.find("missing.jpg"), std::string::npos) << missing.error;

  std::ofstream(dir_ / "garbage.jpg") << "not an image";
  const SynthResult garbage = Synthesize(dir_ / "garbage.jpg", dir_ / "b", options);
  EXPECT_EQ(garbage.failure, SynthResult::Failure::kBadInput);
  EXPECT_NE(garbage.error.find("garbage.jpg"), std::string::npos) << garbage.error;

  ASSERT_TRUE(io::WriteImage(dir_ / "square.png", cv::Mat(64, 64, CV_32FC3, cv::Scalar::all(0.5)),
                             io::WriteOptions())
                  .ok);
  const SynthResult square = Synthesize(dir_ / "square.png", dir_ / "c", options);
  EXPECT_EQ(square.failure, SynthResult::Failure::kBadInput);
  EXPECT_NE(square.error.find("equirectangular"), std::string::npos) << square.error;

  options.fov_deg = 0;
  const SynthResult bad = Synthesize(dir_ / "square.png", dir_ / "d", options);
  EXPECT_EQ(bad.failure, SynthResult::Failure::kBadOptions);
  EXPECT_NE(bad.error.find("fov_deg"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir_ / "d"));
}

}  // namespace
}  // namespace plumb::synth
