// Exposure compensation and seam finding on the reduced canvas the compositor hands them (issue
// 5): 12 views warped onto a 1448x724 equirectangular canvas (about 1 MP) of the procedural scene
// (lib/synth/procedural.h, seed 1, converted to linear light), two rows of six 75x59 degree
// views at pitch -25 and +25 degrees, the rows 30 degrees of yaw apart, views 60 degrees apart in
// a row; the views that cross the 360 edge come as two pieces each. Each view has its own
// exposure (0.8 to 1.25) and is shifted by up to 2 canvas pixels (misalignment, so that seams
// have something to avoid). Times are medians of the wall clock (multi-threaded graph cut) or of
// thread CPU time, beside the targets; the compositor's whole budget is 5 s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "lib/compose/exposure.h"
#include "lib/compose/seams.h"
#include "lib/synth/procedural.h"
#include "solvers/gravity.h"
#include "tests/bench/bench_table.h"

namespace plumb::compose {
namespace {

constexpr int kHeight = 724;
constexpr int kWidth = 2 * kHeight;

// A pinhole view (hfov x vfov) warped onto the canvas: its canvas mask and pixels of `pano`
// (shifted by `shift` canvas pixels), times `gain`; split into pieces at the 360 edge.
void AddView(const cv::Mat& pano, const Mat3& R_world_from_camera, double hfov_rad, double vfov_rad,
             int source, double gain, cv::Point shift, std::vector<WarpedImage>* warped) {
  const double tx = std::tan(hfov_rad / 2), ty = std::tan(vfov_rad / 2);
  cv::Mat1b canvas_mask(kHeight, kWidth, uchar{0});
  for (int v = 0; v < kHeight; ++v) {
    const double lat = (0.5 - (v + 0.5) / kHeight) * M_PI;
    for (int u = 0; u < kWidth; ++u) {
      const double lon = ((u + 0.5) / kWidth - 0.5) * 2 * M_PI;
      const Vec3 ray_in_world(std::cos(lat) * std::sin(lon), -std::sin(lat),
                              std::cos(lat) * std::cos(lon));
      const Vec3 x_in_camera = R_world_from_camera.transpose() * ray_in_world;
      if (x_in_camera.z() <= 0) continue;
      if (std::abs(x_in_camera.x() / x_in_camera.z()) > tx) continue;
      if (std::abs(x_in_camera.y() / x_in_camera.z()) > ty) continue;
      canvas_mask(v, u) = 255;
    }
  }
  // Columns the view covers: a view across the edge covers both ends.
  cv::Mat column_any;
  cv::reduce(canvas_mask, column_any, 0, cv::REDUCE_MAX);
  std::vector<cv::Range> spans;
  for (int u = 0; u < kWidth;) {
    if (!column_any.at<uchar>(0, u)) {
      ++u;
      continue;
    }
    const int start = u;
    while (u < kWidth && column_any.at<uchar>(0, u)) ++u;
    spans.emplace_back(start, u);
  }
  for (const cv::Range& span : spans) {
    const cv::Mat1b strip = canvas_mask.colRange(span);
    const cv::Rect rows = cv::boundingRect(strip);
    const cv::Rect roi(span.start, rows.y, span.size(), rows.height);
    WarpedImage w;
    w.source = source;
    w.corner = roi.tl();
    w.mask = canvas_mask(roi).clone();
    w.pixels = cv::Mat(roi.size(), CV_32FC3);
    for (int y = 0; y < roi.height; ++y) {
      const int py = std::clamp(roi.y + y + shift.y, 0, kHeight - 1);
      for (int x = 0; x < roi.width; ++x) {
        const int px = (roi.x + x + shift.x + kWidth) % kWidth;
        w.pixels.at<cv::Vec3f>(y, x) = pano.at<cv::Vec3f>(py, px) * static_cast<float>(gain);
      }
    }
    warped->push_back(w);
  }
}

const std::vector<WarpedImage>& Views() {
  static const std::vector<WarpedImage> views = [] {
    synth::ProceduralOptions options;
    options.height = kHeight;
    cv::Mat pano = synth::RenderProceduralEquirect(options);
    cv::pow(pano, 2.2, pano);  // Display-encoded to linear light.
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> gain(0.8, 1.25);
    std::uniform_int_distribution<int> shift(-2, 2);
    std::vector<WarpedImage> warped;
    const double deg = M_PI / 180;
    for (int k = 0; k < 12; ++k) {
      const int row = k / 6;
      const double yaw = (60.0 * (k % 6) + 30.0 * row) * deg;
      const double pitch = (row == 0 ? -25.0 : 25.0) * deg;
      // One draw per statement: the order of a call's arguments is the compiler's choice.
      const double view_gain = gain(rng);
      const int shift_x = shift(rng);
      const int shift_y = shift(rng);
      AddView(pano, RotationY(yaw) * AlignmentFromRollPitch(0, pitch), 75 * deg, 59 * deg, k,
              view_gain, cv::Point(shift_x, shift_y), &warped);
    }
    return warped;
  }();
  return views;
}

void CountPixels(benchmark::State& state) {
  double covered = 0;
  for (const WarpedImage& w : Views()) covered += cv::countNonZero(w.mask);
  state.counters["pieces"] = static_cast<double>(Views().size());
  state.counters["view_px"] = covered;
}

void BM_ComputeGains(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(ComputeGains(Views(), 12, GainOptions()));
  CountPixels(state);
}

void BM_ComputeBlockGains(benchmark::State& state) {
  GainOptions options;
  options.block_gains = true;
  for (auto _ : state) benchmark::DoNotOptimize(ComputeGains(Views(), 12, options));
  CountPixels(state);
}

void Seams(benchmark::State& state, SeamMethod method, int threads) {
  SeamOptions options;
  options.method = method;
  options.wrap_width_px = kWidth;
  options.threads = threads;
  for (auto _ : state) benchmark::DoNotOptimize(FindSeams(Views(), options));
  CountPixels(state);
}

void BM_SeamsVoronoi(benchmark::State& state) { Seams(state, SeamMethod::kVoronoi, 1); }
void BM_SeamsGraphCut(benchmark::State& state) { Seams(state, SeamMethod::kGraphCut, 0); }
void BM_SeamsGraphCut1Thread(benchmark::State& state) { Seams(state, SeamMethod::kGraphCut, 1); }

BENCHMARK(BM_ComputeGains)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ComputeBlockGains)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SeamsVoronoi)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SeamsGraphCut)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SeamsGraphCut1Thread)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace plumb::compose

int main(int argc, char** argv) {
  plumb::compose::Views();  // Render the scene before timing.
  return plumb::bench::RunWithTargets(
      argc, argv, "Exposure compensation and seams, 12 views on a 1448x724 canvas, ms",
      {{"BM_ComputeGains", 100, "global gains; compose <= 5 s total"},
       {"BM_ComputeBlockGains", 200, "block gains, 32 px blocks; compose <= 5 s total"},
       {"BM_SeamsVoronoi", 100, "compose <= 5 s total"},
       {"BM_SeamsGraphCut/real_time", 1000, "all cores, wall clock; compose <= 5 s total", true},
       {"BM_SeamsGraphCut1Thread", 0, "one thread; compose <= 5 s total"}});
}
