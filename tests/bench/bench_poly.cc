// Polynomial root finders, ns per call, over 1024 pre-generated polynomials per benchmark.
//
// Quadratic, cubic and quartic: Gaussian coefficients, the input a minimal solver produces (a mix
// of real and complex roots). The *RealRoots variants: all roots real, the most work per call.
// QuarticOneRootApart: real roots, one far from the others in magnitude (the split path).
// Sturm6 / Sturm8: degree 6 and 8 with all roots real (uniform in [-4, 4], 0.5 apart).
// ByCriticalPoints6: the sextic solver of the gravity solvers, on both kinds of input; In6: the
// same for only the roots inside two intervals.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "solvers/poly/closed_form.h"
#include "solvers/poly/sturm.h"
#include "tests/bench/bench_table.h"
#include "tests/support/polynomial_roots.h"

namespace plumb::poly {
namespace {

constexpr int kNumPolynomials = 1024;  // Power of two: cycle with a mask.

std::vector<double> GaussianCoefficients(int degree, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<double> c(kNumPolynomials * (degree + 1));
  for (double& v : c) v = normal(rng);
  return c;
}

// Expanded lead * prod (x - r_i) with real roots uniform in [-4, 4], pairwise >= 0.5 apart.
std::vector<double> RealRootCoefficients(int degree, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> lead(0.5, 2.0);
  std::vector<double> out;
  out.reserve(kNumPolynomials * (degree + 1));
  for (int k = 0; k < kNumPolynomials; ++k) {
    const std::vector<double> roots = testing::SeparatedRoots(degree, 4.0, 0.5, rng);
    const std::vector<double> c = testing::Expand(roots, {}, lead(rng));
    out.insert(out.end(), c.begin(), c.end());
  }
  return out;
}

// Quartics with three such roots and a fourth 2^6 to 2^20 times above or below them
// (alternately, either sign): those that SolveQuartic splits, as it does 3-7% of the quartics of
// H1f(G), H1lambda(G) and H2f12(G).
std::vector<double> OneRootApartCoefficients(unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> lead(0.5, 2.0), bits(6.0, 20.0);
  std::vector<double> out;
  out.reserve(kNumPolynomials * 5);
  for (int k = 0; k < kNumPolynomials; ++k) {
    std::vector<double> roots = testing::SeparatedRoots(3, 4.0, 0.5, rng);
    const double magnitude = std::exp2(k % 2 ? bits(rng) : -bits(rng));
    roots.push_back(k % 4 < 2 ? magnitude : -magnitude);
    const std::vector<double> c = testing::Expand(roots, {}, lead(rng));
    out.insert(out.end(), c.begin(), c.end());
  }
  return out;
}

template <int Degree, class Solve>
void Run(benchmark::State& state, const std::vector<double>& coefficients, Solve solve) {
  double roots[kMaxSturmDegree];
  int i = 0;
  for (auto _ : state) {
    const double* c = &coefficients[(i & (kNumPolynomials - 1)) * (Degree + 1)];
    int n = solve(c, roots);
    benchmark::DoNotOptimize(n);
    benchmark::DoNotOptimize(roots);
    ++i;
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_SolveQuadratic(benchmark::State& state) {
  static const std::vector<double> c = GaussianCoefficients(2, 1);
  Run<2>(state, c, [](const double* p, double* r) { return SolveQuadratic(p, r); });
}

void BM_SolveCubic(benchmark::State& state) {
  static const std::vector<double> c = GaussianCoefficients(3, 2);
  Run<3>(state, c, [](const double* p, double* r) { return SolveCubic(p, r); });
}

void BM_SolveQuartic(benchmark::State& state) {
  static const std::vector<double> c = GaussianCoefficients(4, 3);
  Run<4>(state, c, [](const double* p, double* r) { return SolveQuartic(p, r); });
}

void BM_SolveCubicRealRoots(benchmark::State& state) {
  static const std::vector<double> c = RealRootCoefficients(3, 4);
  Run<3>(state, c, [](const double* p, double* r) { return SolveCubic(p, r); });
}

void BM_SolveQuarticRealRoots(benchmark::State& state) {
  static const std::vector<double> c = RealRootCoefficients(4, 5);
  Run<4>(state, c, [](const double* p, double* r) { return SolveQuartic(p, r); });
}

void BM_SolveQuarticOneRootApart(benchmark::State& state) {
  static const std::vector<double> c = OneRootApartCoefficients(9);
  Run<4>(state, c, [](const double* p, double* r) { return SolveQuartic(p, r); });
}

void BM_SolveSturm4(benchmark::State& state) {
  static const std::vector<double> c = GaussianCoefficients(4, 3);
  Run<4>(state, c, [](const double* p, double* r) { return SolveSturm(p, 4, r); });
}

void BM_SolveSturm6(benchmark::State& state) {
  static const std::vector<double> c = RealRootCoefficients(6, 6);
  Run<6>(state, c, [](const double* p, double* r) { return SolveSturm(p, 6, r); });
}

void BM_SolveSturm8(benchmark::State& state) {
  static const std::vector<double> c = RealRootCoefficients(8, 7);
  Run<8>(state, c, [](const double* p, double* r) { return SolveSturm(p, 8, r); });
}

// The eliminants of H2lambda-f(G) and H3lambda12f12(G) are sextics solved by their critical points.
void BM_SolveByCriticalPoints6(benchmark::State& state) {
  static const std::vector<double> c = GaussianCoefficients(6, 8);
  Run<6>(state, c, [](const double* p, double* r) { return SolveByCriticalPoints(p, 6, r); });
}

void BM_SolveByCriticalPoints6RealRoots(benchmark::State& state) {
  static const std::vector<double> c = RealRootCoefficients(6, 6);
  Run<6>(state, c, [](const double* p, double* r) { return SolveByCriticalPoints(p, 6, r); });
}

// H2lambda-f(G) asks only for the roots where its depths are positive: two intervals of the eight
// units the roots spread over, holding two roots on average.
void BM_SolveByCriticalPointsIn6RealRoots(benchmark::State& state) {
  static const std::vector<double> c = RealRootCoefficients(6, 6);
  static const OpenInterval intervals[2] = {{-3.0, -2.0}, {0.5, 1.5}};
  Run<6>(state, c,
         [](const double* p, double* r) { return SolveByCriticalPointsIn(p, 6, intervals, 2, r); });
}

BENCHMARK(BM_SolveQuadratic);
BENCHMARK(BM_SolveCubic);
BENCHMARK(BM_SolveCubicRealRoots);
BENCHMARK(BM_SolveQuartic);
BENCHMARK(BM_SolveQuarticRealRoots);
BENCHMARK(BM_SolveQuarticOneRootApart);
BENCHMARK(BM_SolveSturm4);
BENCHMARK(BM_SolveSturm6);
BENCHMARK(BM_SolveSturm8);
BENCHMARK(BM_SolveByCriticalPoints6);
BENCHMARK(BM_SolveByCriticalPoints6RealRoots);
BENCHMARK(BM_SolveByCriticalPointsIn6RealRoots);

}  // namespace
}  // namespace plumb::poly

int main(int argc, char** argv) {
  return plumb::bench::RunWithTargets(
      argc, argv, "Polynomial root finders, ns per call",
      {{"BM_SolveQuadratic", 0, "Gaussian coefficients"},
       {"BM_SolveCubic", 0, "Gaussian coefficients"},
       {"BM_SolveCubicRealRoots", 0, "3 real roots"},
       {"BM_SolveQuartic", 150, "Gaussian coefficients"},
       {"BM_SolveQuarticRealRoots", 150, "4 real roots"},
       {"BM_SolveQuarticOneRootApart", 0, "4 real roots, one 2^6-2^20 apart (split)"},
       {"BM_SolveSturm4", 0, "Gaussian coefficients, degree 4"},
       {"BM_SolveSturm6", 1000, "6 real roots"},
       {"BM_SolveSturm8", 0, "8 real roots"},
       {"BM_SolveByCriticalPoints6", 400, "Gaussian coefficients"},
       {"BM_SolveByCriticalPoints6RealRoots", 0, "6 real roots"},
       {"BM_SolveByCriticalPointsIn6RealRoots", 0, "6 real roots, 2 in the intervals on average"}});
}
