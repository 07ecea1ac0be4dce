#include "lib/report/report.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <set>

#include "tests/support/temp_dir.h"

namespace plumb::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class ReportTest : public testing::TempDirTest {};

// Values with full 17-digit mantissas, so that any rounding on the way shows.
ReportImage Image(const std::string& file, double yaw, double lambda, const std::string& gravity) {
  ReportImage image;
  image.file = file;
  image.camera.width = 4032;
  image.camera.height = 3024;
  image.camera.focal_px = 3100.0 / 3.0;
  image.camera.principal_point = Vec2(2015.5 + 1.0 / 7.0, 1511.5 - 1.0 / 9.0);
  image.camera.lambda = lambda;
  image.camera.distortion_scale_px = 2016;
  image.camera.R_world_from_camera =
      (Eigen::AngleAxisd(yaw, Vec3::UnitY()) * Eigen::AngleAxisd(0.1 / 3.0, Vec3::UnitX()) *
       Eigen::AngleAxisd(-0.05 / 7.0, Vec3::UnitZ()))
          .toRotationMatrix();
  image.gravity = gravity;
  return image;
}

Report MakeTestReport() {
  Report report;
  ReportPanorama first;
  first.images = {Image("IMG_0001.jpg", 0.0, -0.05 / 3.0, "sidecar"),
                  Image("sub/IMG_0002.jpg", 0.7, -0.05 / 3.0, "xmp"),
                  Image("IMG_0003.jpg", -2.9, 0.0, "none")};
  first.images[0].gravity_rejected = "sidecar disagrees with 3 of 3 overlapping images by 3.1 deg";
  first.output = "pano.jpg";
  first.projection = "equirectangular";
  first.used_gravity = true;
  first.bundle = {true,       1.0 / 3.0, 0.2 / 7.0, 17, 2, 1234, 56, "Function tolerance reached.",
                  0.125 / 3.0};
  ReportPanorama second;
  second.images = {Image("IMG_0007.jpg", 1.0, 0.01, "none"),
                   Image("IMG_0008.jpg", 1.5, 0.01, "none")};
  second.used_gravity = false;  // `plumb align`: no output or projection.
  report.panoramas = {first, second};
  report.unregistered = {{"IMG_0009.jpg", "no verified pair: best had 6 inliers of 40 matches"},
                         {"IMG_0010.jpg", "unreadable"}};
  report.timings_s = {0.1 / 3.0, 1.25,      0.5 / 7.0, 2.0 / 3.0, 0.3, 4.0 / 3.0, 6.0 + 1.0 / 7.0,
                      0.01,      0.2 / 3.0, 0.4,       0.5,       0.6, 0.7};
  return report;
}

