// Determinism of the plumb binary (issue 9): the same inputs, seed and thread count give a
// byte-identical report.json once its wall-clock fields (timings_s and each panorama's
// bundle.time_s) are zeroed; with other thread counts the cameras agree within 1e-9.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "app/exit_codes.h"
#include "lib/report/report.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace plumb::app {
namespace {

namespace fs = std::filesystem;
using plumb::testing::ReadTextFile;
using plumb::testing::ShellQuote;

constexpr int kThreadCounts[] = {1, 2, 4};

// text with every match of `pattern` replaced by its group 1 followed by 0.
std::string ZeroMatches(const std::string& text, const std::regex& pattern) {
  std::string out;
  auto last = text.cbegin();
  for (std::sregex_iterator it(text.cbegin(), text.cend(), pattern), end; it != end; ++it) {
    out.append(last, (*it)[0].first);
    out += (*it)[1].str() + "0";
    last = (*it)[0].second;
  }
  return out.append(last, text.cend());
}

// The report text with every number of the timings_s object and every bundle "time_s" replaced
// by 0; everything else, formatting included, byte for byte.
std::string ZeroTimings(const std::string& text) {
  const std::string out = ZeroMatches(text, std::regex("(\"time_s\":\\s*)[-+0-9.eE]+"));
  const size_t begin = out.find("\"timings_s\"");
  if (begin == std::string::npos) return out;
  const size_t end = out.find('}', begin);
  return out.substr(0, begin) +
         ZeroMatches(out.substr(begin, end - begin), std::regex("(:\\s*)[-+0-9.eE]+")) +
         out.substr(end);
}

// The first line where a and b differ, with its number, for a readable failure.
std::string FirstDifference(const std::string& a, const std::string& b) {
  std::istringstream in_a(a), in_b(b);
  std::string line_a, line_b;
  for (int line = 1;; ++line) {
    const bool more_a = static_cast<bool>(std::getline(in_a, line_a));
    const bool more_b = static_cast<bool>(std::getline(in_b, line_b));
    if (!more_a && !more_b) return "no difference";
    if (line_a != line_b || more_a != more_b) {
      return "line " + std::to_string(line) + ":\n  " + line_a + "\n  " + line_b;
    }
  }
}

struct RunReport {
  std::string text;  // report.json as written.
  report::Report report;
  std::string output;  // The panorama file's bytes (stitch).
};

class DeterminismTest : public plumb::testing::TempDirTest {
 protected:
  // Two sets, made once: `plain` as cli_test.cc's (5 views, 480x320, gravity sidecars) and
  // `distorted` with barrel distortion, run with a per-image focal and distortion model.
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("plumb_determinism_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    const std::string synth = ShellQuote(PLUMB_EXECUTABLE) + " synth ";
    const std::string plain = synth + "procedural:3 " + ShellQuote((root_ / "plain").string()) +
                              " --views 5 --step-deg 40 --fov-deg 75 --size 480x320"
                              " --pitch-deg 6 --roll-deg 4 --seed 11 --quality 92";
    const std::string distorted =
        synth + "procedural:8 " + ShellQuote((root_ / "distorted").string()) +
        " --views 5 --step-deg 35 --fov-deg 80 --size 480x360 --pitch-deg 8 --roll-deg 5"
        " --lambda -0.12 --seed 21 --quality 92";
    for (const std::string& command : {plain, distorted}) {
      ASSERT_EQ(std::system((command + " >/dev/null").c_str()), 0) << command;
    }
    // Only images and sidecars are inputs.
    for (const char* set : {"plain", "distorted"}) fs::remove(root_ / set / "ground_truth.json");
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }

  // `plumb SUBCOMMAND SET --report ... --threads T --seed 5 ARGS`, the report read back, and the
  // panorama when the subcommand is stitch.
  RunReport Plumb(const std::string& subcommand, const std::string& set, int threads,
                  const std::string& args) {
    const fs::path output = dir_ / "pano.jpg";
    const fs::path report = dir_ / (set + "_" + std::to_string(threads) + ".json");
    const std::string command =
        ShellQuote(PLUMB_EXECUTABLE) + " " + subcommand + " " + ShellQuote((root_ / set).string()) +
        " --report " + ShellQuote(report.string()) + " --threads " + std::to_string(threads) +
        " --seed 5 --quiet --force " + args +
        (subcommand == "stitch" ? " -o " + ShellQuote(output.string()) : "");
    const plumb::testing::CommandOutcome outcome = plumb::testing::RunShell(command, dir_);
    RunReport run;
    EXPECT_EQ(outcome.code, kExitSuccess) << command << "\n" << outcome.err;
    run.text = ReadTextFile(report);
    EXPECT_FALSE(run.text.empty()) << command;
    EXPECT_TRUE(report::ReadReport(report, &run.report).ok) << command;
    if (subcommand == "stitch") {
      run.output = ReadTextFile(output);
      EXPECT_FALSE(run.output.empty()) << command;
    }
    return run;
  }

