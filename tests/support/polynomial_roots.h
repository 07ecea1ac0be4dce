// Polynomials built from known roots, for testing root finders.
#pragma once

#include <gtest/gtest.h>

#include <complex>
#include <cstdint>
#include <random>
#include <vector>

namespace plumb::testing {

// Ascending coefficients of lead * prod (x - r) * prod (x - z)(x - conj z), in long double.
std::vector<double> Expand(const std::vector<double>& real_roots,
                           const std::vector<std::complex<double>>& pairs = {}, double lead = 1.0);

// Distance-based tolerance: relative for large roots, absolute near zero.
double Tolerance(double relative, double root);

// Roots uniform in [-range, range], pairwise at least min_separation apart.
std::vector<double> SeparatedRoots(int count, double range, double min_separation,
                                   std::mt19937_64& rng);

// A non-zero leading factor of random sign and magnitude in [0.1, 10].
double RandomLead(std::mt19937_64& rng);

// Complex root with |imaginary part| in [min_imag, 3], real part in [-range, range].
std::complex<double> RandomComplex(double range, double min_imag, std::mt19937_64& rng);

// found[0..n) sorted ascending, each within Tolerance(relative) of one distinct expected root,
// and as many as there are distinct expected roots.
::testing::AssertionResult RootsMatch(const double* found, int n, std::vector<double> expected,
                                      double relative);

// A root finder of the solvers/poly/sturm.h shape: ascending coefficients, the real roots sorted.
using RootFinder = int (*)(const double* coefficients, int degree, double* roots);

// `trials` random polynomials of `degree` from rng(seed), each checked with RootsMatch (1e-9):
// roots in [-4, 4] at least 0.5 apart times a random scale in [1e-3, 1e3] (the expanded
// coefficients then determine them to about 1e-11 relative even at degree 8) ...
::testing::AssertionResult FindsSeparatedRealRoots(RootFinder solve, int degree, int trials,
                                                   std::uint64_t seed);
// ... or real roots beside one or more complex pairs (degree >= 2), which must not show.
::testing::AssertionResult FindsRealRootsBesideComplexPairs(RootFinder solve, int degree,
                                                            int trials, std::uint64_t seed);
// x^degree - r^degree for |r| from 1e5 to 1e30 (degree >= 2): a leading coefficient negligible
// against the constant, which carries every root all the same, so the degree must not drop.
::testing::AssertionResult FindsPurePowerRoots(RootFinder solve, int degree);

}  // namespace plumb::testing