void ExpectSame(const Report& a, const Report& b) {
  ASSERT_EQ(a.panoramas.size(), b.panoramas.size());
  for (size_t p = 0; p < a.panoramas.size(); ++p) {
    const ReportPanorama& x = a.panoramas[p];
    const ReportPanorama& y = b.panoramas[p];
    ASSERT_EQ(x.images.size(), y.images.size());
    for (size_t i = 0; i < x.images.size(); ++i) {
      const camera::Camera& c = x.images[i].camera;
      const camera::Camera& d = y.images[i].camera;
      EXPECT_EQ(x.images[i].file, y.images[i].file);
      EXPECT_EQ(x.images[i].gravity, y.images[i].gravity);
      EXPECT_EQ(x.images[i].gravity_rejected, y.images[i].gravity_rejected);
      EXPECT_EQ(c.width, d.width);
      EXPECT_EQ(c.height, d.height);
      EXPECT_EQ(c.focal_px, d.focal_px);  // Exact: doubles round-trip.
      EXPECT_EQ(c.principal_point, d.principal_point);
      EXPECT_EQ(c.lambda, d.lambda);
      EXPECT_EQ(c.distortion_scale_px, d.distortion_scale_px);
      EXPECT_EQ(c.R_world_from_camera, d.R_world_from_camera);
    }
    EXPECT_EQ(x.output, y.output);
    EXPECT_EQ(x.projection, y.projection);
    EXPECT_EQ(x.used_gravity, y.used_gravity);
    EXPECT_EQ(x.bundle.success, y.bundle.success);
    EXPECT_EQ(x.bundle.initial_rms_px, y.bundle.initial_rms_px);
    EXPECT_EQ(x.bundle.final_rms_px, y.bundle.final_rms_px);
    EXPECT_EQ(x.bundle.iterations, y.bundle.iterations);
    EXPECT_EQ(x.bundle.solves, y.bundle.solves);
    EXPECT_EQ(x.bundle.observations, y.bundle.observations);
    EXPECT_EQ(x.bundle.outliers_removed, y.bundle.outliers_removed);
    EXPECT_EQ(x.bundle.termination, y.bundle.termination);
    EXPECT_EQ(x.bundle.time_s, y.bundle.time_s);
  }
  ASSERT_EQ(a.unregistered.size(), b.unregistered.size());
  for (size_t i = 0; i < a.unregistered.size(); ++i) {
    EXPECT_EQ(a.unregistered[i].file, b.unregistered[i].file);
    EXPECT_EQ(a.unregistered[i].reason, b.unregistered[i].reason);
  }
  const Timings& s = a.timings_s;
  const Timings& t = b.timings_s;
  EXPECT_EQ(s.load, t.load);
  EXPECT_EQ(s.features, t.features);
  EXPECT_EQ(s.match, t.match);
  EXPECT_EQ(s.pairwise, t.pairwise);
  EXPECT_EQ(s.bundle, t.bundle);
  EXPECT_EQ(s.compose, t.compose);
  EXPECT_EQ(s.total, t.total);
  EXPECT_EQ(s.compose_low_resolution, t.compose_low_resolution);
  EXPECT_EQ(s.compose_exposure, t.compose_exposure);
  EXPECT_EQ(s.compose_seams, t.compose_seams);
  EXPECT_EQ(s.compose_warp, t.compose_warp);
  EXPECT_EQ(s.compose_blend, t.compose_blend);
  EXPECT_EQ(s.compose_output, t.compose_output);
}

std::set<std::string> Keys(const json& object) {
  std::set<std::string> keys;
  for (const auto& item : object.items()) keys.insert(item.key());
  return keys;
}

TEST_F(ReportTest, RoundTripIsExact) {
  const Report report = MakeTestReport();
  const fs::path path = dir_ / "report.json";
  const io::IoStatus written = WriteReport(path, report, false);
  ASSERT_TRUE(written.ok) << written.error;
  Report back;
  const io::IoStatus read = ReadReport(path, &back);
  ASSERT_TRUE(read.ok) << read.error;
  ExpectSame(report, back);

  // An empty run too.
  ASSERT_TRUE(WriteReport(dir_ / "empty.json", Report(), false).ok);
  Report empty = report;
  ASSERT_TRUE(ReadReport(dir_ / "empty.json", &empty).ok);
  ExpectSame(Report(), empty);
}

