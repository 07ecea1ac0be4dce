// The synthetic study of Ding et al. (ICCV 2021, Sec. 4.1, Fig. 3): random two-view problems in
// the paper's set-up (tests/support/synthetic.h: 200 points in [-3,3]x[-3,3]x[4,6], f = 1000 px,
// roll and pitch up to 30 degrees), every applicable solver on a minimal sample, the solution
// closest to the truth scored (as the paper does). One CSV row per problem and solver;
// scripts/eval/synthetic.py turns the rows into box plots and tables of medians.
//
// Experiments (each noise level gets its own --problems problems):
//   noise          lambda = 0, image noise 0-2 px: H1(G), H2 (known focal); H1f(G), H2f12(G),
//                  H2f, H3f12, H4 (unknown focal).
//   gravity_noise  roll and pitch noise 0-0.5 deg at 2 px: all solvers, the distortion ones on
//                  a lambda = -0.4 scene; the baselines ignore gravity (a flat reference).
//   distortion     lambda = -0.4 (CONVENTIONS scale), image noise 0-2 px: H1l(G), H2lf(G),
//                  H3l12f12(G), H3lf, H5l, H6l12.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "app/exit_codes.h"
#include "lib/io/atomic_file.h"
#include "solvers/gravity.h"
#include "solvers/h2.h"
#include "solvers/h2f.h"
#include "solvers/h3f12.h"
#include "solvers/h3lf.h"
#include "solvers/h4.h"
#include "solvers/h5l.h"
#include "solvers/h6l12.h"
#include "tests/support/solver_battery.h"
#include "tests/support/synthetic.h"
#include "tests/support/truth_errors.h"

namespace plumb::eval {
namespace {

using testing::GravitySolver;

enum class Experiment { kNoise, kGravityNoise, kDistortion };

struct StudyOptions {
  std::string experiment = "noise";  // noise | gravity_noise | distortion.
  int problems = 1000;               // Problems per noise level [count].
  std::uint64_t seed = 1;            // Seeds every level's generator.
  std::string out;                   // Per-problem CSV [path]; empty: none written.
  bool check = false;                // Exit 1 unless noise-free and 1 px errors are sane.

  std::string Check() const {
    if (experiment != "noise" && experiment != "gravity_noise" && experiment != "distortion")
      return "--experiment must be noise, gravity_noise or distortion, not '" + experiment + "'";
    if (problems < 1) return "--problems must be at least 1";
    if (check && experiment == "gravity_noise")
      return "--check needs a noise-free level: use --experiment noise or distortion";
    return "";
  }
  Experiment Kind() const {
    if (experiment == "gravity_noise") return Experiment::kGravityNoise;
    return experiment == "distortion" ? Experiment::kDistortion : Experiment::kNoise;
  }
};

enum class Solver {
  kH1G,
  kH2,
  kH1fG,
  kH2f12G,
  kH2f,
  kH3f12,
  kH4,  // lambda = 0.
  kH1lG,
  kH2lfG,
  kH3l12f12G,
  kH3lf,
  kH5l,
  kH6l12,  // lambda = -0.4.
};
constexpr Solver kUndistortedSolvers[] = {Solver::kH1G,    Solver::kH2,  Solver::kH1fG,
                                          Solver::kH2f12G, Solver::kH2f, Solver::kH3f12,
                                          Solver::kH4};
constexpr Solver kDistortedSolvers[] = {Solver::kH1lG, Solver::kH2lfG, Solver::kH3l12f12G,
                                        Solver::kH3lf, Solver::kH5l,   Solver::kH6l12};

struct SolverInfo {
  const char* key;    // The solver's file name.
  const char* label;  // The paper's name.
  int sample_size;
  int focals;       // Focals estimated: 0 (given the truth), 1 (common) or 2.
  int lambdas;      // Distortions estimated: 0, 1 (common) or 2.
  bool homography;  // A general homography: focal(s) and rotation extracted from H.
  bool gravity;     // Uses the gravity prior.
};

SolverInfo InfoOf(Solver s) {
  switch (s) {
    case Solver::kH1G:
      return {"h1_gravity", "H1(G)", 1, 0, 0, false, true};
    case Solver::kH2:
      return {"h2", "H2", 2, 0, 0, false, false};
    case Solver::kH1fG:
      return {"h1f_gravity", "H1f(G)", 1, 1, 0, false, true};
    case Solver::kH2f12G:
      return {"h2f12_gravity", "H2f12(G)", 2, 2, 0, false, true};
    case Solver::kH2f:
      return {"h2f", "H2f", 2, 1, 0, false, false};
    case Solver::kH3f12:
      return {"h3f12", "H3f12", 3, 2, 0, false, false};
    case Solver::kH4:
      return {"h4", "H4", 4, 1, 0, true, false};
    case Solver::kH1lG:
      return {"h1l_gravity", "H1λ(G)", 1, 0, 1, false, true};
    case Solver::kH2lfG:
      return {"h2lf_gravity", "H2λf(G)", 2, 1, 1, false, true};
    case Solver::kH3l12f12G:
      return {"h3l12f12_gravity", "H3λ12f12(G)", 3, 2, 2, false, true};
    case Solver::kH3lf:
      return {"h3lf", "H3λf", 3, 1, 1, false, false};
    case Solver::kH5l:
      return {"h5l", "H5λ", 5, 1, 1, true, false};
    case Solver::kH6l12:
      return {"h6l12", "H6λ12", 6, 2, 2, true, false};
  }
  return {"?", "?", 0, 0, 0, false, false};
}

// One candidate solution as rotation and intrinsics (focals the truth where not estimated).
struct Estimate {
  Mat3 R_2_from_1;
  double f1 = 0, f2 = 0, lambda1 = 0, lambda2 = 0;

