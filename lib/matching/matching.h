// Descriptor matching between images: mutual nearest neighbours that also pass Lowe's ratio test
// (Lowe, IJCV 2004) in both directions, by exact brute force or a FLANN kd-tree forest.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "lib/features/features.h"
#include "lib/progress.h"

namespace plumb::matching {

// Keypoint i of image A and keypoint j of image B are each other's nearest neighbour.
struct Match {
  int i = 0;
  int j = 0;
  // The larger of the two ratio-test values d1/d2 (A->B for i, B->A for j), on L2 distances
  // (not squared). Lower is more distinctive; always < MatchOptions::max_ratio.
  float ratio = 0.0f;
};

struct PairMatches {
  int image_a = 0;
  int image_b = 0;
  // Sorted by increasing i.
  std::vector<Match> matches;
};

struct MatchOptions {
  enum class Method {
    kAuto,        // FLANN when sqrt(|A| |B|) >= the crossover below, else brute force.
    kBruteForce,  // Exact (a blocked GEMM on |a|^2 + |b|^2 - 2 a.b).
    kFlann,       // Approximate kd-tree forest, deterministic (seeded).
  };

  // Lowe's ratio d1/d2 on L2 distances (not squared) must be below this in both directions.
  float max_ratio = 0.8f;
  Method method = Method::kAuto;
  // kAuto's crossover, in descriptors per set; 0 = measured for this CPU (bench_features): about
  // 40000 where the AVX2 brute-force kernels run, 7000 on baseline x86-64. Below it exact search
  // is faster, and it never loses matches to approximation.
  int flann_min_descriptors = 0;
  // Brute force may use the CPU's AVX2/FMA kernel; false forces the portable Eigen GEMM, whose
  // float rounding (hence near-tie outcomes) is the same on every x86-64 machine.
  bool simd = true;
  int flann_trees = 4;
  // Leaves visited per query; more is slower and closer to exact.
  int flann_checks = 128;
  // Seeds the kd-tree construction, so repeated runs give the same matches.
  std::uint32_t flann_seed = 0x5eed;
  // MatchPairs drops pairs with fewer matches than this.
  int min_matches = 16;
  // MatchPairs' worker threads across pairs; 0 = all cores. The output does not depend on it.
  int threads = 0;
  Progress progress;  // MatchPairs reports stage "matching" per pair.

  // Empty when valid, else what is wrong.
  std::string Check() const;
};

// Mutual nearest neighbours between descriptor rows of `a` and `b` (CV_32F, same width) that pass
// the ratio test both ways, sorted by increasing i. Empty when either set has fewer than two rows
// (the ratio test needs a second neighbour) or the types disagree. Requires options.Check() empty.
std::vector<Match> MatchDescriptors(const cv::Mat& a, const cv::Mat& b,
                                    const MatchOptions& options);

// MatchDescriptors on two images' features (features::UnitDescriptors of each).
std::vector<Match> MatchFeatures(const features::ImageFeatures& a, const features::ImageFeatures& b,
                                 const MatchOptions& options);

struct PairSelectionOptions {
  enum class Mode {
    kAll,         // Every pair i < j.
    kSequential,  // i with i+1 .. i+window (an ordered sweep).
    // The pairs whose strongest keypoints match, for large unordered sets (the job of Hugin's
    // cpfind --multirow, without its intermediate alignment): the coarse_keypoints strongest
    // descriptors of every image are matched against every other image's (256 of 4000 take
    // 1/500 of a full match's time: 4.8 s for the 44,850 pairs of scripts/eval/load.sh's 300
    // images, whose 2034 selected pairs then take 106 s); pairs with at least coarse_min_matches
    // are candidates. Strongest first, a candidate is kept when one of its images has fewer than
    // coarse_min_degree pairs so far, or when no kept pair links both images to a third one
    // (a triangle would make it redundant). So each image keeps its best few overlaps and rows
    // of a multi-row set stay linked along their length. Below coarse_min_images images: every
    // pair. Needs the features overload of SelectPairs.
    kCoarse,
  };

  Mode mode = Mode::kAll;
  // kSequential: how many successors each image is paired with.
  int window = 2;
  // kSequential: successors wrap past the last image to the first (a closed 360-degree sweep).
  bool wrap = false;
  // kCoarse: descriptors per image in the coarse matching, the strongest [count].
  int coarse_keypoints = 256;
  // kCoarse: coarse matches for a pair to be a candidate [count]; pairs of unrelated images have
  // a few chance matches.
  int coarse_min_matches = 8;
  // kCoarse: pairs each image keeps regardless of triangles, its strongest candidates [count].
  int coarse_min_degree = 6;
  // kCoarse: sets with fewer images match every pair [count].
  int coarse_min_images = 40;
  // kCoarse: workers for the coarse matching; 0 = all cores. The output does not depend on it.
  int threads = 0;
  Progress progress;  // kCoarse reports stage "pair selection" per image.

  // Empty when valid, else what is wrong.
  std::string Check() const;
};

// Image pairs (i, j) with i < j, sorted, without duplicates, for n images. kCoarse, which needs
// the features, gives every pair here.
std::vector<std::pair<int, int>> SelectPairs(int n, const PairSelectionOptions& options);

// The same for the images of `features`, kCoarse included: its coarse matching is exact and
// takes the ratio test and simd of `match` (not its method, threads, progress or min_matches).
// Requires options.Check() and match.Check() empty.
std::vector<std::pair<int, int>> SelectPairs(const std::vector<features::ImageFeatures>& features,
                                             const PairSelectionOptions& options,
                                             const MatchOptions& match);

// Matches of each pair (first = image_a) with at least options.min_matches matches, in the order
// of `pairs`, with options.threads workers across pairs. Pairs naming a missing image are skipped.
std::vector<PairMatches> MatchPairs(const std::vector<features::ImageFeatures>& features,
                                    const std::vector<std::pair<int, int>>& pairs,
                                    const MatchOptions& options);

}  // namespace plumb::matching
