#include "lib/compose/compose.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "lib/compose/projection.h"
#include "lib/io/image.h"
#include "lib/synth/synth.h"
#include "tests/support/images.h"
#include "tests/support/temp_dir.h"

namespace plumb::compose {
namespace {

namespace fs = std::filesystem;
const char* kPanorama = "../shared/data/equirect/pannellum_examplepano.jpg";

// Peak signal-to-noise ratio of b against a over mask, for values in [0, 1].
double Psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  diff = diff.mul(diff);
  const cv::Scalar sum = cv::sum(diff.setTo(0, mask == 0));
  const double mse = (sum[0] + sum[1] + sum[2]) / (3.0 * cv::countNonZero(mask));
  return 10.0 * std::log10(1.0 / mse);
}

class ComposeTest : public testing::TempDirTest {
 protected:
  // Views with exact cameras, as EXR so that no JPEG loss enters (EXR holds the panorama's
  // encoded values; the compositor takes float files as they are).
  void MakeViews(int views, double step_deg, double scale_view = 1.0, double yaw0_deg = 0) {
    synth::SynthOptions options;
    options.yaw0_deg = yaw0_deg;
    options.views = views;
    options.step_deg = step_deg;
    options.width = 512;
    options.height = 384;
    options.extension = "exr";
    options.gravity_noise_deg = 0;
    options.seed = 7;
    synth_ = synth::Synthesize(fs::path(kPanorama), dir_, options);
    ASSERT_TRUE(synth_.ok()) << synth_.error;
    for (const synth::SynthView& view : synth_.views) {
      images_.push_back({dir_ / view.image_file, view.camera});
    }
    if (scale_view != 1.0) ScaleFile(images_[1 % views].path, scale_view);
  }

  void ScaleFile(const fs::path& path, double factor) {
    cv::Mat pixels = testing::LoadPixels(path.string()) * factor;
    io::WriteOptions write;
    write.overwrite = true;
    ASSERT_TRUE(io::WriteImage(path, pixels, write).ok);
  }

  synth::SynthResult synth_;
  std::vector<ComposeImage> images_;
};

TEST_F(ComposeTest, StitchOfExactViewsReproducesTheSourcePanorama) {
  if (!fs::exists(kPanorama)) GTEST_SKIP() << kPanorama << " missing";
  MakeViews(8, 45);
  ComposeOptions options;
  options.canvas.width = 2048;
  const ComposeResult result = ComposePanorama(images_, options);
  ASSERT_TRUE(result.error.empty()) << result.error;
  EXPECT_EQ(result.canvas.projection, Projection::kEquirectangular);
  EXPECT_TRUE(result.canvas.full_360);
  ASSERT_EQ(result.pixels.cols, 2048);

  // The canvas lies on the source's pixel grid, shifted by whole rows: find the shift.
  const Vec2 origin =
      EquirectFromDirection(WorldRayFromCanvasPixel(result.canvas, Vec2(0, 0)), 2048, 1024);
  EXPECT_NEAR(origin.x(), 0.0, 1e-6);
  const int row = static_cast<int>(std::lround(origin.y()));
  EXPECT_NEAR(origin.y(), row, 1e-6);
  cv::Mat source = testing::LoadPixels(kPanorama);
  cv::resize(source, source, cv::Size(2048, 1024), 0, 0, cv::INTER_AREA);
  const cv::Mat expected = source(cv::Rect(0, row, 2048, result.pixels.rows));
  cv::Mat inner;  // Away from the footprint's edge, where the views' own border filtering acts.
  cv::erode(result.mask, inner, cv::Mat::ones(9, 9, CV_8U));
  ASSERT_GT(cv::countNonZero(inner), 2048 * 300);
  const double psnr = Psnr(expected, result.pixels, inner);
  EXPECT_GT(psnr, 30.0);
  std::cout << "PSNR against the source panorama: " << psnr << " dB\n";
  // Equal exposures: gains stay at 1.
  for (const Eigen::Vector3d& g : result.gains) EXPECT_NEAR(g.mean(), 1.0, 0.02);
}

TEST_F(ComposeTest, GainsRecoverAKnownExposureOffset) {
  if (!fs::exists(kPanorama)) GTEST_SKIP() << kPanorama << " missing";
  MakeViews(8, 45, /*scale_view=*/0.7);
  ComposeOptions options;
  options.canvas.width = 1024;
  const ComposeResult result = ComposePanorama(images_, options);
  ASSERT_TRUE(result.error.empty()) << result.error;
  double others = 0;
  for (size_t i = 0; i < result.gains.size(); ++i) others += i == 1 ? 0 : result.gains[i].mean();
  others /= result.gains.size() - 1;
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(result.gains[1][c] / others, 1 / 0.7, 0.01 / 0.7) << result.gains[1].transpose();
  }
}

