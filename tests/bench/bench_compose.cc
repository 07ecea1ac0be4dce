// Composition and the whole `plumb stitch` on a 12-view 1024x768 set cut from
// pannellum_examplepano.jpg, composed to a 4096x2048 equirectangular: wall time and peak memory
// (maximum resident set of a child process; the composed rows are dropped as they come, as
// when streamed to a file), median of the runs, beside the targets and
// the competitors' figures measured for the issue. `--large` adds the 100-megapixel case (24
// views of 12 MP from unsplash_lake_sunset.jpg in three rows; slow to generate, cached in /tmp).
//
//   bench_compose [--runs N] [--large]      (from the project root, ../shared/data beside it)
//   bench_compose --compose-child DIR WIDTH [PREVIEW.png]
//                 (internal: compose DIR's views with their true cameras; PREVIEW: the panorama
//                 downscaled by 2 above 2048 columns, by 8 above 8192, to look at)
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "lib/compose/compose.h"
#include "lib/io/colour.h"
#include "lib/io/ground_truth.h"
#include "lib/io/image.h"
#include "lib/synth/synth.h"

extern char** environ;

namespace plumb::bench {
namespace {

namespace fs = std::filesystem;

struct Measure {
  double seconds = 0;
  double peak_mb = 0;
  bool ok = false;
};

// Runs argv as a child process: its wall time and maximum resident set.
Measure RunChild(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = 0;
  Measure m;
  if (posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) != 0) return m;
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  m.peak_mb = usage.ru_maxrss / 1024.0;
  m.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  posix_spawn_file_actions_destroy(&actions);
  return m;
}

Measure Median(const std::vector<std::string>& args, int runs) {
  std::vector<Measure> all;
  for (int r = 0; r < runs; ++r) all.push_back(RunChild(args));
  std::sort(all.begin(), all.end(),
            [](const Measure& a, const Measure& b) { return a.seconds < b.seconds; });
  Measure m = all[all.size() / 2];
  for (const Measure& x : all) m.ok = m.ok && x.ok;
  return m;
}

// This process' peak resident set so far (VmHWM) [MB].
double PeakResidentMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0;
}

int ComposeChild(const fs::path& dir, int width, const fs::path& preview_path) {
  // One set, or a folder of sets (rows of views made separately).
  std::vector<fs::path> sets;
  if (fs::exists(dir / "ground_truth.json")) {
    sets.push_back(dir);
  } else {
    for (const fs::directory_entry& e : fs::directory_iterator(dir)) sets.push_back(e.path());
    std::sort(sets.begin(), sets.end());
  }
  std::vector<compose::ComposeImage> images;
  for (const fs::path& set : sets) {
    io::GroundTruth truth;
    if (const io::IoStatus s = io::ReadGroundTruth(set / "ground_truth.json", &truth); !s.ok) {
      std::cerr << s.error << "\n";
      return 1;
    }
    for (const io::GroundTruthImage& image : truth.images) {
      images.push_back(
          {set / image.file, camera::MakeCamera(image.width, image.height, image.focal_px,
                                                image.lambda, image.R_world_from_camera)});
    }
  }
  compose::ComposeOptions options;
  options.canvas.width = width;
  // Where the memory goes: the peak so far at the end of each stage.
  options.progress = [](std::string_view stage, int done, int total) {
    if (done == total) std::cerr << stage << " done: peak " << PeakResidentMb() << " MB\n";
  };
  // Rows are dropped as they come (the composition alone, as streamed to a file), or kept
  // downscaled by a power of two for the preview (output_rows is a multiple of it).
  int rows = 0;
  const int shrink = width > 8192 ? 8 : width > 2048 ? 2 : 1;
  cv::Mat preview;
  const compose::ComposeResult result =
      compose::ComposePanorama(images, options, [&](const compose::ComposedRows& part) {
        rows += part.pixels.rows;
        if (!preview_path.empty()) {
          cv::Mat small;
          cv::resize(part.pixels, small,
                     cv::Size(part.pixels.cols / shrink, (part.pixels.rows + shrink - 1) / shrink),
                     0, 0, cv::INTER_AREA);
          preview.push_back(small);
        }
        return std::string();
      });
  if (!result.error.empty()) {
    std::cerr << result.error << "\n";
    return 1;
  }
  const compose::ComposeTimings& t = result.timings;
  std::cerr << "compose " << result.crop.width << "x" << rows << " (" << result.levels
            << " levels, " << result.strips << " strips): low resolution " << t.low_resolution
            << " s, exposure " << t.exposure << " s, seams " << t.seams << " s, warp "
            << t.full_resolution << " s, blend " << t.blend << " s\n";
  if (!preview_path.empty()) {
    io::EncodeSrgb(&preview);
    io::WriteOptions write;
    write.overwrite = true;
    if (const io::IoStatus s = io::WriteImage(preview_path, preview, write); !s.ok) {
      std::cerr << s.error << "\n";
      return 1;
    }
  }
  return 0;
}

