#include "lib/features/features.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "tests/support/images.h"

namespace plumb::features {
namespace {

const std::string kSequences = "../shared/data/sequences/";

// Index of the keypoint of `set` nearest to p, and its distance.
std::pair<int, double> Nearest(const std::vector<Eigen::Vector2d>& set, const Eigen::Vector2d& p) {
  int best = -1;
  double best_d = 1e300;
  for (int k = 0; k < static_cast<int>(set.size()); ++k) {
    const double d = (set[k] - p).norm();
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return {best, best_d};
}

void ExpectIdentical(const ImageFeatures& a, const ImageFeatures& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.error, b.error);
  for (int k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.keypoints_px[k], b.keypoints_px[k]) << k;
    ASSERT_EQ(a.scales_px[k], b.scales_px[k]) << k;
    ASSERT_EQ(a.orientations_rad[k], b.orientations_rad[k]) << k;
  }
  if (a.size() > 0) {
    EXPECT_EQ(cv::norm(a.descriptors, b.descriptors, cv::NORM_INF), 0.0);
  }
}

TEST(ExtractOptions, Check) {
  EXPECT_EQ(ExtractOptions().Check(), "");
  ExtractOptions o;
  o.max_keypoints = 0;
  EXPECT_NE(o.Check(), "");
  o = ExtractOptions();
  o.max_dimension = -1;
  EXPECT_NE(o.Check(), "");
  o = ExtractOptions();
  o.threads = -2;
  EXPECT_NE(o.Check(), "");
  o = ExtractOptions();
  o.max_dimension = 0;  // Full resolution.
  EXPECT_EQ(o.Check(), "");
}

TEST(Extract, BudgetGeometryAndRootSift) {
  const cv::Mat image = testing::LoadPixels(kSequences + "vlfeat_river/river1.jpg");
  ASSERT_FALSE(image.empty());
  ASSERT_EQ(image.cols, 1024);
  ASSERT_EQ(image.rows, 768);
  ExtractOptions options;
  options.max_keypoints = 1500;
  const ImageFeatures f = ExtractImage(image, options);
  ASSERT_EQ(f.error, "");
  EXPECT_EQ(f.width, 1024);
  EXPECT_EQ(f.height, 768);
  EXPECT_EQ(f.working_width, 1024);  // Below max_dimension: no scaling.
  // This canyon view has far more than 1500 SIFT keypoints: the budget is filled, not exceeded.
  EXPECT_EQ(f.size(), 1500);
  ASSERT_EQ(f.descriptors.rows, f.size());
  ASSERT_EQ(f.descriptors.cols, 128);
  ASSERT_EQ(f.descriptors.type(), CV_8U);
  const cv::Mat unit = UnitDescriptors(f);
  ASSERT_EQ(unit.rows, f.size());
  ASSERT_EQ(unit.type(), CV_32F);
  ASSERT_EQ(static_cast<int>(f.scales_px.size()), f.size());
  ASSERT_EQ(static_cast<int>(f.orientations_rad.size()), f.size());
  ASSERT_EQ(static_cast<int>(f.responses.size()), f.size());
  for (int k = 0; k < f.size(); ++k) {
    const Eigen::Vector2d& p = f.keypoints_px[k];
    EXPECT_GE(p.x(), 0.0);
    EXPECT_LE(p.x(), f.width - 1.0);
    EXPECT_GE(p.y(), 0.0);
    EXPECT_LE(p.y(), f.height - 1.0);
    EXPECT_GT(f.scales_px[k], 0.0f);
    EXPECT_GE(f.orientations_rad[k], 0.0f);
    EXPECT_LT(f.orientations_rad[k], static_cast<float>(2.0 * M_PI));
    if (k > 0) {
      EXPECT_LE(f.responses[k], f.responses[k - 1]);  // Strongest first.
    }
    const cv::Mat d = unit.row(k);
    double min_value = 0.0;
    cv::minMaxLoc(d, &min_value);
    EXPECT_GE(min_value, 0.0) << k;
    EXPECT_NEAR(cv::norm(d, cv::NORM_L2), 1.0, 1e-5) << k;
    // RootSIFT: the squares are the L1-normalised histogram.
    const cv::Mat h = f.descriptors.row(k);
    const double l1 = cv::norm(h, cv::NORM_L1);
    for (int c = 0; c < 128; c += 37) {
      EXPECT_NEAR(d.at<float>(c) * d.at<float>(c), h.at<uchar>(c) / l1, 1e-6) << k;
    }
  }
  // A prefix of the strongest rows has the same values as the whole.
  const cv::Mat strongest = UnitDescriptors(f, 100);
  ASSERT_EQ(strongest.rows, 100);
  EXPECT_EQ(cv::norm(strongest, unit.rowRange(0, 100), cv::NORM_INF), 0.0);
  EXPECT_EQ(UnitDescriptors(f, 5000).rows, f.size());
  // The budget keeps the strongest: a smaller budget gives a prefix of a larger one.
  options.max_keypoints = 500;
  const ImageFeatures small = ExtractImage(image, options);
  ASSERT_EQ(small.size(), 500);
  for (int k = 0; k < small.size(); ++k) {
    EXPECT_EQ(small.keypoints_px[k], f.keypoints_px[k]) << k;
  }
}

TEST(Extract, PlainSiftIsUnitNormToo) {
  const cv::Mat image = testing::LoadPixels(kSequences + "vlfeat_roofs/roofs1.jpg");
  ASSERT_FALSE(image.empty());
  ExtractOptions options;
  options.root_sift = false;
  options.max_keypoints = 300;
  const ImageFeatures f = ExtractImage(image, options);
  ASSERT_EQ(f.size(), 300);
  EXPECT_FALSE(f.root_sift);
  const cv::Mat unit = UnitDescriptors(f);
  for (int k = 0; k < f.size(); ++k) {
    EXPECT_NEAR(cv::norm(unit.row(k), cv::NORM_L2), 1.0, 1e-5);
    // Plain SIFT: the histogram scaled.
    const cv::Mat h = f.descriptors.row(k);
    const double l2 = cv::norm(h, cv::NORM_L2);
    EXPECT_NEAR(unit.at<float>(k, 5), h.at<uchar>(5) / l2, 1e-6);
  }
}

// The descriptors are kept as 8 bits because OpenCV's float SIFT descriptors are the same
// integers: nothing is lost, and matching is unchanged.
TEST(Extract, EightBitDescriptorsEqualOpenCvsFloatOnes) {
  const cv::Mat image = testing::LoadPixels(kSequences + "vlfeat_roofs/roofs1.jpg");
  ASSERT_FALSE(image.empty());
  cv::Mat gray, gray8;
  cv::cvtColor(image, gray, cv::COLOR_RGB2GRAY);
  cv::normalize(gray, gray8, 0, 255, cv::NORM_MINMAX, CV_8U);
  const ExtractOptions o;
  auto sift = [&](int type) {
    return cv::SIFT::create(500, o.octave_layers, o.contrast_threshold, o.edge_threshold, o.sigma,
                            type);
  };
  std::vector<cv::KeyPoint> keypoints;
  sift(CV_8U)->detect(gray8, keypoints);
  ASSERT_GE(keypoints.size(), 500u);
  cv::Mat as_8u, as_float;
  sift(CV_8U)->compute(gray8, keypoints, as_8u);
  sift(CV_32F)->compute(gray8, keypoints, as_float);
  ASSERT_EQ(as_8u.type(), CV_8U);
  ASSERT_EQ(as_float.type(), CV_32F);
  ASSERT_EQ(as_8u.rows, as_float.rows);
  cv::Mat widened;
  as_8u.convertTo(widened, CV_32F);
  EXPECT_EQ(cv::norm(widened, as_float, cv::NORM_INF), 0.0);
}

// Pixel-centre convention: full-resolution x = (working x + 0.5) * 2 - 0.5 for a 2x downscale.
Eigen::Vector2d HalveCentred(const Eigen::Vector2d& p) {
  return (p + Eigen::Vector2d(0.5, 0.5)) / 2.0 - Eigen::Vector2d(0.5, 0.5);
}

TEST(Extract, DownscaledKeypointsAreInFullResolutionUnits) {
  const cv::Mat image = testing::LoadPixels(kSequences + "vlfeat_roofs/roofs1.jpg");
  ASSERT_FALSE(image.empty());
  ExtractOptions options;
  options.max_keypoints = 1000;
  options.max_dimension = std::max(image.cols, image.rows);
  const ImageFeatures original = ExtractImage(image, options);
  ASSERT_EQ(original.size(), 1000);

  // Nearest-neighbour upscaling: INTER_AREA brings back the very same working image, so every
  // keypoint must come back to within rounding.
  cv::Mat doubled;
  cv::resize(image, doubled, cv::Size(), 2.0, 2.0, cv::INTER_NEAREST);
  const ImageFeatures exact = ExtractImage(doubled, options);
  ASSERT_EQ(exact.error, "");
  EXPECT_EQ(exact.width, 2 * image.cols);
  EXPECT_EQ(exact.height, 2 * image.rows);
  EXPECT_EQ(exact.working_width, image.cols);
  EXPECT_EQ(exact.working_height, image.rows);
  ASSERT_EQ(exact.size(), original.size());
  int same = 0;
  for (int k = 0; k < exact.size(); ++k) {
    const auto [index, distance] =
        Nearest(original.keypoints_px, HalveCentred(exact.keypoints_px[k]));
    if (distance < 1e-3) {
      ++same;
      // Scales are in full-resolution units too.
      EXPECT_NEAR(exact.scales_px[k], 2.0f * original.scales_px[index], 1e-3f);
    }
  }
  EXPECT_GE(same, exact.size() * 99 / 100);

  // Bilinear upscaling changes the pixels slightly; keypoints still land within a pixel.
  cv::resize(image, doubled, cv::Size(), 2.0, 2.0, cv::INTER_LINEAR);
  const ImageFeatures smooth = ExtractImage(doubled, options);
  ASSERT_EQ(smooth.error, "");
  std::vector<double> distances;
  for (const Eigen::Vector2d& p : smooth.keypoints_px) {
    distances.push_back(Nearest(original.keypoints_px, HalveCentred(p)).second);
  }
  std::sort(distances.begin(), distances.end());
  EXPECT_LT(distances[distances.size() / 2], 0.2);  // Median; about 0.12 px.
  // About 75%: the weakest keypoints of the budget change with the pixels.
  const auto within_1px = std::lower_bound(distances.begin(), distances.end(), 1.0);
  EXPECT_GE(within_1px - distances.begin(), static_cast<long>(distances.size() * 0.65));
}

// Gaussian blobs at known sub-pixel centres: SIFT must find each one where it is (OpenCV's own
// coordinates are biased by a quarter pixel), also through the downscaling path.
TEST(Extract, KeypointsAreUnbiased) {
  for (int factor : {1, 2}) {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int found = 0;
    for (int t = 0; t < 30; ++t) {
      const Eigen::Vector2d centre(factor * (60 + t * 2.37), factor * (50 + t * 1.91));
      const double sigma = factor * (3.0 + t % 4);
      cv::Mat image(factor * 200, factor * 240, CV_32F);
      for (int y = 0; y < image.rows; ++y) {
        for (int x = 0; x < image.cols; ++x) {
          const double r2 = (Eigen::Vector2d(x, y) - centre).squaredNorm();
          image.at<float>(y, x) =
              static_cast<float>(0.15 + 0.7 * std::exp(-r2 / (2 * sigma * sigma)));
        }
      }
      ExtractOptions options;
      options.max_dimension = 240;  // factor 2: detected at half size.
      const ImageFeatures f = ExtractImage(image, options);
      const auto [index, distance] = Nearest(f.keypoints_px, centre);
      if (index >= 0 && distance < 1.0 * factor) {
        sum += f.keypoints_px[index] - centre;
        ++found;
      }
    }
    ASSERT_GE(found, 25) << factor;
    const Eigen::Vector2d bias = sum / found;
    EXPECT_LT(bias.norm(), 0.05 * factor) << factor << ": " << bias.transpose();
  }
}

TEST(Extract, SameResultForEveryThreadCountAndInputType) {
  std::vector<cv::Mat> images;
  for (const char* name : {"vlfeat_river/river1.jpg", "vlfeat_river/river2.jpg",
                           "vlfeat_roofs/roofs1.jpg", "vlfeat_roofs/roofs2.jpg"}) {
    images.push_back(testing::LoadPixels(kSequences + name));
    ASSERT_FALSE(images.back().empty()) << name;
  }
  ExtractOptions options;
  options.max_keypoints = 2000;
  options.max_dimension = 800;  // Exercises the downscaling path on the river images.
  options.threads = 1;
  const std::vector<ImageFeatures> one = Extract(images, options);
  options.threads = 2;
  const std::vector<ImageFeatures> two = Extract(images, options);
  options.threads = 0;
  const std::vector<ImageFeatures> all = Extract(images, options);
  ASSERT_EQ(one.size(), images.size());
  ASSERT_EQ(two.size(), images.size());
  for (size_t i = 0; i < images.size(); ++i) {
    EXPECT_EQ(one[i].error, "");
    EXPECT_GT(one[i].size(), 500);
    ExpectIdentical(one[i], two[i]);
    ExpectIdentical(one[i], all[i]);
    ExpectIdentical(one[i], ExtractImage(images[i], options));
  }
  EXPECT_EQ(one[0].working_width, 800);
  EXPECT_EQ(one[0].working_height, 600);

  // 8-bit input holds the same values as OIIO's float conversion (v / 255): same features.
  cv::Mat as_8u;
  images[2].convertTo(as_8u, CV_8U, 255.0);
  ExpectIdentical(ExtractImage(as_8u, options), one[2]);
}

TEST(Extract, GrayAndLinearInput) {
  const cv::Mat image = testing::LoadPixels(kSequences + "vlfeat_roofs/roofs2.jpg");
  ASSERT_FALSE(image.empty());
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_RGB2GRAY);
  ExtractOptions options;
  options.max_keypoints = 800;
  const ImageFeatures f = ExtractImage(gray, options);
  EXPECT_EQ(f.error, "");
  EXPECT_EQ(f.size(), 800);