// The layout external scripts parse (../shared/CONVENTIONS.md, "Report"), read here with plain
// nlohmann rather than ReadReport.
TEST_F(ReportTest, WrittenJsonHasTheConventionsLayout) {
  const Report report = MakeTestReport();
  const fs::path path = dir_ / "report.json";
  ASSERT_TRUE(WriteReport(path, report, false).ok);
  const json root = json::parse(testing::ReadTextFile(path));

  ASSERT_TRUE(root.is_object());
  EXPECT_EQ(Keys(root), (std::set<std::string>{"version", "panoramas", "unregistered",
                                               "unregistered_reasons", "timings_s"}));
  ASSERT_TRUE(root["version"].is_number_integer());
  EXPECT_EQ(root["version"], 1);

  ASSERT_TRUE(root["panoramas"].is_array());
  ASSERT_EQ(root["panoramas"].size(), 2u);
  for (size_t p = 0; p < 2; ++p) {
    const json& panorama = root["panoramas"][p];
    const ReportPanorama& truth = report.panoramas[p];
    ASSERT_TRUE(panorama.is_object());
    EXPECT_EQ(Keys(panorama),
              (std::set<std::string>{"images", "output", "projection", "used_gravity", "bundle"}));
    ASSERT_TRUE(panorama["output"].is_string());
    ASSERT_TRUE(panorama["projection"].is_string());
    EXPECT_EQ(panorama["output"], truth.output);
    EXPECT_EQ(panorama["projection"], truth.projection);
    EXPECT_EQ(panorama["used_gravity"], truth.used_gravity);
    const json& bundle = panorama["bundle"];
    EXPECT_EQ(Keys(bundle), (std::set<std::string>{"success", "initial_rms_px", "final_rms_px",
                                                   "iterations", "solves", "observations",
                                                   "outliers_removed", "termination", "time_s"}));
    EXPECT_EQ(bundle["final_rms_px"], truth.bundle.final_rms_px);
    EXPECT_TRUE(bundle["observations"].is_number_integer());

    ASSERT_TRUE(panorama["images"].is_array());
    ASSERT_EQ(panorama["images"].size(), truth.images.size());
    for (size_t i = 0; i < truth.images.size(); ++i) {
      const json& image = panorama["images"][i];
      const camera::Camera& camera = truth.images[i].camera;
      std::set<std::string> keys = {"file",
                                    "width",
                                    "height",
                                    "focal_px",
                                    "principal_point",
                                    "distortion",
                                    "R_world_from_camera",
                                    "gravity"};
      // Written only when set.
      if (!truth.images[i].gravity_rejected.empty()) {
        keys.insert("gravity_rejected");
        EXPECT_EQ(image["gravity_rejected"], truth.images[i].gravity_rejected);
      }
      EXPECT_EQ(Keys(image), keys);
      ASSERT_TRUE(image["file"].is_string());
      EXPECT_EQ(image["file"], truth.images[i].file);
      ASSERT_TRUE(image["width"].is_number_integer());
      ASSERT_TRUE(image["height"].is_number_integer());
      EXPECT_EQ(image["width"], camera.width);
      EXPECT_EQ(image["height"], camera.height);
      ASSERT_TRUE(image["focal_px"].is_number());
      EXPECT_EQ(image["focal_px"].get<double>(), camera.focal_px);
      ASSERT_TRUE(image["principal_point"].is_array());
      ASSERT_EQ(image["principal_point"].size(), 2u);
      EXPECT_EQ(image["principal_point"][0].get<double>(), camera.principal_point.x());
      EXPECT_EQ(image["principal_point"][1].get<double>(), camera.principal_point.y());
      const json& distortion = image["distortion"];
      EXPECT_EQ(Keys(distortion), (std::set<std::string>{"model", "lambda", "scale_px"}));
      EXPECT_EQ(distortion["model"], "division");
      ASSERT_TRUE(distortion["lambda"].is_number());
      ASSERT_TRUE(distortion["scale_px"].is_number());
      EXPECT_EQ(distortion["lambda"].get<double>(), camera.lambda);
      EXPECT_EQ(distortion["scale_px"].get<double>(), camera.distortion_scale_px);
      const json& R = image["R_world_from_camera"];
      ASSERT_TRUE(R.is_array());
      ASSERT_EQ(R.size(), 3u);
      for (int r = 0; r < 3; ++r) {
        ASSERT_TRUE(R[r].is_array());
        ASSERT_EQ(R[r].size(), 3u);
        for (int c = 0; c < 3; ++c) {
          ASSERT_TRUE(R[r][c].is_number());
          EXPECT_EQ(R[r][c].get<double>(), camera.R_world_from_camera(r, c));  // Row-major.
        }
      }
      ASSERT_TRUE(image["gravity"].is_string());
      EXPECT_EQ(image["gravity"], truth.images[i].gravity);
    }
  }

  ASSERT_TRUE(root["unregistered"].is_array());
  EXPECT_EQ(root["unregistered"], json::array({"IMG_0009.jpg", "IMG_0010.jpg"}));
  ASSERT_TRUE(root["unregistered_reasons"].is_array());
  EXPECT_EQ(root["unregistered_reasons"][1]["file"], "IMG_0010.jpg");
  EXPECT_EQ(root["unregistered_reasons"][1]["reason"], "unreadable");

  const json& timings = root["timings_s"];
  EXPECT_EQ(
      Keys(timings),
      (std::set<std::string>{"load", "features", "match", "pairwise", "bundle", "compose", "total",
                             "compose_low_resolution", "compose_exposure", "compose_seams",
                             "compose_warp", "compose_blend", "compose_output"}));
  for (const auto& item : timings.items()) EXPECT_TRUE(item.value().is_number()) << item.key();
  EXPECT_EQ(timings["total"].get<double>(), report.timings_s.total);
  EXPECT_EQ(timings["features"].get<double>(), report.timings_s.features);
}

