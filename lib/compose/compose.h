// Composition: registered cameras and their image files in, the blended panorama out (float,
// linear light), row by row. Stages: canvas choice, a low-resolution pass (warp, exposure gains,
// seams), then one image at a time at full resolution: warp, gain, seam mask, blend.
//
// Bounded memory: a canvas above whole_canvas_megapixels is composed in strips of columns
// (multiband only). Every image is decoded and warped once, a few columns at a time, with its
// gains and seam applied, into a scratch file (half float; the next image decodes meanwhile).
// Each strip, with a margin of 4 * 2^d px (d = min(levels, 4) detail levels), reads back the
// images that meet it and blends the fine bands; the images' Gaussian levels d, gathered over
// the whole canvas at 2^-d scale, blend the coarse bands once. The strips' detail goes to the
// scratch file (half float), their mask stays in memory (1 byte per canvas pixel), and the rows
// then go out with the coarse bands added.
//
// Full 360 canvases blend across the left/right edge, so the seam at +-180 degrees is joined like
// any other: blended whole, the blender reaches a margin beyond both edges, fed with the pieces
// moved by the canvas width; in strips, the canvas is extended by copies of its first columns and
// those columns are then taken from the copies.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "lib/camera/camera.h"
#include "lib/compose/canvas.h"
#include "lib/compose/exposure.h"
#include "lib/compose/seams.h"
#include "lib/compose/warp.h"
#include "lib/progress.h"

namespace plumb::compose {

enum class BlendMethod { kMultiBand, kFeather, kNone };
const char* BlendMethodName(BlendMethod method);  // "multiband", "feather", "none".
bool ParseBlendMethod(const std::string& name, BlendMethod* method);

struct ComposeOptions {
  CanvasOptions canvas;
  bool crop = false;  // Cut to the largest rectangle of valid pixels.
  BlendMethod blend = BlendMethod::kMultiBand;
  SeamOptions seams;  // seams.wrap_width_px is set by the compositor.
  bool exposure = true;
  GainOptions gains;
  WarpOptions warp;
  double low_resolution_megapixels = 0.5;  // Canvas size of the exposure and seam pass [MP].
  // Canvases up to this size are blended in one piece (fastest; ~40 bytes per pixel) [MP];
  // larger ones in strips (multiband; feather and none always blend in one piece).
  double whole_canvas_megapixels = 24;
  double strip_megapixels = 4;  // Canvas pixels of a strip, margins included [MP].
  int output_rows = 256;        // Rows handed to the sink at a time [px], >= 1.
  // Where strips keep the warped images and blended strips (a temporary file, gone when the
  // composition ends; about 8 bytes per warped pixel plus 6 per canvas pixel). Empty: the
  // system's temporary directory.
  std::filesystem::path scratch_directory;
  // Per image in "warp", per strip in "blend" (1 for the whole canvas), start and finish of
  // "exposure" and "seams" (lib/progress.h); empty: nobody listens.
  Progress progress;

  std::string Check() const;  // Empty when valid.
};

struct ComposeImage {
  std::filesystem::path path;
  camera::Camera camera;
};

struct ComposeTimings {
  // full_resolution: loading and warping; output: in the sink (encoding and writing).
  double low_resolution = 0, exposure = 0, seams = 0, full_resolution = 0, blend = 0,
         output = 0;  // [s]
};

struct ComposeResult {
  std::string error;  // An image could not be read (names it): no panorama.
  Canvas canvas;      // Before cropping.
  cv::Rect crop;      // The part of the canvas in pixels (the whole canvas without --crop).
  cv::Mat pixels;     // CV_32FC3, linear RGB, crop's size (empty when streamed to a sink).
  cv::Mat mask;       // CV_8U, 255 where an image contributed (empty when streamed).
  std::vector<Eigen::Vector3d> gains;  // Per image (1 without exposure compensation).
  int levels = 0;                      // Multiband levels used.
  int strips = 1;                      // Pieces the canvas was blended in.
  ComposeTimings timings;
};

// A run of finished panorama rows.
struct ComposedRows {
  const Canvas* canvas = nullptr;  // Before cropping.
  cv::Rect crop;                   // The panorama's part of the canvas (its size).
  int first_row = 0;               // Panorama row of pixels' first row.
  cv::Mat pixels;  // CV_32FC3, linear RGB, crop.width columns; the sink may change it in place.
  cv::Mat mask;    // CV_8U, 255 where an image contributed.
};
// Takes rows top to bottom, each row once; returns "" to go on, else an error (naming the file)
// that ends the composition.
using RowSink = std::function<std::string(const ComposedRows& rows)>;

// Integer image formats are taken to be sRGB-encoded and decoded to linear light; float formats
// are linear already. The rows go to sink (result.pixels and mask stay empty); a sink error is
// result.error.
ComposeResult ComposePanorama(const std::vector<ComposeImage>& images,
                              const ComposeOptions& options, const RowSink& sink);
// The same, collected into result.pixels and result.mask.
ComposeResult ComposePanorama(const std::vector<ComposeImage>& images,
                              const ComposeOptions& options);

}  // namespace plumb::compose
