#include "lib/features/features.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <numeric>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <thread>

#include "lib/io/colour.h"

namespace plumb::features {
namespace {

constexpr int kDescriptorSize = 128;

// OpenCV 4's SIFT doubles the image with resize() (pixel centres: x -> 2x + 0.5) but halves the
// coordinates as x = X / 2, so every keypoint lands a quarter pixel right of and below the true
// position (OpenCV 4.8 added an opt-in precise upscale for this). Removed here; the blob test in
// features_test.cc measures it and fails if a new OpenCV changes the behaviour.
constexpr double kSiftUpscaleBias = 0.25;

// The gray working image as float in [0, 1], or an error message.
std::string ToGrayFloat(const cv::Mat& image, cv::Mat* gray) {
  double scale = 1.0;
  switch (image.depth()) {
    case CV_8U:
      scale = 1.0 / 255.0;
      break;
    case CV_16U:
      scale = 1.0 / 65535.0;
      break;
    case CV_32F:
    case CV_64F:
      break;
    default:
      return "unsupported pixel depth (need 8U, 16U, 32F or 64F)";
  }
  // Always a fresh buffer, so later in-place steps never touch the caller's pixels.
  cv::Mat as_float;
  image.convertTo(as_float, CV_32F, scale);
  switch (image.channels()) {
    case 1:
      *gray = as_float;
      break;
    case 3:  // RGB, the order io loads pixels in.
      cv::cvtColor(as_float, *gray, cv::COLOR_RGB2GRAY);
      break;
    case 4:
      cv::cvtColor(as_float, *gray, cv::COLOR_RGBA2GRAY);
      break;
    default:
      return "unsupported channel count (need 1, 3 or 4)";
  }
  return "";
}

// Rows of `descriptors` (CV_32F) to unit L2 norm, through RootSIFT or plain L2 normalisation.
void NormaliseDescriptors(bool root_sift, cv::Mat* descriptors) {
  for (int r = 0; r < descriptors->rows; ++r) {
    float* d = descriptors->ptr<float>(r);
    if (root_sift) {
      // SIFT histograms are non-negative, so the L1 norm is the plain sum.
      double sum = 0.0;
      for (int k = 0; k < kDescriptorSize; ++k) sum += d[k];
      if (sum <= 0.0) continue;
      const float inv = static_cast<float>(1.0 / sum);
      for (int k = 0; k < kDescriptorSize; ++k) d[k] = std::sqrt(d[k] * inv);
    } else {
      double sq = 0.0;
      for (int k = 0; k < kDescriptorSize; ++k) sq += static_cast<double>(d[k]) * d[k];
      if (sq <= 0.0) continue;
      const float inv = static_cast<float>(1.0 / std::sqrt(sq));
      for (int k = 0; k < kDescriptorSize; ++k) d[k] *= inv;
    }
  }
}

// A total order on keypoints (strongest first), so the output does not depend on the order in
// which OpenCV's threads happened to emit them.
bool StrongerKeypoint(const cv::KeyPoint& a, const cv::KeyPoint& b) {
  if (a.response != b.response) return a.response > b.response;
  if (a.pt.x != b.pt.x) return a.pt.x < b.pt.x;
  if (a.pt.y != b.pt.y) return a.pt.y < b.pt.y;
  if (a.size != b.size) return a.size > b.size;
  if (a.angle != b.angle) return a.angle < b.angle;
  return a.octave < b.octave;
}

ImageFeatures ExtractImageUnchecked(const cv::Mat& image, const ExtractOptions& options) {
  ImageFeatures out;
  out.width = image.cols;
  out.height = image.rows;
  if (image.empty()) {
    out.error = "empty image";
    return out;
  }

  cv::Mat gray;
  out.error = ToGrayFloat(image, &gray);
  if (!out.error.empty()) return out;

  out.working_width = out.width;
  out.working_height = out.height;
  const int longer = std::max(out.width, out.height);
  if (options.max_dimension > 0 && longer > options.max_dimension) {
    const double s = static_cast<double>(options.max_dimension) / longer;
    out.working_width = std::max(1, static_cast<int>(std::lround(out.width * s)));
    out.working_height = std::max(1, static_cast<int>(std::lround(out.height * s)));
    cv::Mat small;
    cv::resize(gray, small, cv::Size(out.working_width, out.working_height), 0, 0, cv::INTER_AREA);
    gray = small;
  }
  // Downscale first: averaging linear values is the physically right order.
  if (options.linear_float_input && (image.depth() == CV_32F || image.depth() == CV_64F)) {
    io::EncodeSrgb(&gray);
  }
  cv::Mat gray8;
  gray.convertTo(gray8, CV_8U, 255.0);  // Rounds and saturates.

  cv::Ptr<cv::SIFT> sift =
      cv::SIFT::create(options.max_keypoints, options.octave_layers, options.contrast_threshold,
                       options.edge_threshold, options.sigma, CV_8U);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  sift->detectAndCompute(gray8, cv::noArray(), keypoints, descriptors);

  // OpenCV keeps every keypoint tied with the budget's last, so it may return a few too many.
  std::vector<int> order(keypoints.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return StrongerKeypoint(keypoints[a], keypoints[b]); });
  if (static_cast<int>(order.size()) > options.max_keypoints) order.resize(options.max_keypoints);