TEST_F(ReportTest, RefusesToOverwriteUnlessAsked) {
  const fs::path path = dir_ / "report.json";
  ASSERT_TRUE(WriteReport(path, MakeTestReport(), false).ok);
  const std::string before = testing::ReadTextFile(path);
  const io::IoStatus again = WriteReport(path, Report(), false);
  EXPECT_FALSE(again.ok);
  EXPECT_NE(again.error.find(path.string()), std::string::npos) << again.error;
  EXPECT_EQ(testing::ReadTextFile(path), before);

  ASSERT_TRUE(WriteReport(path, Report(), true).ok);
  Report back = MakeTestReport();
  ASSERT_TRUE(ReadReport(path, &back).ok);
  EXPECT_TRUE(back.panoramas.empty());
  EXPECT_TRUE(back.unregistered.empty());
}

TEST_F(ReportTest, FailedWriteLeavesNoFile) {
  // A folder that does not exist.
  const fs::path missing = dir_ / "no_such_folder" / "report.json";
  EXPECT_FALSE(WriteReport(missing, MakeTestReport(), false).ok);
  EXPECT_FALSE(fs::exists(missing.parent_path()));

  // Numbers JSON cannot hold: refused, naming the key, nothing written (no temporary left).
  const fs::path path = dir_ / "report.json";
  Report report = MakeTestReport();
  report.timings_s.total = NAN;
  io::IoStatus status = WriteReport(path, report, false);
  EXPECT_FALSE(status.ok);
  EXPECT_NE(status.error.find("timings_s.total"), std::string::npos) << status.error;
  report = MakeTestReport();
  report.panoramas[1].images[0].camera.focal_px = INFINITY;
  status = WriteReport(path, report, false);
  EXPECT_FALSE(status.ok);
  EXPECT_NE(status.error.find("panoramas[1].images[0].focal_px"), std::string::npos)
      << status.error;
  report = MakeTestReport();
  report.panoramas[0].images[2].gravity = "imu";
  status = WriteReport(path, report, false);
  EXPECT_FALSE(status.ok);
  EXPECT_NE(status.error.find("panoramas[0].images[2].gravity"), std::string::npos) << status.error;
  EXPECT_TRUE(fs::is_empty(dir_));
}

// File names need not be UTF-8 (Linux allows any bytes); JSON must be: the others become U+FFFD.
TEST_F(ReportTest, NamesThatAreNotUtf8AreWrittenWithReplacementCharacters) {
  Report report = MakeTestReport();
  report.unregistered[0].file = "bad\xff name.jpg";
  ASSERT_TRUE(WriteReport(dir_ / "report.json", report, false).ok);
  Report read;
  ASSERT_TRUE(ReadReport(dir_ / "report.json", &read).ok);
  EXPECT_EQ(read.unregistered[0].file, "bad\xef\xbf\xbd name.jpg");
}