TEST_F(ComposeTest, FloatInputKeepsValuesAboveOneAndIsLinear) {
  if (!fs::exists(kPanorama)) GTEST_SKIP() << kPanorama << " missing";
  MakeViews(8, 45);
  ComposeOptions options;
  options.canvas.width = 1024;
  options.exposure = false;
  options.seams.method = SeamMethod::kVoronoi;  // Colour-blind, so the same seams for both.
  const ComposeResult plain = ComposePanorama(images_, options);
  ASSERT_TRUE(plain.error.empty()) << plain.error;
  for (const ComposeImage& image : images_) ScaleFile(image.path, 4.0);
  const ComposeResult bright = ComposePanorama(images_, options);
  ASSERT_TRUE(bright.error.empty()) << bright.error;
  double max_value = 0;
  cv::minMaxLoc(bright.pixels.reshape(1), nullptr, &max_value);
  EXPECT_GT(max_value, 2.0);
  // Half-float EXR views hold 11 significant bits: compare within that.
  cv::Mat diff;
  cv::absdiff(bright.pixels, plain.pixels * 4.0, diff);
  double max_diff = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
  EXPECT_LT(max_diff, 4.0 * 2e-3);
}

TEST_F(ComposeTest, CropKeepsOnlyValidPixels) {
  if (!fs::exists(kPanorama)) GTEST_SKIP() << kPanorama << " missing";
  MakeViews(3, 40);
  ComposeOptions options;
  options.crop = true;
  const ComposeResult result = ComposePanorama(images_, options);
  ASSERT_TRUE(result.error.empty()) << result.error;
  EXPECT_FALSE(result.canvas.full_360);
  EXPECT_EQ(cv::countNonZero(result.mask), result.mask.rows * result.mask.cols);
  EXPECT_GT(result.crop.area(), 0.5 * result.canvas.width * result.canvas.height);
}

// Largest absolute difference of two CV_32FC3 images over mask.
double MaxDiff(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  cv::Mat largest;
  cv::reduce(diff.reshape(1, static_cast<int>(diff.total())), largest, 1, cv::REDUCE_MAX);
  double worst = 0;
  cv::minMaxLoc(largest.reshape(1, diff.rows), nullptr, &worst, nullptr, nullptr, mask);
  return worst;
}

// Strips (fine bands per strip, coarse bands over the whole canvas) reproduce the whole-canvas
// blend: the same mask, and pixels close to it: within 7e-3 (under two 8-bit steps;
// measured 4.6e-3) away from the panorama's outer border, within 3e-2 next to it, where each strip
// extends the images into the empty canvas from its own part only (measured 1.4e-2, a few pixels
// near image corners). Not equal: issue 5's note says why this is still open.
cv::Mat Interior(const cv::Mat& mask, int levels) {
  cv::Mat inner;
  const int r = 1 << levels;
  cv::erode(mask, inner,
            cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1)));
  return inner;
}

