// One robust-estimation loop for every model plumb fits: uniform or PROSAC sampling, MSAC
// scoring with early bail-out, adaptive termination, GC-RANSAC-style local optimisation (spatial
// coherence graph-cut labelling, then least squares in the model's own parameters, then least
// squares iterated at a threshold shrinking to the inlier threshold) and a final polish on all
// inliers (least squares on a subsample of them, then one step on all).
//
// Estimator concept (see lib/robust/pair_estimator.h for the one plumb uses):
//   using Model = ...;
//   int NumData() const;
//   int SampleSize() const;
//   int Solve(const int* sample, Model* models, int capacity) const;  // Minimal solutions.
//   // Squared errors [px^2] of data [begin, begin + count) into errors[0 .. count): batched, so
//   // that an estimator can score many data at once in SIMD registers.
//   void SquaredErrors(const Model& model, int begin, int count, double* errors) const;
//   bool Refine(const int* indices, int count, Model* model) const;   // Least squares (LO).
//   bool Polish(const int* indices, int count, Model* model) const;   // Final least squares.
//   bool PolishStep(const int* indices, int count, Model* model) const;  // One step of Polish.
//   const NeighbourGraph* Neighbours() const;  // Correspondence graph, or nullptr for no
//   graph-cut.
#pragma once

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "lib/robust/graph_cut.h"
#include "lib/robust/neighbourhood.h"

namespace plumb::robust {

enum class Sampler { kUniform, kProsac };

struct RansacOptions {
  double threshold_px = 3.0;  // Inlier threshold on the symmetric transfer error [px].
  double confidence = 0.99;   // Adaptive termination confidence.
  int max_iterations = 10000;
  int min_iterations = 1;
  Sampler sampler = Sampler::kProsac;  // PROSAC needs the data ordered best first.
  bool local_optimization = true;
  double spatial_coherence = 0.975;  // Graph-cut smoothness weight relative to the unary terms.
  // Graph-cut + least-squares rounds per new best model. One: further rounds refit what the
  // polish's re-selection refits anyway (same models on the real pairs, 25 % less time).
  int max_lo_rounds = 1;
  int lo_max_points = 256;  // Least squares inside LO uses at most this many inliers.
  // Then least squares iterated from the best model, each on the inliers of the last fit at a
  // threshold that shrinks from lo_threshold_multiplier times threshold_px to threshold_px in
  // lo_shrink_steps fits (Lebeda, Matas and Chum, BMVC 2012). A minimal model can be well off in
  // a poorly determined unknown (a focal from one point of a level view) and still keep a band
  // of the matches; least squares on those alone stays in the band, the wider threshold lets
  // the rest pull it out. Level captures, 501 real pairs: H1f(G) 494 -> 499 right models.
  double lo_threshold_multiplier = 3.0;
  int lo_shrink_steps = 4;  // 0: no iterated least squares.
  // They run only when the matches within the widest threshold outnumber the inliers by more
  // than this fraction: 3 in 4 LO runs on bench_pairwise's pairs do not (on its undistorted
  // pairs those gain less than 3 % from the fits), which cost about 0.07 ms each.
  double lo_shrink_min_gain = 0.05;
  int polish_rounds = 3;        // Final re-selection + least squares on all inliers.
  int polish_max_points = 256;  // The polish's least squares use at most this many inliers.
  std::uint64_t seed = 1;

  // Empty when valid, else what is wrong.
  std::string Check() const;
};

struct RansacTimings {
  double sample_and_solve_s = 0;
  double score_s = 0;
  double local_optimization_s = 0;
  double polish_s = 0;
};

template <class Model>
struct RansacResult {
  bool success = false;
  std::string failure;  // Why, when !success.
  Model model{};
  std::vector<char> inliers;
  int num_inliers = 0;
  int iterations = 0;
  int local_optimizations = 0;
  RansacTimings timings;
};

// Iterations needed so that an all-inlier sample was drawn with the given confidence.
int RequiredIterations(double inlier_ratio, int sample_size, double confidence, int max_iterations);

// PROSAC (Chum & Matas, CVPR 2005): samples from a growing prefix of quality-ordered data.
class ProsacSampler {
 public:
  ProsacSampler(int num_data, int sample_size, std::uint64_t seed);
  // Draws sample_size distinct indices into sample.
  void Draw(int* sample);

 private:
  int num_data_, m_;
  std::mt19937_64 rng_;
  int n_;          // Current prefix size.
  double T_n_;     // Expected samples from the prefix n.
  int T_n_prime_;  // Iteration at which the prefix grows.
  int t_ = 0;
};

class UniformSampler {
 public:
  UniformSampler(int num_data, int sample_size, std::uint64_t seed)
      : num_data_(num_data), m_(sample_size), rng_(seed) {}
  void Draw(int* sample);

