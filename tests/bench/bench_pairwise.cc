// Robust pairwise estimation on real image pairs (issue 3): EstimatePairGeometry per camera model
// and minimal solver, with gravity and without it (issue 7's baselines), on views cut out of five
// equirectangular panoramas (tests/support/real_pairs.h: 1024x768, 80 degree FOV, pitch within 10
// and roll within 5 degrees, gravity noise 0.06 degree RMS, 8000 SIFT keypoints, ratio 0.8), five
// pairs each 10 to 50 degrees of yaw apart, undistorted and with lambda = -0.2. Features, matches
// and ground truth are prepared before timing; each benchmark iteration runs EstimatePairGeometry
// on the next pair (only that call is timed, wall clock), so one repetition visits every pair once.
// Google Benchmark's figures are means over pairs; the closing table gives per solver and condition
// medians over pairs: of the time (each pair's median over repetitions, wall and thread CPU), of
// the mean transfer error of the ground-truth inliers and of the focal error (pairs with a model),
// and the failure rate (no model, or the ground-truth inliers' mean error above the 3 px inlier
// threshold), beside the targets for H1f(G) and the seed paper's Table 2. A second table splits the
// time into EstimatePairGeometry's stages.
//
//   build-*/tests/bench/bench_pairwise   (from the project root: it reads ../shared/data)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iterator>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "lib/robust/pair_geometry.h"
#include "tests/bench/bench_table.h"
#include "tests/support/real_pairs.h"
#include "tests/support/truth_errors.h"

