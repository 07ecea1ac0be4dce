#include "lib/pipeline/inputs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>

#include "lib/io/image.h"
#include "tests/support/temp_dir.h"

namespace plumb::pipeline {
namespace {

namespace fs = std::filesystem;

const fs::path kSamples = "../shared/data/metadata";

// exiftool's dump of exiftool_Apple.jpg: Apple:AccelerationVector, and the gravity it means in the
// stored frame (the accelerometer reads up; image x = device y, image y = device x).
const Vec3 kAppleAcceleration(-0.6483164083, 0.002264119004, -0.7500767578);
const Vec3 kAppleGravityStored =
    -Vec3(kAppleAcceleration.y(), kAppleAcceleration.x(), kAppleAcceleration.z()).normalized();

class InputsTest : public testing::TempDirTest {
 protected:
  fs::path Copy(const fs::path& sample, const std::string& name) {
    fs::copy_file(sample, dir_ / name, fs::copy_options::overwrite_existing);
    fs::permissions(dir_ / name, fs::perms::owner_read | fs::perms::owner_write);
    return dir_ / name;
  }
  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
  }
  static LoadInputsOptions Options() {
    LoadInputsOptions options;
    options.min_images = 1;
    return options;
  }
  std::vector<InputImage> Collect(const std::vector<fs::path>& args) {
    LoadedInputs loaded;
    const io::IoStatus s = LoadInputs(args, Options(), &loaded);
    EXPECT_TRUE(s.ok) << s.error;
    EXPECT_EQ(loaded.features.size(), loaded.inputs.size());
    return loaded.inputs;
  }
};

void ExpectNear(const Vec3& actual, const Vec3& expected, double tolerance) {
  EXPECT_NEAR((actual - expected).norm(), 0.0, tolerance)
      << "actual " << actual.transpose() << ", expected " << expected.transpose();
}

TEST_F(InputsTest, PrecedenceSidecarThenCsvThenMetadataThenNone) {
  // Four copies of the DJI thumbnail (gimbal roll 0, pitch +1) and one image without metadata.
  const fs::path dji = kSamples / "dji_gimbal_xmp/exifr_issue-13_Mavic2Pro_thumb.jpg";
  Copy(dji, "a_sidecar_and_csv.jpg");
  Copy(dji, "b_csv.jpg");
  Copy(dji, "c_metadata.jpg");
  Copy(kSamples / "gpano_xmp/exifr_issue-4_gpano_thumb.jpg", "e_gpano.jpg");
  ASSERT_TRUE(io::WriteImage(dir_ / "d_plain.png", cv::Mat(6, 8, CV_32FC3, cv::Scalar::all(0.5)),
                             io::WriteOptions())
                  .ok);
  Write("a_sidecar_and_csv.json", R"({"gravity": [1, 0, 0], "sigma_deg": 0.3})");
  Write("gravity.csv", "file,gx,gy,gz\na_sidecar_and_csv.jpg,0,0,1\nb_csv.jpg,0,-1,0\n");

  const std::vector<InputImage> inputs = Collect({dir_});
  ASSERT_EQ(inputs.size(), 5u);
  EXPECT_EQ(inputs[0].gravity_kind, "sidecar");  // NAME.json beats gravity.csv and XMP.
  ExpectNear(inputs[0].gravity->gravity_in_camera, Vec3(1, 0, 0), 1e-12);
  EXPECT_EQ(inputs[0].gravity->sigma_deg, 0.3);
  EXPECT_EQ(inputs[1].gravity_kind, "sidecar");  // gravity.csv beats XMP.
  ExpectNear(inputs[1].gravity->gravity_in_camera, Vec3(0, -1, 0), 1e-12);
  EXPECT_NE(inputs[1].gravity->source.find("gravity.csv"), std::string::npos);

  EXPECT_EQ(inputs[2].gravity_kind, "xmp");
  ASSERT_TRUE(inputs[2].gravity);
  EXPECT_EQ(inputs[2].gravity->source, "xmp:drone-dji");
  EXPECT_EQ(inputs[2].gravity->sigma_deg, io::kMetadataGravitySigmaDeg);
  const double p = 1.0 * M_PI / 180;  // Pitch +1: looking up, gravity leans backwards.
  ExpectNear(inputs[2].gravity->gravity_in_camera, Vec3(0, std::cos(p), -std::sin(p)), 1e-6);
  for (int k = 0; k < 3; ++k) EXPECT_TRUE(inputs[k].warnings.empty()) << inputs[k].name;

  EXPECT_EQ(inputs[3].name, "d_plain.png");
  EXPECT_EQ(inputs[3].gravity_kind, "none");
  EXPECT_FALSE(inputs[3].gravity);
  ASSERT_EQ(inputs[3].warnings.size(), 1u);
  EXPECT_NE(inputs[3].warnings[0].find("d_plain.png"), std::string::npos);
  EXPECT_NE(inputs[3].warnings[0].find("without gravity"), std::string::npos);

  EXPECT_EQ(inputs[4].gravity_kind, "xmp");
  EXPECT_EQ(inputs[4].gravity->source, "xmp:gpano");
}

// The Apple sample with its IFD0 Orientation (SHORT, big-endian) patched from 1 to `orientation`.
std::string AppleWithOrientation(int orientation) {
  std::string bytes =
      testing::ReadTextFile(kSamples / "apple_AccelerationVector/exiftool_Apple.jpg");
  const std::string entry("\x01\x12\x00\x03\x00\x00\x00\x01\x00\x01", 10);
  const size_t at = bytes.find(entry);
  EXPECT_NE(at, std::string::npos);
  if (at != std::string::npos) bytes[at + 9] = static_cast<char>(orientation);
  return bytes;
}

TEST_F(InputsTest, MetadataGravityTurnsWithOrientationSidecarDoesNot) {
  for (int orientation = 1; orientation <= 8; ++orientation) {
    SCOPED_TRACE(orientation);
    Write("phone.jpg", AppleWithOrientation(orientation));
    std::vector<InputImage> inputs = Collect({dir_ / "phone.jpg"});
    ASSERT_EQ(inputs.size(), 1u);
    EXPECT_EQ(inputs[0].info.orientation, orientation);
    ASSERT_TRUE(inputs[0].gravity);
    EXPECT_EQ(inputs[0].gravity_kind, "xmp");
    EXPECT_EQ(inputs[0].gravity->source, "makernote:apple");
    // By hand: the displayed image's axes in the stored frame's terms (image_test checks the
    // pixels of each case).
    const Vec3& g = kAppleGravityStored;
    const Vec3 expected[9] = {{},
                              {g.x(), g.y(), g.z()},
                              {-g.x(), g.y(), g.z()},
                              {-g.x(), -g.y(), g.z()},
                              {g.x(), -g.y(), g.z()},
                              {g.y(), g.x(), g.z()},
                              {-g.y(), g.x(), g.z()},
                              {-g.y(), -g.x(), g.z()},
                              {g.y(), -g.x(), g.z()}};
    ExpectNear(inputs[0].gravity->gravity_in_camera, expected[orientation], 1e-9);

    // A sidecar speaks of the image as plumb shows it: kept as written.
    Write("phone.json", R"({"gravity": [0, 0.6, 0.8]})");
    inputs = Collect({dir_ / "phone.jpg"});
    EXPECT_EQ(inputs[0].gravity_kind, "sidecar");
    ExpectNear(inputs[0].gravity->gravity_in_camera, Vec3(0, 0.6, 0.8), 1e-12);
    fs::remove(dir_ / "phone.json");
  }
}

TEST_F(InputsTest, FocalFromSidecarElseExif) {
  const fs::path apple = kSamples / "apple_AccelerationVector/exiftool_Apple.jpg";
  const double exif_focal = 28 / std::hypot(36.0, 24.0) * std::hypot(8.0, 8.0);
  Copy(apple, "a.jpg");
  Copy(apple, "b.jpg");
  Copy(apple, "c.jpg");
  Write("b.json", R"({"gravity": [0, 1, 0], "focal_px": 123.5})");
  Write("c.json", R"({"gravity": [0, 1, 0]})");
  const std::vector<InputImage> inputs = Collect({dir_});
  ASSERT_EQ(inputs.size(), 3u);
  EXPECT_NEAR(inputs[0].known_focal_px, exif_focal, 1e-9);
  EXPECT_EQ(inputs[0].focal_source, "exif:35mm");
  EXPECT_EQ(inputs[1].known_focal_px, 123.5);
  EXPECT_EQ(inputs[1].focal_source, "sidecar");
  EXPECT_NEAR(inputs[2].known_focal_px, exif_focal, 1e-9);  // Sidecar without a focal.
  EXPECT_EQ(inputs[2].focal_source, "exif:35mm");
}

TEST_F(InputsTest, UnusedMetadataIsAWarning) {
  // The Pix4D thumbnail's focal-plane focal (2795 px on 48 px) is rejected, and says so.
  Copy(kSamples / "pix4d_camera_xmp/tiny_drone_image.jpg", "tiny.jpg");
  const std::vector<InputImage> inputs = Collect({dir_});
  ASSERT_EQ(inputs.size(), 1u);
  EXPECT_EQ(inputs[0].gravity_kind, "xmp");
  EXPECT_EQ(inputs[0].known_focal_px, 0);
  ASSERT_FALSE(inputs[0].warnings.empty());
  EXPECT_NE(inputs[0].warnings[0].find("tiny.jpg"), std::string::npos);
  EXPECT_NE(inputs[0].warnings[0].find("exif:focal-plane"), std::string::npos);
}

// A file that is not an image is skipped, named with the reason, and the rest goes on; strict
// makes it the error. Progress counts every image, the skipped one too, from 0 to the total.
TEST_F(InputsTest, UnreadableImageIsSkippedOrWithStrictAnError) {
  for (const char* name : {"a.png", "c.png"}) {
    ASSERT_TRUE(io::WriteImage(dir_ / name, cv::Mat(40, 60, CV_32FC3, cv::Scalar::all(0.5)),
                               io::WriteOptions())
                    .ok);
  }
  Write("b.jpg", "not a JPEG");
  LoadInputsOptions options = Options();
  std::mutex mutex;
  std::vector<std::pair<int, int>> reports;
  options.progress = [&](std::string_view stage, int done, int total) {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(stage, "features");
    reports.emplace_back(done, total);
  };
  options.features.threads = 2;
  LoadedInputs loaded;
  io::IoStatus s = LoadInputs({dir_}, options, &loaded);
  ASSERT_TRUE(s.ok) << s.error;
  ASSERT_EQ(loaded.inputs.size(), 2u);
  EXPECT_EQ(loaded.inputs[0].name, "a.png");
  EXPECT_EQ(loaded.inputs[1].name, "c.png");
  EXPECT_EQ(loaded.inputs[1].info.width, 60);
  ASSERT_EQ(loaded.skipped.size(), 1u);
  EXPECT_EQ(loaded.skipped[0].name, "b.jpg");
  EXPECT_NE(loaded.skipped[0].reason.find((dir_ / "b.jpg").string() + ": cannot read as an image"),
            std::string::npos)
      << loaded.skipped[0].reason;
  ASSERT_EQ(reports.size(), 4u);
  EXPECT_EQ(reports.front(), std::make_pair(0, 3));
  EXPECT_NE(std::find(reports.begin(), reports.end(), std::make_pair(3, 3)), reports.end());

  options.strict = true;
  s = LoadInputs({dir_}, options, &loaded);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.error.find("b.jpg: cannot read as an image"), std::string::npos) << s.error;

