// `pairs_table --lambda L --out pairs.csv [...]`: the seed paper's real-data experiment (Sec. 4.2,
// Table 2, Fig. 4) on the panoramas of ../shared/data/equirect, the C++ half of
// scripts/eval/pairs.py. Per panorama, 80-degree views every --step-deg of yaw (the SUN360
// protocol) and every pair of them that overlaps, cut out by tests/support/real_pairs.h with
// distortion lambda, pitch, roll and gravity noise; per pair, EstimatePairGeometry with every
// camera model, once through the gravity solvers and once through the non-gravity baselines, plus
// the paper's other known-focal baseline H4 (the 4-point homography) beside H2. For the distorted
// conditions the models without a distortion sample with their own minimal solver and fit lambda
// in the least squares, as the paper's H6lambda polish does. One CSV row per
// (pair, estimate): thread CPU and wall time of EstimatePairGeometry alone, median and mean
// transfer error of the ground-truth inliers, focal, lambda and rotation error, success.
//
// Pairs run in parallel (--threads workers, each making its own pairs); each estimate runs on one
// thread and its CPU time is that thread's, which other work on the machine does not inflate.
// Run from the project root (it reads ../shared/data).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "lib/io/atomic_file.h"
#include "lib/robust/pair_geometry.h"
#include "lib/timing.h"
#include "tests/support/real_pairs.h"
#include "tests/support/truth_errors.h"

namespace {

namespace fs = std::filesystem;
using plumb::robust::CameraModel;

struct Options {
  std::vector<std::string> panoramas;  // Names under ../shared/data/equirect; empty: every JPEG.
  double step_deg = 10.0;              // Yaw between consecutive views [deg].
  double lambda = 0.0;                 // Distortion of every view (CONVENTIONS scale).
  double gravity_noise_deg = 0.06;     // RMS angle of the gravity error [deg].
  double pitch_deg = 10.0;             // Pitch ~ U[-pitch_deg, pitch_deg] per view [deg].
  double roll_deg = 5.0;               // Roll ~ U[-roll_deg, roll_deg] per view [deg].
  int keypoints = 8000;                // SIFT keypoints per view.
  double threshold_px = 3.0;           // RANSAC's and the ground truth's inlier threshold [px].
  double confidence = 0.99;            // RANSAC's termination confidence.
  int max_pairs = 0;                   // A seeded random subset of this many pairs; 0: all.
  int min_truth_inliers = 10;          // Pairs with fewer ground-truth inliers are skipped.
  int threads = 2;                     // Workers across pairs.
  std::uint64_t seed = 1;              // Views' pitch, roll and gravity noise, subset, RANSAC.
  std::string out;                     // CSV path.