  bool Finite() const {
    return R_2_from_1.allFinite() && std::isfinite(f1) && std::isfinite(f2) &&
           std::isfinite(lambda1) && std::isfinite(lambda2);
  }
};

// Homography solvers: the focal(s) from H as in the paper (Brown et al.'s extraction, h4.h),
// then the rotation of H with them. False when H is not that of a rotation.
bool EstimateFromHomography(const Mat3& H, int focals, Estimate* e) {
  const bool ok = focals == 2 ? FocalsFromRotationHomography(H, &e->f1, &e->f2)
                              : FocalFromRotationHomography(H, &e->f1);
  if (!ok) return false;
  if (focals != 2) e->f2 = e->f1;
  return RotationFromHomography(H, e->f1, e->f2, &e->R_2_from_1);
}

// Runs the solver on the first sample_size points; the generator draws its points independently,
// so they are a random minimal sample. Returns the solver's solution count.
int RunSolver(Solver s, const testing::SyntheticPair& pair, std::vector<Estimate>* estimates) {
  estimates->clear();
  const Vec2* x1 = pair.x1.data();
  const Vec2* x2 = pair.x2.data();
  const double S = pair.prior.distortion_scale_px;
  const SolverInfo info = InfoOf(s);
  StitchModels models;
  int count = 0;
  switch (s) {
    case Solver::kH1G:
      count = testing::RunGravitySolver(GravitySolver::kH1, pair, 0, &models);
      break;
    case Solver::kH1fG:
      count = testing::RunGravitySolver(GravitySolver::kH1f, pair, 0, &models);
      break;
    case Solver::kH2f12G:
      count = testing::RunGravitySolver(GravitySolver::kH2f12, pair, 0, &models);
      break;
    case Solver::kH1lG:
      count = testing::RunGravitySolver(GravitySolver::kH1l, pair, 0, &models);
      break;
    case Solver::kH2lfG:
      count = testing::RunGravitySolver(GravitySolver::kH2lf, pair, 0, &models);
      break;
    case Solver::kH3l12f12G:
      count = testing::RunGravitySolver(GravitySolver::kH3l12f12, pair, 0, &models);
      break;
    case Solver::kH2:
      count = h2(pair.f1, pair.f2, x1, x2, &models);
      break;
    case Solver::kH2f:
      count = h2f(x1, x2, &models);
      break;
    case Solver::kH3f12:
      count = h3f12(x1, x2, &models);
      break;
    case Solver::kH4: {
      Mat3 H;
      count = h4(x1, x2, &H);
      Estimate e;
      if (count == 1 && EstimateFromHomography(H, info.focals, &e)) estimates->push_back(e);
      return count;
    }
    case Solver::kH3lf:
      count = h3lf(S, x1, x2, &models);
      break;
    case Solver::kH5l:
      count = h5l(S, x1, x2, &models);
      break;
    case Solver::kH6l12:
      count = h6l12(S, S, x1, x2, info.sample_size, &models);
      break;
  }
  for (int i = 0; i < models.size; ++i) {
    const StitchModel& m = models[i];
    Estimate e{m.R_2_from_1, m.f1, m.f2, m.lambda1, m.lambda2};
    if (info.homography && !EstimateFromHomography(m.H_2_from_1, info.focals, &e)) continue;
    estimates->push_back(e);
  }
  return count;
}

// NaN marks a quantity the solver does not estimate (focal_relative, lambda_abs) or, for all
// three, a problem without a usable solution.
struct Errors {
  double focal_relative = NAN;  // |f_e - f_g| / f_g, the worse camera for two focals.
  double rotation_deg = NAN;    // Angle of R_e R_g^T.
  double lambda_abs = NAN;      // |lambda_e - lambda_g|, the worse camera for two.
  bool ok = false;              // A solution was scored.

