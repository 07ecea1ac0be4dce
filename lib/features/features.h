// SIFT keypoints with RootSIFT descriptors (Arandjelovic & Zisserman, CVPR 2012), detected at a
// working resolution and reported in full-resolution pixel units.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace plumb::features {

struct ExtractOptions {
  // Per-image keypoint budget; when SIFT finds more, the strongest (by response) are kept.
  int max_keypoints = 8000;
  // Longer side of the working image, in pixels. Larger images are downscaled to it (INTER_AREA)
  // before detection; 0 detects at full resolution.
  int max_dimension = 2000;
  // UnitDescriptors applies RootSIFT (L1-normalise, then sqrt) so that L2 distance is the
  // Hellinger distance; otherwise it L2-normalises the SIFT descriptors.
  bool root_sift = true;
  // Floating-point input holds linear light: apply the sRGB transfer curve before quantising to
  // the 8 bits OpenCV's SIFT needs, so that shadows keep their texture.
  bool linear_float_input = false;
  // OpenCV SIFT detector parameters (same meaning and defaults as cv::SIFT::create).
  int octave_layers = 3;
  double contrast_threshold = 0.04;
  double edge_threshold = 10.0;
  double sigma = 1.6;
  // Worker threads across images; 0 = all cores. The output does not depend on it.
  int threads = 0;

  // Empty when valid, else what is wrong.
  std::string Check() const;
};

struct ImageFeatures {
  // Full-resolution size of the input image, in pixels.
  int width = 0;
  int height = 0;
  // Size of the image SIFT ran on; keypoints were mapped back from it to full resolution.
  int working_width = 0;
  int working_height = 0;

  // Per keypoint, sorted by decreasing response. Positions in full-resolution pixels, pixel (0,0)
  // being the centre of the top-left pixel.
  std::vector<Eigen::Vector2d> keypoints_px;
  // Diameter of the SIFT support region (cv::KeyPoint::size), in full-resolution pixels.
  std::vector<float> scales_px;
  // Dominant gradient orientation, radians in [0, 2pi), atan2(dy, dx) in pixel axes (x right,
  // y down), i.e. clockwise on screen.
  std::vector<float> orientations_rad;
  // DoG response (contrast); larger is stronger.
  std::vector<float> responses;
  // One CV_8U row of 128 per keypoint: OpenCV's SIFT descriptor, which is integral in [0, 255]
  // (its float form holds the same integers), at a quarter of the float size: 300 images of 8000
  // keypoints take 300 MB. UnitDescriptors gives the rows matching compares.
  cv::Mat descriptors;
  bool root_sift = true;  // ExtractOptions::root_sift: how UnitDescriptors normalises.

  // Empty on success; otherwise why the image gave no features (bad data, not a crash).
  std::string error;

  int size() const { return static_cast<int>(keypoints_px.size()); }
};

// Features of one image. Accepts 1, 3 (RGB) or 4 (RGBA) channels of CV_8U, CV_16U, CV_32F or
// CV_64F; floating point is taken to lie in [0, 1]. Requires options.Check() to be empty.
ImageFeatures ExtractImage(const cv::Mat& image, const ExtractOptions& options);

// The first max_rows (strongest) descriptors of `features` (all when it has fewer), as CV_32F rows
// of unit L2 norm: RootSIFT or L2-normalised SIFT as features.root_sift says; an all-zero row
// stays zero. The same values for the same row whatever max_rows is.
cv::Mat UnitDescriptors(const ImageFeatures& features,
                        int max_rows = std::numeric_limits<int>::max());

// Features of each image, in input order, with options.threads workers across images. Each
// image's result is the same as ExtractImage's, whatever the thread count.
std::vector<ImageFeatures> Extract(const std::vector<cv::Mat>& images,
                                   const ExtractOptions& options);

}  // namespace plumb::features