TEST_F(ComposeTest, StripsMatchTheWholeCanvasBlend) {
  if (!fs::exists(kPanorama)) GTEST_SKIP() << kPanorama << " missing";
  MakeViews(8, 45);
  ComposeOptions options;
  options.canvas.width = 4096;
  const ComposeResult whole = ComposePanorama(images_, options);
  ASSERT_TRUE(whole.error.empty()) << whole.error;
  ASSERT_EQ(whole.strips, 1);
  ASSERT_GT(whole.levels, 4);  // So that the coarse bands are blended apart.
  options.whole_canvas_megapixels = 0;
  options.strip_megapixels = 0.5;
  std::vector<int> first_rows;
  cv::Mat pixels(whole.pixels.size(), CV_32FC3, cv::Scalar::all(-1)), mask(pixels.size(), CV_8U);
  const ComposeResult strips = ComposePanorama(images_, options, [&](const ComposedRows& rows) {
    first_rows.push_back(rows.first_row);
    EXPECT_EQ(rows.crop, whole.crop);
    EXPECT_EQ(rows.pixels.cols, whole.pixels.cols);
    const cv::Rect part(0, rows.first_row, rows.pixels.cols, rows.pixels.rows);
    rows.pixels.copyTo(pixels(part));
    rows.mask.copyTo(mask(part));
    return std::string();
  });
  ASSERT_TRUE(strips.error.empty()) << strips.error;
  EXPECT_GT(strips.strips, 8);
  EXPECT_TRUE(strips.pixels.empty());
  ASSERT_GE(first_rows.size(), 2u);
  EXPECT_EQ(first_rows[0], 0);
  for (size_t k = 1; k < first_rows.size(); ++k) {
    EXPECT_EQ(first_rows[k], first_rows[k - 1] + options.output_rows);
  }
  EXPECT_EQ(cv::countNonZero(mask != whole.mask), 0);
  const double worst = MaxDiff(pixels, whole.pixels, Interior(whole.mask, whole.levels));
  EXPECT_LT(worst, 7e-3);
  const double border = MaxDiff(pixels, whole.pixels, whole.mask);
  EXPECT_LT(border, 3e-2);
  std::cout << whole.levels << " levels, " << strips.strips
            << " strips: largest difference to the whole canvas " << worst << " inside, " << border
            << " next to the border\n";
}

// Mean absolute difference of columns a and b of a CV_32FC3 image over the rows where both are
// valid.
double ColumnDifference(const cv::Mat& pixels, const cv::Mat& mask, int a, int b) {
  double sum = 0;
  int count = 0;
  for (int y = 0; y < pixels.rows; ++y) {
    if (mask.at<uchar>(y, a) == 0 || mask.at<uchar>(y, b) == 0) continue;
    const cv::Vec3f d = pixels.at<cv::Vec3f>(y, a) - pixels.at<cv::Vec3f>(y, b);
    sum += (std::abs(d[0]) + std::abs(d[1]) + std::abs(d[2])) / 3;
    ++count;
  }
  return count > 0 ? sum / count : 0;
}

// A full 360 whose seam at +-180 degrees joins two views of different exposure (no gains, so the
// step must be blended away): the left and right columns meet as smoothly as neighbouring
// columns anywhere else, blended whole (multiband, feather) or in strips. Without blending across
// the edge the step stays (measured 0.058 against 0.014 for neighbouring columns).
TEST_F(ComposeTest, FullCircleBlendsAcrossTheLeftRightEdge) {
  if (!fs::exists(kPanorama)) GTEST_SKIP() << kPanorama << " missing";
  MakeViews(8, 45, /*scale_view=*/1.0, /*yaw0_deg=*/22.5);  // Views 3, 4 meet at 180 degrees.
  ScaleFile(images_[4].path, 0.6);
  for (int run = 0; run < 3; ++run) {
    const BlendMethod method = run == 1 ? BlendMethod::kFeather : BlendMethod::kMultiBand;
    ComposeOptions options;
    options.canvas.width = 2048;
    options.exposure = false;
    options.blend = method;
    if (run == 2) {
      options.whole_canvas_megapixels = 0;
      options.strip_megapixels = 0.3;
    }
    options.seams.method = SeamMethod::kVoronoi;
    const ComposeResult result = ComposePanorama(images_, options);
    ASSERT_TRUE(result.error.empty()) << result.error;
    ASSERT_TRUE(result.canvas.full_360);
    const int w = result.pixels.cols;
    std::vector<double> interior;
    for (int x = 0; x + 1 < w; ++x) {
      interior.push_back(ColumnDifference(result.pixels, result.mask, x, x + 1));
    }
    std::sort(interior.begin(), interior.end());
    const double typical = interior[interior.size() / 2];
    const double edge = ColumnDifference(result.pixels, result.mask, 0, w - 1);
    EXPECT_LT(edge, 2.0 * typical) << BlendMethodName(method) << ", " << result.strips << " strips";
    // Both edge columns are covered where the difference is taken.
    EXPECT_GT(cv::countNonZero(result.mask.col(0) & result.mask.col(w - 1)), result.mask.rows / 2);
    std::cout << BlendMethodName(method) << " in " << result.strips
              << " strips: edge columns differ by " << edge
              << ", neighbouring columns typically by " << typical << "\n";
  }
}

