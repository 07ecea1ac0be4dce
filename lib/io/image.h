// Reading and writing images through OpenImageIO.
//
// Pixels are cv::Mat CV_32FC1 (grey) or CV_32FC3 in the file's channel order, R, G, B (not
// OpenCV's BGR: convert with cv::COLOR_RGB2GRAY and friends). Values are kept in the file's
// encoding: integer formats map to [0, 1] (8-bit JPEG/PNG stay sRGB-encoded), float formats (EXR,
// float TIFF) keep their linear values, > 1 included. No colour transform happens anywhere here.
// An alpha channel is dropped; extra channels beyond the first three are ignored.
//
// EXIF orientation is honoured: ImageInfo's size and LoadImage's pixels are the image as displayed
// (rotated/mirrored from the stored pixels); every pixel coordinate downstream is of that image.
// Metadata describing the capture (gravity) is in the stored frame: OrientationDisplayFromStored
// turns it. HEIF decoding applies the file's rotation itself (OIIO then reports orientation 1).
//
// Work scale: `pixels` may be smaller than the file (LoadOptions). Pixel centres map as
// x_work = (x_full + 0.5) * scale - 0.5 (the cv::resize convention), with scale = pixels.cols /
// width; everything downstream speaks full-resolution pixels.
#pragma once

#include <OpenImageIO/imageio.h>

#include <cstdint>
#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "lib/io/status.h"
#include "solvers/types.h"

namespace plumb::io {

struct ImageInfo {
  int width = 0;                          // Full-resolution size, as displayed [px].
  int height = 0;                         // [px]
  int orientation = 1;                    // EXIF orientation (1..8) of the stored pixels.
  int channels = 0;                       // As stored in the file (alpha included).
  bool is_float = false;                  // Float/half pixels (linear), else integer.
  std::string format;                     // OIIO's format name, e.g. "jpeg", "openexr".
  std::optional<double> exif_focal_mm;    // Exif:FocalLength, when present and > 0.
  std::optional<double> exif_focal_35mm;  // Exif:FocalLengthIn35mmFilm, when present and > 0.
};

struct LoadedImage {
  std::filesystem::path path;
  ImageInfo info;      // info.width/height are the file's full resolution.
  double scale = 1.0;  // pixels.cols / info.width (work scale; 1 = full resolution).
  cv::Mat pixels;      // CV_32FC1 or CV_32FC3 (RGB), pixels.rows = round(info.height * scale).
};

struct LoadOptions {
  double scale = 1.0;     // Work scale in (0, 1]: downscale (with area averaging) by this factor.
  int max_dimension = 0;  // When > 0, also downscale so that max(cols, rows) <= this [px].
  // Larger images are refused before decoding, which holds the full resolution: 200 Mpx is 600 MB
  // at 8 bits per channel, 1.2 GB at 16 [px].
  int64_t max_pixels = 200'000'000;

