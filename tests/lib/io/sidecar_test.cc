#include "lib/io/sidecar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/temp_dir.h"

namespace plumb::io {
namespace {

namespace fs = std::filesystem;

class SidecarTest : public testing::TempDirTest {
 protected:
  fs::path Write(const std::string& name, const std::string& contents) {
    const fs::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << contents;
    return path;
  }
};

// (Rx(pitch) Rz(roll))^T e_y written out independently of solvers/gravity.h.
Vec3 GravityOfRollPitch(double roll_deg, double pitch_deg) {
  const double r = roll_deg * M_PI / 180.0, p = pitch_deg * M_PI / 180.0;
  Mat3 Rx, Rz;
  Rx << 1, 0, 0, 0, std::cos(p), -std::sin(p), 0, std::sin(p), std::cos(p);
  Rz << std::cos(r), -std::sin(r), 0, std::sin(r), std::cos(r), 0, 0, 0, 1;
  return (Rx * Rz).transpose() * Vec3(0, 1, 0);
}

TEST_F(SidecarTest, SidecarPathReplacesAnyExtension) {
  EXPECT_EQ(SidecarPathFor("a/IMG_1.jpg"), fs::path("a/IMG_1.json"));
  EXPECT_EQ(SidecarPathFor("a/b.c.TIFF"), fs::path("a/b.c.json"));
}

TEST_F(SidecarTest, ReadsGravityVectorNormalisedWithDefaults) {
  Write("img.jpg", "");
  Write("img.json", R"({"gravity": [0, 2, 0]})");
  std::optional<GravityReading> reading;
  const IoStatus status = ReadGravitySidecar(dir_ / "img.jpg", &reading);
  ASSERT_TRUE(status.ok) << status.error;
  ASSERT_TRUE(reading.has_value());
  EXPECT_NEAR((reading->gravity_in_camera - Vec3(0, 1, 0)).norm(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(reading->sigma_deg, 0.1);
  EXPECT_FALSE(reading->focal_px.has_value());
  EXPECT_FALSE(reading->focal_35mm.has_value());
  EXPECT_EQ(reading->source, (dir_ / "img.json").string());
}

TEST_F(SidecarTest, ReadsOptionalKeys) {
  GravityReading reading;
  const IoStatus status = ParseGravitySidecar(
      R"({"gravity": [0.1, 0.9, -0.2], "sigma_deg": 0.5, "focal_px": 3100.5, "focal_35mm": 26,
          "comment": "ignored"})",
      "x.json", &reading);
  ASSERT_TRUE(status.ok) << status.error;
  EXPECT_NEAR((reading.gravity_in_camera - Vec3(0.1, 0.9, -0.2).normalized()).norm(), 0, 1e-15);
  EXPECT_DOUBLE_EQ(reading.sigma_deg, 0.5);
  EXPECT_DOUBLE_EQ(*reading.focal_px, 3100.5);
  EXPECT_DOUBLE_EQ(*reading.focal_35mm, 26.0);
}

TEST_F(SidecarTest, RollPitchFormMatchesRotationConvention) {
  for (const auto& [roll, pitch] :
       {std::pair{0.0, 0.0}, {5.0, -7.0}, {-30.0, 20.0}, {90.0, 45.0}}) {
    GravityReading reading;
    const std::string text = "{\"roll_deg\": " + std::to_string(roll) +
                             ", \"pitch_deg\": " + std::to_string(pitch) + "}";
    const IoStatus status = ParseGravitySidecar(text, "rp.json", &reading);
    ASSERT_TRUE(status.ok) << status.error;
    EXPECT_NEAR((reading.gravity_in_camera - GravityOfRollPitch(roll, pitch)).norm(), 0.0, 1e-12)
        << "roll " << roll << " pitch " << pitch;
  }
  // Positive pitch looks up: gravity gains a backward (-z) component.
  GravityReading up;
  ASSERT_TRUE(ParseGravitySidecar(R"({"roll_deg": 0, "pitch_deg": 10})", "up.json", &up).ok);
  EXPECT_LT(up.gravity_in_camera.z(), 0.0);
}

TEST_F(SidecarTest, MissingSidecarIsNoGravityNotAnError) {
  std::optional<GravityReading> reading = GravityReading();
  const IoStatus status = ReadGravitySidecar(dir_ / "none.jpg", &reading);
  EXPECT_TRUE(status.ok) << status.error;
  EXPECT_FALSE(reading.has_value());
  const IoStatus found = FindGravity(dir_ / "none.jpg", &reading);
  EXPECT_TRUE(found.ok) << found.error;
  EXPECT_FALSE(reading.has_value());
}

// A syntax error says where (file:line:column) and what the parser expected, without the JSON
// library's exception prefix; NaN gets a hint.
TEST_F(SidecarTest, SyntaxErrorsGiveLineColumnAndExpectation) {
  GravityReading reading;
  IoStatus s = ParseGravitySidecar("{\n  \"gravity\": [0, 1, 0],\n}\n", "a/b.json", &reading);
  ASSERT_FALSE(s.ok);
  EXPECT_EQ(s.error.rfind("a/b.json:3:1: not valid JSON: ", 0), 0u) << s.error;
  EXPECT_NE(s.error.find("expected"), std::string::npos) << s.error;
  EXPECT_EQ(s.error.find("json.exception"), std::string::npos) << s.error;
  s = ParseGravitySidecar("{\"gravity\": [NaN, 1, 0]}", "c.json", &reading);
  ASSERT_FALSE(s.ok);
  EXPECT_EQ(s.error.rfind("c.json:1:14: not valid JSON: ", 0), 0u) << s.error;
  EXPECT_NE(s.error.find("JSON has no NaN"), std::string::npos) << s.error;
}

TEST_F(SidecarTest, MalformedSidecarsNameTheFileAndTheProblem) {
  const std::pair<const char*, const char*> cases[] = {
      {"{\"gravity\": [0, 1, 0]", "not valid JSON"},
      {"NaN", "not valid JSON"},
      {"{\"gravity\": [NaN, 1, 0]}", "not valid JSON"},
      {"[0, 1, 0]", "expected a JSON object"},
      {"{}", "missing \"gravity\""},
      {"{\"gravity\": [0, 1]}", "array of 3 numbers"},
      {"{\"gravity\": \"down\"}", "array of 3 numbers"},
      {"{\"gravity\": [0, \"1\", 0]}", "array of 3 numbers"},
      {"{\"gravity\": [0, 0, 0]}", "zero length"},
      {"{\"gravity\": [1e-300, 0, 0]}", "zero length"},
      {"{\"gravity\": [1e400, 1, 0]}", "overflow"},
      {"{\"roll_deg\": 3}", "missing \"pitch_deg\""},
      {"{\"roll_deg\": \"3\", \"pitch_deg\": 0}", "\"roll_deg\" must be a finite number"},
      {"{\"gravity\": [0, 1, 0], \"pitch_deg\": 2}", "both"},
      {"{\"gravity\": [0, 1, 0], \"sigma_deg\": -1}", "\"sigma_deg\" must be a positive number"},
      {"{\"gravity\": [0, 1, 0], \"sigma_deg\": 0}", "\"sigma_deg\" must be a positive number"},
      {"{\"gravity\": [0, 1, 0], \"focal_px\": \"big\"}", "\"focal_px\" must be a positive"},
      {"{\"gravity\": [0, 1, 0], \"focal_35mm\": -26}", "\"focal_35mm\" must be a positive"},
  };
  for (const auto& [text, expected] : cases) {
    Write("bad.json", text);
    std::optional<GravityReading> reading;
    const IoStatus status = ReadGravitySidecar(dir_ / "bad.jpg", &reading);
    EXPECT_FALSE(status.ok) << text;
    EXPECT_NE(status.error.find((dir_ / "bad.json").string()), std::string::npos) << status.error;
    EXPECT_NE(status.error.find(expected), std::string::npos)
        << "input " << text << " gave: " << status.error;
    EXPECT_FALSE(reading.has_value());
  }
}

TEST_F(SidecarTest, ReadsCsvWithOptionalColumnsQuotesAndComments) {
  Write("gravity.csv",
        "\xEF\xBB\xBF# exported by hand\r\n"
        "file, gx, gy, gz, sigma_deg, note\r\n"
        "\r\n"
        "IMG_1.jpg, 0, 1, 0, 0.05, a\r\n"
        "\"odd, name.jpg\",0.1,0.9,0.1,,b\r\n"
        "IMG_3.jpg,+1e-1,-2,3.5e0,2,c\r\n");
  GravityTable table;
  const IoStatus status = ReadGravityCsv(dir_ / "gravity.csv", &table);
  ASSERT_TRUE(status.ok) << status.error;
  ASSERT_EQ(table.by_file.size(), 3u);
  const GravityReading& first = table.by_file.at("IMG_1.jpg");
  EXPECT_NEAR((first.gravity_in_camera - Vec3(0, 1, 0)).norm(), 0, 1e-15);
  EXPECT_DOUBLE_EQ(first.sigma_deg, 0.05);
  EXPECT_EQ(first.source, (dir_ / "gravity.csv").string() + ":4");
  const GravityReading& odd = table.by_file.at("odd, name.jpg");
  EXPECT_NEAR((odd.gravity_in_camera - Vec3(0.1, 0.9, 0.1).normalized()).norm(), 0, 1e-15);
  EXPECT_DOUBLE_EQ(odd.sigma_deg, kDefaultGravitySigmaDeg);
  EXPECT_NEAR(
      (table.by_file.at("IMG_3.jpg").gravity_in_camera - Vec3(0.1, -2, 3.5).normalized()).norm(), 0,
      1e-15);
}

TEST_F(SidecarTest, MissingCsvIsAnEmptyTable) {
  GravityTable table;
  table.by_file["stale"] = GravityReading();
  const IoStatus status = ReadGravityCsv(dir_ / "gravity.csv", &table);
  EXPECT_TRUE(status.ok);
  EXPECT_TRUE(table.by_file.empty());
}

TEST_F(SidecarTest, MalformedCsvNamesFileLineAndProblem) {
  const std::string name = (dir_ / "gravity.csv").string();
  const std::pair<const char*, std::string> cases[] = {
      {"", name + ": empty"},
      {"# only a comment\n", name + ": empty"},
      {"file,gx,gy\na.jpg,0,1\n", name + ":1: expected the header file,gx,gy,gz"},
      {"file,gx,gy,gz,gx\n", name + ":1: column \"gx\" appears twice"},
      {"file,gx,gy,gz\na.jpg,0,1\n", name + ":2: expected 4 comma-separated fields"},
      {"file,gx,gy,gz\n\na.jpg,0,1,0,9\n", name + ":3: expected 4"},
      {"file,gx,gy,gz\na.jpg,0,one,0\n", name + ":2: gy must be a number, got \"one\""},
      {"file,gx,gy,gz\na.jpg,0,1,0x\n", name + ":2: gz must be a number"},
      {"file,gx,gy,gz\na.jpg,0,0,0\n", name + ":2: gravity has zero length"},
      {"file,gx,gy,gz\na.jpg,nan,1,0\n", name + ":2: gravity must be three finite numbers"},
      {"file,gx,gy,gz\na.jpg,inf,1,0\n", name + ":2: gravity must be three finite numbers"},
      {"file,gx,gy,gz\n,0,1,0\n", name + ":2: empty file name"},
      {"file,gx,gy,gz\na.jpg,0,1,0\na.jpg,0,1,0\n", name + ":3: \"a.jpg\" is listed twice"},
      {"file,gx,gy,gz,sigma_deg\na.jpg,0,1,0,-0.1\n", name + ":2: sigma_deg must be a positive"},
      {"file,gx,gy,gz\n\"a.jpg,0,1,0\n", name + ":2: unterminated double quote"},
  };
  for (const auto& [text, expected] : cases) {
    Write("gravity.csv", text);
    GravityTable table;
    const IoStatus status = ReadGravityCsv(dir_ / "gravity.csv", &table);
    EXPECT_FALSE(status.ok) << text;
    EXPECT_NE(status.error.find(expected), std::string::npos)
        << "input:\n"
        << text << "\ngave: " << status.error << "\nexpected: " << expected;
  }
}

TEST_F(SidecarTest, FindGravityPrefersTheImageSidecarOverTheFolderCsv) {
  Write("gravity.csv", "file,gx,gy,gz\na.jpg,0,1,0\nb.jpg,1,1,0\n");
  Write("b.json", R"({"gravity": [0, 1, 1]})");
  std::optional<GravityReading> a, b, c;
  ASSERT_TRUE(FindGravity(dir_ / "a.jpg", &a).ok);
  ASSERT_TRUE(FindGravity(dir_ / "b.jpg", &b).ok);
  ASSERT_TRUE(FindGravity(dir_ / "c.jpg", &c).ok);
  ASSERT_TRUE(a && b);
  EXPECT_NEAR((a->gravity_in_camera - Vec3(0, 1, 0)).norm(), 0, 1e-15);
  EXPECT_NEAR((b->gravity_in_camera - Vec3(0, 1, 1).normalized()).norm(), 0, 1e-15);
  EXPECT_FALSE(c.has_value());
  // A broken CSV is reported for an image without its own sidecar.
  Write("gravity.csv", "file,gx\n");
  const IoStatus status = FindGravity(dir_ / "a.jpg", &a);
  EXPECT_FALSE(status.ok);
  EXPECT_NE(status.error.find("gravity.csv:1"), std::string::npos) << status.error;
}

TEST_F(SidecarTest, WriteThenReadRoundTrip) {
  GravityReading reading;
  reading.gravity_in_camera = Vec3(0.01, 0.99, -0.12).normalized();
  reading.sigma_deg = 0.06;
  reading.focal_px = 610.25;
  ASSERT_TRUE(WriteGravitySidecar(dir_ / "v.json", reading, false).ok);
  EXPECT_FALSE(WriteGravitySidecar(dir_ / "v.json", reading, false).ok);  // Exists.
  std::optional<GravityReading> back;
  ASSERT_TRUE(ReadGravitySidecar(dir_ / "v.jpg", &back).ok);
  ASSERT_TRUE(back.has_value());
  EXPECT_NEAR((back->gravity_in_camera - reading.gravity_in_camera).norm(), 0, 1e-15);
  EXPECT_DOUBLE_EQ(back->sigma_deg, 0.06);
  EXPECT_DOUBLE_EQ(*back->focal_px, 610.25);
  EXPECT_FALSE(back->focal_35mm.has_value());
}

}  // namespace
}  // namespace plumb::io
