#include "lib/io/metadata.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "tests/support/temp_dir.h"

namespace plumb::io {
namespace {

namespace fs = std::filesystem;

const fs::path kSamples = "../shared/data/metadata";

constexpr double kDeg = M_PI / 180.0;

// The numbers after the colon of a dump line "[GROUP] Tag : v1 v2 ..." (exiftool -a -G1).
std::vector<double> DumpValues(const fs::path& image, const std::string& group,
                               const std::string& tag) {
  std::ifstream dump(image.string() + ".exiftool.txt");
  std::string line;
  while (std::getline(dump, line)) {
    if (line.rfind("[" + group + "]", 0) != 0) continue;
    const size_t colon = line.find(':');
    std::istringstream name(line.substr(group.size() + 2, colon - group.size() - 2));
    std::string word;
    name >> word;
    if (word != tag) continue;
    std::istringstream values(line.substr(colon + 1));
    std::vector<double> out;
    for (double v; values >> v;) out.push_back(v);
    return out;
  }
  return {};
}

double DumpValue(const fs::path& image, const std::string& group, const std::string& tag) {
  const std::vector<double> v = DumpValues(image, group, tag);
  return v.empty() ? NAN : v[0];
}

// CONVENTIONS: R_world_from_camera = Rx(pitch) Rz(roll), gravity = R^T [0, 1, 0], written out with
// explicit matrices (independent of solvers/gravity.h).
Vec3 ConventionGravity(double roll_deg, double pitch_deg) {
  const double r = roll_deg * kDeg, p = pitch_deg * kDeg;
  Mat3 Rx, Rz;
  Rx << 1, 0, 0, 0, std::cos(p), -std::sin(p), 0, std::sin(p), std::cos(p);
  Rz << std::cos(r), -std::sin(r), 0, std::sin(r), std::cos(r), 0, 0, 0, 1;
  return (Rx * Rz).transpose() * Vec3(0, 1, 0);
}

// Pix4D: R_ned_from_body = Rz(yaw) Ry(pitch) Rx(roll), body x = image top, y = image right, z =
// viewing direction; gravity is NED +z.
Vec3 Pix4dGravity(double roll_deg, double pitch_deg) {
  const double r = roll_deg * kDeg, p = pitch_deg * kDeg;
  Mat3 Rx, Ry;
  Rx << 1, 0, 0, 0, std::cos(r), -std::sin(r), 0, std::sin(r), std::cos(r);
  Ry << std::cos(p), 0, std::sin(p), 0, 1, 0, -std::sin(p), 0, std::cos(p);
  const Vec3 body = (Ry * Rx).transpose() * Vec3(0, 0, 1);
  return Vec3(body.y(), -body.x(), body.z());  // Camera x = right, y = down (= -top), z = view.
}

void ExpectNear(const Vec3& actual, const Vec3& expected, double tolerance) {
  EXPECT_NEAR((actual - expected).norm(), 0.0, tolerance)
      << "actual " << actual.transpose() << ", expected " << expected.transpose();
}

// By path, checked against the read from an image already open (the pipeline's one open): the
// same values, and the image still open for its pixels.
ImageMetadata Read(const fs::path& path) {
  ImageMetadata m;
  const IoStatus s = ReadImageMetadata(path, MetadataOptions(), &m);
  EXPECT_TRUE(s.ok) << s.error;
  OpenedImage opened;
  ImageMetadata from_open;
  if (OpenImage(path, &opened).ok) {
    EXPECT_TRUE(ReadImageMetadata(opened, MetadataOptions(), &from_open).ok);
    EXPECT_NE(opened.input, nullptr);
    EXPECT_EQ(from_open.gravity_source, m.gravity_source);
    EXPECT_EQ(from_open.gravity_in_stored_camera.has_value(),
              m.gravity_in_stored_camera.has_value());
    if (m.gravity_in_stored_camera && from_open.gravity_in_stored_camera) {
      EXPECT_EQ(*from_open.gravity_in_stored_camera, *m.gravity_in_stored_camera);
    }
    EXPECT_EQ(from_open.sensor_orientation, m.sensor_orientation);
    EXPECT_EQ(from_open.focal_px, m.focal_px);
    EXPECT_EQ(from_open.notes, m.notes);
  }
  return m;
}

TEST(MetadataConversions, HandComputedValues) {
  // DJI gimbal pitch -60 (looking down): gravity leans forward, [0, cos 60, sin 60].
  ExpectNear(GravityFromRollPitchDeg(0, -60), Vec3(0, 0.5, std::sqrt(3.0) / 2), 1e-12);
  ExpectNear(GravityFromRollPitchDeg(0, -90), Vec3(0, 0, 1), 1e-12);  // Nadir.
  // Roll > 0 dips the right side: gravity gains +x.
  ExpectNear(GravityFromRollPitchDeg(30, 0), Vec3(0.5, std::sqrt(3.0) / 2, 0), 1e-12);
  // Pix4D: 0/0 looks straight down, pitch 90 looks at the horizon with the image upright.
  ExpectNear(GravityFromPix4dDeg(0, 0), Vec3(0, 0, 1), 1e-12);
  ExpectNear(GravityFromPix4dDeg(0, 90), Vec3(0, 1, 0), 1e-12);
  ExpectNear(GravityFromPix4dDeg(90, 0), Vec3(1, 0, 0), 1e-12);  // Right wing down 90.
  // Apple: landscape with the top to the left, up is the phone's right edge (exiftool's -x):
  // gravity straight down the image.
  ExpectNear(*GravityFromAppleAcceleration(Vec3(-1, 0, 0)), Vec3(0, 1, 0), 1e-12);
  // Face up on a table (camera looking down): reads -z (up = out of the screen).
  ExpectNear(*GravityFromAppleAcceleration(Vec3(0, 0, -1)), Vec3(0, 0, 1), 1e-12);
  EXPECT_FALSE(GravityFromAppleAcceleration(Vec3::Zero()));
  EXPECT_FALSE(GravityFromAppleAcceleration(Vec3(NAN, 0, 1)));
  // 35 mm: a 36 mm focal on a 3:2 frame is its width.
  EXPECT_NEAR(FocalPxFrom35mm(36, 3000, 2000), 3000, 1e-9);
}

TEST(MetadataOptions, Check) {
  EXPECT_EQ(MetadataOptions().Check(), "");
  MetadataOptions bad;
  bad.min_fov_deg = 130;
  EXPECT_NE(bad.Check(), "");
  bad = MetadataOptions();
  bad.max_fov_deg = 180;
  EXPECT_NE(bad.Check(), "");
  ImageMetadata m;
  EXPECT_FALSE(ReadImageMetadata(kSamples / "gpano_xmp/exifr_issue-4_gpano_thumb.jpg", bad, &m).ok);
}

TEST(MetadataSamples, DjiGimbalXmp) {
  const char* files[] = {"100_0005_0018.tif",
                         "100_0005_0136.tif",
                         "100_0005_0140.tif",
                         "100_0005_0142.tif",
                         "exifr_001_DJI_XT_thermal.tif",
                         "exifr_002_DJI_XT2_thermal.tiff",
                         "exifr_issue-13_Mavic2Pro_thumb.jpg",
                         "exifr_issue-3_DJI_FLIR.jpg"};
  for (const char* file : files) {
    SCOPED_TRACE(file);
    const fs::path path = kSamples / "dji_gimbal_xmp" / file;
    const double roll = DumpValue(path, "XMP-drone-dji", "GimbalRollDegree");
    const double pitch = DumpValue(path, "XMP-drone-dji", "GimbalPitchDegree");
    ASSERT_TRUE(std::isfinite(roll) && std::isfinite(pitch));
    const ImageMetadata m = Read(path);
    ASSERT_TRUE(m.gravity_in_stored_camera);
    EXPECT_EQ(m.gravity_source, "xmp:drone-dji");
    EXPECT_EQ(m.sensor_orientation, 1);
    ExpectNear(*m.gravity_in_stored_camera, ConventionGravity(roll, pitch), 1e-6);
  }
  // The README's example: gimbal pitch -60, roll 0.
  const ImageMetadata m = Read(kSamples / "dji_gimbal_xmp/100_0005_0018.tif");
  ExpectNear(*m.gravity_in_stored_camera, Vec3(0, 0.5, std::sqrt(3.0) / 2), 1e-6);
}

TEST(MetadataSamples, Pix4dCameraXmp) {
  for (const char* file : {"tiny_drone_image.jpg", "tiny_drone_image_2.jpg"}) {
    SCOPED_TRACE(file);
    const fs::path path = kSamples / "pix4d_camera_xmp" / file;
    const double roll = DumpValue(path, "XMP-Camera", "Roll");
    const double pitch = DumpValue(path, "XMP-Camera", "Pitch");
    ASSERT_TRUE(std::isfinite(roll) && std::isfinite(pitch));
    const ImageMetadata m = Read(path);
    ASSERT_TRUE(m.gravity_in_stored_camera);
    EXPECT_EQ(m.gravity_source, "xmp:pix4d");
    ExpectNear(*m.gravity_in_stored_camera, Pix4dGravity(roll, pitch), 1e-6);
    // A mapping camera: gravity within 10 degrees of the viewing direction.
    EXPECT_GT(m.gravity_in_stored_camera->z(), std::cos(10 * kDeg));
    // 5.2 mm at 13652 px/inch is a 2795 px focal: meant for the 4000 px capture, not 48 px.
    EXPECT_FALSE(m.focal_px);
    EXPECT_FALSE(m.notes.empty());
  }
  // The multispectral sample has only the sun sensor's IrradiancePitch/Roll: not the camera's.
  const ImageMetadata m = Read(kSamples / "pix4d_camera_xmp/tiny_drone_image_multispec.tif");
  EXPECT_FALSE(m.gravity_in_stored_camera);
  EXPECT_EQ(m.gravity_source, "");
}

TEST(MetadataSamples, GpanoXmpSelfClosingDescription) {
  // OIIO skips this packet's self-closing rdf:Description: read from the APP1 segment here.
  const fs::path path = kSamples / "gpano_xmp/exifr_issue-4_gpano_thumb.jpg";
  const double roll = DumpValue(path, "XMP-GPano", "PoseRollDegrees");
  const double pitch = DumpValue(path, "XMP-GPano", "PosePitchDegrees");
  const ImageMetadata m = Read(path);
  ASSERT_TRUE(m.gravity_in_stored_camera);
  EXPECT_EQ(m.gravity_source, "xmp:gpano");
  ExpectNear(*m.gravity_in_stored_camera, ConventionGravity(roll, pitch), 1e-9);
}

TEST(MetadataSamples, RicohThetaMakerNote) {
  const fs::path path = kSamples / "ricoh_theta_accelerometer/Ver1.10.JPG";
  const std::vector<double> roll_pitch = DumpValues(path, "Ricoh", "Accelerometer");
  ASSERT_EQ(roll_pitch.size(), 2u);
  const ImageMetadata m = Read(path);
  ASSERT_TRUE(m.gravity_in_stored_camera);
  EXPECT_EQ(m.gravity_source, "makernote:ricoh-theta");
  ExpectNear(*m.gravity_in_stored_camera, ConventionGravity(roll_pitch[0], roll_pitch[1]), 1e-9);
  ExpectNear(*m.gravity_in_stored_camera,
             Vec3(std::sin(47 * kDeg) * std::cos(35 * kDeg),
                  std::cos(47 * kDeg) * std::cos(35 * kDeg), std::sin(35 * kDeg)),
             1e-9);
  // 6 mm equivalent: a 146 degree fisheye (a 360 camera), not a pinhole focal.
  EXPECT_EQ(m.focal_35mm.value_or(0), 6);
  EXPECT_FALSE(m.focal_px);
}

// The accelerometer reads up; gravity in the stored frame is -(a_y, a_x, a_z).
void ExpectAppleSample(const fs::path& path) {
  const std::vector<double> a = DumpValues(path, "Apple", "AccelerationVector");
  ASSERT_EQ(a.size(), 3u);
  const ImageMetadata m = Read(path);
  ASSERT_TRUE(m.gravity_in_stored_camera);
  EXPECT_EQ(m.gravity_source, "makernote:apple");
  ExpectNear(*m.gravity_in_stored_camera, -Vec3(a[1], a[0], a[2]).normalized(), 1e-9);
  const double focal_35mm = DumpValue(path, "ExifIFD", "FocalLengthIn35mmFormat");
  ASSERT_TRUE(m.focal_px);
  EXPECT_EQ(m.focal_source, "exif:35mm");
  EXPECT_EQ(m.focal_35mm.value_or(0), focal_35mm);
}

TEST(MetadataSamples, AppleMakerNoteJpeg) {
  const fs::path path = kSamples / "apple_AccelerationVector/exiftool_Apple.jpg";
  ExpectAppleSample(path);
  const ImageMetadata m = Read(path);
  // Camera looking down about 49 degrees (z = 0.75 of a 0.99 g reading), level roll.
  EXPECT_NEAR(std::asin(m.gravity_in_stored_camera->z()) / kDeg, 49.16, 0.01);
  EXPECT_NEAR(m.gravity_in_stored_camera->x(), 0.0, 0.01);
  EXPECT_NEAR(*m.focal_px, 28 / std::hypot(36.0, 24.0) * std::hypot(8.0, 8.0), 1e-9);
}

TEST(MetadataSamples, AppleMakerNoteHeif) {
  ImageMetadata probe;
  const fs::path first = kSamples / "apple_AccelerationVector/heic-iphone.heic";
  if (!ReadImageMetadata(first, MetadataOptions(), &probe).ok) {
    GTEST_SKIP() << "this OpenImageIO build reads no HEIF";
  }
  EXPECT_EQ(probe.sensor_orientation, 1);  // From the Exif item (OIIO drops the tag for HEIF).
  for (const char* file : {"heic-iphone.heic", "heic-iphone7.heic", "heic-maybebroken.HEIC"}) {
    SCOPED_TRACE(file);
    ExpectAppleSample(kSamples / "apple_AccelerationVector" / file);
  }
  // The office photo looks down about 20 degrees (its floor fills the lower half).
  const ImageMetadata m = Read(kSamples / "apple_AccelerationVector/heic-maybebroken.HEIC");
  EXPECT_NEAR(std::asin(m.gravity_in_stored_camera->z()) / kDeg, 20.5, 0.2);
  EXPECT_NEAR(*m.focal_px, 28 / std::hypot(36.0, 24.0) * std::hypot(4032.0, 3024.0), 1e-6);
}

// ParseImageMetadata on a file's bytes alone (a header without attributes) finds what the bytes
// hold, maker notes and the XMP packet OIIO skips; with OIIO's header of the file it gives what
// ReadImageMetadata gives.
TEST(MetadataSamples, ParsedFromBytes) {
  for (const char* file :
       {"apple_AccelerationVector/exiftool_Apple.jpg", "gpano_xmp/exifr_issue-4_gpano_thumb.jpg",
        "ricoh_theta_accelerometer/Ver1.10.JPG"}) {
    SCOPED_TRACE(file);
    const fs::path path = kSamples / file;
    const ImageMetadata from_file = Read(path);
    ASSERT_TRUE(from_file.gravity_in_stored_camera);
    const std::string bytes = testing::ReadTextFile(path);
    ImageMetadata from_bytes;
    ASSERT_TRUE(
        ParseImageMetadata(bytes, "jpeg", OIIO::ImageSpec(), MetadataOptions(), &from_bytes).ok);
    ASSERT_TRUE(from_bytes.gravity_in_stored_camera);
    EXPECT_EQ(from_bytes.gravity_source, from_file.gravity_source);
    ExpectNear(*from_bytes.gravity_in_stored_camera, *from_file.gravity_in_stored_camera, 1e-12);
    EXPECT_FALSE(from_bytes.focal_px);  // The EXIF focal comes from OIIO's attributes.

    OpenedImage opened;
    ASSERT_TRUE(OpenImage(path, &opened).ok);
    ImageMetadata with_header;
    ASSERT_TRUE(ParseImageMetadata(bytes, opened.input->format_name(), opened.input->spec(),
                                   MetadataOptions(), &with_header)
                    .ok);
    EXPECT_EQ(with_header.gravity_source, from_file.gravity_source);
    EXPECT_EQ(with_header.focal_px, from_file.focal_px);
    EXPECT_EQ(with_header.sensor_orientation, from_file.sensor_orientation);
    EXPECT_EQ(with_header.notes, from_file.notes);

    // Another format's bytes are not searched: nothing without attributes.
    ImageMetadata as_png;
    ASSERT_TRUE(ParseImageMetadata(bytes, "png", OIIO::ImageSpec(), MetadataOptions(), &as_png).ok);
    EXPECT_FALSE(as_png.gravity_in_stored_camera);
  }
  MetadataOptions bad;
  bad.min_fov_deg = 0;
  ImageMetadata m;
  EXPECT_FALSE(ParseImageMetadata("", "jpeg", OIIO::ImageSpec(), bad, &m).ok);
}

class MetadataFileTest : public testing::TempDirTest {};

// A small grey JPEG with the given attributes, written by OIIO.
fs::path WriteJpeg(const fs::path& path, int width, int height,
                   const std::function<void(OIIO::ImageSpec*)>& attributes) {
  OIIO::ImageSpec spec(width, height, 1, OIIO::TypeDesc::UINT8);
  attributes(&spec);
  std::vector<unsigned char> pixels(width * height, 128);
  auto out = OIIO::ImageOutput::create(path.string());
  EXPECT_TRUE(out && out->open(path.string(), spec));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, pixels.data()));
  out->close();
  return path;
}

