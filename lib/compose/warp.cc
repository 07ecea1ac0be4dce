#include "lib/compose/warp.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "solvers/gravity.h"

namespace plumb::compose {

namespace {

constexpr double kPi = M_PI;
constexpr int kRoiMargin = 2;       // [canvas px] around the border's bounding box.
constexpr int kMinLevelSize = 4;    // Smallest pyramid level edge [px].
constexpr int kFootprintGrid = 16;  // Spacing of the footprint pre-scan [canvas px].

// Canvas pixel -> source pixel, the per-pixel map of the warp.
class SourceMap {
 public:
  SourceMap(const camera::Camera& camera, const Canvas& canvas, double source_scale)
      : camera_(camera),
        canvas_(canvas),
        R_camera_from_canvas_(camera.R_world_from_camera.transpose() *
                              RotationY(canvas.centre_yaw_rad)),
        source_scale_(source_scale) {}

  // Rays in the canvas frame (any length) of pixel columns x0.. and rows y0.., for a block:
  // equirectangular and cylindrical rays factor into a column part and a row part.
  void PrepareBlock(int x0, int y0, int cols, int rows) {
    x0_ = x0;
    y0_ = y0;
    const bool separable = canvas_.projection == Projection::kEquirectangular ||
                           canvas_.projection == Projection::kCylindrical;
    if (!separable) return;
    column_.resize(cols);
    row_.resize(rows);
    for (int i = 0; i < cols; ++i) {
      const double a = canvas_.plane_origin.x() + (x0 + i) / canvas_.pixels_per_radian;
      column_[i] = Vec2(std::sin(a), std::cos(a));
    }
    for (int j = 0; j < rows; ++j) {
      const double b = canvas_.plane_origin.y() + (y0 + j) / canvas_.pixels_per_radian;
      row_[j] = canvas_.projection == Projection::kEquirectangular ? Vec2(std::cos(b), std::sin(b))
                                                                   : Vec2(1.0, b);
    }
  }

  // Source pixel of block pixel (i, j); false behind the camera or where the distortion has no
  // inverse.
  bool Map(int i, int j, Vec2* source_pixel) const {
    Vec3 ray_in_canvas;
    switch (canvas_.projection) {
      case Projection::kEquirectangular:
      case Projection::kCylindrical:
        ray_in_canvas =
            Vec3(row_[j].x() * column_[i].x(), row_[j].y(), row_[j].x() * column_[i].y());
        break;
      default:
        ray_in_canvas = DirectionFromPlane(
            canvas_.projection,
            canvas_.plane_origin + Vec2(x0_ + i, y0_ + j) / canvas_.pixels_per_radian);
        break;
    }
    Vec2 pixel;
    if (!camera::PixelFromRayInCamera(camera_, R_camera_from_canvas_ * ray_in_canvas, &pixel)) {
      return false;
    }
    *source_pixel = (pixel + Vec2::Constant(0.5)) * source_scale_ - Vec2::Constant(0.5);
    return true;
  }