  // Too few readable images: the error lists the skipped ones.
  options.strict = false;
  options.min_images = 3;
  s = LoadInputs({dir_}, options, &loaded);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.error.find("need at least 3 readable images, got 2; skipped "), std::string::npos)
      << s.error;
}

TEST_F(InputsTest, MalformedSidecarIsAnErrorEvenWhenNotStrict) {
  ASSERT_TRUE(io::WriteImage(dir_ / "a.png", cv::Mat(8, 8, CV_32FC3, cv::Scalar::all(0.5)),
                             io::WriteOptions())
                  .ok);
  Write("a.json", "{\"gravity\": [0, 1]}");
  LoadedInputs loaded;
  const io::IoStatus s = LoadInputs({dir_}, Options(), &loaded);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.error.find("a.json"), std::string::npos) << s.error;
}

TEST_F(InputsTest, ImageExtensions) {
  EXPECT_TRUE(IsImageFile("a/IMG_1.HEIC"));
  EXPECT_TRUE(IsImageFile("b.heif"));
  EXPECT_TRUE(IsImageFile("c.JPG"));
  EXPECT_FALSE(IsImageFile("c.json"));
  EXPECT_FALSE(IsImageFile("gravity.csv"));
}

}  // namespace
}  // namespace plumb::pipeline