  // Runs twice per thread count: byte-identical reports up to the timings (and panoramas) within
  // a count, the same registration and cameras within 1e-9 across counts. In fact the reports are
  // byte-identical across counts too, since bundle adjustment runs on one Ceres thread
  // (BundleOptions::reproducible) and every other stage's result is per image or per pair.
  void CheckDeterministic(const std::string& subcommand, const std::string& set,
                          const std::string& args) {
    std::map<int, RunReport> first;
    for (int threads : kThreadCounts) {
      SCOPED_TRACE(set + ", --threads " + std::to_string(threads));
      first[threads] = Plumb(subcommand, set, threads, args);
      const RunReport second = Plumb(subcommand, set, threads, args);
      ASSERT_FALSE(first[threads].text.empty());
      // The zeroing touched only the timings: the rest still parses to the same structure.
      const std::string zeroed = ZeroTimings(first[threads].text);
      ASSERT_EQ(nlohmann::json::parse(zeroed).size(),
                nlohmann::json::parse(first[threads].text).size());
      EXPECT_EQ(nlohmann::json::parse(zeroed)["timings_s"]["total"], 0);
      EXPECT_TRUE(zeroed == ZeroTimings(second.text))
          << FirstDifference(zeroed, ZeroTimings(second.text));
      EXPECT_TRUE(first[threads].output == second.output) << "the panoramas differ";
    }
    const report::Report& reference = first[1].report;
    ASSERT_EQ(reference.panoramas.size(), 1u);
    ASSERT_EQ(reference.panoramas[0].images.size(), 5u) << "every view registers";
    for (int threads : kThreadCounts) {
      SCOPED_TRACE(set + ", --threads " + std::to_string(threads) + " against 1");
      const std::string zeroed = ZeroTimings(first[threads].text);
      EXPECT_TRUE(zeroed == ZeroTimings(first[1].text))
          << FirstDifference(zeroed, ZeroTimings(first[1].text));
      EXPECT_TRUE(first[threads].output == first[1].output) << "the panoramas differ";
      const report::Report& other = first[threads].report;
      ASSERT_EQ(other.panoramas.size(), reference.panoramas.size());
      EXPECT_EQ(other.unregistered.size(), reference.unregistered.size());
      const auto& images = reference.panoramas[0].images;
      ASSERT_EQ(other.panoramas[0].images.size(), images.size());
      for (size_t k = 0; k < images.size(); ++k) {
        const camera::Camera& a = images[k].camera;
        const camera::Camera& b = other.panoramas[0].images[k].camera;
        EXPECT_EQ(other.panoramas[0].images[k].file, images[k].file);
        EXPECT_NEAR(a.focal_px, b.focal_px, 1e-9) << images[k].file;
        EXPECT_NEAR(a.lambda, b.lambda, 1e-9) << images[k].file;
        EXPECT_LE((a.principal_point - b.principal_point).cwiseAbs().maxCoeff(), 1e-9);
        EXPECT_LE((a.R_world_from_camera - b.R_world_from_camera).cwiseAbs().maxCoeff(), 1e-9)
            << images[k].file;
      }
    }
  }

  static fs::path root_;
};

fs::path DeterminismTest::root_;

TEST(ZeroTimingsTest, ZeroesOnlyTheWallClockFields) {
  const std::string text =
      "{\n  \"panoramas\": [{\"bundle\": {\"final_rms_px\": 0.25, \"time_s\": 1.5e-3}}],\n"
      "  \"timings_s\": {\n    \"load\": 0.125,\n    \"total\": 12\n  },\n  \"version\": 1\n}\n";
  EXPECT_EQ(ZeroTimings(text),
            "{\n  \"panoramas\": [{\"bundle\": {\"final_rms_px\": 0.25, \"time_s\": 0}}],\n"
            "  \"timings_s\": {\n    \"load\": 0,\n    \"total\": 0\n  },\n  \"version\": 1\n}\n");
}

// The whole stitch (features, matching, pairs, bundle, compose) with gravity, auto camera model.
TEST_F(DeterminismTest, StitchReportsAreReproducibleAcrossThreadCounts) {
  CheckDeterministic("stitch", "plain", "--width 400");
}

// Barrel distortion, a focal and lambda per image (the largest bundle problem per image).
TEST_F(DeterminismTest, DistortedVaryingCameraAlignmentIsReproducibleAcrossThreadCounts) {
  CheckDeterministic("align", "distorted", "--camera varying");
}

}  // namespace
}  // namespace plumb::app