  // Linear light in, flagged as such: the sRGB curve restores (approximately) the display image.
  cv::Mat linear(gray.size(), CV_32F);
  for (int r = 0; r < gray.rows; ++r) {
    for (int c = 0; c < gray.cols; ++c) {
      const float v = gray.at<float>(r, c);
      linear.at<float>(r, c) = v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
    }
  }
  options.linear_float_input = true;
  const ImageFeatures g = ExtractImage(linear, options);
  ASSERT_EQ(g.size(), 800);
  int close = 0;
  for (const Eigen::Vector2d& p : g.keypoints_px) {
    if (Nearest(f.keypoints_px, p).second < 0.5) ++close;
  }
  EXPECT_GE(close, g.size() * 8 / 10);
}

TEST(Extract, BadImagesReportAnError) {
  ExtractOptions options;
  const ImageFeatures empty = ExtractImage(cv::Mat(), options);
  EXPECT_NE(empty.error, "");
  EXPECT_EQ(empty.size(), 0);
  const ImageFeatures two_channels =
      ExtractImage(cv::Mat(64, 64, CV_32FC2, cv::Scalar(0.5)), options);
  EXPECT_NE(two_channels.error, "");
  EXPECT_EQ(two_channels.size(), 0);
  // A flat image is valid and simply has no keypoints.
  const ImageFeatures flat = ExtractImage(cv::Mat(64, 64, CV_8UC1, cv::Scalar(128)), options);
  EXPECT_EQ(flat.error, "");
  EXPECT_EQ(flat.size(), 0);
  EXPECT_EQ(flat.descriptors.rows, 0);
  // A batch keeps going past a bad image.
  const std::vector<ImageFeatures> batch =
      Extract({cv::Mat(), cv::Mat(64, 64, CV_8UC1, cv::Scalar(1))}, options);
  ASSERT_EQ(batch.size(), 2u);
  EXPECT_NE(batch[0].error, "");
  EXPECT_EQ(batch[1].error, "");
}

}  // namespace
}  // namespace plumb::features
