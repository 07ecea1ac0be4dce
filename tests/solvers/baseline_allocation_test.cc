// No baseline solver may touch the heap: RANSAC calls them millions of times, and h6l12 refines on
// every inlier set of a distorted pair.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "solvers/h2.h"
#include "solvers/h2f.h"
#include "solvers/h3f12.h"
#include "solvers/h3lf.h"
#include "solvers/h5l.h"
#include "solvers/h6l12.h"
#include "tests/support/allocation_counter.h"
#include "tests/support/synthetic.h"

namespace plumb::testing {
namespace {

TEST(BaselineAllocationTest, BaselinesNeverAllocate) {
  std::mt19937_64 rng(7);
  std::vector<SyntheticPair> problems;
  for (int p = 0; p < 300; ++p) {
    SyntheticPairOptions o;
    o.f2_px = p % 2 ? 1000.0 : 1300.0;
    o.lambda1 = p % 3 ? -0.4 : 0.0;
    o.lambda2 = p % 2 ? o.lambda1 : -0.2;
    o.pixel_noise_px = p % 4 ? 1.0 : 0.0;
    o.num_points = 100;
    problems.push_back(MakeSyntheticPair(o, rng));
  }
  int solutions[7] = {0, 0, 0, 0, 0, 0, 0};
  StitchModels models;
  const long before = AllocationCount();
  for (const SyntheticPair& pair : problems) {
    const Vec2* x1 = pair.x1.data();
    const Vec2* x2 = pair.x2.data();
    const double S = pair.prior.distortion_scale_px;
    solutions[0] += h2(pair.f1, pair.f2, x1, x2, &models);
    solutions[1] += h2f(x1, x2, &models);
    solutions[2] += h3f12(x1, x2, &models);
    solutions[3] += h5l(S, x1, x2, &models);
    solutions[4] += h6l12(S, S, x1, x2, 6, &models);
    // The least squares paths: the eigen solver and points beyond the first ones.
    solutions[5] += h6l12(S, S, x1, x2, static_cast<int>(pair.x1.size()), &models);
    solutions[6] += h3lf(S, x1, x2, &models);
  }
  EXPECT_EQ(AllocationCount() - before, 0);
  for (int k = 0; k < 7; ++k) {
    SCOPED_TRACE(k);
    EXPECT_GT(solutions[k], 0);  // The calls did run.
  }
}

TEST(BaselineAllocationTest, CounterSeesAllocations) {
  const long before = AllocationCount();
  std::vector<int> values(100, 1);
  volatile int* escaped = values.data();
  EXPECT_EQ(escaped[99], 1);
  EXPECT_GE(AllocationCount() - before, 1);
}

}  // namespace
}  // namespace plumb::testing
