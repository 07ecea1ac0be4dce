// Synthetic pairs as the robust estimator takes them.
#pragma once

#include <random>

#include "lib/robust/pair_estimator.h"
#include "tests/support/synthetic.h"

namespace plumb::testing {

// The pair's matches with its gravity alignments, distortion scale and true focals as the known
// ones, then `outliers` uniform matches (x in [-800, 800], y in [-600, 600] px) appended.
robust::PairData PairDataWithOutliers(const SyntheticPair& pair, int outliers,
                                      std::mt19937_64& rng);

}  // namespace plumb::testing
