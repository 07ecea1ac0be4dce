// ns per call of the non-gravity baselines: h4 on minimal samples, its least squares refinement on
// 200 points, the focal extraction, and the minimal solvers h2, h2f, h3f12, h5l, h6l12 (and
// h6l12's least squares on 200 points), on noise-free problems of the paper's Sec. 4.1 set-up
// (yaw up to 45 degrees, roll and pitch up to 30; lambda = -0.4 for the distortion solvers).
// Problems are made beforehand.
#include <benchmark/benchmark.h>

#include <vector>

#include "solvers/h2.h"
#include "solvers/h2f.h"
#include "solvers/h3f12.h"
#include "solvers/h3lf.h"
#include "solvers/h4.h"
#include "solvers/h5l.h"
#include "solvers/h6l12.h"
#include "tests/bench/bench_table.h"
#include "tests/support/synthetic.h"

namespace plumb::testing {
namespace {

constexpr int kProblems = 1024;  // A power of two: the index wraps with a mask.

struct Problem {
  SyntheticPair pair;
  Mat3 H_2_from_1;  // h4_least_squares of the pair, for the extraction benchmarks.
};

const std::vector<Problem>& Problems() {
  static const std::vector<Problem> problems = [] {
    std::vector<Problem> list;
    std::mt19937_64 rng(2027);
    for (int p = 0; p < kProblems; ++p) {
      SyntheticPairOptions o;
      o.f2_px = p % 2 ? 1000.0 : 1300.0;
      Problem problem{MakeSyntheticPair(o, rng), Mat3::Identity()};
      h4_least_squares(problem.pair.x1.data(), problem.pair.x2.data(),
                       static_cast<int>(problem.pair.x1.size()), &problem.H_2_from_1);
      list.push_back(problem);
    }
    return list;
  }();
  return problems;
}

void BenchH4(benchmark::State& state) {
  const std::vector<Problem>& problems = Problems();
  Mat3 H;
  size_t i = 0;
  long solutions = 0;
  for (auto _ : state) {
    solutions += h4(problems[i].pair.x1.data(), problems[i].pair.x2.data(), &H);
    benchmark::DoNotOptimize(H);
    i = (i + 1) & (kProblems - 1);
  }
  state.counters["solutions_per_call"] =
      benchmark::Counter(static_cast<double>(solutions) / state.iterations());
}

void BenchH4LeastSquares200(benchmark::State& state) {
  const std::vector<Problem>& problems = Problems();
  Mat3 H;
  size_t i = 0;
  for (auto _ : state) {
    const SyntheticPair& pair = problems[i].pair;
    benchmark::DoNotOptimize(
        h4_least_squares(pair.x1.data(), pair.x2.data(), static_cast<int>(pair.x1.size()), &H));
    benchmark::DoNotOptimize(H);
    i = (i + 1) & (kProblems - 1);
  }
}

void BenchFocalFromRotationHomography(benchmark::State& state) {
  const std::vector<Problem>& problems = Problems();
  double f = 0;
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(FocalFromRotationHomography(problems[i].H_2_from_1, &f));
    benchmark::DoNotOptimize(f);
    i = (i + 1) & (kProblems - 1);
  }
}

void BenchFocalsFromRotationHomography(benchmark::State& state) {
  const std::vector<Problem>& problems = Problems();
  double f1 = 0, f2 = 0;
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(FocalsFromRotationHomography(problems[i].H_2_from_1, &f1, &f2));
    benchmark::DoNotOptimize(f1);
    benchmark::DoNotOptimize(f2);
    i = (i + 1) & (kProblems - 1);
  }
}

void BenchRotationFromHomography(benchmark::State& state) {
  const std::vector<Problem>& problems = Problems();
  Mat3 R;
  size_t i = 0;
  for (auto _ : state) {
    const Problem& p = problems[i];
    benchmark::DoNotOptimize(RotationFromHomography(p.H_2_from_1, p.pair.f1, p.pair.f2, &R));
    benchmark::DoNotOptimize(R);
    i = (i + 1) & (kProblems - 1);
  }
}

// Distorted problems for the lambda solvers: one lambda for h5l, two for h6l12.
const std::vector<SyntheticPair>& DistortedProblems() {
  static const std::vector<SyntheticPair> problems = [] {
    std::vector<SyntheticPair> list;
    std::mt19937_64 rng(2028);
    for (int p = 0; p < kProblems; ++p) {
      SyntheticPairOptions o;
      o.lambda1 = -0.4;
      o.lambda2 = p % 2 ? -0.4 : -0.2;
      list.push_back(MakeSyntheticPair(o, rng));
    }
    return list;
  }();
  return problems;
}

