// GC-RANSAC's spatial-coherence machinery: the 4-D hypersphere neighbourhood graph of 2,000 and
// 8,000 correspondences (radius 20 px, x1 uniform over 1024x768, x2 a homography of x1 plus 1 px
// noise, half of them outliers with random x2), and the min-cut labelling of 2,000 of them with
// GC-RANSAC unaries (threshold 3 px, residuals to the true homography) on a warm workspace.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <random>
#include <vector>

#include "lib/robust/graph_cut.h"
#include "lib/robust/neighbourhood.h"
#include "tests/bench/bench_table.h"

namespace plumb::robust {
namespace {

constexpr double kRadiusPx = 20.0;
constexpr double kThresholdPx = 3.0;

struct Problem {
  std::vector<Eigen::Vector2d> x1, x2;
  std::vector<double> squared_residuals;
};

Eigen::Vector2d Warp(const Eigen::Vector2d& p) {
  const double w = 1 + 1e-4 * p.x() - 6e-5 * p.y();
  return Eigen::Vector2d((0.97 * p.x() + 0.04 * p.y() + 210) / w,
                         (-0.03 * p.x() + 1.01 * p.y() - 15) / w);
}

Problem MakeProblem(int n, unsigned seed, double width = 1024, double height = 768) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0, width), uy(0, height), u01(0, 1);
  std::normal_distribution<double> noise(0, 1);
  Problem p;
  // One draw per statement: the order of a call's arguments is the compiler's choice.
  const auto draw = [&rng](auto& distribution_x, auto& distribution_y) {
    const double x = distribution_x(rng);
    const double y = distribution_y(rng);
    return Eigen::Vector2d(x, y);
  };
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d a = draw(ux, uy);
    const Eigen::Vector2d b = u01(rng) < 0.5 ? draw(ux, uy) : Warp(a) + draw(noise, noise);
    p.x1.push_back(a);
    p.x2.push_back(b);
    p.squared_residuals.push_back((Warp(a) - b).squaredNorm());
  }
  return p;
}

void BuildGraph(benchmark::State& state, int n) {
  const Problem p = MakeProblem(n, 1);
  std::size_t edges = 0;
  for (auto _ : state) {
    NeighbourGraph g = BuildNeighbourGraph(p.x1, p.x2, kRadiusPx);
    edges = g.neighbours.size() / 2;
    benchmark::DoNotOptimize(g.neighbours.data());
  }
  state.counters["edges"] = static_cast<double>(edges);
}

void BM_BuildNeighbourGraph2000(benchmark::State& state) { BuildGraph(state, 2000); }
void BM_BuildNeighbourGraph8000(benchmark::State& state) { BuildGraph(state, 8000); }

void Label(benchmark::State& state, int n, double smoothness, double width = 1024,
           double height = 768) {
  const Problem p = MakeProblem(n, 2, width, height);
  const NeighbourGraph g = BuildNeighbourGraph(p.x1, p.x2, kRadiusPx);
  std::vector<double> cost_inlier(n), cost_outlier(n);
  GcRansacUnaries(p.squared_residuals.data(), n, kThresholdPx, cost_inlier.data(),
                  cost_outlier.data());
  GraphCutWorkspace workspace;
  std::vector<char> labels;
  LabelByGraphCut(g, cost_inlier.data(), cost_outlier.data(), smoothness, &workspace, &labels);
  for (auto _ : state) {
    LabelByGraphCut(g, cost_inlier.data(), cost_outlier.data(), smoothness, &workspace, &labels);
    benchmark::DoNotOptimize(labels.data());
  }
  int inliers = 0;
  for (char l : labels) inliers += l;
  state.counters["edges"] = static_cast<double>(g.neighbours.size() / 2);
  state.counters["inliers"] = inliers;
  state.counters["augmentations"] = workspace.augmentations;
}

// 0.975: the weight a GC-RANSAC loop passes as smoothness; 3.0: far stronger than useful, where
// most edges between disagreeing unaries carry flow. Dense: the same 2,000 correspondences in a
// 256x192 corner, 16 times the density and about 15 times the edges.
void BM_LabelByGraphCut2000(benchmark::State& state) { Label(state, 2000, 0.975); }
void BM_LabelByGraphCut2000Strong(benchmark::State& state) { Label(state, 2000, 3.0); }
void BM_LabelByGraphCut2000Dense(benchmark::State& state) { Label(state, 2000, 0.975, 256, 192); }
void BM_LabelByGraphCut2000DenseStrong(benchmark::State& state) {
  Label(state, 2000, 3.0, 256, 192);
}
void BM_LabelByGraphCut8000(benchmark::State& state) { Label(state, 8000, 0.975); }

BENCHMARK(BM_BuildNeighbourGraph2000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BuildNeighbourGraph8000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LabelByGraphCut2000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LabelByGraphCut2000Strong)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LabelByGraphCut2000Dense)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LabelByGraphCut2000DenseStrong)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LabelByGraphCut8000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace plumb::robust

int main(int argc, char** argv) {
  return plumb::bench::RunWithTargets(
      argc, argv, "GC-RANSAC neighbourhood graph and graph-cut labelling, us",
      {{"BM_BuildNeighbourGraph2000", 0, "2,000 correspondences, r = 20 px, 1024x768"},
       {"BM_BuildNeighbourGraph8000", 5000, "8,000 correspondences, r = 20 px, 1024x768"},
       {"BM_LabelByGraphCut2000", 1000, "2,000 nodes, smoothness 0.975, warm workspace"},
       {"BM_LabelByGraphCut2000Strong", 0, "2,000 nodes, smoothness 3"},
       {"BM_LabelByGraphCut2000Dense", 0, "2,000 nodes in 256x192, smoothness 0.975"},
       {"BM_LabelByGraphCut2000DenseStrong", 0, "2,000 nodes in 256x192, smoothness 3"},
       {"BM_LabelByGraphCut8000", 0, "8,000 nodes, smoothness 0.975"}});
}