  std::string Check() const;  // Empty when valid, else names the bad field.
};

// Camera-frame vectors of the image as stored to those of the image as displayed with this EXIF
// orientation: [A 0; 0 1] where A maps centred pixel coordinates, e.g. 6 (rotated 90 degrees
// clockwise for display) gives x' = -y, y' = x. Mirrored orientations (2, 4, 5, 7) are reflections.
// Values outside 1..8 are treated as 1.
Mat3 OrientationDisplayFromStored(int orientation);

// The extension of path in lower case, with its dot (".jpg").
std::string LowerExtension(const std::filesystem::path& path);

// An image file opened once, its header read: one open serves the header, the metadata
// (lib/io/metadata.h) and the pixels. Worth it because an open is not free: OIIO's HEIF reader
// decodes the whole image when it opens the file.
struct OpenedImage {
  std::filesystem::path path;
  ImageInfo info;
  std::unique_ptr<OIIO::ImageInput> input;  // Null once the pixels have been loaded.
};

// Opens path and reads its header. Errors name the file: missing, not an image, no pixels, or a
// header claiming more pixels than the file can hold: no format we read compresses by more than
// kMaxCompressionRatio (deflate and LZW stay below 1500:1, JPEG below 1100:1), so a 20000x20000
// header in a small file is refused without allocating anything. HEIF is exempt (HEVC can code a
// flat image in almost nothing).
constexpr double kMaxCompressionRatio = 4096;  // Decoded bytes (stored pixel type) per file byte.
IoStatus OpenImage(const std::filesystem::path& path, OpenedImage* image);

// Reads the header only (size, orientation, format, EXIF focal) without decoding pixels.
IoStatus ReadImageInfo(const std::filesystem::path& path, ImageInfo* info);

// Decodes subimage 0 at full resolution (refusing more than options.max_pixels; 8/16-bit integer
// formats are decoded in their own type and converted to float only after downscaling, so a
// 12000x6000 panorama costs its 8-bit size), then downscales to the work scale with cv::INTER_AREA
// and applies the EXIF orientation. Errors name the file.
IoStatus LoadImage(const std::filesystem::path& path, const LoadOptions& options,
                   LoadedImage* image);
// The same from an opened file, which it closes (opened->input is null afterwards).
IoStatus LoadImage(OpenedImage* opened, const LoadOptions& options, LoadedImage* image);

struct WriteOptions {
  int jpeg_quality = 95;   // [1, 100]
  bool overwrite = false;  // Replace an existing file; otherwise refuse.
  bool png_16bit = false;  // PNG as 16-bit instead of 8-bit.

  std::string Check() const;  // Empty when valid.
};

// Writes a CV_32FC1 or CV_32FC3 (RGB) image; the format follows the extension:
//   .jpg/.jpeg  8-bit, values in [0, 1] (sRGB-encoded, as loaded), jpeg_quality
//   .png        8-bit (or 16-bit with png_16bit)
//   .tif/.tiff  16-bit integer
//   .exr        half float, values kept (> 1 included)
// Integer formats clamp to [0, 1] and round. The image goes to an unnamed file in the target's
// folder (ImageFileOutput below), named only when complete: a failed write, a full disk or a
// killed process leaves no partial file.
// The pixel type written for path's extension (the table above); an error for another extension.
IoStatus OutputFileType(const std::filesystem::path& path, const WriteOptions& options,
                        OIIO::TypeDesc* type);
// The spec both writers (this one and image_stream.h's) open a width x height file with: its
// pixel type, the format's compression and quality; an error for another extension or, without
// options.overwrite, an existing path.
IoStatus OutputSpec(const std::filesystem::path& path, int width, int height, int channels,
                    const WriteOptions& options, OIIO::ImageSpec* spec);

IoStatus WriteImage(const std::filesystem::path& path, const cv::Mat& pixels,
                    const WriteOptions& options);

// An OpenImageIO writer whose bytes go to a PendingFile (lib/io/atomic_file.h): nothing appears
// at the path before Commit(), not even after a kill -9. The file itself catches a failed write
// (a full disk), whatever the format's library makes of it (libjpeg would end the process,
// libpng only prints a warning). Both writers (WriteImage, image_stream.h) use it.
class ImageFileOutput {
 public:
  ImageFileOutput();
  ~ImageFileOutput();  // Discards the file unless committed.
  ImageFileOutput(const ImageFileOutput&) = delete;
  ImageFileOutput& operator=(const ImageFileOutput&) = delete;

  // Starts the file for path (format by its extension) with spec; without overwrite an existing
  // path is refused. Errors name path.
  IoStatus Open(const std::filesystem::path& path, const OIIO::ImageSpec& spec, bool overwrite);
  // Rows [y_begin, y_end) of pixels of type, y_stride [bytes] apart.
  IoStatus WriteScanlines(int y_begin, int y_end, OIIO::TypeDesc type, const void* data,
                          OIIO::stride_t y_stride);
  // Closes the image and puts the file at the path. Errors name the path; a full disk says so.
  IoStatus Commit();
  void Discard();

 private:
  IoStatus Fail(const std::string& what);
  struct State;
  std::unique_ptr<State> state_;
  std::filesystem::path path_;
};

}  // namespace plumb::io
