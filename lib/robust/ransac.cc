#include "lib/robust/ransac.h"

namespace plumb::robust {

std::string RansacOptions::Check() const {
  if (!(threshold_px > 0)) return "ransac: threshold_px must be positive";
  if (!(confidence > 0 && confidence < 1)) return "ransac: confidence must be in (0, 1)";
  if (max_iterations < 1) return "ransac: max_iterations must be at least 1";
  if (min_iterations < 0 || min_iterations > max_iterations) {
    return "ransac: min_iterations must be in [0, max_iterations]";
  }
  if (spatial_coherence < 0) return "ransac: spatial_coherence must be >= 0";
  if (max_lo_rounds < 0 || polish_rounds < 0) return "ransac: rounds must be >= 0";
  if (lo_max_points < 8) return "ransac: lo_max_points must be at least 8";
  if (!(lo_threshold_multiplier >= 1)) return "ransac: lo_threshold_multiplier must be >= 1";
  if (lo_shrink_steps < 0) return "ransac: lo_shrink_steps must be >= 0";
  if (!(lo_shrink_min_gain >= 0)) return "ransac: lo_shrink_min_gain must be >= 0";
  if (polish_max_points < 8) return "ransac: polish_max_points must be at least 8";
  return "";
}

int RequiredIterations(double inlier_ratio, int sample_size, double confidence,
                       int max_iterations) {
  const double all_inlier = std::pow(std::clamp(inlier_ratio, 0.0, 1.0), sample_size);
  if (all_inlier >= 1.0 - 1e-12) return 1;
  if (all_inlier <= 1e-12) return max_iterations;
  const double k = std::log(1.0 - confidence) / std::log(1.0 - all_inlier);
  return static_cast<int>(std::min<double>(std::ceil(k), max_iterations));
}

ProsacSampler::ProsacSampler(int num_data, int sample_size, std::uint64_t seed)
    : num_data_(num_data), m_(sample_size), rng_(seed), n_(sample_size), T_n_prime_(1) {
  // T_n: expected number of samples drawn from the first n points among T_N = 200000 samples.
  constexpr double kTN = 200000;
  T_n_ = kTN;
  for (int i = 0; i < m_; ++i) T_n_ *= static_cast<double>(m_ - i) / (num_data_ - i);
}

void ProsacSampler::Draw(int* sample) {
  ++t_;
  if (t_ == T_n_prime_ && n_ < num_data_) {
    const double T_next = T_n_ * (n_ + 1) / (n_ + 1 - m_);
    T_n_prime_ += static_cast<int>(std::ceil(T_next - T_n_));
    T_n_ = T_next;
    ++n_;
  }
  // Past the schedule, sample the whole prefix; otherwise the newest point is always in.
  const bool whole_prefix = T_n_prime_ < t_ || n_ >= num_data_;
  const int pool = whole_prefix ? n_ : n_ - 1;
  const int draw = whole_prefix ? m_ : m_ - 1;
  for (int k = 0; k < draw; ++k) {
    while (true) {
      const int candidate = std::uniform_int_distribution<int>(0, pool - 1)(rng_);
      if (std::find(sample, sample + k, candidate) == sample + k) {
        sample[k] = candidate;
        break;
      }
    }
  }
  if (!whole_prefix) sample[m_ - 1] = n_ - 1;
}

void UniformSampler::Draw(int* sample) {
  for (int k = 0; k < m_; ++k) {
    while (true) {
      const int candidate = std::uniform_int_distribution<int>(0, num_data_ - 1)(rng_);
      if (std::find(sample, sample + k, candidate) == sample + k) {
        sample[k] = candidate;
        break;
      }
    }
  }
}

}  // namespace plumb::robust