 private:
  const camera::Camera& camera_;
  const Canvas& canvas_;
  const Mat3 R_camera_from_canvas_;
  const double source_scale_;
  int x0_ = 0, y0_ = 0;
  std::vector<Vec2> column_, row_;
};

// Squared long axis of the footprint ellipse J * unit circle (J: columns d(source)/dx,
// d(source)/dy): the larger eigenvalue of J J^T.
double SquaredFootprintOf(const Vec2& d_dx, const Vec2& d_dy) {
  const double a = d_dx.squaredNorm(), c = d_dy.squaredNorm(), b = d_dx.dot(d_dy);
  return 0.5 * (a + c) + std::sqrt(0.25 * (a - c) * (a - c) + b * b);
}

// Keys' cubic (a = -0.5) weights of taps -1, 0, 1, 2 at fraction t.
void CubicWeights(float t, float w[4]) {
  w[0] = ((-0.5f * t + 1.0f) * t - 0.5f) * t;
  w[1] = (1.5f * t - 2.5f) * t * t + 1.0f;
  w[2] = ((-1.5f * t + 2.0f) * t + 0.5f) * t;
  w[3] = (0.5f * t - 0.5f) * t * t;
}

// Bicubic sample of a CV_32FC3 image at (x, y), edges replicated, weighted into sum.
void AccumulateBicubic(const cv::Mat& image, double x, double y, float weight, float sum[3]) {
  const double fx = std::floor(x), fy = std::floor(y);
  float wx[4], wy[4];
  CubicWeights(static_cast<float>(x - fx), wx);
  CubicWeights(static_cast<float>(y - fy), wy);
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy);
  int columns[4], rows[4];
  if (ix >= 1 && ix + 2 < image.cols && iy >= 1 && iy + 2 < image.rows) {
    for (int k = 0; k < 4; ++k) {
      columns[k] = 3 * (ix - 1 + k);
      rows[k] = iy - 1 + k;
    }
  } else {
    for (int k = 0; k < 4; ++k) {
      columns[k] = 3 * std::clamp(ix - 1 + k, 0, image.cols - 1);
      rows[k] = std::clamp(iy - 1 + k, 0, image.rows - 1);
    }
  }
  float acc[3] = {0, 0, 0};
  for (int r = 0; r < 4; ++r) {
    const float* row = image.ptr<float>(rows[r]);
    float row_acc[3] = {0, 0, 0};
    for (int k = 0; k < 4; ++k) {
      const float* p = row + columns[k];
      row_acc[0] += wx[k] * p[0];
      row_acc[1] += wx[k] * p[1];
      row_acc[2] += wx[k] * p[2];
    }
    acc[0] += wy[r] * row_acc[0];
    acc[1] += wy[r] * row_acc[1];
    acc[2] += wy[r] * row_acc[2];
  }
  sum[0] += weight * acc[0];
  sum[1] += weight * acc[1];
  sum[2] += weight * acc[2];
}

// The largest footprint over an ROI, on a grid (decides how many pyramid levels to build).
double MaxFootprint(const camera::Camera& camera, const Canvas& canvas, double source_scale,
                    const cv::Rect& roi) {
  SourceMap map(camera, canvas, source_scale);
  double largest = 0.0;
  for (int y = roi.y; y < roi.br().y; y += kFootprintGrid) {
    for (int x = roi.x; x < roi.br().x; x += kFootprintGrid) {
      map.PrepareBlock(x, y, 2, 2);
      Vec2 s, s_x, s_y;
      if (map.Map(0, 0, &s) && map.Map(1, 0, &s_x) && map.Map(0, 1, &s_y)) {
        largest = std::max(largest, std::sqrt(SquaredFootprintOf(s_x - s, s_y - s)));
      }
    }
  }
  return largest;
}

std::vector<cv::Mat> BuildPyramid(const cv::Mat& source, int levels) {
  std::vector<cv::Mat> pyramid = {source};
  while (static_cast<int>(pyramid.size()) < levels &&
         std::min(pyramid.back().cols, pyramid.back().rows) >= 2 * kMinLevelSize) {
    cv::Mat next;
    cv::pyrDown(pyramid.back(), next);
    pyramid.push_back(next);
  }
  return pyramid;
}

// Warps the canvas pixels of tile (canvas coordinates) into pixels/mask (ROI coordinates, the
// ROI's top-left at roi_corner).
void WarpTile(const std::vector<cv::Mat>& pyramid, const camera::Camera& camera,
              const Canvas& canvas, double source_scale, const WarpOptions& options,
              const cv::Rect& tile, const cv::Point& roi_corner, cv::Mat* pixels, cv::Mat* mask) {
  // The map with a one-pixel apron, for the footprint's differences.
  const int cols = tile.width + 2, rows = tile.height + 2;
  SourceMap map(camera, canvas, source_scale);
  map.PrepareBlock(tile.x - 1, tile.y - 1, cols, rows);
  std::vector<Vec2> source_pixel(static_cast<size_t>(cols) * rows);
  std::vector<char> valid(source_pixel.size());
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const size_t k = static_cast<size_t>(j) * cols + i;
      valid[k] = map.Map(i, j, &source_pixel[k]);
    }
  }
  const cv::Mat& source = pyramid[0];
  const double max_x = source.cols - 1.0, max_y = source.rows - 1.0;
  const int levels = static_cast<int>(pyramid.size());
  const double squared_threshold = options.max_footprint_px * options.max_footprint_px;
  // Difference of the map along one axis at k, central where both neighbours exist.
  auto derivative = [&](size_t k, size_t step) -> Vec2 {
    const bool before = valid[k - step], after = valid[k + step];
    if (before && after) return 0.5 * (source_pixel[k + step] - source_pixel[k - step]);
    if (after) return source_pixel[k + step] - source_pixel[k];
    if (before) return source_pixel[k] - source_pixel[k - step];
    return Vec2::Zero();
  };
  for (int j = 1; j + 1 < rows; ++j) {
    const int out_y = tile.y + j - 1 - roi_corner.y;
    float* out = pixels->ptr<float>(out_y) + 3 * (tile.x - roi_corner.x);
    uchar* out_mask = mask->ptr<uchar>(out_y) + (tile.x - roi_corner.x);
    for (int i = 1; i + 1 < cols; ++i, out += 3, ++out_mask) {
      const size_t k = static_cast<size_t>(j) * cols + i;
      const Vec2& s = source_pixel[k];
      if (!valid[k] || !(s.x() >= 0.0 && s.x() <= max_x && s.y() >= 0.0 && s.y() <= max_y)) {
        continue;  // Pixels and mask stay 0.
      }
      float sum[3] = {0, 0, 0};
      double level = 0.0;
      if (levels > 1) {
        const double squared = SquaredFootprintOf(derivative(k, 1), derivative(k, cols));
        if (squared > squared_threshold) {
          level = std::min(0.5 * std::log2(squared / squared_threshold), levels - 1.0);
        }
      }
      const int lower = static_cast<int>(level);
      const float upper_weight = static_cast<float>(level - lower);
      const double lower_scale = std::ldexp(1.0, -lower);
      AccumulateBicubic(pyramid[lower], s.x() * lower_scale, s.y() * lower_scale,
                        1.0f - upper_weight, sum);
      if (upper_weight > 0.0f) {
        AccumulateBicubic(pyramid[lower + 1], s.x() * 0.5 * lower_scale, s.y() * 0.5 * lower_scale,
                          upper_weight, sum);
      }
      out[0] = sum[0];
      out[1] = sum[1];
      out[2] = sum[2];
      *out_mask = 255;
    }
  }
}

}  // namespace

