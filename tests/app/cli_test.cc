// The plumb binary as a user runs it: messages, exit codes (app/exit_codes.h), progress output,
// reports, and scripts/batch.sh. One small synthetic set (plumb synth) serves every test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "app/exit_codes.h"
#include "lib/io/ground_truth.h"
#include "lib/io/image.h"
#include "lib/report/report.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace plumb::app {
namespace {

namespace fs = std::filesystem;
using plumb::testing::ReadTextFile;

constexpr int kViews = 5;

using Outcome = plumb::testing::CommandOutcome;
using plumb::testing::Contains;

std::string Quote(const std::string& s) { return plumb::testing::ShellQuote(s); }
Outcome Shell(const std::string& command, const fs::path& dir) {
  return plumb::testing::RunShell(command, dir);
}
std::string Plumb() { return Quote(PLUMB_EXECUTABLE); }

class CliTest : public plumb::testing::TempDirTest {
 protected:
  // kViews views of the procedural scene, 480x320, a 225-degree sweep, gravity sidecars: made
  // once for the suite.
  static void SetUpTestSuite() {
    set_ = fs::temp_directory_path() / ("plumb_cli_set_" + std::to_string(::getpid()));
    fs::remove_all(set_);
    const std::string command = Plumb() + " synth procedural:3 " + Quote(set_.string()) +
                                " --views " + std::to_string(kViews) +
                                " --step-deg 40 --fov-deg 75 --size 480x320 --pitch-deg 6"
                                " --roll-deg 4 --seed 11 --quality 92";
    ASSERT_EQ(std::system((command + " >/dev/null").c_str()), 0) << command;
  }
  static void TearDownTestSuite() { fs::remove_all(set_); }

  // A copy of the set in dir_/name (images and sidecars, not the ground truth).
  fs::path CopySet(const std::string& name) {
    return plumb::testing::CopyImagesAndSidecars(set_, dir_ / name);
  }
  // plumb stitch at a small output width (fast), outputs in dir_.
  Outcome Stitch(const std::string& args) {
    return Shell(Plumb() + " stitch --width 800 " + args, dir_);
  }
  static void Write(const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
  }

