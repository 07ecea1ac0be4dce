// No lost output: `plumb stitch` killed with SIGKILL while it writes the panorama, or stopped by a
// full disk, leaves the previous file as it was or no panorama at all: never a partial file, never
// a temporary file in sight.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "app/exit_codes.h"
#include "lib/io/image.h"
#include "tests/support/run_command.h"
#include "tests/support/small_disk.h"
#include "tests/support/temp_dir.h"

namespace plumb::app {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using plumb::testing::Contains;
using plumb::testing::ReadTextFile;

std::string Quote(const std::string& s) { return plumb::testing::ShellQuote(s); }

std::vector<std::string> Entries(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder)) {
    names.push_back(entry.path().filename().string());
  }
  return names;
}

// True when path is a whole image of the given width that decodes.
bool IsCompleteImage(const fs::path& path, int width) {
  io::LoadedImage image;
  return io::LoadImage(path, io::LoadOptions(), &image).ok && image.info.width == width;
}

// plumb with args in the background, stderr to err_path.
pid_t Start(const std::vector<std::string>& args, const fs::path& err_path) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  const int null = ::open("/dev/null", O_RDWR);
  const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ::dup2(null, 0);
  ::dup2(null, 1);
  ::dup2(err, 2);
  std::vector<char*> argv = {const_cast<char*>(PLUMB_EXECUTABLE)};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(PLUMB_EXECUTABLE, argv.data());
  ::_exit(127);
}

// Waits until err_path holds text; false when the process ended first (then reaped into *status)
// or after a minute.
bool WaitForText(pid_t pid, const fs::path& err_path, const std::string& text, int* status) {
  const auto give_up = Clock::now() + std::chrono::seconds(60);
  while (Clock::now() < give_up) {
    if (Contains(ReadTextFile(err_path), text)) return true;
    if (::waitpid(pid, status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

class OutputSafetyTest : public plumb::testing::TempDirTest {
 protected:
  // Three 480x320 views, 40 degrees apart, with gravity sidecars.
  static void SetUpTestSuite() {
    set_ = fs::temp_directory_path() / ("plumb_output_safety_set_" + std::to_string(::getpid()));
    fs::remove_all(set_);
    const std::string command = Quote(PLUMB_EXECUTABLE) + " synth procedural:5 " +
                                Quote(set_.string()) +
                                " --views 3 --step-deg 40 --fov-deg 75 --size 480x320 --seed 2"
                                " >/dev/null";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }
  static void TearDownTestSuite() { fs::remove_all(set_); }

  // A small, valid image that no stitch produces: the "previous" panorama.
  static std::string MakePrevious(const fs::path& path) {
    EXPECT_TRUE(io::WriteImage(path, cv::Mat(32, 64, CV_32FC3, {0.2, 0.4, 0.6}), {}).ok);
    return ReadTextFile(path);
  }

  static fs::path set_;
};

fs::path OutputSafetyTest::set_;

constexpr int kWidth = 4000;  // Output width [px]: a write that lasts long enough to interrupt.

// SIGKILL at several moments after blending (which writes the rows as they are done) started,
// with and without a previous pano.jpg: the folder then holds the previous file unchanged or
// nothing (or, killed after the commit, the complete new panorama), and nothing else.
TEST_F(OutputSafetyTest, KillDuringTheWriteLeavesThePreviousFileOrNothing) {
  const fs::path out = dir_ / "out", err = dir_ / "stderr.txt";
  fs::create_directories(out);
  const std::vector<std::string> args = {
      "stitch",  set_.string(),          "-o",        (out / "pano.jpg").string(),
      "--width", std::to_string(kWidth), "--threads", "1",
      "--force"};
  // One whole run: how long blending and writing take (to spread the kills over it).
  int status = 0;
  pid_t pid = Start(args, err);
  ASSERT_TRUE(WaitForText(pid, err, "blend: started", &status)) << ReadTextFile(err);
  const auto blend_start = Clock::now();
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  const double write_s = std::chrono::duration<double>(Clock::now() - blend_start).count();
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == kExitSuccess) << ReadTextFile(err);
  ASSERT_TRUE(IsCompleteImage(out / "pano.jpg", kWidth));
  fs::remove(out / "pano.jpg");

  int interrupted = 0;
  for (const bool previous : {false, true}) {
    for (const double fraction : {0.0, 0.4, 0.8}) {
      SCOPED_TRACE(std::string(previous ? "with" : "without") + " a previous file, kill at " +
                   std::to_string(fraction) + " of the write");
      const std::string before = previous ? MakePrevious(out / "pano.jpg") : "";
      pid = Start(args, err);
      bool running = WaitForText(pid, err, "blend: started", &status);
      if (running) {
        std::this_thread::sleep_for(std::chrono::duration<double>(fraction * write_s));
        ::kill(pid, SIGKILL);
        ASSERT_EQ(::waitpid(pid, &status, 0), pid);
        running = WIFSIGNALED(status);
      }
      // A kill after the commit (or no kill at all) finds the new panorama, whole.
      const std::vector<std::string> left = Entries(out);
      const bool whole_new = left == std::vector<std::string>{"pano.jpg"} &&
                             ReadTextFile(out / "pano.jpg") != before &&
                             IsCompleteImage(out / "pano.jpg", kWidth);
      const bool untouched = previous ? left == std::vector<std::string>{"pano.jpg"} &&
                                            ReadTextFile(out / "pano.jpg") == before
                                      : left.empty();
      EXPECT_TRUE(whole_new || untouched) << left.size() << " entries";
      interrupted += running && untouched;
      for (const auto& entry : fs::directory_iterator(out)) fs::remove(entry.path());
    }
  }
  EXPECT_GE(interrupted, 1);  // At least a kill right at the start of blending hit a writer.
}

// A full disk (a 2 MB tmpfs) under a 16-bit TIFF panorama: exit code 1, the message names the file
// and says the disk is full, no partial file, and a previous file stays as it was.
TEST_F(OutputSafetyTest, FullDiskNamesTheFileAndKeepsThePrevious) {
  const plumb::testing::SmallDisk disk(dir_ / "disk", "2m");
  if (!disk.mounted) {
    GTEST_SKIP() << "cannot mount a tmpfs at " << disk.folder << " (" << disk.error
                 << "): needs root or CAP_SYS_ADMIN";
  }
  const fs::path pano = disk.folder / "pano.tif";
  const std::string command = Quote(PLUMB_EXECUTABLE) + " stitch " + Quote(set_.string()) + " -o " +
                              Quote(pano.string()) + " --width 2000 --force";
  plumb::testing::CommandOutcome run = plumb::testing::RunShell(command, dir_);
  EXPECT_EQ(run.code, kExitStitchFailed) << run.err;
  EXPECT_TRUE(Contains(run.err, "plumb stitch: " + pano.string() + ": the disk is full (" +
                                    std::strerror(ENOSPC) + ")"))
      << run.err;
  EXPECT_TRUE(Entries(disk.folder).empty());

  const std::string before = MakePrevious(pano);
  run = plumb::testing::RunShell(command, dir_);
  EXPECT_EQ(run.code, kExitStitchFailed) << run.err;
  EXPECT_TRUE(Contains(run.err, pano.string() + ": the disk is full")) << run.err;
  EXPECT_EQ(Entries(disk.folder), std::vector<std::string>{"pano.tif"});
  EXPECT_EQ(ReadTextFile(pano), before);
}

}  // namespace
}  // namespace plumb::app