TEST_F(MetadataFileTest, FocalFromFocalPlaneResolution) {
  const fs::path plain = WriteJpeg(dir_ / "plane.jpg", 200, 150, [](OIIO::ImageSpec* spec) {
    spec->attribute("Exif:FocalLength", 4.0f);
    spec->attribute("Exif:FocalPlaneXResolution", 1000.0f);  // Per inch (the EXIF default unit).
    spec->attribute("Exif:FocalPlaneResolutionUnit", 2);
  });
  ImageMetadata m = Read(plain);
  ASSERT_TRUE(m.focal_px);
  EXPECT_EQ(m.focal_source, "exif:focal-plane");
  EXPECT_NEAR(*m.focal_px, 4.0 * 1000.0 / 25.4, 1e-3);
  EXPECT_FALSE(m.gravity_in_stored_camera);

  // Resized to half of the 400 px capture: half the pixels per mm.
  const fs::path resized = WriteJpeg(dir_ / "resized.jpg", 200, 150, [](OIIO::ImageSpec* spec) {
    spec->attribute("Exif:FocalLength", 4.0f);
    spec->attribute("Exif:FocalPlaneXResolution", 1000.0f);
    spec->attribute("Exif:FocalPlaneResolutionUnit", 3);  // Per cm.
    spec->attribute("Exif:PixelXDimension", 400);
  });
  m = Read(resized);
  ASSERT_TRUE(m.focal_px);
  EXPECT_NEAR(*m.focal_px, 4.0 * 100.0 * 0.5, 1e-3);

  // The 35 mm equivalent wins over the focal plane.
  const fs::path both = WriteJpeg(dir_ / "both.jpg", 300, 200, [](OIIO::ImageSpec* spec) {
    spec->attribute("Exif:FocalLength", 4.0f);
    spec->attribute("Exif:FocalPlaneXResolution", 1000.0f);
    spec->attribute("Exif:FocalLengthIn35mmFilm", 36);
  });
  m = Read(both);
  EXPECT_EQ(m.focal_source, "exif:35mm");
  EXPECT_NEAR(*m.focal_px, 300, 1e-6);
}