namespace plumb {
namespace {

using robust::CameraModel;
using robust::PairGeometry;
using testing::Median;
using testing::RealPair;

constexpr double kDistortedLambda = -0.2;
constexpr double kThresholdPx = 3.0;  // RANSAC's inlier threshold; above it a model is wrong.
const char* const kPanoramas[] = {"pannellum_examplepano.jpg", "vrview_dolphins.jpg",
                                  "panolens_building.jpg", "lowres/chichen-itza.jpg",
                                  "lowres/taj-mahal.jpg"};
constexpr double kYawsApartDeg[] = {10.0, 20.0, 30.0, 40.0, 50.0};
constexpr int kPairsPerCondition =
    static_cast<int>(std::size(kPanoramas) * std::size(kYawsApartDeg));

enum Condition { kUndistorted = 0, kDistorted = 1 };
const char* ConditionName(int condition) {
  return condition == kUndistorted ? "undistorted" : "distorted";
}

struct Dataset {
  std::vector<RealPair> pairs;
  std::string error;  // Non-empty when a panorama could not be used.
};

// The pairs of one condition, made on first use (outside any timed region).
const Dataset& Pairs(int condition) {
  static Dataset datasets[2];
  static bool made[2] = {false, false};
  if (made[condition]) return datasets[condition];
  made[condition] = true;
  Dataset& out = datasets[condition];
  const auto start = std::chrono::steady_clock::now();
  testing::RealPairOptions options;  // 8000 keypoints, 0.06 degree gravity noise.
  std::uint64_t seed = 100 + 1000 * condition;
  double yaw_offset = 0;
  for (const char* name : kPanoramas) {
    std::vector<testing::RealPairSpec> specs;
    for (size_t k = 0; k < std::size(kYawsApartDeg); ++k) {
      const double yaw1 = std::fmod(yaw_offset + 72.0 * k, 360.0);  // Spread over the scenery.
      specs.push_back(
          {yaw1, kYawsApartDeg[k], condition == kDistorted ? kDistortedLambda : 0.0, seed++});
    }
    yaw_offset += 23;
    std::vector<RealPair> made_pairs;
    if (!testing::MakeRealPairs(testing::EquirectPanorama(name), specs, options, &made_pairs,
                                &out.error))
      return out;
    for (RealPair& pair : made_pairs) out.pairs.push_back(std::move(pair));
  }
  std::fprintf(stderr, "prepared %zu %s pairs in %.1f s\n", out.pairs.size(),
               ConditionName(condition),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return out;
}

struct Case {
  const char* solver;  // Expected minimal solver (PairGeometry::solver).
  CameraModel camera;
  bool use_gravity;
  int condition;
  // The minimal solver's model when it differs from camera (distortion from the least squares).
  std::optional<CameraModel> minimal_camera = std::nullopt;
  // Least squares with a distortion the minimal solver does not estimate.
  bool LambdaFromLeastSquares() const {
    return minimal_camera && !robust::HasDistortion(*minimal_camera) &&
           robust::HasDistortion(camera);
  }
  std::string Name() const {
    std::string suffix;
    if (LambdaFromLeastSquares()) {
      suffix = "+lambda_ls";
    } else if (minimal_camera) {
      suffix = std::string("+") + robust::CameraModelName(camera) + "_ls";
    }
    // Without gravity one solver may serve several camera models (h5l, h6l12).
    const std::string camera_name =
        use_gravity ? "" : std::string("/no_gravity_") + robust::CameraModelName(camera);
    return std::string("pairwise/") + solver + suffix + camera_name + "/" +
           ConditionName(condition);
  }
  // The table's solver column: the non-gravity rows name the camera model (one solver may serve
  // several).
  std::string Label(const std::string& reported_solver) const {
    std::string label = reported_solver;
    if (!use_gravity)
      label += std::string(" (no gravity, ") + robust::CameraModelName(camera) + ")";
    if (LambdaFromLeastSquares()) label += " + lambda least squares";
    return label;
  }
  // The H1f(G) targets: 1-point focal samples, with the distortion refined when present.
  bool IsH1fTarget() const {
    return use_gravity &&
           (condition == kUndistorted ? camera == CameraModel::kFocal : minimal_camera.has_value());
  }
};

const std::vector<Case>& Cases() {
  static const std::vector<Case> cases = {
      {"h1_gravity", CameraModel::kCalibrated, true, kUndistorted},
      {"h1f_gravity", CameraModel::kFocal, true, kUndistorted},
      {"h2f12_gravity", CameraModel::kVaryingFocal, true, kUndistorted},
      // Without gravity (issue 7's baselines; h4 is the fallback of a calibrated pair without a
      // known focal, which these pairs have).
      {"h2", CameraModel::kCalibrated, false, kUndistorted},
      {"h2f", CameraModel::kFocal, false, kUndistorted},
      {"h3f12", CameraModel::kVaryingFocal, false, kUndistorted},
      {"h1f_gravity", CameraModel::kFocal, true, kDistorted},
      {"h1f_gravity", CameraModel::kFocalDistortion, true, kDistorted, CameraModel::kFocal},
      {"h1l_gravity", CameraModel::kDistortion, true, kDistorted},
      {"h2lf_gravity", CameraModel::kFocalDistortion, true, kDistorted},
      {"h3l12f12_gravity", CameraModel::kVarying, true, kDistorted},
      {"h5l", CameraModel::kDistortion, false, kDistorted},
      {"h3lf", CameraModel::kFocalDistortion, false, kDistorted},
      {"h5l", CameraModel::kFocalDistortion, false, kDistorted, CameraModel::kDistortion},
      {"h6l12", CameraModel::kFocalDistortion, false, kDistorted, CameraModel::kVarying},
      {"h6l12", CameraModel::kVarying, false, kDistorted},
      // Undistorted samples, lambda from the least squares.
      {"h2f", CameraModel::kFocalDistortion, false, kDistorted, CameraModel::kFocal},
      {"h3f12", CameraModel::kVarying, false, kDistorted, CameraModel::kVaryingFocal},
  };
  return cases;
}

// One timed call.
struct Call {
  double wall_s, cpu_s;
  double neighbourhood_s, sample_and_solve_s, score_s, local_optimization_s, polish_s;
};

// What the estimator said about one pair (deterministic: fixed seed), and its timed calls.
struct PairRecord {
  bool seen = false;
  bool success = false;
  std::string solver;
  robust::PairModel model;
  std::vector<char> inliers;
  int num_inliers = 0, iterations = 0, local_optimizations = 0;
  std::vector<Call> calls;
};

std::map<std::string, std::vector<PairRecord>>& Records() {
  static std::map<std::string, std::vector<PairRecord>> records;
  return records;
}

double ThreadCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

void BM_Pairwise(benchmark::State& state, const Case& c) {
  const Dataset& data = Pairs(c.condition);
  if (!data.error.empty() || data.pairs.empty()) {
    state.SkipWithError((data.error.empty() ? "no pairs" : data.error).c_str());
    return;
  }
  robust::PairOptions options;
  options.camera = c.camera;
  options.use_gravity = c.use_gravity;
  options.minimal_camera = c.minimal_camera;
  std::vector<PairRecord>& records = Records()[c.Name()];
  records.resize(data.pairs.size());
  size_t next = 0;
  for (auto _ : state) {
    const size_t index = next++ % data.pairs.size();
    const RealPair& pair = data.pairs[index];
    const double cpu0 = ThreadCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    const PairGeometry g = robust::EstimatePairGeometry(pair.data, options);
    const auto t1 = std::chrono::steady_clock::now();
    const double cpu1 = ThreadCpuSeconds();
    benchmark::DoNotOptimize(g.model);
    const double wall = std::chrono::duration<double>(t1 - t0).count();
    state.SetIterationTime(wall);
    PairRecord& r = records[index];
    r.calls.push_back({wall, cpu1 - cpu0, g.neighbourhood_s, g.timings.sample_and_solve_s,
                       g.timings.score_s, g.timings.local_optimization_s, g.timings.polish_s});
    if (!r.seen) {
      r.seen = true;
      r.success = g.success;
      r.solver = g.solver;
      r.model = g.model;
      r.inliers = g.inliers;
      r.num_inliers = g.num_inliers;
      r.iterations = g.iterations;
      r.local_optimizations = g.local_optimizations;
    }
  }
}

// Median over a pair's calls of one field.
double MedianOfCalls(const PairRecord& r, double Call::*field) {
  std::vector<double> v;
  for (const Call& call : r.calls) v.push_back(call.*field);
  return Median(v);
}

// Mean of sqrt(SymmetricTransferError2) over the estimator's own inliers [px].
double OwnInlierError(const RealPair& pair, const PairRecord& r) {
  double sum = 0;
  int count = 0;
  for (size_t i = 0; i < r.inliers.size(); ++i) {
    if (!r.inliers[i]) continue;
    sum += std::sqrt(robust::SymmetricTransferError2(r.model, pair.data.scales, pair.data.x1[i],
                                                     pair.data.x2[i]));
    ++count;
  }
  return count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
}

// Fraction of the ground-truth inliers the estimator kept.
double Recall(const RealPair& pair, const PairRecord& r) {
  int kept = 0;
  for (size_t i = 0; i < r.inliers.size(); ++i) kept += r.inliers[i] && pair.truth_inliers[i];
  return pair.num_truth_inliers > 0 ? static_cast<double>(kept) / pair.num_truth_inliers : 0.0;
}

void PrintPairs() {
  for (int condition : {kUndistorted, kDistorted}) {
    bool used = false;
    for (const Case& c : Cases()) used |= c.condition == condition && Records().count(c.Name());
    if (!used) continue;
    const Dataset& data = Pairs(condition);
    std::printf("\n## %s pairs\n\n| pair | keypoints | matches | ground-truth inliers |\n",
                ConditionName(condition));
    std::printf("|---|---:|---:|---:|\n");
    for (const RealPair& p : data.pairs)
      std::printf("| %s | %d / %d | %zu | %d (%.1f %%) |\n", p.label.c_str(), p.keypoints[0],
                  p.keypoints[1], p.data.x1.size(), p.num_truth_inliers,
                  100.0 * p.num_truth_inliers / std::max<size_t>(p.data.x1.size(), 1));
  }
}

void PrintTables() {
  std::printf(
      "\n## Pairwise estimation on real pairs (medians over pairs; errors over pairs with a "
      "model; failure: no model, or ground-truth inliers' mean error > %.0f px)\n\n",
      kThresholdPx);
  std::printf(
      "| solver | condition | pairs | time/pair [ms] wall (cpu) | GT-inlier error [px] | "
      "focal error [%%] | failure rate | target (H1f(G)) | paper Table 2 (GC-RANSAC + H1f(G)) | "
      "lambda error | rotation error [deg] | GT inliers found [%%] | error on own inliers [px] "
      "| reported success |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|---|---|---:|---:|---:|---:|---:|\n");
  struct Stage {
    std::string name;
    double total, neighbourhood, solve, score, lo, polish;
    double share[5];
    double iterations, los;
  };
  std::vector<Stage> stages;
  for (const Case& c : Cases()) {
    const auto it = Records().find(c.Name());
    if (it == Records().end()) continue;
    const std::vector<PairRecord>& records = it->second;
    const Dataset& data = Pairs(c.condition);
    std::vector<double> wall, cpu, transfer, own, recall, focal, lambda, rotation, iterations, los;
    std::vector<double> neighbourhood, solve, score, lo, polish;
    double sums[6] = {0, 0, 0, 0, 0, 0};
    int failures = 0, pairs = 0, reported = 0;
    std::string solver_name = c.solver;
    for (size_t i = 0; i < records.size(); ++i) {
      const PairRecord& r = records[i];
      if (!r.seen) continue;
      ++pairs;
      if (r.solver != c.solver) solver_name = r.solver + " (expected " + c.solver + ")";
      wall.push_back(MedianOfCalls(r, &Call::wall_s));
      cpu.push_back(MedianOfCalls(r, &Call::cpu_s));
      neighbourhood.push_back(MedianOfCalls(r, &Call::neighbourhood_s));
      solve.push_back(MedianOfCalls(r, &Call::sample_and_solve_s));
      score.push_back(MedianOfCalls(r, &Call::score_s));
      lo.push_back(MedianOfCalls(r, &Call::local_optimization_s));
      polish.push_back(MedianOfCalls(r, &Call::polish_s));
      for (const Call& call : r.calls) {
        sums[0] += call.wall_s;
        sums[1] += call.neighbourhood_s;
        sums[2] += call.sample_and_solve_s;
        sums[3] += call.score_s;
        sums[4] += call.local_optimization_s;
        sums[5] += call.polish_s;
      }
      iterations.push_back(r.iterations);
      los.push_back(r.local_optimizations);
      if (!r.success) {
        ++failures;
        continue;
      }
      ++reported;
      const testing::PairErrors e = testing::EvaluateModel(data.pairs[i], r.model);
      if (!(e.transfer_px <= kThresholdPx)) ++failures;
      transfer.push_back(e.transfer_px);
      own.push_back(OwnInlierError(data.pairs[i], r));
      recall.push_back(100 * Recall(data.pairs[i], r));
      focal.push_back(100 * e.focal_rel);
      lambda.push_back(e.lambda_abs);
      rotation.push_back(e.rotation_deg);
    }
    if (pairs == 0) continue;
    const std::string solver = c.Label(solver_name);
    const bool h1f = c.IsH1fTarget();
    const char* target = !h1f                          ? "-"
                         : c.condition == kUndistorted ? "<= 1 ms, <= 0.7 px, <= 0.2 %"
                                                       : "<= 1 ms, <= 1.5 px, <= 0.2 %";
    const char* paper = !h1f                          ? "-"
                        : c.condition == kUndistorted ? "7.8 ms, 0.7 px"
                                                      : "16.5 ms, 2.4 px";
    std::printf(
        "| %s | %s | %d | %.3f (%.3f) | %.3f | %.3f | %.0f %% (%d/%d) | %s | %s | %.4f | %.4f | "
        "%.1f | %.3f | %d/%d |\n",
        solver.c_str(), ConditionName(c.condition), pairs, 1e3 * Median(wall), 1e3 * Median(cpu),
        Median(transfer), Median(focal), 100.0 * failures / pairs, failures, pairs, target, paper,
        Median(lambda), Median(rotation), Median(recall), Median(own), reported, pairs);
    Stage s;
    s.name = solver + " / " + ConditionName(c.condition);
    s.total = Median(wall);
    s.neighbourhood = Median(neighbourhood);
    s.solve = Median(solve);
    s.score = Median(score);
    s.lo = Median(lo);
    s.polish = Median(polish);
    for (int k = 0; k < 5; ++k) s.share[k] = sums[0] > 0 ? 100 * sums[k + 1] / sums[0] : 0;
    s.iterations = Median(iterations);
    s.los = Median(los);
    stages.push_back(s);
  }

  std::printf(
      "\n## Stages of EstimatePairGeometry (median per pair [ms]; share of the summed wall time "
      "[%%])\n\n");
  std::printf(
      "| solver / condition | total | neighbourhood graph | sample + solve | score | local "
      "optimisation | polish | other | iterations | LO runs |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (const Stage& s : stages) {
    const double other = 100 - (s.share[0] + s.share[1] + s.share[2] + s.share[3] + s.share[4]);
    std::printf(
        "| %s | %.3f | %.3f (%.0f %%) | %.3f (%.0f %%) | %.3f (%.0f %%) | %.3f (%.0f %%) | %.3f "
        "(%.0f %%) | %.0f %% | %.0f | %.0f |\n",
        s.name.c_str(), 1e3 * s.total, 1e3 * s.neighbourhood, s.share[0], 1e3 * s.solve, s.share[1],
        1e3 * s.score, s.share[2], 1e3 * s.lo, s.share[3], 1e3 * s.polish, s.share[4], other,
        s.iterations, s.los);
  }
}

}  // namespace
}  // namespace plumb

int main(int argc, char** argv) {
  using plumb::Case;
  std::vector<plumb::bench::Target> targets;
  for (const Case& c : plumb::Cases()) {
    benchmark::RegisterBenchmark(c.Name().c_str(), plumb::BM_Pairwise, c)
        ->Iterations(plumb::kPairsPerCondition)  // One repetition visits every pair once.
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond);
    const bool h1f = c.IsH1fTarget();
    // Google Benchmark's run name carries the fixed iteration count and the manual timing.
    const std::string run_name =
        c.Name() + "/iterations:" + std::to_string(plumb::kPairsPerCondition) + "/manual_time";
    targets.push_back({run_name, h1f ? 1.0 : 0.0,
                       h1f ? (c.condition == plumb::kUndistorted
                                  ? "mean over pairs; paper Table 2: 7.8 ms (GC-RANSAC + H1f(G))"
                                  : "mean over pairs; paper Table 2: 16.5 ms (GC-RANSAC + H1f(G))")
                           : "mean over pairs",
                       /*real_time=*/true});
  }
  const int status = plumb::bench::RunWithTargets(
      argc, argv, "EstimatePairGeometry per real pair, mean over pairs, ms", targets);
  if (!plumb::Records().empty()) {
    plumb::PrintPairs();
    plumb::PrintTables();
  }
  return status;
}