  std::string Check() const {
    if (!(step_deg > 0 && step_deg < 90)) return "--step-deg must be in (0, 90)";
    const double views = 360.0 / step_deg;
    if (std::abs(views - std::round(views)) > 1e-9) return "--step-deg must divide 360";
    if (!(lambda > -1 && lambda <= 0.5)) return "--lambda must be in (-1, 0.5]";
    if (!(gravity_noise_deg >= 0 && gravity_noise_deg <= 45))
      return "--gravity-noise-deg must be in [0, 45]";
    if (keypoints < 100) return "--keypoints must be at least 100";
    if (!(threshold_px > 0)) return "--threshold must be positive";
    if (!(confidence > 0 && confidence < 1)) return "--confidence must be in (0, 1)";
    if (max_pairs < 0) return "--max-pairs must be >= 0";
    if (min_truth_inliers < 0) return "--min-truth-inliers must be >= 0";
    if (threads < 1) return "--threads must be positive";
    if (out.empty()) return "--out is required";
    for (const std::string& name : panoramas)
      if (!fs::is_regular_file(plumb::testing::EquirectPanorama(name)))
        return "no panorama " + plumb::testing::EquirectPanorama(name).string();
    return "";
  }
};

constexpr double kFovDeg = 80.0;  // RealPairOptions' default, the paper's.

// Every JPEG under ../shared/data/equirect, as names relative to it, sorted.
std::vector<std::string> AllPanoramas() {
  const fs::path root = plumb::testing::EquirectPanorama("");
  std::vector<std::string> names;
  std::error_code error;
  for (auto it = fs::recursive_directory_iterator(root, error);
       !error && it != fs::recursive_directory_iterator(); it.increment(error)) {
    if (it->is_regular_file() && it->path().extension() == ".jpg")
      names.push_back(fs::relative(it->path(), root).string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// One estimate per pair: camera and minimal models, gravity or baseline.
struct Case {
  CameraModel camera;
  std::optional<CameraModel> minimal_camera;
  bool use_gravity;
  plumb::robust::BaselineSolver baseline = plumb::robust::BaselineSolver::kByCamera;
};

CameraModel WithDistortion(CameraModel model) {
  switch (model) {
    case CameraModel::kCalibrated:
      return CameraModel::kDistortion;
    case CameraModel::kFocal:
      return CameraModel::kFocalDistortion;
    case CameraModel::kVaryingFocal:
      return CameraModel::kVarying;
    default:
      return model;
  }
}

std::vector<Case> Cases(bool distorted) {
  std::vector<Case> cases;
  for (const bool gravity : {true, false}) {
    for (const CameraModel model :
         {CameraModel::kCalibrated, CameraModel::kFocal, CameraModel::kDistortion,
          CameraModel::kFocalDistortion, CameraModel::kVaryingFocal, CameraModel::kVarying}) {
      if (distorted && !plumb::robust::HasDistortion(model))
        cases.push_back({WithDistortion(model), model, gravity});
      else
        cases.push_back({model, std::nullopt, gravity});
      if (!gravity && model == CameraModel::kCalibrated) {
        Case h4 = cases.back();  // H4 on the same known-focal pair as H2 (and its + lambda LS).
        h4.baseline = plumb::robust::BaselineSolver::kH4;
        cases.push_back(h4);
      }
    }
  }
  return cases;
}

struct PairSlot {
  int panorama;  // Index into the panorama list.
  plumb::testing::RealPairSpec spec;
};

// The overlapping pairs of views every step_deg, seeded per pair so that every condition (lambda)
// sees the same views; a seeded subset when max_pairs bounds them.
std::vector<PairSlot> PlanPairs(const Options& options, int num_panoramas) {
  const int views = static_cast<int>(std::lround(360.0 / options.step_deg));
  std::vector<PairSlot> slots;
  for (int p = 0; p < num_panoramas; ++p) {
    for (int i = 0; i < views; ++i) {
      // Views k steps apart overlap while k steps are less than the field of view.
      for (int k = 1; k * options.step_deg < kFovDeg && 2 * k <= views; ++k) {
        if (2 * k == views && i >= views / 2) continue;  // (i, i + 180 deg) counted once.
        plumb::testing::RealPairSpec spec;
        spec.yaw1_deg = i * options.step_deg;
        spec.yaw_apart_deg = k * options.step_deg;
        spec.lambda = options.lambda;
        spec.seed = options.seed * 1000003 + slots.size() + 1;
        slots.push_back({p, spec});
      }
    }
  }
  if (options.max_pairs > 0 && static_cast<int>(slots.size()) > options.max_pairs) {
    std::vector<int> order(slots.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
    std::mt19937_64 rng(options.seed);
    std::shuffle(order.begin(), order.end(), rng);
    order.resize(options.max_pairs);
    std::sort(order.begin(), order.end());
    std::vector<PairSlot> subset;
    for (const int i : order) subset.push_back(slots[i]);
    slots = std::move(subset);
  }
  return slots;
}

// One MakeRealPairs call: some pairs of one panorama (it loads the panorama once per call).
struct Task {
  int panorama;
  std::vector<plumb::testing::RealPairSpec> specs;
};

std::vector<Task> MakeTasks(const std::vector<PairSlot>& slots, int max_specs) {
  std::vector<Task> tasks;
  for (const PairSlot& slot : slots) {
    if (tasks.empty() || tasks.back().panorama != slot.panorama ||
        static_cast<int>(tasks.back().specs.size()) >= max_specs)
      tasks.push_back({slot.panorama, {}});
    tasks.back().specs.push_back(slot.spec);
  }
  return tasks;
}

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

std::string CsvText(std::string text) {
  std::replace(text.begin(), text.end(), '"', '\'');
  return "\"" + text + "\"";
}

std::string Number(double value) {
  if (!std::isfinite(value)) return "";
  std::ostringstream s;
  s.precision(6);
  s << value;
  return s.str();
}

const char* kHeader =
    "lambda,panorama,yaw1_deg,yaw_apart_deg,seed,matches,truth_inliers,solver,camera,"
    "minimal_camera,gravity,success,failure,inliers,iterations,time_cpu_ms,time_wall_ms,"
    "median_error_px,mean_error_px,focal_error,lambda_error,rotation_error_deg\n";

// The CSV rows of one pair: every case's estimate, timed alone.
std::string EvaluatePair(const plumb::testing::RealPair& pair, const std::string& panorama,
                         const std::vector<Case>& cases, const Options& options) {
  std::string rows;
  for (const Case& c : cases) {
    plumb::robust::PairOptions estimate;
    estimate.camera = c.camera;
    estimate.minimal_camera = c.minimal_camera;
    estimate.use_gravity = c.use_gravity;
    estimate.baseline = c.baseline;
    estimate.ransac.threshold_px = options.threshold_px;
    estimate.ransac.confidence = options.confidence;
    estimate.ransac.seed = pair.spec.seed;
    const double cpu0 = ThreadCpuSeconds();
    const plumb::Clock::time_point start = plumb::Clock::now();
    const plumb::robust::PairGeometry g = plumb::robust::EstimatePairGeometry(pair.data, estimate);
    const double wall_s = plumb::SecondsSince(start);
    const double cpu_s = ThreadCpuSeconds() - cpu0;

    const double nan = std::nan("");
    double median_px = nan, mean_px = nan, focal = nan, lambda = nan, rotation = nan;
    bool success = g.success;
    std::string failure = g.failure;
    if (g.success) {
      median_px = plumb::testing::Median(plumb::testing::TruthInlierErrors(pair, g.model));
      const plumb::testing::PairErrors e = plumb::testing::EvaluateModel(pair, g.model);
      mean_px = e.transfer_px;
      focal = e.focal_rel;
      lambda = e.lambda_abs;
      rotation = e.rotation_deg;
      // A model that does not carry the true inliers is a failure whatever RANSAC says.
      if (!(mean_px <= options.threshold_px)) {
        success = false;
        failure = "wrong model: ground-truth inliers' mean error above the threshold";
      }
    }
    std::ostringstream row;
    row << Number(options.lambda) << ',' << CsvText(panorama) << ',' << pair.spec.yaw1_deg << ','
        << pair.spec.yaw_apart_deg << ',' << pair.spec.seed << ',' << pair.data.x1.size() << ','
        << pair.num_truth_inliers << ',' << g.solver << ','
        << plumb::robust::CameraModelName(c.camera) << ','
        << (c.minimal_camera ? plumb::robust::CameraModelName(*c.minimal_camera) : "") << ','
        << (g.used_gravity ? 1 : 0) << ',' << (success ? 1 : 0) << ','
        << CsvText(success ? "" : failure) << ',' << g.num_inliers << ',' << g.iterations << ','
        << Number(1e3 * cpu_s) << ',' << Number(1e3 * wall_s) << ',' << Number(median_px) << ','
        << Number(mean_px) << ',' << Number(focal) << ',' << Number(lambda) << ','
        << Number(rotation) << '\n';
    rows += row.str();
  }
  return rows;
}

int Run(const Options& options) {
  const std::vector<std::string> panoramas =
      options.panoramas.empty() ? AllPanoramas() : options.panoramas;
  if (panoramas.empty()) {
    std::cerr << "pairs_table: no panoramas under " << plumb::testing::EquirectPanorama("") << "\n";
    return 1;
  }
  const std::vector<PairSlot> slots = PlanPairs(options, static_cast<int>(panoramas.size()));
  // Enough tasks to keep every worker busy, few enough to load each panorama rarely.
  const int max_specs =
      std::max(1, static_cast<int>(slots.size() / (4 * options.threads * panoramas.size())));
  const std::vector<Task> tasks = MakeTasks(slots, std::max(max_specs, 8));
  const std::vector<Case> cases = Cases(options.lambda != 0);

  plumb::testing::RealPairOptions make;
  make.fov_deg = kFovDeg;
  make.pitch_deg = options.pitch_deg;
  make.roll_deg = options.roll_deg;
  make.gravity_noise_deg = options.gravity_noise_deg;
  make.max_keypoints = options.keypoints;
  make.inlier_threshold_px = options.threshold_px;

  std::vector<std::string> rows(tasks.size());  // Per task, in plan order.
  std::vector<std::string> errors(tasks.size());
  std::vector<int> skipped(tasks.size(), 0);
  std::atomic<size_t> next{0};
  std::atomic<int> done{0};
  std::mutex log_mutex;
  const plumb::Clock::time_point start = plumb::Clock::now();
  auto worker = [&]() {
    for (size_t t = next++; t < tasks.size(); t = next++) {
      const Task& task = tasks[t];
      std::vector<plumb::testing::RealPair> pairs;
      if (!plumb::testing::MakeRealPairs(plumb::testing::EquirectPanorama(panoramas[task.panorama]),
                                         task.specs, make, &pairs, &errors[t])) {
        if (errors[t].empty()) errors[t] = "could not make pairs";
        errors[t] = panoramas[task.panorama] + ": " + errors[t];
        continue;
      }
      for (const plumb::testing::RealPair& pair : pairs) {
        if (pair.num_truth_inliers < options.min_truth_inliers) {
          ++skipped[t];
          continue;
        }
        rows[t] += EvaluatePair(pair, panoramas[task.panorama], cases, options);
      }
      const int finished = done += static_cast<int>(task.specs.size());
      const std::lock_guard<std::mutex> lock(log_mutex);
      std::cerr << "pairs_table: lambda " << options.lambda << ": " << finished << "/"
                << slots.size() << " pairs, " << plumb::SecondsSince(start) << " s\n";
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < options.threads; ++k) pool.emplace_back(worker);
  for (std::thread& thread : pool) thread.join();

  std::string csv = kHeader;
  int failed_tasks = 0, total_skipped = 0;
  for (size_t t = 0; t < tasks.size(); ++t) {
    csv += rows[t];
    total_skipped += skipped[t];
    if (!errors[t].empty()) {
      ++failed_tasks;
      std::cerr << "pairs_table: " << errors[t] << "\n";
    }
  }
  if (const plumb::io::IoStatus status =
          plumb::io::WriteFileAtomically(options.out, csv, /*overwrite=*/true);
      !status.ok) {
    std::cerr << "pairs_table: " << status.error << "\n";
    return 1;
  }
  std::cerr << "pairs_table: lambda " << options.lambda << ": " << slots.size()
            << " pairs planned, " << total_skipped << " skipped (fewer than "
            << options.min_truth_inliers << " ground-truth inliers), " << cases.size()
            << " estimates per pair, " << plumb::SecondsSince(start) << " s -> " << options.out
            << "\n";
  return failed_tasks > 0 ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app(
      "The seed paper's Table 2 experiment: robust pair estimation on views cut out of "
      "equirectangular panoramas, one CSV row per (pair, estimate)");
  app.add_option("--panoramas", options.panoramas,
                 "Names under ../shared/data/equirect (default: every JPEG there)");
  app.add_option("--step-deg", options.step_deg, "Yaw step between views [deg]");
  app.add_option("--lambda", options.lambda, "Division-model distortion (CONVENTIONS scale)");
  app.add_option("--gravity-noise-deg", options.gravity_noise_deg, "RMS gravity error [deg]");
  app.add_option("--pitch-deg", options.pitch_deg, "Pitch within +-this per view [deg]");
  app.add_option("--roll-deg", options.roll_deg, "Roll within +-this per view [deg]");
  app.add_option("--keypoints", options.keypoints, "SIFT keypoints per view");
  app.add_option("--threshold", options.threshold_px, "Inlier threshold [px]");
  app.add_option("--confidence", options.confidence, "RANSAC confidence");
  app.add_option("--max-pairs", options.max_pairs, "Seeded random subset of pairs (0: all)");
  app.add_option("--min-truth-inliers", options.min_truth_inliers,
                 "Skip pairs with fewer ground-truth inliers");
  app.add_option("--threads", options.threads, "Workers across pairs");
  app.add_option("--seed", options.seed, "Views, subset and RANSAC seed");
  app.add_option("--out", options.out, "CSV output")->required();
  CLI11_PARSE(app, argc, argv);
  if (const std::string problem = options.Check(); !problem.empty()) {
    std::cerr << "pairs_table: " << problem << "\n";
    return 2;
  }
  return Run(options);
}
