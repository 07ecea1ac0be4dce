#include "tests/support/pair_data.h"

#include "tests/support/random_vectors.h"

namespace plumb::testing {

robust::PairData PairDataWithOutliers(const SyntheticPair& pair, int outliers,
                                      std::mt19937_64& rng) {
  robust::PairData data;
  data.x1 = pair.x1;
  data.x2 = pair.x2;
  std::uniform_real_distribution<double> x(-800, 800), y(-600, 600);
  for (int k = 0; k < outliers; ++k) {
    data.x1.push_back(DrawVec2(x, y, rng));
    data.x2.push_back(DrawVec2(x, y, rng));
  }
  data.scales = {pair.prior.distortion_scale_px, pair.prior.distortion_scale_px};
  data.has_gravity = true;
  data.R1_align = pair.prior.R1_align;
  data.R2_align = pair.prior.R2_align;
  data.known_focal1_px = pair.f1;
  data.known_focal2_px = pair.f2;
  return data;
}

}  // namespace plumb::testing
