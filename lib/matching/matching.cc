#include "lib/matching/matching.h"

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <functional>
#include <limits>
#include <opencv2/flann.hpp>
#include <set>
#include <thread>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#endif

namespace plumb::matching {
namespace {

using RowMatrixXf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Folds candidate `candidate` at squared distance d_sq into a nearest-two state. Candidates
// arrive in increasing index order, so strict comparisons keep the lowest index on ties: the
// result depends on the data alone.
inline void OfferTo(float d_sq, int candidate, float* d1_sq, float* d2_sq, int* index) {
  if (d_sq < *d1_sq) {
    *d2_sq = *d1_sq;
    *d1_sq = d_sq;
    *index = candidate;
  } else if (d_sq < *d2_sq) {
    *d2_sq = d_sq;
  }
}

// The two smallest squared distances from one descriptor to a set, and the nearest's index.
struct Nearest2 {
  float d1_sq = std::numeric_limits<float>::infinity();
  float d2_sq = std::numeric_limits<float>::infinity();
  int index = -1;

  void Offer(float d_sq, int candidate) { OfferTo(d_sq, candidate, &d1_sq, &d2_sq, &index); }

  // Lowe's ratio on L2 (not squared) distances; 1 when the second neighbour is as close as the
  // first (duplicates: ambiguous by definition).
  float Ratio() const {
    if (index < 0 || !(d2_sq > 0.0f)) return 1.0f;
    return std::sqrt(std::max(d1_sq, 0.0f) / d2_sq);
  }
};

// Nearest-two states of all of B's descriptors, as arrays so that 8 are updated at once.
struct ColumnsNearest2 {
  explicit ColumnsNearest2(int n)
      : d1_sq(n, std::numeric_limits<float>::infinity()),
        d2_sq(n, std::numeric_limits<float>::infinity()),
        index(n, -1) {}
  std::vector<float> d1_sq, d2_sq;
  std::vector<int> index;
};

cv::Mat Continuous(const cv::Mat& m) { return m.isContinuous() ? m : m.clone(); }

// Rows of A per block of the distance matrix: 252 x 8000 floats (8 MB) keeps memory flat for any
// set size. A multiple of the AVX2 tile height.
constexpr int kBlockRows = 252;
constexpr int kTileRows = 6;
constexpr int kTileCols = 16;

// Squared distance from the dot product; the same operation order in the vector code below, so
// both give identical results.
inline float DistanceSq(float a_sq, float b_sq, float dot) {
  return std::max(a_sq + b_sq - 2.0f * dot, 0.0f);
}

// Row r of A (global index) against columns [c_begin, c_end) of one dot-product row.
void ScanScalar(const float* dots_row, float a_sq, const float* b_sq, int c_begin, int c_end, int r,
                Nearest2* row_best, ColumnsNearest2* columns) {
  for (int c = c_begin; c < c_end; ++c) {
    const float d_sq = DistanceSq(a_sq, b_sq[c], dots_row[c]);
    row_best->Offer(d_sq, c);
    OfferTo(d_sq, r, &columns->d1_sq[c], &columns->d2_sq[c], &columns->index[c]);
  }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define PLUMB_MATCHING_HAVE_AVX2_KERNEL 1
#endif

#ifdef PLUMB_MATCHING_HAVE_AVX2_KERNEL
// The build targets baseline x86-64 (SSE2), where Eigen's GEMM and a scalar scan limit exact
// matching; these AVX2/FMA kernels, chosen at run time, make it about three times faster.

// Panels of B per pass (32 x 16 x 128 floats = 256 KB): stays in L2 while A's tiles sweep it.
constexpr int kChunkPanels = 32;

bool HasAvx2Fma() {
  static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
}

// B's rows as column panels of kTileCols, k-major, zero-padded: panel p holds
// packed[(p * dim + k) * kTileCols + c] = b(p * kTileCols + c, k).
std::vector<float> PackPanels(const cv::Mat& b) {
  const int nb = b.rows, dim = b.cols;
  const int panels = (nb + kTileCols - 1) / kTileCols;
  std::vector<float> packed(static_cast<size_t>(panels) * dim * kTileCols, 0.0f);
  for (int j = 0; j < nb; ++j) {
    const float* row = b.ptr<float>(j);
    float* out =
        packed.data() + static_cast<size_t>(j / kTileCols) * dim * kTileCols + j % kTileCols;
    for (int k = 0; k < dim; ++k) out[k * kTileCols] = row[k];
  }
  return packed;
}

// dots[r * stride + c] = a_r . b_c for rows r < rows (a multiple of kTileRows, row-major with
// stride dim) and all packed columns of B (stride = panels * kTileCols).
__attribute__((target("avx2,fma"))) void BlockDotsAvx2(const float* a, int rows,
                                                       const float* packed, int panels, int dim,
                                                       float* dots, int stride) {
  for (int p0 = 0; p0 < panels; p0 += kChunkPanels) {
    const int p1 = std::min(panels, p0 + kChunkPanels);
    for (int r0 = 0; r0 < rows; r0 += kTileRows) {
      const float* a_tile = a + static_cast<size_t>(r0) * dim;
      for (int p = p0; p < p1; ++p) {
        const float* panel = packed + static_cast<size_t>(p) * dim * kTileCols;
        __m256 acc[kTileRows][2];
#pragma GCC unroll 6
        for (int r = 0; r < kTileRows; ++r) acc[r][0] = acc[r][1] = _mm256_setzero_ps();
        for (int k = 0; k < dim; ++k) {
          const __m256 b0 = _mm256_loadu_ps(panel + k * kTileCols);
          const __m256 b1 = _mm256_loadu_ps(panel + k * kTileCols + 8);
#pragma GCC unroll 6
          for (int r = 0; r < kTileRows; ++r) {
            const __m256 x = _mm256_broadcast_ss(a_tile + r * dim + k);
            acc[r][0] = _mm256_fmadd_ps(x, b0, acc[r][0]);
            acc[r][1] = _mm256_fmadd_ps(x, b1, acc[r][1]);
          }
        }
        float* out = dots + static_cast<size_t>(r0) * stride + p * kTileCols;
#pragma GCC unroll 6
        for (int r = 0; r < kTileRows; ++r) {
          _mm256_storeu_ps(out + r * stride, acc[r][0]);
          _mm256_storeu_ps(out + r * stride + 8, acc[r][1]);
        }
      }
    }
  }
}

// ScanScalar over a whole row, 8 columns at a time. Each lane keeps its own nearest two (d2 =
// min(d2, max(d, d1)) is the branch-free form of OfferTo); the lanes are merged at the end,
// lowest index first on ties, so the result equals the scalar scan's exactly.
__attribute__((target("avx2,fma"))) void ScanAvx2(const float* dots_row, float a_sq,
                                                  const float* b_sq, int nb, int r,
                                                  Nearest2* row_best, ColumnsNearest2* columns) {
  const int nv = nb / 8 * 8;
  const __m256 ra = _mm256_set1_ps(a_sq), two = _mm256_set1_ps(2.0f), zero = _mm256_setzero_ps();
  const __m256i r_index = _mm256_set1_epi32(r);
  __m256i c_index = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i eight = _mm256_set1_epi32(8);
  __m256 best1 = _mm256_set1_ps(std::numeric_limits<float>::infinity()), best2 = best1;
  __m256i index1 = _mm256_set1_epi32(-1);
  float* col_d1 = columns->d1_sq.data();
  float* col_d2 = columns->d2_sq.data();
  int* col_index = columns->index.data();
  for (int c = 0; c < nv; c += 8) {
    const __m256 d = _mm256_max_ps(_mm256_sub_ps(_mm256_add_ps(ra, _mm256_loadu_ps(b_sq + c)),
                                                 _mm256_mul_ps(two, _mm256_loadu_ps(dots_row + c))),
                                   zero);
    const __m256 row_closer = _mm256_cmp_ps(d, best1, _CMP_LT_OQ);
    best2 = _mm256_min_ps(best2, _mm256_max_ps(d, best1));
    best1 = _mm256_min_ps(best1, d);
    index1 = _mm256_blendv_epi8(index1, c_index, _mm256_castps_si256(row_closer));
    c_index = _mm256_add_epi32(c_index, eight);

    __m256 c1 = _mm256_loadu_ps(col_d1 + c), c2 = _mm256_loadu_ps(col_d2 + c);
    __m256i ci = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(col_index + c));
    const __m256 col_closer = _mm256_cmp_ps(d, c1, _CMP_LT_OQ);
    c2 = _mm256_min_ps(c2, _mm256_max_ps(d, c1));
    c1 = _mm256_min_ps(c1, d);
    ci = _mm256_blendv_epi8(ci, r_index, _mm256_castps_si256(col_closer));
    _mm256_storeu_ps(col_d1 + c, c1);
    _mm256_storeu_ps(col_d2 + c, c2);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(col_index + c), ci);
  }
  alignas(32) float lane_d1[8], lane_d2[8];
  alignas(32) int lane_index[8];
  _mm256_store_ps(lane_d1, best1);
  _mm256_store_ps(lane_d2, best2);
  _mm256_store_si256(reinterpret_cast<__m256i*>(lane_index), index1);
  // The two smallest of all lanes' two smallest are the row's two smallest.
  Nearest2 merged;
  for (int l = 0; l < 8; ++l) {
    merged.Offer(lane_d1[l], 0);
    merged.Offer(lane_d2[l], 0);
  }
  merged.index = -1;
  for (int l = 0; l < 8; ++l) {
    if (lane_index[l] >= 0 && lane_d1[l] == merged.d1_sq &&
        (merged.index < 0 || lane_index[l] < merged.index)) {
      merged.index = lane_index[l];
    }
  }
  *row_best = merged;
  ScanScalar(dots_row, a_sq, b_sq, nv, nb, r, row_best, columns);  // The last nb % 8 columns.
}
#endif  // PLUMB_MATCHING_HAVE_AVX2_KERNEL

// Whether BruteForceNearest runs the AVX2 kernels on this CPU.
bool FastBruteForce() {
#ifdef PLUMB_MATCHING_HAVE_AVX2_KERNEL
  return HasAvx2Fma();
#else
  return false;
#endif
}

// Descriptors per set above which FLANN (4 trees, 128 checks) beats brute force, one thread on a
// 2-core AMD EPYC (bench_features). 8000 x 8000 RootSIFT: 0.17 s with the AVX2 kernels, 0.54 s
// with Eigen's SSE2 GEMM, 0.48 s FLANN; with AVX2, brute force still wins at 32000 (3.1 s vs
// 4.0 s) and 40000 (4.8 s vs 5.3 s).
constexpr double kCrossoverFastBruteForce = 40000;
constexpr double kCrossoverBaseline = 7000;

// Exact nearest two in both directions from one distance matrix, built block by block as
// |a|^2 + |b|^2 - 2 a.b (a GEMM: several times faster than cv::BFMatcher's pairwise loop).
void BruteForceNearest(const cv::Mat& a, const cv::Mat& b, bool simd, std::vector<Nearest2>* a_to_b,
                       std::vector<Nearest2>* b_to_a) {
  const int na = a.rows, nb = b.rows, dim = a.cols;
  Eigen::Map<const RowMatrixXf> A(a.ptr<float>(), na, dim);
  Eigen::Map<const RowMatrixXf> B(b.ptr<float>(), nb, dim);
  const Eigen::VectorXf a_sq = A.rowwise().squaredNorm();
  const Eigen::VectorXf b_sq = B.rowwise().squaredNorm();
  a_to_b->assign(na, Nearest2());
  ColumnsNearest2 columns(nb);

  bool avx2 = false;
  int stride = nb;
  std::vector<float> packed, a_block;
#ifdef PLUMB_MATCHING_HAVE_AVX2_KERNEL
  avx2 = simd && HasAvx2Fma();
  const int panels = (nb + kTileCols - 1) / kTileCols;
  if (avx2) {
    packed = PackPanels(b);
    stride = panels * kTileCols;
    a_block.resize(static_cast<size_t>(kBlockRows) * dim);
  }
#else
  (void)simd;
#endif
  // Room for a block's rows rounded up to whole tiles.
  std::vector<float> dots(static_cast<size_t>(std::min(kBlockRows, na + kTileRows)) * stride);

  for (int r0 = 0; r0 < na; r0 += kBlockRows) {
    const int m = std::min(kBlockRows, na - r0);
    if (avx2) {
#ifdef PLUMB_MATCHING_HAVE_AVX2_KERNEL
      const int rows = (m + kTileRows - 1) / kTileRows * kTileRows;
      std::copy_n(a.ptr<float>(r0), static_cast<size_t>(m) * dim, a_block.begin());
      std::fill(a_block.begin() + static_cast<size_t>(m) * dim,
                a_block.begin() + static_cast<size_t>(rows) * dim, 0.0f);
      BlockDotsAvx2(a_block.data(), rows, packed.data(), panels, dim, dots.data(), stride);
      for (int r = 0; r < m; ++r) {
        ScanAvx2(dots.data() + static_cast<size_t>(r) * stride, a_sq[r0 + r], b_sq.data(), nb,
                 r0 + r, &(*a_to_b)[r0 + r], &columns);
      }
#endif
    } else {
      Eigen::Map<RowMatrixXf>(dots.data(), m, nb).noalias() = A.middleRows(r0, m) * B.transpose();
      for (int r = 0; r < m; ++r) {
        ScanScalar(dots.data() + static_cast<size_t>(r) * stride, a_sq[r0 + r], b_sq.data(), 0, nb,
                   r0 + r, &(*a_to_b)[r0 + r], &columns);
      }
    }
  }
  b_to_a->resize(nb);
  for (int c = 0; c < nb; ++c) {
    (*b_to_a)[c] = {columns.d1_sq[c], columns.d2_sq[c], columns.index[c]};
  }
}

// Nearest two in `data` for each row of `queries` listed in `query_rows` (all rows if empty),
// through a seeded kd-tree forest.
void FlannNearest(const cv::Mat& data, const cv::Mat& queries, const std::vector<int>& query_rows,
                  const MatchOptions& options, std::vector<Nearest2>* out) {
  // cvflann draws its random split dimensions and shuffles from the calling thread's
  // cv::theRNG(); seed it for the build and give the caller its generator back afterwards.
  cv::RNG& rng = cv::theRNG();
  const cv::RNG saved = rng;
  rng = cv::RNG(options.flann_seed);
  cv::flann::Index index(data, cv::flann::KDTreeIndexParams(options.flann_trees),
                         cvflann::FLANN_DIST_L2);
  rng = saved;

  cv::Mat q;
  if (query_rows.empty()) {
    q = queries;
  } else {
    q.create(static_cast<int>(query_rows.size()), queries.cols, CV_32F);
    for (int k = 0; k < q.rows; ++k) queries.row(query_rows[k]).copyTo(q.row(k));
  }
  cv::Mat indices, dists_sq;
  index.knnSearch(q, indices, dists_sq, 2, cv::flann::SearchParams(options.flann_checks));
  out->assign(queries.rows, Nearest2());
  for (int k = 0; k < q.rows; ++k) {
    Nearest2& n = (*out)[query_rows.empty() ? k : query_rows[k]];
    const int i1 = indices.at<int>(k, 0), i2 = indices.at<int>(k, 1);
    if (i1 < 0 || i2 < 0) continue;  // Too few leaves reached: treat as unmatched.
    n.index = i1;
    n.d1_sq = dists_sq.at<float>(k, 0);
    n.d2_sq = dists_sq.at<float>(k, 1);
  }
}

// Runs job(k) for every k in [0, n) on `threads` workers (0 = all cores), each claiming the next
// k in turn, so that uneven jobs balance.
void ParallelFor(int n, int threads, const std::function<void(int)>& job) {
  int workers = threads > 0 ? threads : static_cast<int>(std::thread::hardware_concurrency());
  workers = std::clamp(workers, 1, std::max(n, 1));
  std::atomic<int> next{0};
  auto work = [&]() {
    for (int k = next++; k < n; k = next++) job(k);
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < workers; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
}

// Coarse matches of every pair i < j of the images' strongest descriptors: score[i * n + j].
std::vector<int> CoarseScores(const std::vector<features::ImageFeatures>& features,
                              const PairSelectionOptions& options, const MatchOptions& match) {
  const int n = static_cast<int>(features.size());
  std::vector<cv::Mat> coarse(n);
  ParallelFor(n, options.threads, [&](int i) {
    coarse[i] = features::UnitDescriptors(features[i], options.coarse_keypoints);
  });
  MatchOptions exact = match;
  exact.method = MatchOptions::Method::kBruteForce;  // A few hundred rows: a kd-tree costs more.
  std::vector<int> score(static_cast<size_t>(n) * n, 0);
  std::atomic<int> done{0};
  if (options.progress) options.progress("pair selection", 0, n);
  ParallelFor(n, options.threads, [&](int i) {
    for (int j = i + 1; j < n; ++j) {
      score[static_cast<size_t>(i) * n + j] =
          static_cast<int>(MatchDescriptors(coarse[i], coarse[j], exact).size());
    }
    if (options.progress) options.progress("pair selection", ++done, n);
  });
  return score;
}

// kCoarse's choice among the scored pairs (PairSelectionOptions::Mode::kCoarse).
std::vector<std::pair<int, int>> CoarsePairs(int n, const std::vector<int>& score,
                                             const PairSelectionOptions& options) {
  struct Candidate {
    int score, i, j;
  };
  std::vector<Candidate> candidates;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const int s = score[static_cast<size_t>(i) * n + j];
      if (s >= options.coarse_min_matches) candidates.push_back({s, i, j});
    }
  }
  // Strongest first, ties in index order: the choice depends on the scores alone.
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) {
    if (a.score != b.score) return a.score > b.score;
    return a.i != b.i ? a.i < b.i : a.j < b.j;
  });
  std::vector<std::vector<int>> neighbours(n);
  std::vector<char> linked(static_cast<size_t>(n) * n, 0);
  std::vector<std::pair<int, int>> pairs;
  for (const Candidate& c : candidates) {
    const int degree = static_cast<int>(std::min(neighbours[c.i].size(), neighbours[c.j].size()));
    bool triangle = false;
    for (int k : neighbours[c.i]) triangle = triangle || linked[static_cast<size_t>(k) * n + c.j];
    if (degree >= options.coarse_min_degree && triangle) continue;
    neighbours[c.i].push_back(c.j);
    neighbours[c.j].push_back(c.i);
    linked[static_cast<size_t>(c.i) * n + c.j] = linked[static_cast<size_t>(c.j) * n + c.i] = 1;
    pairs.push_back({c.i, c.j});
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

}  // namespace

