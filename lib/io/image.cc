#include "lib/io/image.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <system_error>

#include "lib/io/atomic_file.h"

namespace plumb::io {

namespace fs = std::filesystem;

namespace {

std::string OiioError(const OIIO::ImageInput* in) {
  std::string message = in != nullptr ? in->geterror() : OIIO::geterror();
  if (message.empty()) message = OIIO::geterror();
  if (message.empty()) message = "unknown error";
  return message;
}

bool SwapsAxes(int orientation) { return orientation >= 5 && orientation <= 8; }

void FillInfo(const OIIO::ImageInput& in, ImageInfo* info) {
  const OIIO::ImageSpec& spec = in.spec();
  const int orientation = spec.get_int_attribute("Orientation", 1);
  info->orientation = orientation >= 1 && orientation <= 8 ? orientation : 1;
  info->width = SwapsAxes(info->orientation) ? spec.height : spec.width;
  info->height = SwapsAxes(info->orientation) ? spec.width : spec.height;
  info->channels = spec.nchannels;
  info->is_float = spec.format.is_floating_point();
  info->format = in.format_name();
  const float focal = spec.get_float_attribute("Exif:FocalLength", 0.0f);
  const float focal35 = spec.get_float_attribute("Exif:FocalLengthIn35mmFilm", 0.0f);
  info->exif_focal_mm.reset();
  info->exif_focal_35mm.reset();
  if (std::isfinite(focal) && focal > 0.0f) info->exif_focal_mm = focal;
  if (std::isfinite(focal35) && focal35 > 0.0f) info->exif_focal_35mm = focal35;
}

std::unique_ptr<OIIO::ImageInput> Open(const fs::path& path, std::string* error) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    *error = path.string() + ": no such file";
    return nullptr;
  }
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // Keep colour unpremultiplied; alpha is dropped.
  auto in = OIIO::ImageInput::open(path.string(), &config);
  if (!in) {
    *error = path.string() + ": cannot read as an image (" + OiioError(nullptr) + ")";
    return nullptr;
  }
  if (in->spec().width <= 0 || in->spec().height <= 0 || in->spec().nchannels <= 0) {
    *error = path.string() + ": image has no pixels";
    return nullptr;
  }
  return in;
}

// The stored pixels as displayed: EXIF says where the stored row 0 and column 0 belong.
cv::Mat ApplyOrientation(const cv::Mat& stored, int orientation) {
  cv::Mat out;
  switch (orientation) {
    case 2:  // Row 0 at the top, column 0 at the right.
      cv::flip(stored, out, 1);
      return out;
    case 3:  // Row 0 at the bottom, column 0 at the right.
      cv::rotate(stored, out, cv::ROTATE_180);
      return out;
    case 4:  // Row 0 at the bottom, column 0 at the left.
      cv::flip(stored, out, 0);
      return out;
    case 5:  // Row 0 at the left, column 0 at the top.
      cv::transpose(stored, out);
      return out;
    case 6:  // Row 0 at the right, column 0 at the top.
      cv::rotate(stored, out, cv::ROTATE_90_CLOCKWISE);
      return out;
    case 7:  // Row 0 at the right, column 0 at the bottom.
      cv::transpose(stored, out);
      cv::rotate(out, out, cv::ROTATE_180);
      return out;
    case 8:  // Row 0 at the left, column 0 at the bottom.
      cv::rotate(stored, out, cv::ROTATE_90_COUNTERCLOCKWISE);
      return out;
    default:
      return stored;
  }
}

}  // namespace

Mat3 OrientationDisplayFromStored(int orientation) {
  Mat3 M;
  switch (orientation) {
    case 2:
      M << -1, 0, 0, 0, 1, 0, 0, 0, 1;
      break;
    case 3:
      M << -1, 0, 0, 0, -1, 0, 0, 0, 1;
      break;
    case 4:
      M << 1, 0, 0, 0, -1, 0, 0, 0, 1;
      break;
    case 5:
      M << 0, 1, 0, 1, 0, 0, 0, 0, 1;
      break;
    case 6:
      M << 0, -1, 0, 1, 0, 0, 0, 0, 1;
      break;
    case 7:
      M << 0, -1, 0, -1, 0, 0, 0, 0, 1;
      break;
    case 8:
      M << 0, 1, 0, -1, 0, 0, 0, 0, 1;
      break;
    default:
      M.setIdentity();
  }
  return M;
}

std::string LoadOptions::Check() const {
  if (!(scale > 0.0 && scale <= 1.0))
    return "scale must be in (0, 1], got " + std::to_string(scale);
  if (max_dimension < 0) return "max_dimension must be >= 0, got " + std::to_string(max_dimension);
  return "";
}

