// Feature extraction and pair matching speed: 8000 SIFT keypoints on 1024x768 images, 1 vs 2
// worker threads across 4 images; one pair of n x n descriptors by brute force vs FLANN (CPU time
// of the one thread: robust to other load); all 6 pairs with 1 vs 2 workers.
//
//   build-*/tests/bench/bench_features   (from the project root: it reads ../shared/data)
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <string>
#include <vector>

#include "lib/features/features.h"
#include "lib/matching/matching.h"
#include "tests/bench/bench_table.h"
#include "tests/support/images.h"

namespace plumb {
namespace {

using matching::MatchOptions;

// Four 1024x768 views: the two river photos and two crops of an equirectangular panorama.
const std::vector<cv::Mat>& Images() {
  static const std::vector<cv::Mat> images = [] {
    std::vector<cv::Mat> out;
    out.push_back(testing::LoadPixels("../shared/data/sequences/vlfeat_river/river1.jpg"));
    out.push_back(testing::LoadPixels("../shared/data/sequences/vlfeat_river/river2.jpg"));
    const cv::Mat pano = testing::LoadPixels("../shared/data/equirect/pannellum_examplepano.jpg");
    if (!pano.empty()) {
      out.push_back(pano(cv::Rect(300, 640, 1024, 768)).clone());
      out.push_back(pano(cv::Rect(2400, 640, 1024, 768)).clone());
    }
    return out;
  }();
  return images;
}

bool HaveImages(benchmark::State& state) {
  if (Images().size() == 4 && !Images()[0].empty() && !Images()[1].empty()) return true;
  state.SkipWithError("test images not found: run from the project root");
  return false;
}

// The two river photos' features, 8000 each, for the matching benchmarks.
const std::vector<features::ImageFeatures>& RiverFeatures() {
  static const std::vector<features::ImageFeatures> f =
      features::Extract({Images()[0], Images()[1]}, features::ExtractOptions());
  return f;
}

// Args: worker threads across images, OpenCV's own thread count inside SIFT (0 = its default,
// all cores; OpenCV serialises concurrent parallel regions, so that only helps one worker).
void BM_Extract4Images(benchmark::State& state) {
  if (!HaveImages(state)) return;
  const int previous = cv::getNumThreads();
  if (state.range(1) > 0) cv::setNumThreads(static_cast<int>(state.range(1)));
  features::ExtractOptions options;
  options.threads = static_cast<int>(state.range(0));
  int keypoints = 0;
  for (auto _ : state) {
    const std::vector<features::ImageFeatures> f = features::Extract(Images(), options);
    keypoints = 0;
    for (const features::ImageFeatures& image : f) keypoints += image.size();
    benchmark::DoNotOptimize(keypoints);
  }
  cv::setNumThreads(previous);
  state.counters["keypoints_per_image"] = keypoints / 4.0;
}
BENCHMARK(BM_Extract4Images)
    ->ArgNames({"threads", "cv_threads"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One pair, the first n descriptors (strongest keypoints) of each river photo.
void MatchPair(benchmark::State& state, const MatchOptions& options) {
  if (!HaveImages(state)) return;
  const int n = static_cast<int>(state.range(0));
  const auto& f = RiverFeatures();
  if (f[0].size() < n || f[1].size() < n) {
    state.SkipWithError("too few keypoints");
    return;
  }
  const cv::Mat a = features::UnitDescriptors(f[0], n), b = features::UnitDescriptors(f[1], n);
  size_t matches = 0;
  for (auto _ : state) {
    matches = matching::MatchDescriptors(a, b, options).size();
    benchmark::DoNotOptimize(matches);
  }
  state.counters["matches"] = static_cast<double>(matches);
}

MatchOptions With(MatchOptions::Method method, bool simd, int checks) {
  MatchOptions options;
  options.method = method;
  options.simd = simd;
  options.flann_checks = checks;
  return options;
}

void BM_MatchBruteForce(benchmark::State& state) {  // AVX2 kernel where the CPU has it.
  MatchPair(state, With(MatchOptions::Method::kBruteForce, true, 128));
}
void BM_MatchBruteForcePortable(benchmark::State& state) {  // Eigen GEMM, baseline x86-64.
  MatchPair(state, With(MatchOptions::Method::kBruteForce, false, 128));
}
void BM_MatchFlann128(benchmark::State& state) {  // 4 trees, 128 checks (the default).
  MatchPair(state, With(MatchOptions::Method::kFlann, true, 128));
}
void BM_MatchFlann64(benchmark::State& state) {  // 4 trees, 64 checks.
  MatchPair(state, With(MatchOptions::Method::kFlann, true, 64));
}
BENCHMARK(BM_MatchBruteForce)
    ->ArgName("n")
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(4000)
    ->Arg(8000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MatchBruteForcePortable)
    ->ArgName("n")
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(4000)
    ->Arg(8000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MatchFlann128)
    ->ArgName("n")
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(4000)
    ->Arg(8000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_MatchFlann64)
    ->ArgName("n")
    ->Arg(1000)
    ->Arg(2000)
    ->Arg(4000)
    ->Arg(8000)
    ->Unit(benchmark::kMillisecond);

// All 6 pairs of the 4 images at 8000 keypoints, 1 vs 2 worker threads across pairs.
void BM_MatchAllPairs(benchmark::State& state) {
  if (!HaveImages(state)) return;
  static const std::vector<features::ImageFeatures> f =
      features::Extract(Images(), features::ExtractOptions());
  const auto pairs = matching::SelectPairs(4, matching::PairSelectionOptions());
  MatchOptions options;
  options.threads = static_cast<int>(state.range(0));
  size_t kept = 0;
  for (auto _ : state) {
    kept = matching::MatchPairs(f, pairs, options).size();
    benchmark::DoNotOptimize(kept);
  }
  state.counters["pairs_kept"] = static_cast<double>(kept);
}
BENCHMARK(BM_MatchAllPairs)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace plumb

int main(int argc, char** argv) {
  using plumb::bench::Target;
  std::vector<Target> targets = {
      {"BM_Extract4Images/threads:1/cv_threads:1/real_time", 0, "4 x 1024x768, 8000 SIFT each",
       true},
      {"BM_Extract4Images/threads:2/cv_threads:1/real_time", 0, "same, 2 workers", true},
      {"BM_Extract4Images/threads:1/cv_threads:0/real_time", 0, "1 worker, OpenCV threads", true},
      {"BM_Extract4Images/threads:2/cv_threads:0/real_time", 0, "2 workers, OpenCV threads", true},
  };
  for (const char* name : {"BM_MatchBruteForce", "BM_MatchBruteForcePortable", "BM_MatchFlann128",
                           "BM_MatchFlann64"}) {
    for (int n : {1000, 2000, 4000, 8000}) {
      targets.push_back({std::string(name) + "/n:" + std::to_string(n), n == 8000 ? 1000.0 : 0.0,
                         std::to_string(n) + " x " + std::to_string(n) + " descriptors, one pair"});
    }
  }
  targets.push_back({"BM_MatchAllPairs/threads:1/real_time", 0, "6 pairs at 8000, 1 worker", true});
  targets.push_back(
      {"BM_MatchAllPairs/threads:2/real_time", 0, "6 pairs at 8000, 2 workers", true});
  return plumb::bench::RunWithTargets(argc, argv, "Features and matching, ms", targets);
}
