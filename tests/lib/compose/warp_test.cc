#include "lib/compose/warp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "lib/compose/crop.h"
#include "lib/synth/procedural.h"
#include "lib/synth/synth.h"
#include "solvers/gravity.h"

namespace plumb::compose {
namespace {

constexpr double kPi = M_PI;
constexpr double kDeg = M_PI / 180.0;

camera::Camera View(double yaw_deg, double pitch_deg, double roll_deg, double fov_deg, int width,
                    int height, double lambda = 0) {
  return synth::MakeViewCamera(
      width, height, fov_deg, lambda,
      RotationY(yaw_deg * kDeg) * AlignmentFromRollPitch(roll_deg * kDeg, pitch_deg * kDeg));
}

// The procedural panorama (2048 x 1024), made once.
const cv::Mat& Panorama() {
  static const cv::Mat panorama = [] {
    synth::ProceduralOptions options;
    options.height = 1024;
    options.seed = 3;
    return synth::RenderProceduralEquirect(options);
  }();
  return panorama;
}

// The panorama with its finest detail (near its Nyquist limit, where any resampling filters)
// taken out: a Gaussian of 1 pixel.
const cv::Mat& SmoothPanorama() {
  static const cv::Mat smooth = [] {
    cv::Mat out;
    cv::GaussianBlur(Panorama(), out, cv::Size(0, 0), 1.0);
    return out;
  }();
  return smooth;
}

cv::Mat RenderView(const camera::Camera& camera, bool smooth = false) {
  static const synth::EquirectPyramid sharp = synth::BuildEquirectPyramid(Panorama());
  static const synth::EquirectPyramid smoothed = synth::BuildEquirectPyramid(SmoothPanorama());
  return synth::RenderView(smooth ? smoothed : sharp, camera, synth::RenderOptions());
}

double Psnr(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  diff = diff.mul(diff);
  double total = 0;
  long long count = 0;
  for (int y = 0; y < diff.rows; ++y) {
    for (int x = 0; x < diff.cols; ++x) {
      if (!mask.at<uchar>(y, x)) continue;
      const cv::Vec3f& d = diff.at<cv::Vec3f>(y, x);
      total += d[0] + d[1] + d[2];
      count += 3;
    }
  }
  EXPECT_GT(count, 0);
  return 10 * std::log10(1.0 / (total / std::max<long long>(count, 1)));
}

cv::Mat Eroded(const cv::Mat& mask, int pixels) {
  cv::Mat out;
  cv::erode(mask, out, cv::Mat::ones(2 * pixels + 1, 2 * pixels + 1, CV_8U), cv::Point(-1, -1), 1,
            cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

// The inverse warp: the camera's image resampled from a warped piece (cv::remap, bicubic), and
// where it is defined (the piece's mask, eroded to keep the bicubic support inside).
void InverseWarp(const WarpedImage& piece, const Canvas& canvas, const camera::Camera& camera,
                 cv::Mat* image, cv::Mat* valid) {
  cv::Mat map_x(camera.height, camera.width, CV_32F), map_y(camera.height, camera.width, CV_32F);
  *valid = cv::Mat::zeros(camera.height, camera.width, CV_8U);
  const cv::Mat inner = Eroded(piece.mask, 2);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Vec3 ray =
          camera.R_world_from_camera * camera::RayInCameraFromPixel(camera, Vec2(x, y));
      Vec2 p;
      map_x.at<float>(y, x) = map_y.at<float>(y, x) = -100;
      if (!CanvasPixelFromWorldRay(canvas, ray, &p)) continue;
      p -= Vec2(piece.corner.x, piece.corner.y);
      map_x.at<float>(y, x) = static_cast<float>(p.x());
      map_y.at<float>(y, x) = static_cast<float>(p.y());
      const int ix = static_cast<int>(std::lround(p.x())),
                iy = static_cast<int>(std::lround(p.y()));
      if (ix >= 0 && iy >= 0 && ix < inner.cols && iy < inner.rows && inner.at<uchar>(iy, ix)) {
        valid->at<uchar>(y, x) = 255;
      }
    }
  }
  cv::remap(piece.pixels, *image, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_CONSTANT);
}

// Excludes a border of the image.
cv::Mat WithoutBorder(const cv::Mat& mask, int border) {
  cv::Mat out = cv::Mat::zeros(mask.size(), CV_8U);
  const cv::Rect inner(border, border, mask.cols - 2 * border, mask.rows - 2 * border);
  mask(inner).copyTo(out(inner));
  return out;
}

TEST(WarpTest, OptionsCheck) {
  EXPECT_EQ(WarpOptions().Check(), "");
  WarpOptions options;
  options.tile_size = 8;
  EXPECT_NE(options.Check(), "");
  options = WarpOptions();
  options.max_footprint_px = 0.5;
  EXPECT_NE(options.Check(), "");
}

TEST(WarpTest, RoundTripReproducesTheView) {
  const camera::Camera camera = View(30, 8, 3, 70, 640, 480, -0.1);
  const cv::Mat view = RenderView(camera);
  // Canvases finer than the view, so that the round trip loses nothing.
  CanvasOptions options;
  const Canvas native = ChooseCanvas({camera}, options);
  options.width = 2 * native.width;
  for (const Canvas& canvas :
       {ChooseCanvas({camera}, options),
        FullSphereCanvas(2 * static_cast<int>(2 * kPi * camera.focal_px)), [&] {
          CanvasOptions cylinder = options;
          cylinder.projection = Projection::kCylindrical;
          return ChooseCanvas({camera}, cylinder);
        }()}) {
    const std::vector<WarpedImage> pieces = WarpImage(view, 1.0, camera, canvas, WarpOptions());
    ASSERT_EQ(pieces.size(), 1u) << ProjectionName(canvas.projection);
    cv::Mat back, valid;
    InverseWarp(pieces[0], canvas, camera, &back, &valid);
    const cv::Mat compared = WithoutBorder(valid, 4);
    EXPECT_GT(cv::countNonZero(compared), 0.9 * (640 - 8) * (480 - 8));
    const double psnr = Psnr(back, view, compared);
    EXPECT_GT(psnr, 40.0) << ProjectionName(canvas.projection);
    std::printf("round trip through %s %dx%d: PSNR %.1f dB\n", ProjectionName(canvas.projection),
                canvas.width, canvas.height, psnr);
  }
}

TEST(WarpTest, ViewWarpedToTheSourceCanvasMatchesTheSource) {
  // A ring of views at about the panorama's resolution, stitched at its width.
  synth::SynthOptions synth_options;
  synth_options.width = 640;
  synth_options.height = 480;
  synth_options.fov_deg = 78;
  std::vector<camera::Camera> cameras;
  for (const synth::SynthView& v : synth::PlanViews(synth_options)) cameras.push_back(v.camera);
  CanvasOptions options;
  options.width = Panorama().cols;
  const Canvas canvas = ChooseCanvas(cameras, options);
  ASSERT_TRUE(canvas.full_360);
  const int first_row = static_cast<int>(
      std::lround((canvas.plane_origin.y() + 0.5 * kPi) * canvas.pixels_per_radian - 0.5));
  for (int i : {0, 4}) {
    const std::vector<WarpedImage> pieces =
        WarpImage(RenderView(cameras[i], true), 1.0, cameras[i], canvas, WarpOptions());
    ASSERT_EQ(pieces.size(), 1u);
    const WarpedImage& piece = pieces[0];
    const cv::Mat source =
        SmoothPanorama()(cv::Rect(piece.corner + cv::Point(0, first_row), piece.pixels.size()));
    const double psnr = Psnr(piece.pixels, source, Eroded(piece.mask, 3));
    EXPECT_GT(psnr, 40.0);
    // The sharp panorama loses some of its finest detail to both resamplings (rendering the view,
    // warping it back), no more.
    const std::vector<WarpedImage> sharp =
        WarpImage(RenderView(cameras[i]), 1.0, cameras[i], canvas, WarpOptions());
    ASSERT_EQ(sharp.size(), 1u);
    ASSERT_EQ(sharp[0].Roi(), piece.Roi());
    const double sharp_psnr =
        Psnr(sharp[0].pixels,
             Panorama()(cv::Rect(piece.corner + cv::Point(0, first_row), piece.pixels.size())),
             Eroded(piece.mask, 3));
    EXPECT_GT(sharp_psnr, 33.0);
    // On the source's grid: no sub-pixel shift between the two inside the footprint.
    const cv::Rect inside = LargestValidRectangle(Eroded(piece.mask, 3));
    cv::Mat grey_piece, grey_source;
    cv::cvtColor(piece.pixels(inside), grey_piece, cv::COLOR_RGB2GRAY);
    cv::cvtColor(source(inside), grey_source, cv::COLOR_RGB2GRAY);
    grey_piece.convertTo(grey_piece, CV_64F);
    grey_source.convertTo(grey_source, CV_64F);
    const cv::Point2d shift = cv::phaseCorrelate(grey_source, grey_piece);
    EXPECT_LT(std::hypot(shift.x, shift.y), 0.05);
    std::printf(
        "view %d on the source grid: PSNR %.1f dB (sharp source %.1f dB), shift (%.3f, %.3f) px\n",
        i, psnr, sharp_psnr, shift.x, shift.y);
  }
}

// Warping in windows of a few columns (SourceWarper) gives exactly WarpImage's pixels: the
// windows' pieces, pasted onto the canvas, equal the whole pieces there (a straddling image with
// a pyramid level in use, so both the wrap and the filtering are covered).
TEST(WarpTest, WindowsReproduceTheWholeWarp) {
  const camera::Camera camera = View(178, 40, 2, 70, 800, 600);
  const cv::Mat view = RenderView(camera);
  const Canvas canvas = FullSphereCanvas(1024);
  const std::vector<WarpedImage> whole = WarpImage(view, 1.0, camera, canvas, WarpOptions());
  ASSERT_EQ(whole.size(), 2u);
  cv::Mat expected = cv::Mat::zeros(canvas.height, canvas.width, CV_32FC3);
  cv::Mat expected_mask = cv::Mat::zeros(canvas.height, canvas.width, CV_8U);
  for (const WarpedImage& piece : whole) {
    piece.pixels.copyTo(expected(piece.Roi()));
    piece.mask.copyTo(expected_mask(piece.Roi()));
  }
  const SourceWarper warper(view, 1.0, camera, canvas, WarpOptions());
  EXPECT_EQ(warper.Rois(), FootprintRois(camera, canvas));
  cv::Mat pasted = cv::Mat::zeros(expected.size(), CV_32FC3);
  cv::Mat pasted_mask = cv::Mat::zeros(expected.size(), CV_8U);
  int pieces = 0;
  for (int x = 0; x < canvas.width; x += 100) {
    for (const WarpedImage& piece : warper.Warp(cv::Rect(x, 0, 100, canvas.height))) {
      EXPECT_GE(piece.corner.x, x);
      EXPECT_LE(piece.Roi().br().x, x + 100);
      piece.pixels.copyTo(pasted(piece.Roi()));
      piece.mask.copyTo(pasted_mask(piece.Roi()));
      ++pieces;
    }
  }
  EXPECT_GT(pieces, 2);
  EXPECT_EQ(cv::countNonZero(pasted_mask != expected_mask), 0);
  EXPECT_EQ(cv::norm(pasted, expected, cv::NORM_INF), 0.0);
}

TEST(WarpTest, StraddlingImageComesAsTwoPiecesThatTile) {
  const camera::Camera camera = View(178, 5, 2, 70, 400, 300);
  const cv::Mat view = RenderView(camera);
  const Canvas canvas = FullSphereCanvas(1024);
  const std::vector<WarpedImage> pieces = WarpImage(view, 1.0, camera, canvas, WarpOptions());
  ASSERT_EQ(pieces.size(), 2u);
  // One piece ends at the right edge, the other starts at the left.
  const WarpedImage& right = pieces[0].corner.x > 0 ? pieces[0] : pieces[1];
  const WarpedImage& left = pieces[0].corner.x > 0 ? pieces[1] : pieces[0];
  EXPECT_EQ(right.Roi().br().x, canvas.width);
  EXPECT_EQ(left.corner.x, 0);
  EXPECT_EQ(left.source, right.source);

  // The same canvas turned half a turn sees the image in one piece: the two pieces, put side by
  // side across the edge, are that piece.
  Canvas turned = canvas;
  turned.centre_yaw_rad = kPi;
  const std::vector<WarpedImage> whole = WarpImage(view, 1.0, camera, turned, WarpOptions());
  ASSERT_EQ(whole.size(), 1u);
  cv::Mat joined = cv::Mat::zeros(canvas.height, canvas.width, CV_32FC3);
  cv::Mat joined_mask = cv::Mat::zeros(canvas.height, canvas.width, CV_8U);
  for (const WarpedImage* piece : {&left, &right}) {
    piece->pixels.copyTo(joined(piece->Roi()));
    piece->mask.copyTo(joined_mask(piece->Roi()));
  }
  // Pixel x of the turned canvas is pixel x + width / 2 of the other.
  int mask_mismatches = 0;
  double max_difference = 0;
  for (int y = 0; y < canvas.height; ++y) {
    for (int x = 0; x < canvas.width; ++x) {
      const int xt = (x + canvas.width / 2) % canvas.width;
      const cv::Point pt(xt - whole[0].corner.x, y - whole[0].corner.y);
      const bool in_whole = pt.x >= 0 && pt.y >= 0 && pt.x < whole[0].pixels.cols &&
                            pt.y < whole[0].pixels.rows && whole[0].mask.at<uchar>(pt);
      const bool in_joined = joined_mask.at<uchar>(y, x) != 0;
      if (in_whole != in_joined) ++mask_mismatches;
      if (in_whole && in_joined) {
        max_difference = std::max(
            max_difference,
            cv::norm(whole[0].pixels.at<cv::Vec3f>(pt) - joined.at<cv::Vec3f>(y, x), cv::NORM_INF));
      }
    }
  }
  EXPECT_LE(mask_mismatches, 2);
  EXPECT_LT(max_difference, 1e-4);
  EXPECT_GT(cv::countNonZero(joined_mask.col(0)), 100);
  EXPECT_GT(cv::countNonZero(joined_mask.col(canvas.width - 1)), 100);
}

TEST(WarpTest, MaskIsWhereTheImageIsSeen) {
  // A source at half resolution on a small full-sphere canvas, with a view of the zenith among
  // them; brute force over every canvas pixel.
  const Canvas canvas = FullSphereCanvas(512);
  for (const camera::Camera& camera :
       {View(-60, 20, 10, 90, 300, 200, -0.15), View(10, 80, 0, 60, 300, 200)}) {
    cv::Mat source(100, 150, CV_32FC3, cv::Scalar(0.5, 0.25, 1.0));
    const double scale = 0.5;
    const std::vector<WarpedImage> pieces = WarpImage(source, scale, camera, canvas, WarpOptions());
    ASSERT_FALSE(pieces.empty());
    cv::Mat mask = cv::Mat::zeros(canvas.height, canvas.width, CV_8U);
    for (const WarpedImage& piece : pieces) {
      EXPECT_EQ(cv::countNonZero(mask(piece.Roi())), 0);  // Pieces do not overlap.
      piece.mask.copyTo(mask(piece.Roi()));
      cv::Mat values;
      piece.pixels.copyTo(values, piece.mask);
      EXPECT_LT(cv::norm(values, cv::Mat(piece.pixels.size(), CV_32FC3, cv::Scalar(0.5, 0.25, 1)),
                         cv::NORM_INF, piece.mask),
                1e-5);
    }
    int mismatches = 0;
    for (int y = 0; y < canvas.height; ++y) {
      for (int x = 0; x < canvas.width; ++x) {
        const Vec3 ray = WorldRayFromCanvasPixel(canvas, Vec2(x, y));
        Vec2 p;
        bool seen =
            camera::PixelFromRayInCamera(camera, camera.R_world_from_camera.transpose() * ray, &p);
        const Vec2 s = (p + Vec2(0.5, 0.5)) * scale - Vec2(0.5, 0.5);
        seen = seen && s.x() >= 0 && s.y() >= 0 && s.x() <= source.cols - 1 &&
               s.y() <= source.rows - 1;
        if (seen != (mask.at<uchar>(y, x) != 0)) ++mismatches;
      }
    }
    EXPECT_EQ(mismatches, 0);
  }
  // A camera looking away from a rectilinear canvas gives nothing.
  Canvas ahead;
  ahead.projection = Projection::kRectilinear;
  ahead.width = ahead.height = 200;
  ahead.pixels_per_radian = 100;
  ahead.plane_origin = Vec2(-1, -1);
  EXPECT_TRUE(WarpImage(cv::Mat(100, 150, CV_32FC3, cv::Scalar::all(1)), 0.5,
                        View(180, 0, 0, 60, 300, 200), ahead, WarpOptions())
                  .empty());
}

// A pattern of horizontal and vertical sinusoids at `frequency` cycles per pixel.
cv::Mat Grating(int width, int height, double frequency) {
  cv::Mat image(height, width, CV_32FC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const float v = static_cast<float>(0.5 + 0.2 * std::sin(2 * kPi * frequency * x) +
                                         0.2 * std::sin(2 * kPi * frequency * y));
      image.at<cv::Vec3f>(y, x) = cv::Vec3f(v, v, v);
    }
  }
  return image;
}

TEST(WarpTest, DownscalingDoesNotAlias) {
  const camera::Camera camera = View(0, 0, 0, 80, 1024, 768);
  const Canvas quarter = ScaleCanvas(ChooseCanvas({camera}, CanvasOptions()), 0.25);
  WarpOptions plain;
  plain.max_footprint_px = 1e9;  // Never the pyramid: plain bicubic.
  auto stats = [&](const cv::Mat& source, const WarpOptions& options, double* mean, double* std) {
    const std::vector<WarpedImage> pieces = WarpImage(source, 1.0, camera, quarter, options);
    ASSERT_EQ(pieces.size(), 1u);
    cv::Mat m, s;
    cv::meanStdDev(pieces[0].pixels, m, s, Eroded(pieces[0].mask, 3));
    *mean = m.at<double>(0);
    *std = s.at<double>(0);
  };
  // 0.35 cycles per source pixel is 1.4 per canvas pixel: nothing of it may survive.
  const cv::Mat fine = Grating(1024, 768, 0.35);
  double mean, std, plain_mean, plain_std;
  stats(fine, WarpOptions(), &mean, &std);
  stats(fine, plain, &plain_mean, &plain_std);
  std::printf("aliased energy: std %.4f with the pyramid, %.4f plain bicubic\n", std, plain_std);
  EXPECT_GT(plain_std, 0.05);  // Plain bicubic aliases it into a visible pattern.
  EXPECT_LT(std, 0.1 * plain_std);
  EXPECT_NEAR(mean, 0.5, 0.01);
  // 0.02 cycles per source pixel (0.08 per canvas pixel) passes.
  const cv::Mat coarse = Grating(1024, 768, 0.02);
  stats(coarse, WarpOptions(), &mean, &std);
  stats(coarse, plain, &plain_mean, &plain_std);
  EXPECT_GT(std, 0.9 * plain_std);
  EXPECT_NEAR(mean, plain_mean, 0.01);
}

}  // namespace
}  // namespace plumb::compose