std::string WriteOptions::Check() const {
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    return "jpeg_quality must be in [1, 100], got " + std::to_string(jpeg_quality);
  }
  return "";
}

IoStatus OpenImage(const fs::path& path, OpenedImage* image) {
  std::string error;
  auto in = Open(path, &error);
  if (!in) return IoStatus::Error(error);
  image->path = path;
  FillInfo(*in, &image->info);
  image->input = std::move(in);
  return IoStatus::Ok();
}

IoStatus ReadImageInfo(const fs::path& path, ImageInfo* info) {
  OpenedImage opened;
  if (const IoStatus s = OpenImage(path, &opened); !s.ok) return s;
  *info = opened.info;
  opened.input->close();
  return IoStatus::Ok();
}

IoStatus LoadImage(const fs::path& path, const LoadOptions& options, LoadedImage* image) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    return IoStatus::Error("LoadOptions: " + problem);
  }
  OpenedImage opened;
  if (const IoStatus s = OpenImage(path, &opened); !s.ok) return s;
  return LoadImage(&opened, options, image);
}

IoStatus LoadImage(OpenedImage* opened, const LoadOptions& options, LoadedImage* image) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    return IoStatus::Error("LoadOptions: " + problem);
  }
  if (!opened->input) return IoStatus::Error(opened->path.string() + ": not open");
  // Closed (and released) on every return.
  const std::unique_ptr<OIIO::ImageInput> in = std::move(opened->input);
  const fs::path& path = opened->path;
  LoadedImage result;
  result.path = path;
  result.info = opened->info;
  const OIIO::ImageSpec& spec = in->spec();
  const int width = spec.width, height = spec.height;  // As stored.
  const int channels = spec.nchannels >= 3 ? 3 : 1;    // Grey(+alpha) -> 1, RGB(+alpha/extra) -> 3.

  // Decode in the stored integer type when there is one: 4x less memory than float for 8-bit.
  int depth = CV_32F;
  OIIO::TypeDesc type = OIIO::TypeDesc::FLOAT;
  double unit = 1.0;
  if (spec.format == OIIO::TypeDesc::UINT8) {
    depth = CV_8U, type = OIIO::TypeDesc::UINT8, unit = 1.0 / 255.0;
  } else if (spec.format == OIIO::TypeDesc::UINT16) {
    depth = CV_16U, type = OIIO::TypeDesc::UINT16, unit = 1.0 / 65535.0;
  }
  cv::Mat decoded;
  try {
    decoded.create(height, width, CV_MAKETYPE(depth, channels));
  } catch (const cv::Exception&) {
    return IoStatus::Error(path.string() + ": out of memory for " + std::to_string(width) + "x" +
                           std::to_string(height) + " pixels");
  }
  if (!in->read_image(0, 0, 0, channels, type, decoded.data, OIIO::AutoStride,
                      static_cast<OIIO::stride_t>(decoded.step[0]))) {
    return IoStatus::Error(path.string() + ": cannot decode pixels (" + OiioError(in.get()) + ")");
  }
  in->close();

  double scale = options.scale;
  if (options.max_dimension > 0) {
    scale = std::min(scale, static_cast<double>(options.max_dimension) / std::max(width, height));
  }
  // Sizes of the displayed image; the stored pixels are resized to its transpose when the
  // orientation swaps axes, then turned (area averaging commutes with flips and transposes).
  const int display_width = result.info.width, display_height = result.info.height;
  const int cols = std::max(1, static_cast<int>(std::lround(display_width * scale)));
  const int rows = std::max(1, static_cast<int>(std::lround(display_height * scale)));
  const bool swap = SwapsAxes(result.info.orientation);
  const cv::Size stored_size = swap ? cv::Size(rows, cols) : cv::Size(cols, rows);
  if (stored_size != cv::Size(width, height)) {
    cv::Mat resized;
    cv::resize(decoded, resized, stored_size, 0, 0, cv::INTER_AREA);
    decoded = resized;
  }
  decoded = ApplyOrientation(decoded, result.info.orientation);
  decoded.convertTo(result.pixels, CV_MAKETYPE(CV_32F, channels), unit);
  result.scale = static_cast<double>(cols) / display_width;
  *image = std::move(result);
  return IoStatus::Ok();
}

std::string LowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

