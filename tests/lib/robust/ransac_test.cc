#include "lib/robust/ransac.h"

#include <gtest/gtest.h>

#include <set>
#include <vector>

namespace plumb::robust {
namespace {

TEST(RansacTest, RequiredIterationsFollowsTheConfidenceFormula) {
  // log(0.01) / log(1 - 0.5^1) = 6.64 -> 7; with 90% outliers and one point: 43.7 -> 44.
  EXPECT_EQ(RequiredIterations(0.5, 1, 0.99, 10000), 7);
  EXPECT_EQ(RequiredIterations(0.1, 1, 0.99, 10000), 44);
  EXPECT_EQ(RequiredIterations(0.1, 4, 0.99, 10000), 10000);  // 46050 capped.
  EXPECT_EQ(RequiredIterations(1.0, 4, 0.99, 10000), 1);
  EXPECT_EQ(RequiredIterations(0.0, 2, 0.99, 500), 500);
}

TEST(RansacTest, ProsacStartsWithTheBestPointsAndGrowsItsPool) {
  ProsacSampler sampler(1000, 2, 3);
  int sample[2];
  sampler.Draw(sample);
  EXPECT_LE(std::max(sample[0], sample[1]), 2);  // The first sample: the best three points.
  int max_index = 0;
  // The schedule reaches the whole set after about T_N = 200000 samples.
  for (int t = 0; t < 250000; ++t) {
    sampler.Draw(sample);
    ASSERT_NE(sample[0], sample[1]);
    for (int k : sample) {
      ASSERT_GE(k, 0);
      ASSERT_LT(k, 1000);
      max_index = std::max(max_index, k);
    }
    if (t == 50) {
      EXPECT_LT(max_index, 200);  // Early samples stay among the best.
    }
  }
  EXPECT_GT(max_index, 990);  // Eventually the whole set is sampled.
}

TEST(RansacTest, UniformSamplesAreDistinctAndCoverTheData) {
  UniformSampler sampler(10, 3, 4);
  std::set<int> seen;
  int sample[3];
  for (int t = 0; t < 200; ++t) {
    sampler.Draw(sample);
    EXPECT_EQ(std::set<int>(sample, sample + 3).size(), 3u);
    seen.insert(sample, sample + 3);
  }
  EXPECT_EQ(seen.size(), 10u);
}

TEST(RansacTest, OptionsCheckNamesTheBadField) {
  RansacOptions o;
  EXPECT_EQ(o.Check(), "");
  o.confidence = 1.0;
  EXPECT_NE(o.Check().find("confidence"), std::string::npos);
  o = RansacOptions{};
  o.threshold_px = 0;
  EXPECT_NE(o.Check().find("threshold"), std::string::npos);
  o = RansacOptions{};
  o.lo_threshold_multiplier = 0.5;
  EXPECT_NE(o.Check().find("lo_threshold_multiplier"), std::string::npos);
  o = RansacOptions{};
  o.lo_shrink_steps = -1;
  EXPECT_NE(o.Check().find("lo_shrink_steps"), std::string::npos);
  o = RansacOptions{};
  o.lo_shrink_min_gain = -0.1;
  EXPECT_NE(o.Check().find("lo_shrink_min_gain"), std::string::npos);
}

TEST(RansacTest, IteratedLeastSquaresShrinkTheirThresholdToTheInlierThreshold) {
  RansacOptions o;  // 3 thresholds down to 1 in four fits.
  const double expected[] = {3.0, 7.0 / 3.0, 5.0 / 3.0, 1.0};
  for (int step = 0; step < 4; ++step)
    EXPECT_DOUBLE_EQ(internal::ShrinkingMultiplier(o, step), expected[step]);
  o.lo_shrink_steps = 1;  // One fit: at the threshold itself.
  EXPECT_EQ(internal::ShrinkingMultiplier(o, 0), 1.0);
}

// A location on the line: the model is one value, a sample of one datum gives it, least squares
// give the mean. Records the number of data of each Refine call.
struct LocationEstimator {
  using Model = double;
  std::vector<double> values;
  mutable std::vector<int> refine_counts;

  int NumData() const { return static_cast<int>(values.size()); }
  int SampleSize() const { return 1; }
  int Solve(const int* sample, Model* models, int /*capacity*/) const {
    models[0] = values[sample[0]];
    return 1;
  }
  void SquaredErrors(const Model& model, int begin, int count, double* errors) const {
    for (int i = 0; i < count; ++i)
      errors[i] = (values[begin + i] - model) * (values[begin + i] - model);
  }
  bool Refine(const int* indices, int count, Model* model) const {
    refine_counts.push_back(count);
    return Polish(indices, count, model);
  }
  bool Polish(const int* indices, int count, Model* model) const {
    double sum = 0;
    for (int i = 0; i < count; ++i) sum += values[indices[i]];
    *model = sum / count;
    return true;
  }
  bool PolishStep(const int* indices, int count, Model* model) const {
    return Polish(indices, count, model);
  }
  const NeighbourGraph* Neighbours() const { return nullptr; }
};

// 100 data at 0 (first, so that PROSAC's first sample is one), then `near` data at `offset`.
LocationEstimator Location(int near, double offset) {
  LocationEstimator estimator;
  estimator.values.assign(100, 0.0);
  estimator.values.insert(estimator.values.end(), near, offset);
  return estimator;
}

TEST(RansacTest, IteratedLeastSquaresRunWhenTheWiderThresholdHoldsManyMoreData) {
  RansacOptions o;
  o.threshold_px = 1.0;
  // 30 data at 2 (within 3 thresholds): LO's fit on the 100 at 0, then four fits at 3, 7/3, 5/3
  // and 1 threshold: the mean 60/130 = 0.46 keeps the data at 2 within 5/3 (1.54), not within 1.
  LocationEstimator within = Location(30, 2.0);
  RansacResult<double> result = EstimateRobust(within, o);
  ASSERT_TRUE(result.success);
  EXPECT_EQ(result.model, 0.0);  // No fit beat the location 0: the data at 2 cost it 30 t^2.
  EXPECT_EQ(result.num_inliers, 100);
  EXPECT_EQ(within.refine_counts, (std::vector<int>{100, 130, 130, 130, 100}));
  // 30 data at 3.5 (beyond 3 thresholds) or 4 at 2 (4 % more, below lo_shrink_min_gain): LO's
  // fit alone.
  for (LocationEstimator few : {Location(30, 3.5), Location(4, 2.0)}) {
    result = EstimateRobust(few, o);
    ASSERT_TRUE(result.success);
    EXPECT_EQ(few.refine_counts, (std::vector<int>{100}));
  }
  LocationEstimator six = Location(6, 2.0);  // 6 % more.
  EstimateRobust(six, o);
  EXPECT_EQ(six.refine_counts.size(), 5u);
  o.lo_shrink_steps = 0;
  within.refine_counts.clear();
  EstimateRobust(within, o);
  EXPECT_EQ(within.refine_counts, (std::vector<int>{100}));
}

}  // namespace
}  // namespace plumb::robust