  const int n = static_cast<int>(order.size());
  // Working pixel centres map to full-resolution ones as (x + 0.5) * s - 0.5.
  const double sx = static_cast<double>(out.width) / out.working_width;
  const double sy = static_cast<double>(out.height) / out.working_height;
  const float size_scale = static_cast<float>(0.5 * (sx + sy));
  out.keypoints_px.resize(n);
  out.scales_px.resize(n);
  out.orientations_rad.resize(n);
  out.responses.resize(n);
  out.descriptors.create(n, kDescriptorSize, CV_8U);
  out.root_sift = options.root_sift;
  for (int k = 0; k < n; ++k) {
    const cv::KeyPoint& kp = keypoints[order[k]];
    const double x = kp.pt.x - kSiftUpscaleBias, y = kp.pt.y - kSiftUpscaleBias;
    out.keypoints_px[k] = Eigen::Vector2d((x + 0.5) * sx - 0.5, (y + 0.5) * sy - 0.5);
    out.scales_px[k] = kp.size * size_scale;
    double angle = std::fmod(kp.angle * (M_PI / 180.0), 2.0 * M_PI);
    if (angle < 0.0) angle += 2.0 * M_PI;
    out.orientations_rad[k] = static_cast<float>(angle);
    if (out.orientations_rad[k] >= static_cast<float>(2.0 * M_PI)) out.orientations_rad[k] = 0.0f;
    out.responses[k] = kp.response;
    descriptors.row(order[k]).copyTo(out.descriptors.row(k));
  }
  return out;
}

}  // namespace

std::string ExtractOptions::Check() const {
  if (max_keypoints < 1) return "max_keypoints must be at least 1";
  if (max_dimension < 0) return "max_dimension must be 0 (full resolution) or positive";
  if (max_dimension > 0 && max_dimension < 16) return "max_dimension must be at least 16 pixels";
  if (octave_layers < 1) return "octave_layers must be at least 1";
  if (!(contrast_threshold >= 0.0)) return "contrast_threshold must be non-negative";
  if (!(edge_threshold > 0.0)) return "edge_threshold must be positive";
  if (!(sigma > 0.0)) return "sigma must be positive";
  if (threads < 0) return "threads must be 0 (all cores) or positive";
  return "";
}

ImageFeatures ExtractImage(const cv::Mat& image, const ExtractOptions& options) {
  // OpenCV reports failures (e.g. allocation) by exception; here they are bad data, not crashes.
  try {
    return ExtractImageUnchecked(image, options);
  } catch (const std::exception& e) {
    ImageFeatures out;
    out.width = image.cols;
    out.height = image.rows;
    out.error = std::string("feature extraction failed: ") + e.what();
    return out;
  }
}

cv::Mat UnitDescriptors(const ImageFeatures& features, int max_rows) {
  const int rows = std::clamp(max_rows, 0, features.descriptors.rows);
  cv::Mat unit;
  features.descriptors.rowRange(0, rows).convertTo(unit, CV_32F);
  NormaliseDescriptors(features.root_sift, &unit);
  return unit;
}

std::vector<ImageFeatures> Extract(const std::vector<cv::Mat>& images,
                                   const ExtractOptions& options) {
  const int n = static_cast<int>(images.size());
  std::vector<ImageFeatures> out(n);
  int workers =
      options.threads > 0 ? options.threads : static_cast<int>(std::thread::hardware_concurrency());
  workers = std::clamp(workers, 1, std::max(n, 1));

  // Each worker claims the next image and writes only its own slot, so the result is in input
  // order for any thread count. OpenCV runs at most one parallel region at a time and serialises
  // concurrent ones, so SIFT's internal threading does not oversubscribe the workers.
  std::atomic<int> next{0};
  auto work = [&]() {
    for (int i = next++; i < n; i = next++) out[i] = ExtractImage(images[i], options);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  return out;
}

}  // namespace plumb::features
