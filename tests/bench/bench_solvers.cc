// ns per call of each minimal solver on problems of the paper's Sec. 4.1 set-up (yaw uniform in
// [-180, 180], roll and pitch up to 30 degrees), made beforehand: noise-free (BenchSolver, what the
// paper and the authors' code were timed on) and with 1 px noise and views at least 10 degrees
// apart (BenchSolverNoisy, a RANSAC sample's lot: there the over-determined solvers refine every
// feasible root, which an exact solution does not need).
#include <benchmark/benchmark.h>

#include <string>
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

// Each solver, its target and what the target is measured against (the figures).
struct Row {
  GravitySolver solver;
  double target_ns;
  const char* reference;
};
constexpr Row kRows[] = {
    {GravitySolver::kH1, 300, "paper 4,000"},
    {GravitySolver::kH1f, 300, "paper 5,000; authors' code here 400"},
    {GravitySolver::kH1l, 300, "paper 5,000; authors' code here 5,900"},
    {GravitySolver::kH2lf, 1000, "paper 5,000; authors' code here 1,550"},
    {GravitySolver::kH2f12, 1000, "authors' code here 410"},
    {GravitySolver::kH3l12f12, 3000, "authors' code here 5,900"},
};

}  // namespace
}  // namespace plumb::testing

int main(int argc, char** argv) {
  using plumb::testing::TraitsOf;
  std::vector<plumb::bench::Target> targets;
  for (const bool noisy : {false, true}) {
    for (const plumb::testing::Row& row : plumb::testing::kRows) {
      const std::string name =
          std::string(noisy ? "BenchSolverNoisy/" : "BenchSolver/") + TraitsOf(row.solver).name;
      benchmark::RegisterBenchmark(name.c_str(), plumb::testing::Run, row.solver, noisy);
      const bool refines = TraitsOf(row.solver).sample_size > 1;
      targets.push_back({name, row.target_ns,
                         !noisy    ? row.reference
                         : refines ? "1 px noise, feasible roots refined"
                                   : "1 px noise"});
    }
  }
  return plumb::bench::RunWithTargets(argc, argv, "Gravity minimal solvers, ns per call", targets);
}