std::string MatchOptions::Check() const {
  if (!(max_ratio > 0.0f && max_ratio <= 1.0f)) return "max_ratio must be in (0, 1]";
  if (flann_min_descriptors < 0) return "flann_min_descriptors must be 0 (measured) or positive";
  if (flann_trees < 1) return "flann_trees must be at least 1";
  if (flann_checks < 2) return "flann_checks must be at least 2";
  if (min_matches < 0) return "min_matches must be non-negative";
  if (threads < 0) return "threads must be 0 (all cores) or positive";
  return "";
}

std::string PairSelectionOptions::Check() const {
  if (window < 1) return "window must be at least 1";
  if (coarse_keypoints < 2) return "coarse_keypoints must be at least 2";
  if (coarse_min_matches < 1) return "coarse_min_matches must be at least 1";
  if (coarse_min_degree < 0) return "coarse_min_degree must be non-negative";
  if (coarse_min_images < 0) return "coarse_min_images must be non-negative";
  if (threads < 0) return "threads must be 0 (all cores) or positive";
  return "";
}

std::vector<Match> MatchDescriptors(const cv::Mat& a_in, const cv::Mat& b_in,
                                    const MatchOptions& options) {
  std::vector<Match> matches;
  if (a_in.rows < 2 || b_in.rows < 2 || a_in.type() != CV_32F || b_in.type() != CV_32F ||
      a_in.cols != b_in.cols || a_in.cols == 0) {
    return matches;
  }
  const cv::Mat a = Continuous(a_in), b = Continuous(b_in);

  bool flann = options.method == MatchOptions::Method::kFlann;
  if (options.method == MatchOptions::Method::kAuto) {
    const double crossover = options.flann_min_descriptors > 0  ? options.flann_min_descriptors
                             : options.simd && FastBruteForce() ? kCrossoverFastBruteForce
                                                                : kCrossoverBaseline;
    flann = std::sqrt(static_cast<double>(a.rows) * b.rows) >= crossover;
  }

  std::vector<Nearest2> a_to_b, b_to_a;
  if (flann) {
    FlannNearest(b, a, {}, options, &a_to_b);
    // Only B's descriptors that some i picked (and that passed i's ratio test) can end in a
    // mutual match, so the reverse search is limited to them; the result is the same.
    std::vector<int> wanted;
    for (const Nearest2& n : a_to_b) {
      if (n.index >= 0 && n.Ratio() < options.max_ratio) wanted.push_back(n.index);
    }
    std::sort(wanted.begin(), wanted.end());
    wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());
    if (wanted.empty()) return matches;
    FlannNearest(a, b, wanted, options, &b_to_a);
  } else {
    BruteForceNearest(a, b, options.simd, &a_to_b, &b_to_a);
  }

  for (int i = 0; i < a.rows; ++i) {
    const Nearest2& forward = a_to_b[i];
    if (forward.index < 0) continue;
    const Nearest2& backward = b_to_a[forward.index];
    if (backward.index != i) continue;
    const float ratio = std::max(forward.Ratio(), backward.Ratio());
    if (ratio < options.max_ratio) matches.push_back({i, forward.index, ratio});
  }
  return matches;
}