  // The closeness to the truth by which the best solution is picked.
  double Score() const {
    return std::max({rotation_deg, std::isnan(focal_relative) ? 0.0 : focal_relative,
                     std::isnan(lambda_abs) ? 0.0 : lambda_abs});
  }
};

Errors ErrorsOf(const SolverInfo& info, const Estimate& e, const testing::SyntheticPair& pair) {
  Errors out;
  out.ok = true;
  out.rotation_deg = testing::RotationErrorDeg(e.R_2_from_1, pair.R_2_from_1);
  if (info.focals > 0) {
    out.focal_relative = std::abs(e.f1 - pair.f1) / pair.f1;
    if (info.focals == 2)
      out.focal_relative = std::max(out.focal_relative, std::abs(e.f2 - pair.f2) / pair.f2);
  }
  if (info.lambdas > 0) {
    out.lambda_abs = std::abs(e.lambda1 - pair.lambda1);
    if (info.lambdas == 2)
      out.lambda_abs = std::max(out.lambda_abs, std::abs(e.lambda2 - pair.lambda2));
  }
  return out;
}

Errors BestErrors(const SolverInfo& info, const std::vector<Estimate>& estimates,
                  const testing::SyntheticPair& pair) {
  Errors best;
  for (const Estimate& e : estimates) {
    if (!e.Finite()) continue;
    const Errors errors = ErrorsOf(info, e, pair);
    if (std::isfinite(errors.Score()) && (!best.ok || errors.Score() < best.Score())) best = errors;
  }
  return best;
}

// The paper's IMU noise: Gaussian noise of sigma_deg on the roll and on the pitch of a camera.
// R_align = Ry(y) Rx(pitch) Rz(roll) for the generator's random solver yaw y, which is kept.
Mat3 PerturbRollPitch(const Mat3& R_align, const Vec3& gravity, double sigma_deg,
                      std::mt19937_64& rng) {
  if (sigma_deg <= 0) return R_align;
  double roll, pitch;
  RollPitchFromGravity(gravity, &roll, &pitch);
  std::normal_distribution<double> noise(0.0, sigma_deg * M_PI / 180.0);
  const double noisy_roll = roll + noise(rng), noisy_pitch = pitch + noise(rng);
  return R_align * AlignmentFromRollPitch(roll, pitch).transpose() *
         AlignmentFromRollPitch(noisy_roll, noisy_pitch);
}

struct Level {
  double image_noise_px;
  double gravity_noise_deg;
};

std::vector<Level> LevelsOf(Experiment experiment) {
  std::vector<Level> levels;
  if (experiment == Experiment::kGravityNoise) {
    for (double sigma : {0.0, 0.1, 0.2, 0.3, 0.4, 0.5}) levels.push_back({2.0, sigma});
  } else {
    for (double sigma : {0.0, 0.5, 1.0, 1.5, 2.0}) levels.push_back({sigma, 0.0});
  }
  return levels;
}

struct Row {
  Level level;
  Solver solver;
  int problem;
  int solutions;
  Errors errors;
};

constexpr double kLambda = -0.4;  // The paper's "medium" distortion, CONVENTIONS scale.

// Every solver of the experiment on each problem of one level; pairs shared by the solvers.
void RunLevel(Experiment experiment, const Level& level, int level_index, const StudyOptions& o,
              std::vector<Row>* rows) {
  std::seed_seq seed{o.seed, static_cast<std::uint64_t>(experiment),
                     static_cast<std::uint64_t>(level_index)};
  std::mt19937_64 rng(seed);
  const bool undistorted = experiment != Experiment::kDistortion;
  const bool distorted = experiment != Experiment::kNoise;
  std::vector<Estimate> estimates;
  for (int p = 0; p < o.problems; ++p) {
    for (const bool with_distortion : {false, true}) {
      if (with_distortion ? !distorted : !undistorted) continue;
      testing::SyntheticPairOptions pair_options;
      pair_options.pixel_noise_px = level.image_noise_px;
      if (with_distortion) pair_options.lambda1 = pair_options.lambda2 = kLambda;
      testing::SyntheticPair pair = testing::MakeSyntheticPair(pair_options, rng);
      pair.prior.R1_align =
          PerturbRollPitch(pair.prior.R1_align, pair.gravity1, level.gravity_noise_deg, rng);
      pair.prior.R2_align =
          PerturbRollPitch(pair.prior.R2_align, pair.gravity2, level.gravity_noise_deg, rng);
      for (const Solver s : with_distortion ? std::vector<Solver>(std::begin(kDistortedSolvers),
                                                                  std::end(kDistortedSolvers))
                                            : std::vector<Solver>(std::begin(kUndistortedSolvers),
                                                                  std::end(kUndistortedSolvers))) {
        const SolverInfo info = InfoOf(s);
        Row row{level, s, p, 0, {}};
        // The generator gives up on a point after many rejected draws; never seen at 200.
        if (static_cast<int>(pair.x1.size()) >= info.sample_size) {
          row.solutions = RunSolver(s, pair, &estimates);
          row.errors = BestErrors(info, estimates, pair);
        }
        rows->push_back(row);
      }
    }
  }
}

std::string Field(double value) {
  if (std::isnan(value)) return "";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", value);
  return buffer;
}

std::string Csv(const StudyOptions& o, const std::vector<Row>& rows) {
  std::ostringstream csv;
  csv << "experiment,image_noise_px,gravity_noise_deg,solver,label,problem,solutions,ok,"
         "focal_error,rotation_error_deg,lambda_error\n";
  for (const Row& r : rows) {
    const SolverInfo info = InfoOf(r.solver);
    csv << o.experiment << ',' << r.level.image_noise_px << ',' << r.level.gravity_noise_deg << ','
        << info.key << ',' << info.label << ',' << r.problem << ',' << r.solutions << ','
        << r.errors.ok << ',' << Field(r.errors.focal_relative) << ','
        << Field(r.errors.rotation_deg) << ',' << Field(r.errors.lambda_abs) << '\n';
  }
  return csv.str();
}

// Medians of one solver at one level over the problems it solved, and how many it failed.
struct Medians {
  double focal = NAN, rotation = NAN, lambda = NAN;
  int failed = 0, problems = 0;
  int exact = 0;  // Problems with every error below kExact.
};

constexpr double kExact = 1e-6;  // Noise-free recovery [relative focal, degrees, lambda].

Medians MediansOf(const std::vector<Row>& rows, int level_index, const std::vector<Level>& levels,
                  Solver s) {
  std::vector<double> focal, rotation, lambda;
  Medians m;
  for (const Row& r : rows) {
    if (r.solver != s || r.level.image_noise_px != levels[level_index].image_noise_px ||
        r.level.gravity_noise_deg != levels[level_index].gravity_noise_deg)
      continue;
    ++m.problems;
    if (!r.errors.ok) {
      ++m.failed;
      continue;
    }
    m.exact += r.errors.Score() < kExact;
    if (!std::isnan(r.errors.focal_relative)) focal.push_back(r.errors.focal_relative);
    if (!std::isnan(r.errors.lambda_abs)) lambda.push_back(r.errors.lambda_abs);
    rotation.push_back(r.errors.rotation_deg);
  }
  m.focal = testing::Median(focal);
  m.rotation = testing::Median(rotation);
  m.lambda = testing::Median(lambda);
  return m;
}

std::vector<Solver> SolversOf(Experiment experiment) {
  std::vector<Solver> solvers;
  if (experiment != Experiment::kDistortion)
    solvers.insert(solvers.end(), std::begin(kUndistortedSolvers), std::end(kUndistortedSolvers));
  if (experiment != Experiment::kNoise)
    solvers.insert(solvers.end(), std::begin(kDistortedSolvers), std::end(kDistortedSolvers));
  return solvers;
}

// Sanity bounds of --check on the 1 px medians, well above the 1000-problem medians (see
// results/synthetic/summary.md) so that only a broken solver or driver trips them. The baselines
// get looser ones: their focals from a noisy minimal sample are ill-conditioned (H4, H5l, H6l12
// read them from a homography; H3lf's degree-18 elimination is noise-sensitive).
struct Bounds {
  double focal_relative, rotation_deg, lambda_abs;
};
constexpr Bounds kGravityBounds{0.05, 1.0, 0.1};
constexpr Bounds kBaselineBounds{0.2, 6.0, 0.2};
constexpr double kMinExactFraction = 0.96;  // Noise-free problems recovered within kExact.

// Prints the medians per level; with check, returns the failed checks ("" when all pass).
std::string Summarise(const StudyOptions& o, const std::vector<Row>& rows, bool check) {
  const Experiment experiment = o.Kind();
  const std::vector<Level> levels = LevelsOf(experiment);
  std::ostringstream failures;
  for (int l = 0; l < static_cast<int>(levels.size()); ++l) {
    std::printf("image noise %.2f px, roll/pitch noise %.2f deg\n", levels[l].image_noise_px,
                levels[l].gravity_noise_deg);
    std::printf("  %-14s %12s %12s %12s %8s %8s\n", "solver", "focal", "rotation_deg", "lambda",
                "failed", "exact");
    for (const Solver s : SolversOf(experiment)) {
      const Medians m = MediansOf(rows, l, levels, s);
      const SolverInfo info = InfoOf(s);
      std::printf("  %-14s %12.4g %12.4g %12.4g %8d %8d\n", info.key, m.focal, m.rotation, m.lambda,
                  m.failed, m.exact);
      if (!check) continue;
      const std::string where =
          std::string(info.key) + " at " + Field(levels[l].image_noise_px) + " px: ";
      if (levels[l].image_noise_px == 0) {
        const auto bad = [](double v) { return !(std::isnan(v) || v < kExact); };
        if (m.exact < kMinExactFraction * m.problems || std::isnan(m.rotation) || bad(m.rotation) ||
            bad(m.focal) || bad(m.lambda))
          failures << where << "noise-free medians " << Field(m.focal) << " / " << Field(m.rotation)
                   << " deg / " << Field(m.lambda) << ", " << m.exact << " of " << m.problems
                   << " exact\n";
      } else if (levels[l].image_noise_px == 1.0) {
        const Bounds& b = info.gravity ? kGravityBounds : kBaselineBounds;
        if (!(m.rotation < b.rotation_deg) || m.focal >= b.focal_relative ||
            m.lambda >= b.lambda_abs)
          failures << where << "medians " << Field(m.focal) << " / " << Field(m.rotation)
                   << " deg / " << Field(m.lambda) << " above the sanity bounds\n";
      }
    }
  }
  return failures.str();
}

int Run(const StudyOptions& o) {
  if (const std::string error = o.Check(); !error.empty()) {
    std::cerr << "synthetic_study: " << error << "\n";
    return app::kExitUsage;
  }
  std::vector<Row> rows;
  const std::vector<Level> levels = LevelsOf(o.Kind());
  for (int l = 0; l < static_cast<int>(levels.size()); ++l)
    RunLevel(o.Kind(), levels[l], l, o, &rows);
  if (!o.out.empty()) {
    const io::IoStatus status = io::WriteFileAtomically(o.out, Csv(o, rows), /*overwrite=*/true);
    if (!status.ok) {
      std::cerr << "synthetic_study: " << status.error << "\n";
      return app::kExitInput;
    }
  }
  const std::string failures = Summarise(o, rows, o.check);
  if (!failures.empty()) {
    std::cerr << "synthetic_study: --check failed:\n" << failures;
    return app::kExitStitchFailed;
  }
  return app::kExitSuccess;
}

}  // namespace
}  // namespace plumb::eval

int main(int argc, char** argv) {
  plumb::eval::StudyOptions options;
  CLI::App app{
      "The paper's synthetic study (Ding et al., ICCV 2021, Sec. 4.1): solver errors vs noise.\n"
      "Exit codes: 0 success, 1 --check failed, 2 bad usage, 3 the CSV could not be written."};
  app.add_option("--experiment", options.experiment, "noise | gravity_noise | distortion")
      ->capture_default_str();
  app.add_option("--problems", options.problems, "Problems per noise level")->capture_default_str();
  app.add_option("--seed", options.seed, "Seed of the problem generator")->capture_default_str();
  app.add_option("--out", options.out, "Per-problem CSV to write");
  app.add_flag("--check", options.check,
               "Exit 1 unless noise-free errors are below 1e-6 and 1 px medians are sane");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? plumb::app::kExitSuccess : plumb::app::kExitUsage;
  }
  return plumb::eval::Run(options);
}