// Runs solve(pair, &models) over the problems, counting solutions.
template <typename Solve>
void RunMinimal(benchmark::State& state, const std::vector<SyntheticPair>& pairs, Solve solve) {
  StitchModels models;
  size_t i = 0;
  long solutions = 0;
  for (auto _ : state) {
    solutions += solve(pairs[i], &models);
    benchmark::DoNotOptimize(models);
    i = (i + 1) & (kProblems - 1);
  }
  state.counters["solutions_per_call"] =
      benchmark::Counter(static_cast<double>(solutions) / state.iterations());
}

// The undistorted pairs of Problems() as a plain list (made once).
const std::vector<SyntheticPair>& UndistortedPairs() {
  static const std::vector<SyntheticPair> pairs = [] {
    std::vector<SyntheticPair> list;
    for (const Problem& p : Problems()) list.push_back(p.pair);
    return list;
  }();
  return pairs;
}

void BenchH2(benchmark::State& state) {
  RunMinimal(state, UndistortedPairs(), [](const SyntheticPair& p, StitchModels* out) {
    return h2(p.f1, p.f2, p.x1.data(), p.x2.data(), out);
  });
}

void BenchH2f(benchmark::State& state) {
  RunMinimal(state, UndistortedPairs(), [](const SyntheticPair& p, StitchModels* out) {
    return h2f(p.x1.data(), p.x2.data(), out);
  });
}

void BenchH3f12(benchmark::State& state) {
  RunMinimal(state, UndistortedPairs(), [](const SyntheticPair& p, StitchModels* out) {
    return h3f12(p.x1.data(), p.x2.data(), out);
  });
}

void BenchH5l(benchmark::State& state) {
  RunMinimal(state, DistortedProblems(), [](const SyntheticPair& p, StitchModels* out) {
    return h5l(p.prior.distortion_scale_px, p.x1.data(), p.x2.data(), out);
  });
}

void BenchH3lf(benchmark::State& state) {
  RunMinimal(state, DistortedProblems(), [](const SyntheticPair& p, StitchModels* out) {
    return h3lf(p.prior.distortion_scale_px, p.x1.data(), p.x2.data(), out);
  });
}

void BenchH6l12(benchmark::State& state) {
  RunMinimal(state, DistortedProblems(), [](const SyntheticPair& p, StitchModels* out) {
    return h6l12(p.prior.distortion_scale_px, p.prior.Scale2(), p.x1.data(), p.x2.data(), 6, out);
  });
}

void BenchH6l12LeastSquares200(benchmark::State& state) {
  RunMinimal(state, DistortedProblems(), [](const SyntheticPair& p, StitchModels* out) {
    return h6l12(p.prior.distortion_scale_px, p.prior.Scale2(), p.x1.data(), p.x2.data(),
                 static_cast<int>(p.x1.size()), out);
  });
}

BENCHMARK(BenchH4)->Name("h4");
BENCHMARK(BenchH4LeastSquares200)->Name("h4_least_squares_200");
BENCHMARK(BenchFocalFromRotationHomography)->Name("FocalFromRotationHomography");
BENCHMARK(BenchFocalsFromRotationHomography)->Name("FocalsFromRotationHomography");
BENCHMARK(BenchRotationFromHomography)->Name("RotationFromHomography");
BENCHMARK(BenchH2)->Name("h2");
BENCHMARK(BenchH2f)->Name("h2f");
BENCHMARK(BenchH3f12)->Name("h3f12");
BENCHMARK(BenchH5l)->Name("h5l");
BENCHMARK(BenchH3lf)->Name("h3lf");
BENCHMARK(BenchH6l12)->Name("h6l12");
BENCHMARK(BenchH6l12LeastSquares200)->Name("h6l12_least_squares_200");

}  // namespace
}  // namespace plumb::testing

int main(int argc, char** argv) {
  return plumb::bench::RunWithTargets(
      argc, argv, "Non-gravity baselines, ns per call",
      {{"h4", 1000, "paper 8,000"},
       {"h4_least_squares_200", 0, "non-minimal refinement, 200 points"},
       {"FocalFromRotationHomography", 0, "common focal"},
       {"FocalsFromRotationHomography", 0, "two focals"},
       {"RotationFromHomography", 0, "SVD projection"},
       {"h2", 6000, "paper 6,000 (Sec. 4.3)"},
       {"h2f", 6000, "paper 6,000 (Sec. 4.3)"},
       {"h3f12", 0, "paper: in its supplement only"},
       {"h5l", 40000, "paper 40,000 (Sec. 4.3)"},
       {"h3lf", 80000, "paper 80,000 (Sec. 4.3)"},
       {"h6l12", 0, "paper: in its supplement only"},
       {"h6l12_least_squares_200", 0, "non-minimal refinement, 200 points"}});
}
