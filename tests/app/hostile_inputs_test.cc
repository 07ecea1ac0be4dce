// The plumb binary on inputs built to break it: truncated and corrupt files, impossible headers,
// wrong extensions, awkward names, degenerate sets. Each gives its documented message and exit
// code (docs/errors.md, app/exit_codes.h): never a crash (signal), a hang (every run is under
// `timeout`) or a memory blow-up. The inputs are made here from a small `plumb synth` set.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "app/exit_codes.h"
#include "lib/io/image.h"
#include "lib/report/report.h"
#include "tests/support/run_command.h"
#include "tests/support/temp_dir.h"

namespace plumb::app {
namespace {

namespace fs = std::filesystem;
using plumb::testing::Contains;
using plumb::testing::ReadTextFile;
using Outcome = plumb::testing::CommandOutcome;

constexpr int kViews = 3;
constexpr const char* kTimeout = "timeout -k 5 60 ";  // A hang fails as exit code 124.

std::string Quote(const std::string& s) { return plumb::testing::ShellQuote(s); }
std::string Plumb() { return kTimeout + Quote(PLUMB_EXECUTABLE); }

void WriteBytes(const fs::path& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

// Peak resident memory of every child process waited for so far [MiB].
double PeakChildMemoryMiB() {
  struct rusage usage {};
  getrusage(RUSAGE_CHILDREN, &usage);
  return usage.ru_maxrss / 1024.0;
}

// bytes with count bytes from offset on replaced by noise (fixed seed).
std::string WithNoise(std::string bytes, size_t offset, size_t count) {
  std::mt19937 random(7);
  for (size_t i = offset; i < offset + count && i < bytes.size(); ++i) {
    bytes[i] = static_cast<char>(random() & 0xff);
  }
  return bytes;
}

// A JPEG whose frame header (SOF) claims 20000x20000 pixels, cut 200 bytes after the start of
// its scan: a few KB that a decoder trusting the header would answer with a 1.2 GB buffer.
std::string HugeJpeg(const std::string& jpeg) {
  std::string bytes = jpeg;
  size_t sof = std::string::npos;
  for (size_t i = 2; i + 9 < bytes.size(); ++i) {
    const auto marker = static_cast<unsigned char>(bytes[i + 1]);
    if (static_cast<unsigned char>(bytes[i]) == 0xff && marker >= 0xc0 && marker <= 0xc2) {
      sof = i;
      break;
    }
  }
  if (sof == std::string::npos) return "";
  for (const size_t at : {sof + 5, sof + 7}) {  // Height, then width: big-endian 16 bits.
    bytes[at] = static_cast<char>(20000 >> 8);
    bytes[at + 1] = static_cast<char>(20000 & 0xff);
  }
  const size_t sos = bytes.find("\xff\xda", sof);
  return bytes.substr(0, sos == std::string::npos ? bytes.size() : sos + 200);
}

// A little-endian TIFF by hand: one IFD claiming a 20000x20000 8-bit RGB image in one
// uncompressed strip, followed by 16 bytes of pixels.
std::string HugeTiff() {
  std::string bytes = std::string("II*\0", 4) + std::string("\x08\0\0\0", 4);
  const auto put16 = [&](uint32_t v) {
    bytes += static_cast<char>(v & 0xff);
    bytes += static_cast<char>(v >> 8 & 0xff);
  };
  const auto put32 = [&](uint32_t v) {
    put16(v & 0xffff);
    put16(v >> 16);
  };
  struct Entry {
    uint16_t tag, type;
    uint32_t value;
  };
  constexpr uint16_t kShort = 3, kLong = 4;
  const uint32_t n = 20000, entries = 9, data = 8 + 2 + entries * 12 + 4;
  const std::vector<Entry> ifd = {{256, kLong, n},  {257, kLong, n},  {258, kShort, 8},
                                  {259, kShort, 1}, {262, kShort, 2}, {273, kLong, data},
                                  {277, kShort, 3}, {278, kLong, n},  {279, kLong, n * n * 3}};
  put16(entries);
  for (const Entry& e : ifd) {
    put16(e.tag);
    put16(e.type);
    put32(1);
    if (e.type == kShort) {
      put16(e.value);
      put16(0);
    } else {
      put32(e.value);
    }
  }
  put32(0);  // No further IFD.
  return bytes + std::string(16, '\x40');
}

class HostileInputsTest : public plumb::testing::TempDirTest {
 protected:
  // kViews views of the procedural scene, 320x240, 40 degrees apart, with gravity sidecars.
  static void SetUpTestSuite() {
    set_ = fs::temp_directory_path() / ("plumb_hostile_set_" + std::to_string(::getpid()));
    fs::remove_all(set_);
    const std::string command = Plumb() + " synth procedural:4 " + Quote(set_.string()) +
                                " --views " + std::to_string(kViews) +
                                " --step-deg 40 --fov-deg 75 --size 320x240 --seed 3 >/dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }
  static void TearDownTestSuite() { fs::remove_all(set_); }

  // A copy of the set (images and sidecars) in dir_/name.
  fs::path CopySet(const std::string& name) {
    return plumb::testing::CopyImagesAndSidecars(set_, dir_ / name);
  }
  static std::string View(int k) {
    return ReadTextFile(set_ / ("view_00" + std::to_string(k) + ".jpg"));
  }
  // A view decoded and written again in another format (by extension).
  static void Convert(int k, const fs::path& path) {
    io::LoadedImage image;
    ASSERT_TRUE(io::LoadImage(set_ / ("view_00" + std::to_string(k) + ".jpg"), {}, &image).ok);
    ASSERT_TRUE(io::WriteImage(path, image.pixels, io::WriteOptions()).ok) << path;
  }

  Outcome Run(const std::string& args) {
    const Outcome run = plumb::testing::RunShell(Plumb() + " " + args, dir_);
    // A signal, a hang (124) or a memory failure never counts as a documented outcome.
    EXPECT_GE(run.code, 0) << args << "\n" << run.err;
    EXPECT_LE(run.code, kExitInput) << args << "\n" << run.err;
    return run;
  }
  // plumb align FOLDER --report dir_/report.json (the cheap way to the load and register stages).
  Outcome Align(const fs::path& folder, const std::string& extra = "") {
    fs::remove(dir_ / "report.json");
    return Run("align " + Quote(folder.string()) + " --report " +
               Quote((dir_ / "report.json").string()) + " " + extra);
  }
  report::Report ReadReport() {
    report::Report report;
    const io::IoStatus s = report::ReadReport(dir_ / "report.json", &report);
    EXPECT_TRUE(s.ok) << s.error;
    return report;
  }
  static int Registered(const report::Report& report) {
    int n = 0;
    for (const auto& panorama : report.panoramas) n += static_cast<int>(panorama.images.size());
    return n;
  }

  static fs::path set_;
};

fs::path HostileInputsTest::set_;

// Each unreadable file beside the good views: skipped with a warning naming it and the reason
// (exit 0, listed as unregistered in the report); alone with --strict an input error (exit 3).
TEST_F(HostileInputsTest, UnreadableFilesAreSkippedNamingTheReason) {
  const fs::path folder = CopySet("bad");
  const fs::path tif = dir_ / "v.tif", exr = dir_ / "v.exr";
  Convert(1, tif);
  Convert(1, exr);
  const std::string jpeg = View(1), tiff = ReadTextFile(tif), openexr = ReadTextFile(exr);
  struct Case {
    std::string file, bytes, reason;
  };
  const std::vector<Case> cases = {
      {"empty.jpg", "", "cannot read as an image"},
      {"cut.jpg", jpeg.substr(0, jpeg.size() / 2), "cannot decode pixels"},
      {"noise.jpg", WithNoise(jpeg, 700, jpeg.size()), "cannot read as an image (JPEG error"},
      {"cut.tif", tiff.substr(0, tiff.size() / 2), "cannot decode pixels"},
      {"noise.tif", WithNoise(tiff, 400, tiff.size()), "cannot decode pixels"},
      {"cut.exr", openexr.substr(0, openexr.size() / 2), "cannot decode pixels"},
      {"noise.exr", WithNoise(openexr, 600, openexr.size()), "cannot decode pixels"},
      {"huge.jpg", HugeJpeg(jpeg), "the header claims 20000x20000 pixels, more than its"},
      {"huge.tif", HugeTiff(), "the header claims 20000x20000 pixels, more than its"},
      {"text.tif", "plain text, not a TIFF\n", "cannot read as an image"},
  };
  for (const Case& c : cases) WriteBytes(folder / c.file, c.bytes);

  const Outcome run = Align(folder);
  EXPECT_EQ(run.code, kExitSuccess) << run.err;
  const report::Report report = ReadReport();
  EXPECT_EQ(Registered(report), kViews);
  EXPECT_EQ(report.unregistered.size(), cases.size());
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    EXPECT_TRUE(
        Contains(run.err, "warning: skipped " + (folder / c.file).string() + ": " + c.reason))
        << run.err;
  }

  // --strict: one case of each reason (each run loads the good views too).
  for (const Case& c : {cases[0], cases[1], cases[7], cases[8]}) {
    SCOPED_TRACE(c.file);
    const fs::path alone = dir_ / ("strict_" + c.file);
    fs::create_directories(alone);
    WriteBytes(alone / c.file, c.bytes);
    const Outcome strict =
        Run("align --strict --report " + Quote((alone / "r.json").string()) + " " +
            Quote((alone / c.file).string()) + " " + Quote((set_ / "view_000.jpg").string()) + " " +
            Quote((set_ / "view_001.jpg").string()));
    EXPECT_EQ(strict.code, kExitInput) << strict.err;
    EXPECT_TRUE(Contains(strict.err, "plumb align: " + (alone / c.file).string() + ": " + c.reason))
        << strict.err;
  }
  // No run came near the memory a 20000x20000 buffer takes (1.2 GB).
  EXPECT_LT(PeakChildMemoryMiB(), 600);
}

// A 1x1 image and a PNG named .jpg among the views: the tiny one is read and left unregistered
// (no features), the misnamed one is read by its content and registers.
TEST_F(HostileInputsTest, TinyAndMisnamedImagesAreRead) {
  const fs::path folder = CopySet("odd");
  ASSERT_TRUE(io::WriteImage(folder / "dot.png", cv::Mat(1, 1, CV_32FC3, {0.5, 0.5, 0.5}), {}).ok);
  fs::remove(folder / "view_002.jpg");
  Convert(2, dir_ / "view_002.png");
  fs::rename(dir_ / "view_002.png", folder / "view_002.jpg");  // A PNG under a JPEG name.
  const Outcome run = Align(folder);
  EXPECT_EQ(run.code, kExitSuccess) << run.err;
  const report::Report report = ReadReport();
  EXPECT_EQ(Registered(report), kViews);
  ASSERT_EQ(report.unregistered.size(), 1u);
  EXPECT_EQ(report.unregistered[0].file, "dot.png");
  EXPECT_FALSE(report.unregistered[0].reason.empty());
}

// Names that are not UTF-8 and names of 255 bytes (the longest a file system allows; such an
// image can have no NAME.json beside it, so it goes without gravity).
TEST_F(HostileInputsTest, NonUtf8AndLongNamesWork) {
  const fs::path folder = CopySet("names");
  const std::string latin1 = "caf\xe9_\xff.jpg";
  const std::string long_name = std::string(251, 'L') + ".jpg";
  fs::rename(folder / "view_000.jpg", folder / latin1);
  fs::rename(folder / "view_000.json", folder / "caf\xe9_\xff.json");
  fs::rename(folder / "view_001.jpg", folder / long_name);
  fs::remove(folder / "view_001.json");
  const Outcome run = Run("stitch --width 400 " + Quote(folder.string()) + " -o " +
                          Quote((dir_ / "pano.jpg").string()) + " --report " +
                          Quote((dir_ / "report.json").string()));
  EXPECT_TRUE(Contains(run.err, long_name + ": no gravity")) << run.err;
  EXPECT_TRUE(fs::exists(dir_ / "pano.jpg"));
  // The report is UTF-8 JSON: the bytes that are not become U+FFFD (docs/errors.md).
  ASSERT_EQ(run.code, kExitSuccess) << run.err;
  EXPECT_EQ(Registered(ReadReport()), kViews);
  EXPECT_TRUE(Contains(ReadTextFile(dir_ / "report.json"), "caf\xef\xbf\xbd_\xef\xbf\xbd.jpg"));
}

TEST_F(HostileInputsTest, FolderWithoutImages) {
  const fs::path folder = dir_ / "nothing";
  fs::create_directories(folder);
  WriteBytes(folder / "notes.txt", "no images here\n");
  const Outcome run = Align(folder);
  EXPECT_EQ(run.code, kExitInput);
  EXPECT_TRUE(Contains(run.err, folder.string() + ": no images in the folder")) << run.err;
}

// The same photo twice under two names: both are placed, at the same rotation.
TEST_F(HostileInputsTest, DuplicateImagesDoNotBreakTheAlignment) {
  const fs::path folder = CopySet("twice");
  fs::copy_file(folder / "view_001.jpg", folder / "view_001_copy.jpg");
  fs::copy_file(folder / "view_001.json", folder / "view_001_copy.json");
  const Outcome run = Align(folder);
  EXPECT_EQ(run.code, kExitSuccess) << run.err;
  const report::Report report = ReadReport();
  ASSERT_EQ(report.panoramas.size(), 1u);
  const report::ReportImage* original = nullptr;
  const report::ReportImage* copy = nullptr;
  for (const report::ReportImage& image : report.panoramas[0].images) {
    if (image.file == "view_001.jpg") original = &image;
    if (image.file == "view_001_copy.jpg") copy = &image;
  }
  ASSERT_NE(original, nullptr);
  ASSERT_NE(copy, nullptr);
  const Mat3 R_copy_from_original =
      copy->camera.R_world_from_camera.transpose() * original->camera.R_world_from_camera;
  const double angle_deg =
      std::acos(std::clamp((R_copy_from_original.trace() - 1) / 2, -1.0, 1.0)) * 180 / M_PI;
  EXPECT_LT(angle_deg, 0.1);
}

// Images without texture (all black) have nothing to match: stitching fails, naming each.
TEST_F(HostileInputsTest, AllBlackImagesFailToRegister) {
  const fs::path folder = dir_ / "black";
  fs::create_directories(folder);
  for (const char* name : {"a.jpg", "b.jpg", "c.jpg"}) {
    ASSERT_TRUE(io::WriteImage(folder / name, cv::Mat(240, 320, CV_32FC3, cv::Scalar::all(0)),
                               io::WriteOptions())
                    .ok);
  }
  const Outcome run = Run("stitch --width 400 " + Quote(folder.string()) + " -o " +
                          Quote((dir_ / "pano.jpg").string()));
  EXPECT_EQ(run.code, kExitStitchFailed) << run.err;
  EXPECT_TRUE(Contains(run.err, "no two images overlap enough to register")) << run.err;
  for (const char* name : {"a.jpg: ", "b.jpg: ", "c.jpg: "}) {
    EXPECT_TRUE(Contains(run.err, name)) << run.err;
  }
  EXPECT_FALSE(fs::exists(dir_ / "pano.jpg"));
}

// cli_test covers zero and NaN gravity in a sidecar and NaN in gravity.csv; here zero length and
// infinity in gravity.csv.
TEST_F(HostileInputsTest, DegenerateGravityInTheCsv) {
  const fs::path folder = CopySet("csv");
  fs::remove(folder / "view_001.json");
  WriteBytes(folder / "gravity.csv", "file,gx,gy,gz\nview_001.jpg,0,0,0\n");
  Outcome run = Align(folder);
  EXPECT_EQ(run.code, kExitInput);
  EXPECT_TRUE(Contains(run.err, (folder / "gravity.csv").string() + ":2: gravity has zero length"))
      << run.err;
  WriteBytes(folder / "gravity.csv", "file,gx,gy,gz\nview_001.jpg,0,inf,0\n");
  run = Align(folder);
  EXPECT_EQ(run.code, kExitInput);
  EXPECT_TRUE(Contains(
      run.err, (folder / "gravity.csv").string() + ":2: gravity must be three finite numbers"))
      << run.err;
}

// scripts/batch.sh over good and hostile folders: the good ones finish, each bad one fails alone
// with its exit code.
TEST_F(HostileInputsTest, BatchFinishesTheGoodFolders) {
  const fs::path good = CopySet("good"), other = CopySet("other");
  const fs::path nothing = dir_ / "nothing", broken = dir_ / "broken", huge = dir_ / "huge";
  for (const fs::path& folder : {nothing, broken, huge}) fs::create_directories(folder);
  WriteBytes(nothing / "notes.txt", "no images\n");
  WriteBytes(broken / "a.jpg", "");
  WriteBytes(broken / "b.jpg", View(0).substr(0, 300));
  WriteBytes(huge / "a.jpg", HugeJpeg(View(0)));
  WriteBytes(huge / "b.tif", HugeTiff());
  const Outcome run = plumb::testing::RunShell(
      std::string(kTimeout) + "scripts/batch.sh --jobs 2 --out " + Quote((dir_ / "out").string()) +
          " --plumb " + Quote(PLUMB_EXECUTABLE) + " " + Quote(good.string()) + " " +
          Quote(nothing.string()) + " " + Quote(broken.string()) + " " + Quote(huge.string()) +
          " " + Quote(other.string()) + " -- --width 400",
      dir_);
  EXPECT_EQ(run.code, 1) << run.err;  // Some folder failed.
  std::istringstream lines(ReadTextFile(dir_ / "out" / "summary.csv"));
  std::vector<std::string> rows;
  for (std::string line; std::getline(lines, line);) rows.push_back(line);
  ASSERT_EQ(rows.size(), 6u);
  const std::string n = std::to_string(kViews);
  EXPECT_EQ(rows[1].rfind(good.string() + "," + n + "," + n + ",", 0), 0u) << rows[1];
  EXPECT_TRUE(Contains(rows[1], ",ok,0")) << rows[1];
  EXPECT_TRUE(Contains(rows[2], ",failed,3")) << rows[2];  // No images.
  EXPECT_TRUE(Contains(rows[3], ",failed,3")) << rows[3];  // Too few readable images.
  EXPECT_TRUE(Contains(rows[4], ",failed,3")) << rows[4];
  EXPECT_EQ(rows[5].rfind(other.string() + "," + n + "," + n + ",", 0), 0u) << rows[5];
  EXPECT_TRUE(Contains(rows[5], ",ok,0")) << rows[5];
  EXPECT_TRUE(fs::exists(dir_ / "out" / "good" / "pano.jpg"));
  EXPECT_TRUE(fs::exists(dir_ / "out" / "other" / "pano.jpg"));
  EXPECT_TRUE(Contains(ReadTextFile(dir_ / "out" / "huge" / "log.txt"), "20000x20000"));
  EXPECT_LT(PeakChildMemoryMiB(), 600);
}

}  // namespace
}  // namespace plumb::app
