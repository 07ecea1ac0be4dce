// Writing an image row by row, so that a panorama never has to be held whole: the rows go in
// order to an unnamed file beside the target (OpenImageIO scanlines through io::ImageFileOutput),
// which Commit() names as the target. Without Commit() (a failed stitch, a full disk, a killed
// process) nothing appears: no partial file, no temporary left behind.
//
// Formats by extension, as io::WriteImage: .jpg/.jpeg 8-bit (jpeg_quality), .png 8-bit (16 with
// png_16bit), .tif/.tiff 16-bit, .exr half float (values kept, > 1 included). Integer formats
// take values in [0, 1] (already encoded), clamped and rounded.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "lib/io/image.h"
#include "lib/io/status.h"

namespace plumb::io {

// Panorama facts stored in the file's header: "Software" = "plumb <version>" always, and where
// the format keeps arbitrary attributes (EXR, TIFF) "plumb:projection" and "plumb:hfov_deg".
struct PanoramaMetadata {
  std::string projection;  // e.g. "equirectangular"; empty: not written.
  double hfov_deg = 0;     // Horizontal field of view [deg]; 0: not written.
};

class ImageStreamWriter {
 public:
  ImageStreamWriter();
  ~ImageStreamWriter();  // Drops the file unless committed.
  ImageStreamWriter(const ImageStreamWriter&) = delete;
  ImageStreamWriter& operator=(const ImageStreamWriter&) = delete;

  // Creates the temporary for a size.width x size.height image of 1 or 3 channels. Fails (and
  // writes nothing) when path exists without options.overwrite, for an unknown extension or when
  // the file cannot be created; errors name the path.
  IoStatus Open(const std::filesystem::path& path, cv::Size size, int channels,
                const WriteOptions& options, const PanoramaMetadata& metadata);
  // The next rows, top to bottom: CV_32F with the image's channel count and width.
  IoStatus WriteRows(const cv::Mat& rows);
  // After the last row: closes the file and puts it at the target (refusing an existing one
  // without overwrite). A write error (a full disk) fails here or in WriteRows, naming the path.
  IoStatus Commit();

  int rows_written() const { return next_row_; }

 private:
  IoStatus Fail(const std::string& what);

  ImageFileOutput out_;
  bool open_ = false;
  std::filesystem::path path_;
  cv::Size size_;
  int channels_ = 0;
  int next_row_ = 0;
  int depth_ = CV_32F;  // Of the buffer handed to OpenImageIO.
};

}  // namespace plumb::io
