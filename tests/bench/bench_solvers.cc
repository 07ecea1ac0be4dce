// ns per call of each minimal solver on problems of the paper's Sec. 4.1 set-up (yaw uniform in
// [-180, 180], roll and pitch up to 30 degrees), made beforehand: noise-free (BenchSolver, what the
// paper and the authors' code were timed on) and with 1 px noise and views at least 10 degrees
// apart (BenchSolverNoisy, a RANSAC sample's lot: there the over-determined solvers refine every
// feasible root, which an exact solution does not need).
#include <benchmark/benchmark.h>

#include <vector>

#include "tests/bench/bench_table.h"
#include "tests/support/solver_battery.h"

namespace plumb::testing {
namespace {

const std::vector<SyntheticPair>& Problems(GravitySolver solver, bool noisy) {
  static std::vector<SyntheticPair> problems[2][6];
  std::vector<SyntheticPair>& list = problems[noisy][static_cast<int>(solver)];
  if (list.empty()) {
    std::mt19937_64 rng(2026);
    SyntheticPairOptions base;
    if (noisy) {
      base.pixel_noise_px = 1.0;
      base.min_relative_yaw_deg = 10.0;
    }
    for (int p = 0; p < 1024; ++p) {
      SyntheticPairOptions o = ProblemOptionsFor(solver, base, rng);
      o.num_points = 3;
      list.push_back(MakeSyntheticPair(o, rng));
    }
  }
  return list;
}

void Run(benchmark::State& state, GravitySolver solver, bool noisy) {
  const std::vector<SyntheticPair>& problems = Problems(solver, noisy);
  StitchModels models;
  size_t i = 0;
  long solutions = 0;
  for (auto _ : state) {
    solutions += RunGravitySolver(solver, problems[i], 0, &models);
    benchmark::DoNotOptimize(models);
    i = (i + 1) & 1023;
  }
  state.counters["solutions_per_call"] =
      benchmark::Counter(static_cast<double>(solutions) / state.iterations());
}
void BenchSolver(benchmark::State& state, GravitySolver solver) { Run(state, solver, false); }
void BenchSolverNoisy(benchmark::State& state, GravitySolver solver) { Run(state, solver, true); }

BENCHMARK_CAPTURE(BenchSolver, h1_gravity, GravitySolver::kH1);
BENCHMARK_CAPTURE(BenchSolver, h1f_gravity, GravitySolver::kH1f);
BENCHMARK_CAPTURE(BenchSolver, h1l_gravity, GravitySolver::kH1l);
BENCHMARK_CAPTURE(BenchSolver, h2lf_gravity, GravitySolver::kH2lf);
BENCHMARK_CAPTURE(BenchSolver, h2f12_gravity, GravitySolver::kH2f12);
BENCHMARK_CAPTURE(BenchSolver, h3l12f12_gravity, GravitySolver::kH3l12f12);
BENCHMARK_CAPTURE(BenchSolverNoisy, h1_gravity, GravitySolver::kH1);
BENCHMARK_CAPTURE(BenchSolverNoisy, h1f_gravity, GravitySolver::kH1f);
BENCHMARK_CAPTURE(BenchSolverNoisy, h1l_gravity, GravitySolver::kH1l);
BENCHMARK_CAPTURE(BenchSolverNoisy, h2lf_gravity, GravitySolver::kH2lf);
BENCHMARK_CAPTURE(BenchSolverNoisy, h2f12_gravity, GravitySolver::kH2f12);
BENCHMARK_CAPTURE(BenchSolverNoisy, h3l12f12_gravity, GravitySolver::kH3l12f12);

}  // namespace
}  // namespace plumb::testing

int main(int argc, char** argv) {
  using plumb::bench::Target;
  return plumb::bench::RunWithTargets(
      argc, argv, "Gravity minimal solvers, ns per call",
      {{"BenchSolver/h1_gravity", 300, "paper 4,000"},
       {"BenchSolver/h1f_gravity", 300, "paper 5,000; authors' code here 400"},
       {"BenchSolver/h1l_gravity", 300, "paper 5,000; authors' code here 5,900"},
       {"BenchSolver/h2lf_gravity", 1000, "paper 5,000; authors' code here 1,550"},
       {"BenchSolver/h2f12_gravity", 1000, "authors' code here 410"},
       {"BenchSolver/h3l12f12_gravity", 3000, "authors' code here 5,900"},
       {"BenchSolverNoisy/h1_gravity", 300, "1 px noise"},
       {"BenchSolverNoisy/h1f_gravity", 300, "1 px noise"},
       {"BenchSolverNoisy/h1l_gravity", 300, "1 px noise"},
       {"BenchSolverNoisy/h2lf_gravity", 1000, "1 px noise, feasible roots refined"},
       {"BenchSolverNoisy/h2f12_gravity", 1000, "1 px noise, feasible roots refined"},
       {"BenchSolverNoisy/h3l12f12_gravity", 3000, "1 px noise, feasible roots refined"}});
}