TEST_F(ReportTest, MalformedFilesNameTheFileAndKey) {
  const fs::path good = dir_ / "good.json";
  ASSERT_TRUE(WriteReport(good, MakeTestReport(), false).ok);
  const json valid = json::parse(testing::ReadTextFile(good));
  const std::vector<std::pair<std::function<void(json&)>, std::string>> cases = {
      {[](json& j) { j.erase("timings_s"); }, "missing \"timings_s\""},
      {[](json& j) { j["timings_s"]["total"] = "x"; }, "timings_s.total: expected a finite number"},
      {[](json& j) { j["timings_s"].erase("compose"); }, "timings_s: missing \"compose\""},
      {[](json& j) { j["version"] = 2; }, "version: expected 1"},
      {[](json& j) { j.erase("version"); }, "missing \"version\""},
      {[](json& j) { j["panoramas"] = 3; }, "panoramas: expected an array"},
      {[](json& j) { j["panoramas"][0]["images"][0]["focal_px"] = "x"; },
       "panoramas[0]: images[0].focal_px: expected a finite number"},
      {[](json& j) { j["panoramas"][1]["images"][1].erase("width"); },
       "panoramas[1]: images[1]: missing \"width\""},
      {[](json& j) { j["panoramas"][0]["images"][2]["R_world_from_camera"][0][0] = 2; },
       "panoramas[0]: images[2].R_world_from_camera: is not a rotation matrix"},
      {[](json& j) { j["panoramas"][0]["images"][0]["gravity_rejected"] = 3; },
       "panoramas[0].images[0].gravity_rejected: expected a string"},
      {[](json& j) { j["panoramas"][0]["images"][1].erase("gravity"); },
       "panoramas[0].images[1]: missing \"gravity\""},
      {[](json& j) { j["panoramas"][0]["images"][0]["gravity"] = "imu"; },
       "panoramas[0].images[0].gravity: expected \"sidecar\", \"xmp\" or \"none\""},
      {[](json& j) { j["panoramas"][1].erase("output"); }, "panoramas[1]: missing \"output\""},
      {[](json& j) { j["panoramas"][0]["projection"] = 1; },
       "panoramas[0].projection: expected a string"},
      {[](json& j) { j["panoramas"][0]["bundle"]["iterations"] = -1; },
       "panoramas[0].bundle.iterations: expected a non-negative integer"},
      {[](json& j) { j["panoramas"][0]["used_gravity"] = "yes"; },
       "panoramas[0].used_gravity: expected true or false"},
      {[](json& j) { j["unregistered"][0] = 3; }, "unregistered[0]: expected a string"},
      {[](json& j) { j["unregistered_reasons"][0]["file"] = "other.jpg"; },
       "unregistered_reasons[0].file: is not unregistered[0]"},
      {[](json& j) { j["unregistered_reasons"].erase(1); },
       "unregistered_reasons: expected one entry per unregistered image"},
  };
  const fs::path path = dir_ / "bad.json";
  for (const auto& [mutate, expected] : cases) {
    json bad = valid;
    mutate(bad);
    std::ofstream(path) << bad.dump(2);
    Report report;
    const io::IoStatus status = ReadReport(path, &report);
    EXPECT_FALSE(status.ok) << expected;
    EXPECT_NE(status.error.find(path.string() + ": "), std::string::npos) << status.error;
    EXPECT_NE(status.error.find(expected), std::string::npos)
        << "gave: " << status.error << "\nexpected: " << expected;
  }
  std::ofstream(path) << "{\"version\": 1,";
  Report report;
  io::IoStatus status = ReadReport(path, &report);
  EXPECT_FALSE(status.ok);
  EXPECT_NE(status.error.find(path.string() + ": not valid JSON"), std::string::npos)
      << status.error;
  status = ReadReport(dir_ / "missing.json", &report);
  EXPECT_FALSE(status.ok);
  EXPECT_NE(status.error.find("missing.json"), std::string::npos) << status.error;

  // Extra keys anywhere are ignored.
  json extra = valid;
  extra["comment"] = "by hand";
  extra["panoramas"][0]["crop"] = json::array({1, 2, 3, 4});
  std::ofstream(path) << extra.dump();
  status = ReadReport(path, &report);
  EXPECT_TRUE(status.ok) << status.error;
}

}  // namespace
}  // namespace plumb::report
