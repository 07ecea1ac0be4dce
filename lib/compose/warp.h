// Resampling one input image onto the panorama canvas (canvas.h): for every canvas pixel of the
// image's footprint, world ray -> camera ray -> distorted pixel (lib/camera's closed form) ->
// bicubic sample (Keys, a = -0.5, edges replicated) of the source.
//
// Anti-aliasing: where one canvas pixel covers more than max_footprint_px source pixels along the
// long axis of its footprint (the singular value of the map's Jacobian, from differences of the
// map between neighbouring canvas pixels), the sample comes from a Gaussian pyramid of the source
// (cv::pyrDown, level k pixel x_k = x_0 / 2^k) at level log2(footprint / max_footprint_px),
// blended between the two nearest levels; levels are built only when the footprint needs them.
//
// The work is cut into square canvas tiles (the map of one tile is all the extra memory a thread
// holds) warped in parallel (cv::parallel_for_).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "lib/camera/camera.h"
#include "lib/compose/canvas.h"
#include "lib/compose/warped_image.h"

namespace plumb::compose {

struct WarpOptions {
  int tile_size = 256;            // Canvas tile edge [px], [16, 4096].
  double max_footprint_px = 1.5;  // [source px], >= 1; larger footprints use the pyramid.

  std::string Check() const;  // Empty when valid, else names the field.
};

// The canvas rectangles that may see the camera's image: the bounding box of its border's canvas
// pixels plus a margin of two pixels, clipped to the canvas (the whole canvas where the footprint
// reaches a point at which the projection is undefined). Two rectangles when the image straddles
// the left/right edge of a full_360 canvas, none when it misses the canvas.
std::vector<cv::Rect> FootprintRois(const camera::Camera& camera, const Canvas& canvas);

// source: CV_32FC3 (linear RGB) of the camera's image at full resolution or a work scale,
// source_scale = source.cols / camera.width (io's convention: x_source = (x + 0.5) * scale - 0.5).
// A canvas pixel is valid (mask 255) where its ray is in front of the camera and lands inside the
// source by at least half a source pixel (x_source in [0, cols - 1], y_source in [0, rows - 1]);
// pixels outside the mask are 0. Each piece is cropped to its mask's bounding box: one piece, two
// for an image straddling the edge of a full_360 canvas, none when no canvas pixel sees it. The
// pieces' source field is 0: the caller sets it to the image's index. Requires options.Check()
// to be empty.
std::vector<WarpedImage> WarpImage(const cv::Mat& source, double source_scale,
                                   const camera::Camera& camera, const Canvas& canvas,
                                   const WarpOptions& options);

// WarpImage in parts: the source's footprint and pyramid are prepared once, then any window of
// the canvas is warped on its own (the same pixels as WarpImage's there), so that a large canvas
// can be warped a few columns at a time. Keeps a reference to source (which must outlive it).
class SourceWarper {
 public:
  // The arguments as for WarpImage.
  SourceWarper(const cv::Mat& source, double source_scale, const camera::Camera& camera,
               const Canvas& canvas, const WarpOptions& options);
  // FootprintRois of the camera on the canvas.
  const std::vector<cv::Rect>& Rois() const { return rois_; }
  // The pieces of Rois() & window (canvas px), each cropped to its mask's bounding box.
  std::vector<WarpedImage> Warp(const cv::Rect& window) const;

 private:
  camera::Camera camera_;
  Canvas canvas_;
  double source_scale_;
  WarpOptions options_;
  std::vector<cv::Rect> rois_;
  std::vector<cv::Mat> pyramid_;
};

}  // namespace plumb::compose