std::vector<Match> MatchFeatures(const features::ImageFeatures& a, const features::ImageFeatures& b,
                                 const MatchOptions& options) {
  // Converted per pair: holding every image's float rows would take four times the memory.
  return MatchDescriptors(features::UnitDescriptors(a), features::UnitDescriptors(b), options);
}

std::vector<std::pair<int, int>> SelectPairs(int n, const PairSelectionOptions& options) {
  std::set<std::pair<int, int>> pairs;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const bool forward = j - i <= options.window;
      // With wrap, j is also i's successor when going round past the last image.
      const bool wrapped = options.wrap && (i + n - j) <= options.window;
      if (options.mode != PairSelectionOptions::Mode::kSequential || forward || wrapped) {
        pairs.insert({i, j});
      }
    }
  }
  return {pairs.begin(), pairs.end()};
}

std::vector<std::pair<int, int>> SelectPairs(const std::vector<features::ImageFeatures>& features,
                                             const PairSelectionOptions& options,
                                             const MatchOptions& match) {
  const int n = static_cast<int>(features.size());
  if (options.mode != PairSelectionOptions::Mode::kCoarse || n < options.coarse_min_images) {
    return SelectPairs(n, options);
  }
  return CoarsePairs(n, CoarseScores(features, options, match), options);
}

