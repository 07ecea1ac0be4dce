#include "tests/support/solver_battery.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "solvers/h1_gravity.h"
#include "solvers/h1f_gravity.h"
#include "solvers/h1l_gravity.h"
#include "solvers/h2f12_gravity.h"
#include "solvers/h2lf_gravity.h"
#include "solvers/h3l12f12_gravity.h"

namespace plumb::testing {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

bool ModelFinite(const StitchModel& m) {
  return m.R_2_from_1.allFinite() && m.H_2_from_1.allFinite() && std::isfinite(m.f1) &&
         std::isfinite(m.f2) && std::isfinite(m.lambda1) && std::isfinite(m.lambda2) &&
         std::isfinite(m.yaw_cos) && std::isfinite(m.yaw_sin);
}

}  // namespace

SolverTraits TraitsOf(GravitySolver solver) {
  switch (solver) {
    case GravitySolver::kH1:
      return {"h1_gravity", 1, false, false, false};
    case GravitySolver::kH1f:
      return {"h1f_gravity", 1, true, false, false};
    case GravitySolver::kH1l:
      return {"h1l_gravity", 1, false, true, false};
    case GravitySolver::kH2lf:
      return {"h2lf_gravity", 2, true, true, false};
    case GravitySolver::kH2f12:
      return {"h2f12_gravity", 2, true, false, true};
    case GravitySolver::kH3l12f12:
      return {"h3l12f12_gravity", 3, true, true, true};
  }
  return {"?", 0, false, false, false};
}

int RunGravitySolver(GravitySolver solver, const SyntheticPair& pair, int first,
                     StitchModels* out) {
  const Vec2* x1 = pair.x1.data() + first;
  const Vec2* x2 = pair.x2.data() + first;
  switch (solver) {
    case GravitySolver::kH1:
      return h1_gravity(pair.prior, x1[0], x2[0], out);
    case GravitySolver::kH1f:
      return h1f_gravity(pair.prior, x1[0], x2[0], out);
    case GravitySolver::kH1l:
      return h1l_gravity(pair.prior, x1[0], x2[0], out);
    case GravitySolver::kH2lf:
      return h2lf_gravity(pair.prior, x1, x2, out);
    case GravitySolver::kH2f12:
      return h2f12_gravity(pair.prior, x1, x2, out);
    case GravitySolver::kH3l12f12:
      return h3l12f12_gravity(pair.prior, x1, x2, out);
  }
  return 0;
}

SyntheticPairOptions ProblemOptionsFor(GravitySolver solver, SyntheticPairOptions o,
                                       std::mt19937_64& rng) {
  const SolverTraits traits = TraitsOf(solver);
  std::uniform_real_distribution<double> focal_ratio(0.6, 1.6), lambda2(-0.5, -0.1);
  if (traits.estimates_lambda && o.lambda1 == 0 && o.lambda2 == 0) {
    o.lambda1 = o.lambda2 = -0.4;
  }
  if (traits.varying) {
    o.f2_px = o.f1_px * focal_ratio(rng);
    if (traits.estimates_lambda) o.lambda2 = lambda2(rng);
  }
  return o;
}

double ModelErrors::Worst() const { return std::max({rotation_deg, focal_relative, lambda_abs}); }

ModelErrors BestModelErrors(GravitySolver solver, const StitchModels& models,
                            const SyntheticPair& pair) {
  const SolverTraits traits = TraitsOf(solver);
  // Without a model every estimated quantity is as wrong as the rotation, so that medians over
  // problems do not count a missing model as an exact one.
  ModelErrors best;
  if (traits.estimates_focal) best.focal_relative = best.rotation_deg;
  if (traits.estimates_lambda) best.lambda_abs = best.rotation_deg;
  for (int i = 0; i < models.size; ++i) {
    const StitchModel& m = models[i];
    ModelErrors e;
    e.rotation_deg = RotationErrorDeg(m.R_2_from_1, pair.R_2_from_1);
    if (traits.estimates_focal) {
      e.focal_relative = std::abs(m.f1 - pair.f1) / pair.f1;
      if (traits.varying)
        e.focal_relative = std::max(e.focal_relative, std::abs(m.f2 - pair.f2) / pair.f2);
    }
    if (traits.estimates_lambda) {
      e.lambda_abs = std::abs(m.lambda1 - pair.lambda1);
      if (traits.varying) e.lambda_abs = std::max(e.lambda_abs, std::abs(m.lambda2 - pair.lambda2));
    }
    if (!std::isfinite(e.Worst())) continue;
    if (e.Worst() < best.Worst()) best = e;
  }
  return best;
}

std::string BatteryStats::Summary() const {
  std::ostringstream s;
  s << "problems " << problems << ", with solution " << with_solution << ", success "
    << success_rate << ", median rotation " << median_rotation_deg << " deg, focal "
    << median_focal_relative << ", lambda " << median_lambda_abs << ", focal<5% "
    << focal_within_5pct << ", nan models " << nan_models;
  return s.str();
}

BatteryStats RunBattery(GravitySolver solver, const SyntheticPairOptions& base, int problems,
                        std::uint64_t seed, double success_threshold) {
  std::mt19937_64 rng(seed);
  const SolverTraits traits = TraitsOf(solver);
  std::vector<double> rotation, focal, lambda;
  BatteryStats stats;
  int successes = 0, focal_ok = 0;
  StitchModels models;
  for (int p = 0; p < problems; ++p) {
    SyntheticPairOptions o = ProblemOptionsFor(solver, base, rng);
    o.num_points = traits.sample_size;
    const SyntheticPair pair = MakeSyntheticPair(o, rng);
    if (static_cast<int>(pair.x1.size()) < traits.sample_size) continue;
    ++stats.problems;
    RunGravitySolver(solver, pair, 0, &models);
    for (int i = 0; i < models.size; ++i) stats.nan_models += !ModelFinite(models[i]);
    if (models.size > 0) ++stats.with_solution;
    const ModelErrors e = BestModelErrors(solver, models, pair);
    rotation.push_back(e.rotation_deg);
    focal.push_back(e.focal_relative);
    lambda.push_back(e.lambda_abs);
    successes += e.Worst() < success_threshold;
    focal_ok += e.rotation_deg < 1e8 && e.focal_relative < 0.05;
  }
  stats.median_rotation_deg = Median(rotation);
  stats.median_focal_relative = Median(focal);
  stats.median_lambda_abs = Median(lambda);
  stats.success_rate = stats.problems ? static_cast<double>(successes) / stats.problems : 0;
  stats.focal_within_5pct = stats.problems ? static_cast<double>(focal_ok) / stats.problems : 0;
  return stats;
}

}  // namespace plumb::testing