TEST_F(MetadataFileTest, OrientationReported) {
  for (int orientation = 1; orientation <= 8; ++orientation) {
    const fs::path path =
        WriteJpeg(dir_ / (std::to_string(orientation) + "_o.jpg"), 16, 8,
                  [&](OIIO::ImageSpec* spec) { spec->attribute("Orientation", orientation); });
    EXPECT_EQ(Read(path).sensor_orientation, orientation);
  }
}

TEST_F(MetadataFileTest, NoMetadataNoGravity) {
  const fs::path path = WriteJpeg(dir_ / "bare.jpg", 16, 8, [](OIIO::ImageSpec*) {});
  const ImageMetadata m = Read(path);
  EXPECT_FALSE(m.gravity_in_stored_camera);
  EXPECT_FALSE(m.focal_px);
  EXPECT_EQ(m.sensor_orientation, 1);
}

TEST_F(MetadataFileTest, MissingFileIsAnError) {
  ImageMetadata m;
  const IoStatus s = ReadImageMetadata(dir_ / "nope.jpg", MetadataOptions(), &m);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.error.find("nope.jpg"), std::string::npos);
}

// Random bytes over the maker note, and the file cut short inside it: no crash, no invented
// gravity beyond a unit vector, the read itself still succeeds when OIIO can open the file.
TEST_F(MetadataFileTest, CorruptMakerNotesAreSkipped) {
  for (const fs::path& sample : {kSamples / "apple_AccelerationVector/exiftool_Apple.jpg",
                                 kSamples / "ricoh_theta_accelerometer/Ver1.10.JPG"}) {
    SCOPED_TRACE(sample.string());
    const std::string original = testing::ReadTextFile(sample);
    size_t note = original.find("Apple iOS");
    if (note == std::string::npos) note = original.find(std::string("Ricoh\0\0\0", 8));
    ASSERT_NE(note, std::string::npos);
    std::mt19937 rng(7);
    for (int trial = 0; trial < 60; ++trial) {
      std::string bytes = original;
      if (trial % 3 == 2) {
        bytes.resize(note + 10 + trial * 7);  // Cut inside the note.
      } else {
        std::uniform_int_distribution<size_t> at(note, note + 400);
        for (int k = 0; k < 8; ++k) bytes[at(rng)] = static_cast<char>(rng());
      }
      const fs::path path = dir_ / "corrupt.jpg";
      std::ofstream(path, std::ios::binary) << bytes;
      ImageMetadata m;
      if (!ReadImageMetadata(path, MetadataOptions(), &m).ok) continue;
      if (m.gravity_in_stored_camera) {
        EXPECT_NEAR(m.gravity_in_stored_camera->norm(), 1.0, 1e-9);
      }
    }
  }
}

}  // namespace
}  // namespace plumb::io