std::string WarpOptions::Check() const {
  if (tile_size < 16 || tile_size > 4096) return "tile_size must be in [16, 4096]";
  if (!(max_footprint_px >= 1.0)) return "max_footprint_px must be >= 1";
  return "";
}

std::vector<cv::Rect> FootprintRois(const camera::Camera& camera, const Canvas& canvas) {
  const cv::Rect whole(0, 0, canvas.width, canvas.height);
  if (whole.empty()) return {};
  // A sample every 4 pixels of the border keeps its curve within the margin.
  const int samples = std::max(16, std::max(camera.width, camera.height) / 4);
  const std::vector<Vec3> rays = BorderRaysInWorld(camera, samples);
  const bool sees_north = CameraSees(camera, Vec3(0, -1, 0));
  const bool sees_south = CameraSees(camera, Vec3(0, 1, 0));
  bool unbounded = false;  // The footprint reaches where the projection is undefined.
  if (canvas.projection == Projection::kCylindrical) unbounded = sees_north || sees_south;
  if (canvas.projection == Projection::kStereographic) {
    unbounded = CameraSees(camera, RotationY(canvas.centre_yaw_rad) * Vec3(0, 0, -1));
  }
  std::vector<Vec2> pixels;
  pixels.reserve(rays.size());
  for (const Vec3& ray : rays) {
    Vec2 pixel;
    if (CanvasPixelFromWorldRay(canvas, ray, &pixel)) {
      pixels.push_back(pixel);
    } else {
      unbounded = true;
    }
  }
  if (unbounded) return {whole};

  const double w = canvas.width;
  double lo_x = pixels[0].x(), hi_x = lo_x, lo_y = pixels[0].y(), hi_y = lo_y;
  double x = pixels[0].x();
  for (size_t i = 1; i <= pixels.size(); ++i) {
    const Vec2& p = pixels[i % pixels.size()];
    // Unwrapped along the border loop on a full_360 canvas: steps are small.
    x = canvas.full_360 ? x + std::remainder(p.x() - x, w) : p.x();
    lo_x = std::min(lo_x, x);
    hi_x = std::max(hi_x, x);
    lo_y = std::min(lo_y, p.y());
    hi_y = std::max(hi_y, p.y());
  }
  bool all_columns = canvas.full_360 && std::abs(x - pixels[0].x()) > 0.5 * w;  // Winds round.
  if (canvas.projection == Projection::kEquirectangular) {
    // The pole's row: the footprint reaches it across all longitudes.
    const double pole_row = 0.5 * kPi * canvas.pixels_per_radian;
    const double centre_row = -canvas.plane_origin.y() * canvas.pixels_per_radian;
    if (sees_north) lo_y = std::min(lo_y, centre_row - pole_row);
    if (sees_south) hi_y = std::max(hi_y, centre_row + pole_row);
    all_columns = all_columns || (canvas.full_360 && (sees_north || sees_south));
  }
  const int top = std::max(0, static_cast<int>(std::floor(lo_y)) - kRoiMargin);
  const int bottom = std::min(canvas.height - 1, static_cast<int>(std::ceil(hi_y)) + kRoiMargin);
  if (top > bottom) return {};
  int left = static_cast<int>(std::floor(lo_x)) - kRoiMargin;
  int right = static_cast<int>(std::ceil(hi_x)) + kRoiMargin;
  if (!canvas.full_360) {
    left = std::max(left, 0);
    right = std::min(right, canvas.width - 1);
    if (left > right) return {};
    return {cv::Rect(left, top, right - left + 1, bottom - top + 1)};
  }
  if (all_columns || right - left + 1 >= canvas.width) {
    return {cv::Rect(0, top, canvas.width, bottom - top + 1)};
  }
  const int shift = static_cast<int>(std::floor(static_cast<double>(left) / canvas.width));
  left -= shift * canvas.width;
  right -= shift * canvas.width;
  if (right < canvas.width) return {cv::Rect(left, top, right - left + 1, bottom - top + 1)};
  return {cv::Rect(left, top, canvas.width - left, bottom - top + 1),
          cv::Rect(0, top, right - canvas.width + 1, bottom - top + 1)};
}

