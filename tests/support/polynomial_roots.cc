#include "tests/support/polynomial_roots.h"

#include <algorithm>
#include <cmath>

namespace plumb::testing {

std::vector<double> Expand(const std::vector<double>& real_roots,
                           const std::vector<std::complex<double>>& pairs, double lead) {
  std::vector<long double> c = {static_cast<long double>(lead)};
  auto multiply = [&c](const std::vector<long double>& f) {  // f ascending.
    std::vector<long double> out(c.size() + f.size() - 1, 0.0L);
    for (size_t i = 0; i < c.size(); ++i)
      for (size_t j = 0; j < f.size(); ++j) out[i + j] += c[i] * f[j];
    c = out;
  };
  for (double r : real_roots) multiply({-static_cast<long double>(r), 1.0L});
  for (const std::complex<double>& z : pairs) {
    const long double re = z.real(), im = z.imag();
    multiply({re * re + im * im, -2.0L * re, 1.0L});
  }
  return std::vector<double>(c.begin(), c.end());
}

double Tolerance(double relative, double root) { return relative * std::max(1.0, std::abs(root)); }

std::vector<double> SeparatedRoots(int count, double range, double min_separation,
                                   std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uniform(-range, range);
  std::vector<double> roots;
  while (static_cast<int>(roots.size()) < count) {
    const double r = uniform(rng);
    bool ok = true;
    for (double s : roots) ok = ok && std::abs(r - s) >= min_separation;
    if (ok) roots.push_back(r);
  }
  return roots;
}

double RandomLead(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> log_magnitude(-1.0, 1.0);
  return (rng() % 2 ? 1.0 : -1.0) * std::pow(10.0, log_magnitude(rng));
}

std::complex<double> RandomComplex(double range, double min_imag, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> re(-range, range), im(min_imag, 3.0);
  return {re(rng), im(rng)};
}

::testing::AssertionResult RootsMatch(const double* found, int n, std::vector<double> expected,
                                      double relative) {
  std::sort(expected.begin(), expected.end());
  expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
  if (n != static_cast<int>(expected.size())) {
    auto failure = ::testing::AssertionFailure();
    failure << "found " << n << " roots, expected " << expected.size() << ":";
    for (int i = 0; i < n; ++i) failure << " " << found[i];
    return failure;
  }
  for (int i = 0; i < n; ++i) {
    if (i > 0 && !(found[i] > found[i - 1])) return ::testing::AssertionFailure() << "not sorted";
    const double error = std::abs(found[i] - expected[i]);
    if (!(error <= Tolerance(relative, expected[i]))) {
      return ::testing::AssertionFailure()
             << "root " << expected[i] << " found as " << found[i] << " (error " << error << ")";
    }
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult FindsSeparatedRealRoots(RootFinder solve, int degree, int trials,
                                                   std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> log_scale(-3.0, 3.0);
  for (int trial = 0; trial < trials; ++trial) {
    const double scale = std::pow(10.0, log_scale(rng));
    std::vector<double> roots = SeparatedRoots(degree, 4.0, 0.5, rng);
    for (double& r : roots) r *= scale;
    const std::vector<double> c = Expand(roots, {}, RandomLead(rng));
    std::vector<double> found(degree + 1);
    const int n = solve(c.data(), degree, found.data());
    for (int i = 0; i < n; ++i) found[i] /= scale;
    for (double& r : roots) r /= scale;
    if (::testing::AssertionResult r = RootsMatch(found.data(), n, roots, 1e-9); !r)
      return r << " (trial " << trial << ")";
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult FindsRealRootsBesideComplexPairs(RootFinder solve, int degree,
                                                            int trials, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  for (int trial = 0; trial < trials; ++trial) {
    const int num_pairs = 1 + static_cast<int>(rng() % (degree / 2));
    const std::vector<double> roots = SeparatedRoots(degree - 2 * num_pairs, 4.0, 0.5, rng);
    std::vector<std::complex<double>> pairs;
    for (int i = 0; i < num_pairs; ++i) pairs.push_back(RandomComplex(4.0, 0.2, rng));
    const std::vector<double> c = Expand(roots, pairs, RandomLead(rng));
    std::vector<double> found(degree + 1);
    const int n = solve(c.data(), degree, found.data());
    if (::testing::AssertionResult r = RootsMatch(found.data(), n, roots, 1e-9); !r)
      return r << " (trial " << trial << ")";
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult FindsPurePowerRoots(RootFinder solve, int degree) {
  for (double r : {1e5, -3e12, 1e30}) {
    std::vector<double> c(degree + 1, 0.0);
    c[0] = -std::pow(r, degree);
    c[degree] = 1.0;
    const std::vector<double> real =
        degree % 2 == 0 ? std::vector<double>{-std::abs(r), std::abs(r)} : std::vector<double>{r};
    std::vector<double> found(degree + 1);
    const int n = solve(c.data(), degree, found.data());
    if (::testing::AssertionResult m = RootsMatch(found.data(), n, real, 1e-12); !m)
      return m << " (x^" << degree << " - r^" << degree << ", r " << r << ")";
  }
  return ::testing::AssertionSuccess();
}

}  // namespace plumb::testing