IoStatus OutputFileType(const std::filesystem::path& path, const WriteOptions& options,
                        OIIO::TypeDesc* type) {
  const std::string ext = LowerExtension(path);
  if (ext == ".jpg" || ext == ".jpeg") {
    *type = OIIO::TypeDesc::UINT8;
  } else if (ext == ".png") {
    *type = options.png_16bit ? OIIO::TypeDesc::UINT16 : OIIO::TypeDesc::UINT8;
  } else if (ext == ".tif" || ext == ".tiff") {
    *type = OIIO::TypeDesc::UINT16;
  } else if (ext == ".exr") {
    *type = OIIO::TypeDesc::HALF;
  } else {
    return IoStatus::Error(path.string() +
                           ": unsupported output extension (use .jpg, .png, .tif or .exr)");
  }
  return IoStatus::Ok();
}

IoStatus OutputSpec(const fs::path& path, int width, int height, int channels,
                    const WriteOptions& options, OIIO::ImageSpec* spec) {
  OIIO::TypeDesc file_type;
  if (const IoStatus s = OutputFileType(path, options, &file_type); !s.ok) return s;
  std::error_code ec;
  if (!options.overwrite && fs::exists(path, ec)) {
    return IoStatus::Error(path.string() + " already exists (not overwriting it)");
  }
  *spec = OIIO::ImageSpec(width, height, channels, file_type);
  const std::string ext = LowerExtension(path);
  if (ext == ".jpg" || ext == ".jpeg") {
    spec->attribute("Compression", "jpeg:" + std::to_string(options.jpeg_quality));
    spec->attribute("CompressionQuality", options.jpeg_quality);
    spec->attribute("oiio:ColorSpace", "sRGB");
  } else if (ext == ".tif" || ext == ".tiff") {
    spec->attribute("Compression", "zip");
  } else if (ext == ".exr") {
    spec->attribute("compression", "zip");
  }
  return IoStatus::Ok();
}

IoStatus WriteImage(const fs::path& path, const cv::Mat& pixels, const WriteOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    return IoStatus::Error(path.string() + ": WriteOptions: " + problem);
  }
  if (pixels.empty() || (pixels.channels() != 1 && pixels.channels() != 3) ||
      (pixels.depth() != CV_32F && pixels.depth() != CV_8U && pixels.depth() != CV_16U)) {
    return IoStatus::Error(path.string() +
                           ": expected a non-empty 1- or 3-channel float, 8-bit or 16-bit image");
  }
  OIIO::ImageSpec spec;
  if (const IoStatus s =
          OutputSpec(path, pixels.cols, pixels.rows, pixels.channels(), options, &spec);
      !s.ok) {
    return s;
  }
  const OIIO::TypeDesc file_type = spec.format;

  // Quantise here (round and clamp, explicit) rather than relying on OIIO's conversion.
  const double unit = pixels.depth() == CV_8U    ? 1.0 / 255.0
                      : pixels.depth() == CV_16U ? 1.0 / 65535.0
                                                 : 1.0;
  cv::Mat buffer;
  OIIO::TypeDesc buffer_type;
  if (file_type == OIIO::TypeDesc::UINT8) {
    pixels.convertTo(buffer, CV_MAKETYPE(CV_8U, pixels.channels()), 255.0 * unit);
    buffer_type = OIIO::TypeDesc::UINT8;
  } else if (file_type == OIIO::TypeDesc::UINT16) {
    pixels.convertTo(buffer, CV_MAKETYPE(CV_16U, pixels.channels()), 65535.0 * unit);
    buffer_type = OIIO::TypeDesc::UINT16;
  } else {
    pixels.convertTo(buffer, CV_MAKETYPE(CV_32F, pixels.channels()), unit);
    buffer_type = OIIO::TypeDesc::FLOAT;
  }

  const fs::path temporary = TemporaryPathFor(path);
  auto out = OIIO::ImageOutput::create(temporary.string());
  if (!out) {
    return IoStatus::Error(path.string() + ": no writer for this format (" + OIIO::geterror() +
                           ")");
  }
  auto fail = [&](const std::string& what) {
    std::string message = out->geterror();
    if (message.empty()) message = OIIO::geterror();
    out.reset();  // Close the file before removing it.
    std::error_code ec;
    fs::remove(temporary, ec);
    return IoStatus::Error(path.string() + ": " + what +
                           (message.empty() ? "" : " (" + message + ")"));
  };
  if (!out->open(temporary.string(), spec)) return fail("cannot create the file");
  if (!out->write_image(buffer_type, buffer.data, OIIO::AutoStride,
                        static_cast<OIIO::stride_t>(buffer.step[0]))) {
    return fail("cannot write the pixels");
  }
  if (!out->close()) return fail("cannot finish the file");
  out.reset();
  return CommitTemporary(temporary, path, options.overwrite);
}

}  // namespace plumb::io