  static fs::path set_;
};

fs::path CliTest::set_;

TEST_F(CliTest, HelpListsTheExitCodes) {
  const Outcome run = Shell(Plumb() + " --help", dir_);
  EXPECT_EQ(run.code, kExitSuccess);
  for (const char* part : {"0 success", "1 stitching failed", "2 bad usage", "3 input errors"}) {
    EXPECT_TRUE(Contains(run.out, part)) << part << "\n" << run.out;
  }
  const Outcome stitch_help = Shell(Plumb() + " stitch --help", dir_);
  EXPECT_TRUE(Contains(stitch_help.out, "--strict")) << stitch_help.out;
  EXPECT_TRUE(Contains(stitch_help.out, "Exit codes")) << stitch_help.out;
  EXPECT_EQ(Shell(Plumb() + " stitch --no-such-option x -o y.jpg", dir_).code, kExitUsage);
}

// --quiet: nothing at all on success; and the same inputs and seed give the same report.json up to
// its timings (timings_s and each bundle's time_s, the only wall-clock fields, are removed).
TEST_F(CliTest, QuietPrintsNothingAndTheReportIsReproducible) {
  const std::string args = Quote(set_.string()) + " -o " + Quote((dir_ / "pano.jpg").string()) +
                           " --report " + Quote((dir_ / "report.json").string()) +
                           " --seed 5 --quiet --force";
  const Outcome first = Stitch(args);
  ASSERT_EQ(first.code, kExitSuccess) << first.err;
  EXPECT_EQ(first.out, "");
  EXPECT_EQ(first.err, "");
  const std::string report1 = ReadTextFile(dir_ / "report.json");
  const Outcome second = Stitch(args);
  ASSERT_EQ(second.code, kExitSuccess) << second.err;
  const std::string report2 = ReadTextFile(dir_ / "report.json");

  auto without_timings = [](const std::string& text) {
    nlohmann::json root = nlohmann::json::parse(text);
    root.erase("timings_s");
    for (auto& panorama : root["panoramas"]) panorama["bundle"].erase("time_s");
    return root.dump(1);
  };
  ASSERT_FALSE(report1.empty());
  EXPECT_EQ(without_timings(report1), without_timings(report2));
  // The report has every stage's time.
  const nlohmann::json timings = nlohmann::json::parse(report1)["timings_s"];
  for (const char* key : {"load", "features", "match", "pairwise", "bundle", "compose", "total"}) {
    EXPECT_TRUE(timings.contains(key)) << key;
  }
}

// Not a terminal: one line per stage start and finish (no bar, no carriage returns), --verbose
// adds the time of every stage.
TEST_F(CliTest, PlainProgressLinesAndVerboseTimings) {
  const Outcome run =
      Stitch(Quote(set_.string()) + " -o " + Quote((dir_ / "pano.jpg").string()) + " --verbose");
  ASSERT_EQ(run.code, kExitSuccess) << run.err;
  EXPECT_FALSE(Contains(run.err, "\r"));
  const std::string views = std::to_string(kViews);
  for (const std::string& line :
       {"features: started (" + views + " to do)", "features: done " + views + "/" + views,
        std::string("matching: done 10/10"), std::string("pairs: done "),
        std::string("alignment: done 1/1"), "warp: done " + views + "/" + views,
        std::string("blend: done 1/1")}) {
    EXPECT_TRUE(Contains(run.err, line)) << line << "\n" << run.err;
  }
  int lines = 0;
  for (char c : run.err) lines += c == '\n';
  EXPECT_LT(lines, 40) << run.err;  // Not a flood.
  for (const char* stage : {"features", "matching", "pairs", "alignment", "exposure", "seams",
                            "warp", "blend", "output", "total"}) {
    EXPECT_TRUE(Contains(run.err, std::string("time ") + stage)) << stage << "\n" << run.err;
  }
  EXPECT_TRUE(Contains(run.out, "wrote ")) << run.out;
}

// Two of the five images lose their sidecars: all five register, the report says which had
// gravity, and every camera's down direction matches the truth within 0.2 deg (the gravity-less
// ones through their pairs with the others).
TEST_F(CliTest, MixedGravityFolderUsesGravityWherePresent) {
  const fs::path folder = CopySet("mixed");
  fs::remove(folder / "view_001.json");
  fs::remove(folder / "view_003.json");
  const Outcome run = Stitch(Quote(folder.string()) + " -o " + Quote((dir_ / "pano.jpg").string()) +
                             " --report " + Quote((dir_ / "report.json").string()));
  ASSERT_EQ(run.code, kExitSuccess) << run.err;
  EXPECT_TRUE(Contains(run.err, "view_001.jpg: no gravity")) << run.err;
  EXPECT_TRUE(Contains(run.err, "view_003.jpg: no gravity")) << run.err;

  report::Report report;
  ASSERT_TRUE(report::ReadReport(dir_ / "report.json", &report).ok);
  io::GroundTruth truth;
  ASSERT_TRUE(io::ReadGroundTruth(set_ / "ground_truth.json", &truth).ok);
  ASSERT_EQ(report.panoramas.size(), 1u);
  EXPECT_TRUE(report.panoramas[0].used_gravity);
  ASSERT_EQ(report.panoramas[0].images.size(), static_cast<size_t>(kViews));
  int without = 0;
  for (const report::ReportImage& image : report.panoramas[0].images) {
    SCOPED_TRACE(image.file);
    const bool lost = image.file == "view_001.jpg" || image.file == "view_003.jpg";
    EXPECT_EQ(image.gravity, lost ? "none" : "sidecar");
    without += lost;
    for (const io::GroundTruthImage& t : truth.images) {
      if (t.file != image.file) continue;
      const Vec3 down = image.camera.R_world_from_camera.transpose() * Vec3::UnitY();
      const Vec3 true_down = t.R_world_from_camera.transpose() * Vec3::UnitY();
      EXPECT_LT(std::acos(std::min(1.0, down.dot(true_down))) * 180 / M_PI, 0.2);
    }
  }
  EXPECT_EQ(without, 2);
}

// A corrupt file among the images: skipped with a warning naming it and the reason, listed as
// unregistered in the report; with --strict it is an input error.
TEST_F(CliTest, CorruptImageIsSkippedOrFatalWithStrict) {
  const fs::path folder = CopySet("corrupt");
  Write(folder / "broken.jpg", "this is not a JPEG file");
  const std::string args = Quote(folder.string()) + " -o " + Quote((dir_ / "pano.jpg").string()) +
                           " --report " + Quote((dir_ / "report.json").string());
  const Outcome run = Stitch(args);
  ASSERT_EQ(run.code, kExitSuccess) << run.err;
  EXPECT_TRUE(Contains(run.err, "warning: skipped " + (folder / "broken.jpg").string() +
                                    ": cannot read as an image"))
      << run.err;
  report::Report report;
  ASSERT_TRUE(report::ReadReport(dir_ / "report.json", &report).ok);
  ASSERT_EQ(report.panoramas.size(), 1u);
  EXPECT_EQ(report.panoramas[0].images.size(), static_cast<size_t>(kViews));
  ASSERT_EQ(report.unregistered.size(), 1u);
  EXPECT_EQ(report.unregistered[0].file, "broken.jpg");
  EXPECT_TRUE(Contains(report.unregistered[0].reason, "unreadable"))
      << report.unregistered[0].reason;

  fs::remove(dir_ / "pano.jpg");
  fs::remove(dir_ / "report.json");
  const Outcome strict = Stitch(args + " --strict");
  EXPECT_EQ(strict.code, kExitInput);
  EXPECT_TRUE(Contains(strict.err, "plumb stitch: " + (folder / "broken.jpg").string() +
                                       ": cannot read as an image"))
      << strict.err;
  EXPECT_FALSE(fs::exists(dir_ / "pano.jpg"));
}

TEST_F(CliTest, MalformedSidecarNamesFileLineAndWhatWasExpected) {
  const fs::path folder = CopySet("sidecar");
  Write(folder / "view_002.json", "{\n  \"gravity\": [0, 1, 0],\n}\n");
  const Outcome run = Stitch(Quote(folder.string()) + " -o " + Quote((dir_ / "pano.jpg").string()));
  EXPECT_EQ(run.code, kExitInput);
  EXPECT_TRUE(Contains(run.err, (folder / "view_002.json").string() + ":3:1: not valid JSON"))
      << run.err;
  EXPECT_TRUE(Contains(run.err, "expected")) << run.err;
  EXPECT_FALSE(Contains(run.err, "json.exception")) << run.err;  // No library internals.
}

TEST_F(CliTest, ZeroAndNanGravityAreNamed) {
  const fs::path folder = CopySet("gravity");
  Write(folder / "view_002.json", R"({"gravity": [0, 0, 0]})");
  const std::string args = Quote(folder.string()) + " -o " + Quote((dir_ / "pano.jpg").string());
  Outcome run = Stitch(args);
  EXPECT_EQ(run.code, kExitInput);
  EXPECT_TRUE(Contains(run.err, "view_002.json: gravity has zero length")) << run.err;

  // JSON has no NaN: the parser's message says where and that NaN is not a number.
  Write(folder / "view_002.json", R"({"gravity": [NaN, 1, 0]})");
  run = Stitch(args);
  EXPECT_EQ(run.code, kExitInput);
  EXPECT_TRUE(Contains(run.err, "view_002.json:1:")) << run.err;
  EXPECT_TRUE(Contains(run.err, "NaN")) << run.err;

  fs::remove(folder / "view_002.json");
  Write(folder / "gravity.csv", "file,gx,gy,gz\nview_002.jpg,nan,1,0\n");
  run = Stitch(args);
  EXPECT_EQ(run.code, kExitInput);
  EXPECT_TRUE(Contains(run.err, (folder / "gravity.csv").string() + ":2: gravity must be three "
                                                                    "finite numbers"))
      << run.err;
}

TEST_F(CliTest, NoOverlapNamesTheImages) {
  const fs::path folder = dir_ / "blank";
  fs::create_directories(folder);
  ASSERT_TRUE(io::WriteImage(folder / "red.png", cv::Mat(120, 160, CV_32FC3, {0.8, 0.1, 0.1}),
                             io::WriteOptions())
                  .ok);
  ASSERT_TRUE(io::WriteImage(folder / "blue.png", cv::Mat(120, 160, CV_32FC3, {0.1, 0.1, 0.8}),
                             io::WriteOptions())
                  .ok);
  const Outcome run = Stitch(Quote(folder.string()) + " -o " + Quote((dir_ / "pano.jpg").string()));
  EXPECT_EQ(run.code, kExitStitchFailed);
  EXPECT_TRUE(Contains(run.err, "no two images overlap enough to register")) << run.err;
  EXPECT_TRUE(Contains(run.err, "red.png: ")) << run.err;
  EXPECT_TRUE(Contains(run.err, "blue.png: ")) << run.err;
}

TEST_F(CliTest, OutputExistsOrFolderMissingIsAUsageError) {
  Write(dir_ / "pano.jpg", "old");
  Outcome run = Stitch(Quote(set_.string()) + " -o " + Quote((dir_ / "pano.jpg").string()));
  EXPECT_EQ(run.code, kExitUsage);
  EXPECT_TRUE(Contains(run.err, (dir_ / "pano.jpg").string() + ": exists (use --force")) << run.err;
  EXPECT_EQ(ReadTextFile(dir_ / "pano.jpg"), "old");

  Write(dir_ / "report.json", "old");
  run = Stitch(Quote(set_.string()) + " -o " + Quote((dir_ / "new.jpg").string()) + " --report " +
               Quote((dir_ / "report.json").string()));
  EXPECT_EQ(run.code, kExitUsage);
  EXPECT_TRUE(Contains(run.err, "report.json exists (use --force")) << run.err;

  run = Stitch(Quote(set_.string()) + " -o " + Quote((dir_ / "missing" / "pano.jpg").string()));
  EXPECT_EQ(run.code, kExitUsage);
  EXPECT_TRUE(
      Contains(run.err, "the output folder " + (dir_ / "missing").string() + " does not exist"))
      << run.err;
  run = Stitch(Quote(set_.string()) + " -o " + Quote((dir_ / "new.jpg").string()) + " --report " +
               Quote((dir_ / "missing" / "report.json").string()));
  EXPECT_EQ(run.code, kExitUsage);
  EXPECT_TRUE(Contains(run.err, "does not exist")) << run.err;

  run = Stitch(Quote((dir_ / "nowhere").string()) + " -o " + Quote((dir_ / "new.jpg").string()));
  EXPECT_EQ(run.code, kExitInput);
  EXPECT_TRUE(Contains(run.err, "nowhere: no such file or folder")) << run.err;
}

// Two good folders and one bad one (a malformed sidecar): the bad one fails alone.
TEST_F(CliTest, BatchScriptSummarisesEveryFolder) {
  const fs::path a = CopySet("a"), b = CopySet("b"), bad = CopySet("bad");
  Write(bad / "view_000.json", "{");
  const Outcome run = Shell("scripts/batch.sh --jobs 2 --out " + Quote((dir_ / "out").string()) +
                                " --plumb " + Plumb() + " " + Quote(a.string()) + " " +
                                Quote(bad.string()) + " " + Quote(b.string()) + " -- --width 600",
                            dir_);
  EXPECT_EQ(run.code, 1) << run.err;  // Some folder failed.
  const std::string csv = ReadTextFile(dir_ / "out" / "summary.csv");
  std::istringstream lines(csv);
  std::vector<std::string> rows;
  for (std::string line; std::getline(lines, line);) rows.push_back(line);
  ASSERT_EQ(rows.size(), 4u) << csv;
  EXPECT_EQ(rows[0], "folder,images,registered,time_s,status,exit_code");
  const std::string n = std::to_string(kViews);
  EXPECT_EQ(rows[1].rfind(a.string() + "," + n + "," + n + ",", 0), 0u) << rows[1];
  EXPECT_TRUE(rows[1].size() > 5 && rows[1].substr(rows[1].size() - 5) == ",ok,0") << rows[1];
  EXPECT_EQ(rows[2].rfind(bad.string() + "," + n + ",0,", 0), 0u) << rows[2];
  EXPECT_TRUE(Contains(rows[2], ",failed,3")) << rows[2];
  EXPECT_TRUE(rows[3].substr(rows[3].size() - 5) == ",ok,0") << rows[3];
  EXPECT_TRUE(fs::exists(dir_ / "out" / "a" / "pano.jpg"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "b" / "report.json"));
  EXPECT_TRUE(Contains(ReadTextFile(dir_ / "out" / "bad" / "log.txt"), "view_000.json"));
}

}  // namespace
}  // namespace plumb::app
