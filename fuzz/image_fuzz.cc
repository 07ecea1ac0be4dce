// libFuzzer target: image files through OpenImageIO as plumb opens them (ReadImageInfo, OpenImage,
// ReadImageMetadata, LoadImage), written to a temporary file named by the format its first bytes
// announce. Inputs over kMaxInputBytes are refused and images over kMaxPixels are not decoded, to
// keep each run fast: the decoders' cost on large images is not what this looks for.
#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "fuzz/fuzz_check.h"
#include "lib/io/image.h"
#include "lib/io/metadata.h"

namespace {

namespace fs = std::filesystem;

constexpr size_t kMaxInputBytes = 256 << 10;
constexpr int64_t kMaxPixels = 1 << 18;
constexpr const char* kExtensions[] = {".jpg", ".png", ".tif", ".exr", ".heic"};

// The extension a file with these first bytes would carry (JPEG by default).
const char* ExtensionFor(std::string_view bytes) {
  auto has = [&](size_t at, std::string_view magic) {
    return bytes.size() >= at + magic.size() && bytes.substr(at, magic.size()) == magic;
  };
  if (has(0, "\x89PNG")) return ".png";
  if (has(0, std::string_view("II*\0", 4)) || has(0, std::string_view("MM\0*", 4))) return ".tif";
  if (has(0, "\x76\x2F\x31\x01")) return ".exr";
  if (has(4, "ftyp")) return ".heic";
  return ".jpg";
}

// One temporary file per extension for this process, removed at exit.
struct TemporaryFiles {
  fs::path stem = fs::temp_directory_path() / ("plumb_image_fuzz_" + std::to_string(getpid()));
  ~TemporaryFiles() {
    std::error_code ec;
    for (const char* ext : kExtensions) fs::remove(fs::path(stem.string() + ext), ec);
  }
};

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // One thread, and only the reader the extension names: what fails there is not retried by
  // every other plugin (video, raw camera formats) on each input.
  OIIO::attribute("threads", 1);
  OIIO::attribute("try_all_readers", 0);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using plumb::fuzz::Require;
  if (size > kMaxInputBytes) return 0;
  static const TemporaryFiles files;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const fs::path path(files.stem.string() + ExtensionFor(bytes));
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    Require(static_cast<bool>(out), "temporary file written");
  }

  plumb::io::ImageInfo info;
  const bool have_info = plumb::io::ReadImageInfo(path, &info).ok;
  plumb::io::OpenedImage opened;
  if (!plumb::io::OpenImage(path, &opened).ok) {
    Require(!have_info, "ReadImageInfo and OpenImage agree");
    return 0;
  }
  Require(have_info && info.width == opened.info.width && info.height == opened.info.height,
          "ReadImageInfo and OpenImage agree");
  Require(info.width > 0 && info.height > 0, "a size");
  Require(info.orientation >= 1 && info.orientation <= 8, "an orientation");

  plumb::io::ImageMetadata metadata;
  Require(plumb::io::ReadImageMetadata(opened, plumb::io::MetadataOptions(), &metadata).ok,
          "malformed metadata never fails the read");
  if (metadata.gravity_in_stored_camera) {
    Require(std::abs(metadata.gravity_in_stored_camera->norm() - 1.0) < 1e-9, "unit gravity");
  }

  if (static_cast<int64_t>(info.width) * info.height > kMaxPixels) return 0;
  plumb::io::LoadOptions options;
  options.max_dimension = 64;  // Exercises the resize and the orientation, cheaply.
  plumb::io::LoadedImage image;
  if (plumb::io::LoadImage(&opened, options, &image).ok) {
    Require(image.pixels.type() == CV_32FC1 || image.pixels.type() == CV_32FC3, "float pixels");
    Require(image.pixels.cols >= 1 && image.pixels.cols <= 64 && image.pixels.rows >= 1 &&
                image.pixels.rows <= 64,
            "the work size");
  }
  return 0;
}
