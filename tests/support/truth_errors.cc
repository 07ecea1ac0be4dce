#include "tests/support/truth_errors.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace plumb::testing {

std::vector<double> TruthInlierErrors(const RealPair& pair, const robust::PairModel& estimate) {
  std::vector<double> errors;
  errors.reserve(pair.num_truth_inliers);
  for (size_t i = 0; i < pair.data.x1.size(); ++i) {
    if (!pair.truth_inliers[i]) continue;
    errors.push_back(std::sqrt(robust::SymmetricTransferError2(estimate, pair.data.scales,
                                                               pair.data.x1[i], pair.data.x2[i])));
  }
  return errors;
}

double Median(std::vector<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t n = values.size();
  std::nth_element(values.begin(), values.begin() + n / 2, values.end());
  const double upper = values[n / 2];
  if (n % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(values.begin(), values.begin() + n / 2));
}

}  // namespace plumb::testing