SourceWarper::SourceWarper(const cv::Mat& source, double source_scale, const camera::Camera& camera,
                           const Canvas& canvas, const WarpOptions& options)
    : camera_(camera), canvas_(canvas), source_scale_(source_scale), options_(options) {
  CV_Assert(source.type() == CV_32FC3 && !source.empty() && source_scale > 0.0 &&
            options.Check().empty());
  rois_ = FootprintRois(camera, canvas);
  double footprint = 0.0;
  for (const cv::Rect& roi : rois_) {
    footprint = std::max(footprint, MaxFootprint(camera, canvas, source_scale, roi));
  }
  // One level of slack: the grid may miss the largest footprint.
  const int levels =
      footprint > options.max_footprint_px
          ? static_cast<int>(std::ceil(std::log2(footprint / options.max_footprint_px))) + 2
          : 1;
  pyramid_ = BuildPyramid(source, levels);
}

std::vector<WarpedImage> SourceWarper::Warp(const cv::Rect& window) const {
  std::vector<WarpedImage> pieces;
  const int tile_size = options_.tile_size;
  for (const cv::Rect& footprint : rois_) {
    const cv::Rect roi = footprint & window;
    if (roi.empty()) continue;
    cv::Mat pixels(roi.size(), CV_32FC3, cv::Scalar::all(0));
    cv::Mat mask(roi.size(), CV_8UC1, cv::Scalar(0));
    const int tiles_x = (roi.width + tile_size - 1) / tile_size;
    const int tiles_y = (roi.height + tile_size - 1) / tile_size;
    cv::parallel_for_(cv::Range(0, tiles_x * tiles_y), [&](const cv::Range& range) {
      for (int t = range.start; t < range.end; ++t) {
        const cv::Rect tile = cv::Rect(roi.x + (t % tiles_x) * tile_size,
                                       roi.y + (t / tiles_x) * tile_size, tile_size, tile_size) &
                              roi;
        WarpTile(pyramid_, camera_, canvas_, source_scale_, options_, tile, roi.tl(), &pixels,
                 &mask);
      }
    });
    const cv::Rect used = cv::boundingRect(mask);
    if (used.empty()) continue;
    WarpedImage piece;
    piece.corner = roi.tl() + used.tl();
    piece.pixels = used.size() == roi.size() ? pixels : pixels(used).clone();
    piece.mask = used.size() == roi.size() ? mask : mask(used).clone();
    pieces.push_back(std::move(piece));
  }
  return pieces;
}

std::vector<WarpedImage> WarpImage(const cv::Mat& source, double source_scale,
                                   const camera::Camera& camera, const Canvas& canvas,
                                   const WarpOptions& options) {
  return SourceWarper(source, source_scale, camera, canvas, options)
      .Warp(cv::Rect(0, 0, canvas.width, canvas.height));
}

}  // namespace plumb::compose
