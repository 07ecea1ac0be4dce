#include "lib/io/image.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <system_error>
#include <vector>

#include "lib/io/atomic_file.h"
#include "lib/io/jpeg_segments.h"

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

// Why OpenImageIO 2.4 must not open the file (it would read past the end of a JPEG segment), or
// empty. Other formats, and JPEG files named otherwise, are told apart by their first bytes.
std::string UnsafeForOiio(const fs::path& path) {
  std::ifstream file(path, std::ios::binary);
  const ReadBytes read = [&file](uint64_t offset, uint64_t size, std::string* out) {
    out->assign(size, '\0');
    file.clear();
    file.seekg(static_cast<std::streamoff>(offset));
    file.read(out->data(), static_cast<std::streamsize>(size));
    out->resize(file ? size : static_cast<uint64_t>(std::max<std::streamsize>(file.gcount(), 0)));
  };
  return FindUnterminatedJpegName(read);
}

// Opens path, or with proxy the bytes it serves (the file itself is checked all the same).
std::unique_ptr<OIIO::ImageInput> Open(const fs::path& path, std::string* error,
                                       OIIO::Filesystem::IOProxy* proxy = nullptr) {
  std::error_code ec;
  if (!fs::exists(path, ec)) {
    *error = path.string() + ": no such file";
    return nullptr;
  }
  if (const std::string problem = UnsafeForOiio(path); !problem.empty()) {
    *error = path.string() + ": malformed JPEG: " + problem;
    return nullptr;
  }
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);  // Keep colour unpremultiplied; alpha is dropped.
  // As an attribute: OpenImageIO 2.4's JPEG reader ignores the proxy argument of open.
  if (proxy != nullptr) config.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  std::unique_ptr<OIIO::ImageInput> in;
  {
    // OpenImageIO 2.4 fills a table the first time a process decodes an ICC profile, without a
    // lock (its issue 3756): files with profiles opened at once crash or hang it. Only opening
    // (the header) is serialised; pixels are still decoded in parallel.
    static std::mutex open_mutex;
    const std::lock_guard<std::mutex> lock(open_mutex);
    in = OIIO::ImageInput::open(path.string(), &config);
    if (!in) {
      *error = path.string() + ": cannot read as an image (" + OiioError(nullptr) + ")";
      return nullptr;
    }
  }
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    *error = path.string() + ": image has no pixels";
    return nullptr;
  }
  const uintmax_t file_bytes = fs::file_size(path, ec);
  const double claimed_bytes = static_cast<double>(spec.width) * spec.height * spec.nchannels *
                               static_cast<double>(spec.format.size());
  if (!ec && std::string(in->format_name()) != "heif" &&
      claimed_bytes > kMaxCompressionRatio * static_cast<double>(file_bytes)) {
    *error = path.string() + ": the header claims " + std::to_string(spec.width) + "x" +
             std::to_string(spec.height) + " pixels, more than its " + std::to_string(file_bytes) +
             " bytes can hold (truncated or corrupt)";
    return nullptr;
  }
  return in;
}

// The warning a decode of the JPEG file path leaves once bytes that libjpeg discards between its
// header segments are taken out, decoding into *decoded (already allocated) again; `warning`, the
// first decode's, when there are none. libjpeg reports only the first warning of a decode, and such
// bytes (some writers leave them) make one while touching no pixel: a warning that stands after
// they are gone is damage. Empty when the copy decodes clean.
std::string WarningWithoutHeaderJunk(const fs::path& path, const std::string& warning, int channels,
                                     OIIO::TypeDesc type, cv::Mat* decoded) {
  std::string bytes;
  if (const IoStatus read = ReadTextFile(path, &bytes); !read.ok) return read.error;
  const std::vector<JpegStrayBytes> junk = FindJpegHeaderStrayBytes(FromBytes(bytes));
  if (junk.empty()) return warning;
  std::string cleaned;
  uint64_t kept_from = 0;
  for (const JpegStrayBytes& run : junk) {
    cleaned.append(bytes, kept_from, run.begin - kept_from);
    kept_from = run.end;
  }
  cleaned.append(bytes, kept_from);
  OIIO::Filesystem::IOMemReader proxy(cleaned.data(), cleaned.size());
  std::string error;
  const std::unique_ptr<OIIO::ImageInput> in = Open(path, &error, &proxy);
  if (!in) return error;
  if (in->spec().width != decoded->cols || in->spec().height != decoded->rows) {
    return "its copy without the stray header bytes has another size";
  }
  if (!in->read_image(0, 0, 0, channels, type, decoded->data, OIIO::AutoStride,
                      static_cast<OIIO::stride_t>(decoded->step[0]))) {
    return OiioError(in.get());
  }
  std::string remaining = in->geterror();
  in->close();
  return remaining;
}

