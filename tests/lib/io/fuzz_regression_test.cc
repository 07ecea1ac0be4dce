// Inputs that crashed a fuzz target (fuzz/), through the same functions in the normal build. Files
// in tests/lib/io/fuzz_regressions/ are named TARGET-... as libFuzzer saves them (the target's name
// without _fuzz); inputs easier to read as their construction are built here.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "lib/io/image.h"
#include "lib/io/metadata.h"
#include "lib/io/sidecar.h"
#include "tests/support/temp_dir.h"

namespace plumb::io {
namespace {

namespace fs = std::filesystem;

const fs::path kRegressions = "tests/lib/io/fuzz_regressions";

std::string BigEndian(uint64_t value, int bytes) {
  std::string out;
  for (int k = bytes - 1; k >= 0; --k) out += static_cast<char>(value >> (8 * k) & 0xFF);
  return out;
}

std::string Box(const std::string& type, const std::string& content) {
  return BigEndian(8 + content.size(), 4) + type + content;
}

ImageMetadata ParseAs(const std::string& bytes, const std::string& format) {
  ImageMetadata metadata;
  const IoStatus status =
      ParseImageMetadata(bytes, format, OIIO::ImageSpec(), MetadataOptions(), &metadata);
  EXPECT_TRUE(status.ok) << status.error;
  return metadata;
}

// A HEIF meta box whose Exif item lies in idat at an 8-byte offset so large that offset + length
// wraps around: the extent must be rejected, not read (it threw std::out_of_range).
TEST(FuzzRegression, HeifExifExtentWrappingAround) {
  const std::string infe =
      Box("infe", std::string("\x02\0\0\0", 4) + BigEndian(1, 2) + BigEndian(0, 2) + "Exif");
  const std::string iinf = Box("iinf", std::string("\0\0\0\0", 4) + BigEndian(1, 2) + infe);
  const std::string idat = Box("idat", std::string(16, 'x'));
  // meta's content: version and flags, iinf, idat, then iloc (so idat's offset is known here).
  const uint64_t idat_begin = 4 + iinf.size() + 8;
  const uint64_t offset = ~uint64_t{0} - 7 - idat_begin;  // idat_begin + offset = 2^64 - 8.
  const std::string iloc =
      Box("iloc", std::string("\x01\0\0\0", 4) + "\x88" + std::string(1, '\0') +   // v1, 8-byte
                      BigEndian(1, 2) +                                            // one item:
                      BigEndian(1, 2) + BigEndian(1, 2) + BigEndian(0, 2) +        // id, idat, ref
                      BigEndian(1, 2) + BigEndian(offset, 8) + BigEndian(16, 8));  // 1 extent
  const std::string file =
      Box("ftyp", "heic") + Box("meta", std::string("\0\0\0\0", 4) + iinf + idat + iloc);
  const ImageMetadata metadata = ParseAs(file, "heif");
  EXPECT_FALSE(metadata.gravity_in_stored_camera);
  EXPECT_EQ(metadata.sensor_orientation, 1);
}

// Every saved input through its target's functions: reported errors, never a crash.
TEST(FuzzRegression, SavedInputs) {
  ASSERT_TRUE(fs::is_directory(kRegressions));
  for (const fs::directory_entry& entry : fs::directory_iterator(kRegressions)) {
    const std::string name = entry.path().filename().string();
    SCOPED_TRACE(name);
    const std::string bytes = testing::ReadTextFile(entry.path());
    const std::string target = name.substr(0, name.find('-'));
    if (target == "sidecar") {
      GravityReading reading;
      const IoStatus status = ParseGravitySidecar(bytes, name, &reading);
      if (!status.ok) {
        EXPECT_EQ(status.error.rfind(name, 0), 0u) << status.error;
      }
    } else if (target == "gravity_csv") {
      GravityTable table;
      const IoStatus status = ParseGravityCsv(bytes, name, &table);
      if (!status.ok) {
        EXPECT_EQ(status.error.rfind(name, 0), 0u) << status.error;
      }
    } else if (target == "metadata") {
      for (const char* format : {"jpeg", "heif"}) ParseAs(bytes, format);
    } else if (target == "image") {
      // Loaded from a file named by its format, as image_fuzz writes it.
      const fs::path path =
          fs::temp_directory_path() / ("plumb_fuzz_regression_" + std::to_string(::getpid()) +
                                       (bytes.rfind("\x89PNG", 0) == 0 ? ".png" : ".jpg"));
      std::ofstream(path, std::ios::binary) << bytes;
      LoadedImage image;
      const IoStatus status = LoadImage(path, LoadOptions(), &image);
      if (!status.ok) {
        EXPECT_EQ(status.error.rfind(path.string(), 0), 0u) << status.error;
      }
      fs::remove(path);
    } else if (name != "README.md") {
      ADD_FAILURE() << "no target named by " << name;
    }
  }
}

}  // namespace
}  // namespace plumb::io