TEST_F(ComposeTest, ProgressReportsEveryImageAndStrip) {
  if (!fs::exists(kPanorama)) GTEST_SKIP() << kPanorama << " missing";
  MakeViews(3, 40);
  for (double whole_mp : {24.0, 0.0}) {
    std::mutex mutex;
    std::map<std::string, std::vector<std::pair<int, int>>> calls;
    ComposeOptions options;
    options.canvas.width = 1600;
    options.whole_canvas_megapixels = whole_mp;
    options.strip_megapixels = 0.3;
    options.progress = [&](std::string_view stage, int done, int total) {
      std::lock_guard<std::mutex> lock(mutex);
      calls[std::string(stage)].emplace_back(done, total);
    };
    const ComposeResult result = ComposePanorama(images_, options);
    ASSERT_TRUE(result.error.empty()) << result.error;
    for (const char* stage : {"exposure", "seams"}) {
      EXPECT_EQ(calls[stage], (std::vector<std::pair<int, int>>{{0, 1}, {1, 1}})) << stage;
    }
    std::vector<std::pair<int, int>> warp, blend;
    for (int i = 0; i <= 3; ++i) warp.emplace_back(i, 3);
    for (int s = 0; s <= result.strips; ++s) blend.emplace_back(s, result.strips);
    EXPECT_EQ(calls["warp"], warp);
    EXPECT_EQ(calls["blend"], blend);
    EXPECT_EQ(result.strips > 1, whole_mp == 0);
  }
}

TEST_F(ComposeTest, CroppedStripsMatchTheCroppedWholeCanvas) {
  if (!fs::exists(kPanorama)) GTEST_SKIP() << kPanorama << " missing";
  MakeViews(3, 40);
  ComposeOptions options;
  options.crop = true;
  options.canvas.width = 1600;
  const ComposeResult whole = ComposePanorama(images_, options);
  ASSERT_TRUE(whole.error.empty()) << whole.error;
  options.whole_canvas_megapixels = 0;
  options.strip_megapixels = 0.3;
  const ComposeResult strips = ComposePanorama(images_, options);
  ASSERT_TRUE(strips.error.empty()) << strips.error;
  EXPECT_GT(strips.strips, 2);
  EXPECT_EQ(strips.crop, whole.crop);
  ASSERT_EQ(strips.pixels.size(), whole.pixels.size());
  EXPECT_EQ(cv::countNonZero(strips.mask), strips.mask.rows * strips.mask.cols);
  EXPECT_LT(MaxDiff(strips.pixels, whole.pixels, Interior(whole.mask, whole.levels)), 7e-3);
  EXPECT_LT(MaxDiff(strips.pixels, whole.pixels, whole.mask), 3e-2);
}

TEST_F(ComposeTest, SinkErrorEndsTheComposition) {
  if (!fs::exists(kPanorama)) GTEST_SKIP() << kPanorama << " missing";
  MakeViews(3, 40);
  int calls = 0;
  const ComposeResult result = ComposePanorama(images_, ComposeOptions(), [&](const ComposedRows&) {
    ++calls;
    return std::string("out.jpg: disk full");
  });
  EXPECT_EQ(result.error, "out.jpg: disk full");
  EXPECT_EQ(calls, 1);
}

TEST_F(ComposeTest, UnreadableImageIsReportedByName) {
  images_.push_back({dir_ / "missing.exr", camera::MakeCamera(512, 384, 400, 0, Mat3::Identity())});
  const ComposeResult result = ComposePanorama(images_, ComposeOptions());
  EXPECT_NE(result.error.find("missing.exr"), std::string::npos) << result.error;
}

}  // namespace
}  // namespace plumb::compose