 private:
  int num_data_, m_;
  std::mt19937_64 rng_;
};

namespace internal {

using Clock = std::chrono::steady_clock;
inline double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// Data scored per batch by Score: large enough for SIMD, small enough to bail out early.
constexpr int kScoreBatch = 128;

// MSAC score (lower is better): sum of min(e^2, t^2); stops once it exceeds bail_out (checked
// after each batch of data).
template <class Estimator, class Model>
double Score(const Estimator& estimator, const Model& model, double t2, double bail_out,
             int* num_inliers) {
  double score = 0;
  int inliers = 0;
  const int n = estimator.NumData();
  double errors[kScoreBatch];
  for (int begin = 0; begin < n && score <= bail_out; begin += kScoreBatch) {
    const int count = std::min(kScoreBatch, n - begin);
    estimator.SquaredErrors(model, begin, count, errors);
    for (int k = 0; k < count; ++k) {
      const bool inlier = errors[k] < t2;
      score += inlier ? errors[k] : t2;
      inliers += inlier;
    }
  }
  *num_inliers = inliers;
  return score;
}

// The MSAC score without bail-out, keeping every squared error: the labelling and the inlier
// selection of the next round then need no second pass over the data.
template <class Estimator, class Model>
double ScoreAll(const Estimator& estimator, const Model& model, double t2,
                std::vector<double>* errors, int* num_inliers) {
  const int n = estimator.NumData();
  errors->resize(n);
  estimator.SquaredErrors(model, 0, n, errors->data());
  double score = 0;
  int inliers = 0;
  for (const double e2 : *errors) {
    const bool inlier = e2 < t2;
    score += inlier ? e2 : t2;
    inliers += inlier;
  }
  *num_inliers = inliers;
  return score;
}

inline void InlierIndices(const std::vector<double>& errors, double t2, std::vector<int>* indices) {
  indices->clear();
  for (int i = 0; i < static_cast<int>(errors.size()); ++i)
    if (errors[i] < t2) indices->push_back(i);
}

// The threshold multiplier of step `step` of local optimisation's iterated least squares: from
// lo_threshold_multiplier down to 1 in equal decrements.
inline double ShrinkingMultiplier(const RansacOptions& options, int step) {
  if (options.lo_shrink_steps <= 1) return 1.0;
  return options.lo_threshold_multiplier -
         step * (options.lo_threshold_multiplier - 1.0) / (options.lo_shrink_steps - 1);
}

// Evenly spaced subset of at most max_points indices (deterministic).
inline void Thin(std::vector<int>* indices, int max_points) {
  const int n = static_cast<int>(indices->size());
  if (n <= max_points) return;
  for (int k = 0; k < max_points; ++k)
    (*indices)[k] = (*indices)[static_cast<long>(k) * n / max_points];
  indices->resize(max_points);
}

}  // namespace internal

template <class Estimator>
RansacResult<typename Estimator::Model> EstimateRobust(const Estimator& estimator,
                                                       const RansacOptions& options) {
  using Model = typename Estimator::Model;
  using internal::Clock;
  RansacResult<Model> result;
  const int n = estimator.NumData();
  const int m = estimator.SampleSize();
  if (n < m) {
    result.failure =
        "too few matches: " + std::to_string(n) + " for a sample of " + std::to_string(m);
    return result;
  }
  const double t2 = options.threshold_px * options.threshold_px;
  constexpr int kCapacity = 16;
  Model models[kCapacity];
  int sample[16];
  ProsacSampler prosac(n, m, options.seed);
  UniformSampler uniform(n, m, options.seed);

  double best_score = t2 * n + 1;
  int best_inliers = 0;
  Model best{};
  bool have_best = false;
  int needed = options.max_iterations;
  std::vector<int> indices;
  // Squared errors of every datum under the best model (valid when best_errors_valid), and of a
  // candidate being tried.
  std::vector<double> best_errors, candidate_errors;
  bool best_errors_valid = false;
  std::vector<double> cost_in, cost_out;
  std::vector<char> labels;
  GraphCutWorkspace workspace;

  // Tries candidate against the best: scored on all data, kept (with its errors) when better.
  const auto try_candidate = [&](const Model& candidate) {
    int candidate_inliers;
    const double candidate_score =
        internal::ScoreAll(estimator, candidate, t2, &candidate_errors, &candidate_inliers);
    if (candidate_score >= best_score) return false;
    best = candidate;
    best_score = candidate_score;
    best_inliers = candidate_inliers;
    best_errors.swap(candidate_errors);
    return true;
  };

  // Graph-cut labelling and least squares around a new best model; keeps what improves the score.
  const auto local_optimize = [&]() {
    ++result.local_optimizations;
    if (!best_errors_valid) {
      int inliers;
      internal::ScoreAll(estimator, best, t2, &best_errors, &inliers);
      best_errors_valid = true;
    }
    const NeighbourGraph* graph = estimator.Neighbours();
    for (int round = 0; round < options.max_lo_rounds; ++round) {
      if (graph != nullptr && options.spatial_coherence > 0) {
        cost_in.resize(n);
        cost_out.resize(n);
        GcRansacUnaries(best_errors.data(), n, options.threshold_px, cost_in.data(),
                        cost_out.data());
        LabelByGraphCut(*graph, cost_in.data(), cost_out.data(), options.spatial_coherence,
                        &workspace, &labels);
        indices.clear();
        for (int i = 0; i < n; ++i)
          if (labels[i]) indices.push_back(i);
      } else {
        internal::InlierIndices(best_errors, t2, &indices);
      }
      if (static_cast<int>(indices.size()) <= m) break;
      internal::Thin(&indices, options.lo_max_points);
      Model candidate = best;
      if (!estimator.Refine(indices.data(), static_cast<int>(indices.size()), &candidate)) break;
      const int inliers_before = best_inliers;
      if (!try_candidate(candidate)) break;
      // The consensus did not grow: another round would refit about the same points.
      if (best_inliers == inliers_before) break;
    }
    if (options.lo_shrink_steps == 0) return;
    // Widening the threshold must gain a good many matches, or the first fit would refit about
    // the points just fitted.
    const double k0 = internal::ShrinkingMultiplier(options, 0);
    int wide = 0;
    for (const double e2 : best_errors) wide += e2 < k0 * k0 * t2;
    if (wide <= (1.0 + options.lo_shrink_min_gain) * best_inliers) return;
    // Each fit is scored like any candidate; the path goes on from the last fit even when it did
    // not beat the best, as the threshold still has to shrink. Scoring leaves the fit's errors in
    // best_errors when it is kept, in candidate_errors when not.
    Model current = best;
    const std::vector<double>* current_errors = &best_errors;
    for (int step = 0; step < options.lo_shrink_steps; ++step) {
      const double k = internal::ShrinkingMultiplier(options, step);
      internal::InlierIndices(*current_errors, k * k * t2, &indices);
      if (static_cast<int>(indices.size()) <= m) return;
      internal::Thin(&indices, options.lo_max_points);
      if (!estimator.Refine(indices.data(), static_cast<int>(indices.size()), &current)) return;
      current_errors = try_candidate(current) ? &best_errors : &candidate_errors;
    }
  };

  int iteration = 0;
  for (; iteration < std::min(needed, options.max_iterations) || iteration < options.min_iterations;
       ++iteration) {
    auto t0 = Clock::now();
    if (options.sampler == Sampler::kProsac) {
      prosac.Draw(sample);
    } else {
      uniform.Draw(sample);
    }
    const int num_models = estimator.Solve(sample, models, kCapacity);
    auto t1 = Clock::now();
    result.timings.sample_and_solve_s += internal::Seconds(t0, t1);
    for (int k = 0; k < num_models; ++k) {
      int inliers;
      const double score = internal::Score(estimator, models[k], t2, best_score, &inliers);
      if (score >= best_score || inliers < m) continue;
      best_score = score;
      best_inliers = inliers;
      best = models[k];
      best_errors_valid = false;
      have_best = true;
      auto t2_start = Clock::now();
      result.timings.score_s += internal::Seconds(t1, t2_start);
      if (options.local_optimization) local_optimize();
      t1 = Clock::now();
      result.timings.local_optimization_s += internal::Seconds(t2_start, t1);
      needed = RequiredIterations(static_cast<double>(best_inliers) / n, m, options.confidence,
                                  options.max_iterations);
    }
    result.timings.score_s += internal::Seconds(t1, Clock::now());
  }
  result.iterations = iteration;
  if (!have_best) {
    result.failure = "no consensus: no minimal sample gave a model with " + std::to_string(m) +
                     " or more inliers";
    return result;
  }

  // Polish: least squares on (at most polish_max_points of) all inliers, re-selected after each
  // solve until they settle.
  auto t0 = Clock::now();
  if (!best_errors_valid) {
    int inliers;
    internal::ScoreAll(estimator, best, t2, &best_errors, &inliers);
  }
  std::vector<int> previous;
  for (int round = 0; round < options.polish_rounds; ++round) {
    internal::InlierIndices(best_errors, t2, &indices);
    if (static_cast<int>(indices.size()) <= m || indices == previous) break;
    previous = indices;
    internal::Thin(&indices, options.polish_max_points);
    Model candidate = best;
    if (!estimator.Polish(indices.data(), static_cast<int>(indices.size()), &candidate)) break;
    if (!try_candidate(candidate)) break;
  }
  // A fit on a subsample is within noise of the one on all inliers, so one step gets there.
  internal::InlierIndices(best_errors, t2, &indices);
  if (static_cast<int>(indices.size()) > options.polish_max_points) {
    Model candidate = best;
    if (estimator.PolishStep(indices.data(), static_cast<int>(indices.size()), &candidate))
      try_candidate(candidate);
  }
  result.timings.polish_s = internal::Seconds(t0, Clock::now());

  result.model = best;
  result.inliers.assign(n, 0);
  int count = 0;
  for (int i = 0; i < n; ++i) {
    if (best_errors[i] < t2) {
      result.inliers[i] = 1;
      ++count;
    }
  }
  result.num_inliers = count;
  result.success = count > m;
  if (!result.success) result.failure = "no consensus: the best model keeps too few inliers";
  return result;
}

}  // namespace plumb::robust
