#include "lib/io/image_stream.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>

#include "lib/version.h"

namespace plumb::io {

namespace fs = std::filesystem;

ImageStreamWriter::ImageStreamWriter() = default;

ImageStreamWriter::~ImageStreamWriter() = default;  // out_ drops an uncommitted file.

IoStatus ImageStreamWriter::Fail(const std::string& what) {
  out_.Discard();
  open_ = false;
  return IoStatus::Error(path_.string() + ": " + what);
}

IoStatus ImageStreamWriter::Open(const fs::path& path, cv::Size size, int channels,
                                 const WriteOptions& options, const PanoramaMetadata& metadata) {
  out_.Discard();
  open_ = false;
  path_ = path;
  size_ = size;
  channels_ = channels;
  next_row_ = 0;
  if (const std::string problem = options.Check(); !problem.empty()) {
    return IoStatus::Error(path.string() + ": WriteOptions: " + problem);
  }
  if (size.width <= 0 || size.height <= 0 || (channels != 1 && channels != 3)) {
    return IoStatus::Error(path.string() + ": expected a non-empty 1- or 3-channel image");
  }
  OIIO::ImageSpec spec;
  if (const IoStatus s = OutputSpec(path, size.width, size.height, channels, options, &spec);
      !s.ok) {
    return s;
  }
  depth_ = spec.format == OIIO::TypeDesc::UINT8    ? CV_8U
           : spec.format == OIIO::TypeDesc::UINT16 ? CV_16U
                                                   : CV_32F;
  spec.attribute("Software", std::string("plumb ") + Version());
  if (!metadata.projection.empty()) spec.attribute("plumb:projection", metadata.projection);
  if (metadata.hfov_deg > 0) {
    spec.attribute("plumb:hfov_deg", static_cast<float>(metadata.hfov_deg));
  }
  if (const IoStatus s = out_.Open(path, spec, options.overwrite); !s.ok) return s;
  open_ = true;
  return IoStatus::Ok();
}

IoStatus ImageStreamWriter::WriteRows(const cv::Mat& rows) {
  if (!open_) return IoStatus::Error(path_.string() + ": not open");
  if (rows.depth() != CV_32F || rows.channels() != channels_ || rows.cols != size_.width ||
      next_row_ + rows.rows > size_.height) {
    return Fail("rows of the wrong type, width or count");
  }
  // Quantise here (round and clamp, explicit) rather than relying on OIIO's conversion.
  cv::Mat buffer;
  const double unit = depth_ == CV_8U ? 255.0 : depth_ == CV_16U ? 65535.0 : 1.0;
  rows.convertTo(buffer, CV_MAKETYPE(depth_, channels_), unit);
  const OIIO::TypeDesc type = depth_ == CV_8U    ? OIIO::TypeDesc::UINT8
                              : depth_ == CV_16U ? OIIO::TypeDesc::UINT16
                                                 : OIIO::TypeDesc::FLOAT;
  if (const IoStatus s = out_.WriteScanlines(next_row_, next_row_ + buffer.rows, type, buffer.data,
                                             static_cast<OIIO::stride_t>(buffer.step[0]));
      !s.ok) {
    open_ = false;
    return s;
  }
  next_row_ += buffer.rows;
  return IoStatus::Ok();
}

IoStatus ImageStreamWriter::Commit() {
  if (!open_) return IoStatus::Error(path_.string() + ": not open");
  if (next_row_ != size_.height) {
    return Fail("only " + std::to_string(next_row_) + " of " + std::to_string(size_.height) +
                " rows were written");
  }
  open_ = false;
  return out_.Commit();
}

}  // namespace plumb::io
