// Per-pair errors against ground truth that the real-pair evaluations share (tests/bench/
// bench_pairwise.cc, eval/pairs_table.cc): the transfer error of every ground-truth inlier, and the
// median of a sample.
#pragma once

#include <vector>

#include "lib/robust/pair_model.h"
#include "tests/support/real_pairs.h"

namespace plumb::testing {

// sqrt(SymmetricTransferError2) under estimate at each of pair's ground-truth inliers, in match
// order [px].
std::vector<double> TruthInlierErrors(const RealPair& pair, const robust::PairModel& estimate);

// Median of values (the mean of the two middle ones for an even count); NaN when empty.
double Median(std::vector<double> values);

}  // namespace plumb::testing