std::vector<PairMatches> MatchPairs(const std::vector<features::ImageFeatures>& features,
                                    const std::vector<std::pair<int, int>>& pairs,
                                    const MatchOptions& options) {
  const int n_images = static_cast<int>(features.size());
  const int n = static_cast<int>(pairs.size());
  std::vector<PairMatches> slots(n);
  std::vector<char> keep(n, 0);

  // Workers claim pairs in turn and fill only their own slot: input order for any thread count.
  std::atomic<int> done{0};
  if (options.progress) options.progress("matching", 0, n);
  ParallelFor(n, options.threads, [&](int k) {
    const auto [ia, ib] = pairs[k];
    if (ia >= 0 && ib >= 0 && ia < n_images && ib < n_images && ia != ib) {
      slots[k].image_a = ia;
      slots[k].image_b = ib;
      try {
        slots[k].matches = MatchFeatures(features[ia], features[ib], options);
        keep[k] = static_cast<int>(slots[k].matches.size()) >= options.min_matches;
      } catch (const std::exception&) {
        // OpenCV failed (allocation): the pair has no usable matches.
      }
    }
    if (options.progress) options.progress("matching", ++done, n);
  });

  std::vector<PairMatches> out;
  for (int k = 0; k < n; ++k) {
    if (keep[k]) out.push_back(std::move(slots[k]));
  }
  return out;
}

}  // namespace plumb::matching