// OpenImageIO's writers write through this into a PendingFile, which keeps the first error.
class PendingFileProxy final : public OIIO::Filesystem::IOProxy {
 public:
  PendingFileProxy(const std::string& name, PendingFile* file)
      : IOProxy(name, Write), file_(file) {}
  const char* proxytype() const override { return "plumb:pending-file"; }
  size_t write(const void* data, size_t size) override {
    const size_t n = file_->Write(data, size, m_pos);
    m_pos += static_cast<int64_t>(n);
    return n;
  }
  size_t pwrite(const void* data, size_t size, int64_t offset) override {
    return file_->Write(data, size, offset);
  }
  size_t read(void* data, size_t size) override {
    const size_t n = file_->Read(data, size, m_pos);
    m_pos += static_cast<int64_t>(n);
    return n;
  }
  size_t pread(void* data, size_t size, int64_t offset) override {
    return file_->Read(data, size, offset);
  }
  size_t size() const override { return static_cast<size_t>(file_->Size()); }

 private:
  PendingFile* file_;
};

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
  if (max_pixels <= 0) return "max_pixels must be > 0, got " + std::to_string(max_pixels);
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
  if (static_cast<double>(width) * height > static_cast<double>(options.max_pixels)) {
    return IoStatus::Error(path.string() + ": " + std::to_string(width) + "x" +
                           std::to_string(height) + " pixels, more than the limit of " +
                           std::to_string(options.max_pixels) + " for decoding");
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
  // A decoder that papered over damage says so only here: libjpeg fills a truncated file with grey
  // and warns "Premature end of JPEG file".
  if (const std::string warning = in->geterror(); !warning.empty()) {
    const bool jpeg = std::string(in->format_name()) == "jpeg";
    in->close();
    const std::string damage =
        jpeg ? WarningWithoutHeaderJunk(path, warning, channels, type, &decoded) : warning;
    if (!damage.empty()) {
      return IoStatus::Error(path.string() + ": cannot decode pixels (" + damage + ")");
    }
  } else {
    in->close();
  }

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

  ImageFileOutput out;
  if (const IoStatus s = out.Open(path, spec, options.overwrite); !s.ok) return s;
  if (const IoStatus s = out.WriteScanlines(0, buffer.rows, buffer_type, buffer.data,
                                            static_cast<OIIO::stride_t>(buffer.step[0]));
      !s.ok) {
    return s;
  }
  return out.Commit();
}

struct ImageFileOutput::State {
  // Destroyed in reverse: the writer (which may still flush) before the proxy and the file.
  PendingFile file;
  std::unique_ptr<PendingFileProxy> proxy;
  std::unique_ptr<OIIO::ImageOutput> image;
};

ImageFileOutput::ImageFileOutput() = default;

ImageFileOutput::~ImageFileOutput() = default;  // ~PendingFile discards an uncommitted file.

void ImageFileOutput::Discard() { state_.reset(); }

IoStatus ImageFileOutput::Fail(const std::string& what) {
  std::string message;
  if (state_ && state_->file.error_number() != 0) {
    message = WriteFailure(path_, state_->file.error_number());
  } else {
    std::string detail = state_ && state_->image ? state_->image->geterror() : "";
    if (detail.empty()) detail = OIIO::geterror();
    message = path_.string() + ": " + what + (detail.empty() ? "" : " (" + detail + ")");
  }
  Discard();
  return IoStatus::Error(message);
}

IoStatus ImageFileOutput::Open(const fs::path& path, const OIIO::ImageSpec& spec, bool overwrite) {
  Discard();
  path_ = path;
  state_ = std::make_unique<State>();
  if (const IoStatus s = state_->file.Create(path, overwrite); !s.ok) {
    Discard();
    return s;
  }
  state_->image = OIIO::ImageOutput::create(path.string());  // The writer for the extension.
  if (!state_->image) return Fail("no writer for this format");
  state_->proxy = std::make_unique<PendingFileProxy>(path.string(), &state_->file);
  OIIO::ImageSpec with_proxy = spec;
  void* proxy = state_->proxy.get();
  with_proxy.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy);
  if (!state_->image->open(path.string(), with_proxy)) return Fail("cannot create the file");
  return IoStatus::Ok();
}

IoStatus ImageFileOutput::WriteScanlines(int y_begin, int y_end, OIIO::TypeDesc type,
                                         const void* data, OIIO::stride_t y_stride) {
  if (!state_ || !state_->image) return IoStatus::Error(path_.string() + ": not open");
  if (!state_->image->write_scanlines(y_begin, y_end, 0, type, data, OIIO::AutoStride, y_stride) ||
      state_->file.error_number() != 0) {
    return Fail("cannot write the pixels");
  }
  return IoStatus::Ok();
}

IoStatus ImageFileOutput::Commit() {
  if (!state_ || !state_->image) return IoStatus::Error(path_.string() + ": not open");
  if (!state_->image->close() || state_->file.error_number() != 0) {
    return Fail("cannot finish the file");
  }
  state_->image.reset();
  const IoStatus s = state_->file.Commit();
  Discard();
  return s;
}

}  // namespace plumb::io