bool MakeSet(const fs::path& panorama, const fs::path& dir, int views, double step, int width,
             int height, double fov, double pitch0 = 0, double pitch = 10) {
  if (fs::exists(dir / "ground_truth.json")) return true;
  synth::SynthOptions options;
  options.pitch0_deg = pitch0;
  options.pitch_deg = pitch;
  options.views = views;
  options.step_deg = step;
  options.width = width;
  options.height = height;
  options.fov_deg = fov;
  options.seed = 11;
  const synth::SynthResult r = synth::Synthesize(panorama, dir, options);
  if (!r.ok()) std::cerr << r.error << "\n";
  return r.ok();
}

void Row(const std::string& name, const Measure& m, double target_s, double target_mb,
         const std::string& reference) {
  char line[512];
  std::snprintf(line, sizeof(line), "| %s | %s | %.2f s | %s | %.0f MB | %s |\n", name.c_str(),
                target_s > 0 ? (std::to_string(target_s).substr(0, 4) + " s").c_str() : "-",
                m.seconds, target_mb > 0 ? (std::to_string(int(target_mb)) + " MB").c_str() : "-",
                m.peak_mb, (m.ok ? reference : "FAILED: " + reference).c_str());
  std::cout << line;
}

}  // namespace
}  // namespace plumb::bench

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  using namespace plumb::bench;
  if ((argc == 4 || argc == 5) && std::string(argv[1]) == "--compose-child") {
    return ComposeChild(argv[2], std::stoi(argv[3]), argc == 5 ? fs::path(argv[4]) : fs::path());
  }
  int runs = 3;
  bool large = false;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--runs" && i + 1 < argc) runs = std::stoi(argv[++i]);
    if (std::string(argv[i]) == "--large") large = true;
  }
  const fs::path self = fs::canonical("/proc/self/exe");
  const fs::path plumb = self.parent_path().parent_path().parent_path() / "app" / "plumb";
  const fs::path work = fs::temp_directory_path() / "plumb_bench_compose";
  const fs::path set12 = work / "pannellum_12";
  if (!MakeSet("../shared/data/equirect/pannellum_examplepano.jpg", set12, 12, 30, 1024, 768, 80)) {
    return 1;
  }
  std::cout << "\n## bench_compose (median of " << runs << " runs, 2 cores)\n\n"
            << "| job | target time | median time | target memory | peak memory | reference |\n"
            << "|---|---|---|---|---|---|\n";
  Row("compose 12 x 1024x768 -> 4096x2048", Median({self, "--compose-child", set12, "4096"}, runs),
      5.0, 0, "Hugin nona + enblend 95 s for the same job");
  const std::string out = (work / "pano.jpg").string();
  Row("plumb stitch, 12 views -> 4096x2048 jpg",
      Median({plumb, "stitch", set12, "-o", out, "--width", "4096", "--force"}, runs), 8.0, 0,
      "OpenCV cv::Stitcher about 8 s end to end");
  if (large) {
    // Three rows of 8 views (pitch -55, 0, +55) so that the canvas spans nearly the whole sphere.
    const fs::path set24 = work / "lake_3x8_12mp";
    for (int row = 0; row < 3; ++row) {
      if (!MakeSet("../shared/data/equirect/unsplash_lake_sunset.jpg",
                   set24 / ("row" + std::to_string(row)), 8, 45, 4000, 3000, 80, 55.0 * (row - 1),
                   3)) {
        return 1;
      }
    }
    Row("compose 24 x 12 MP -> 14142x6928 (98 MP)",
        Median({self, "--compose-child", set24, "14142"}, 1), 0, 1536, "peak memory target 1.5 GB");
  }
  return 0;
}
