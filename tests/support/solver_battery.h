// Runs a gravity solver over many synthetic problems and summarises its errors against the truth.
#pragma once

#include <cstdint>
#include <string>

#include "solvers/types.h"
#include "tests/support/synthetic.h"

namespace plumb::testing {

enum class GravitySolver { kH1, kH1f, kH1l, kH2lf, kH2f12, kH3l12f12 };

struct SolverTraits {
  const char* name;
  int sample_size;
  bool estimates_focal;
  bool estimates_lambda;
  bool varying;  // Different unknowns per camera.
};
SolverTraits TraitsOf(GravitySolver solver);

// Calls the solver on points [first, first + sample_size) of the pair.
int RunGravitySolver(GravitySolver solver, const SyntheticPair& pair, int first, StitchModels* out);

// Options a solver's problems need: distortion for the lambda solvers, different focals and
// distortions for the varying ones (drawn per problem from the rng).
SyntheticPairOptions ProblemOptionsFor(GravitySolver solver, SyntheticPairOptions base,
                                       std::mt19937_64& rng);

struct ModelErrors {
  double rotation_deg = 1e9;
  double focal_relative = 0;  // Max over estimated focals.
  double lambda_abs = 0;      // Max over estimated lambdas.
  double Worst() const;       // Max of the three (rotation in degrees).
};
// Errors of the returned model closest to the truth (every estimated error 1e9 when none returned).
ModelErrors BestModelErrors(GravitySolver solver, const StitchModels& models,
                            const SyntheticPair& pair);

struct BatteryStats {
  int problems = 0;
  int with_solution = 0;  // At least one model returned.
  int nan_models = 0;     // Models with a non-finite entry (must be 0).
  double median_rotation_deg = 0;
  double median_focal_relative = 0;
  double median_lambda_abs = 0;
  double success_rate = 0;       // Worst error < success_threshold.
  double focal_within_5pct = 0;  // Fraction with relative focal error < 0.05.
  std::string Summary() const;
};

BatteryStats RunBattery(GravitySolver solver, const SyntheticPairOptions& base, int problems,
                        std::uint64_t seed, double success_threshold = 1e-6);

}  // namespace plumb::testing
