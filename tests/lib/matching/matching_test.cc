#include "lib/matching/matching.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <mutex>
#include <numeric>
#include <opencv2/imgproc.hpp>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "lib/camera/camera.h"
#include "lib/synth/synth.h"
#include "tests/support/images.h"

namespace plumb::matching {
namespace {

using features::ImageFeatures;
using Method = MatchOptions::Method;

// RootSIFT-like rows: non-negative, unit L2 norm.
void Normalise(cv::Mat row) {
  cv::max(row, 0.0, row);
  row /= cv::norm(row, cv::NORM_L2);
}

cv::Mat RandomDescriptor(std::mt19937* rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  cv::Mat d(1, 128, CV_32F);
  for (int k = 0; k < 128; ++k) d.at<float>(k) = u(*rng);
  Normalise(d);
  return d;
}

cv::Mat Noisy(const cv::Mat& d, float sigma, std::mt19937* rng) {
  std::normal_distribution<float> n(0.0f, sigma);
  cv::Mat out = d.clone();
  for (int k = 0; k < 128; ++k) out.at<float>(k) += n(*rng);
  Normalise(out);
  return out;
}

// A: noisy copies (sigma per coordinate, before renormalising; typical coordinates are ~0.09) of
// `shared` base descriptors plus distractors. B: other noisy copies, shuffled,
// with distractors of its own and, for `twins` of the bases, a second near-identical copy that
// makes them ambiguous (the ratio test must reject those).
struct Synthetic {
  cv::Mat a, b;
  std::vector<int> truth;     // Per row of A: its true partner in B, or -1.
  std::vector<char> twinned;  // Per row of A: its base has a twin in B.
};

Synthetic MakeSynthetic(int shared, int distractors, int twins, std::uint32_t seed,
                        float sigma = 0.02f) {
  std::mt19937 rng(seed);
  std::vector<cv::Mat> base;
  for (int k = 0; k < shared; ++k) base.push_back(RandomDescriptor(&rng));

  Synthetic s;
  for (int k = 0; k < shared; ++k) {
    s.a.push_back(Noisy(base[k], sigma, &rng));
    s.truth.push_back(-1);
    s.twinned.push_back(k < twins);
  }
  for (int k = 0; k < distractors; ++k) {
    s.a.push_back(RandomDescriptor(&rng));
    s.truth.push_back(-1);
    s.twinned.push_back(0);
  }
  // B's rows in a random order; remember where base k's primary copy went.
  std::vector<cv::Mat> b_rows;
  std::vector<int> base_of_row;
  for (int k = 0; k < shared; ++k) {
    b_rows.push_back(Noisy(base[k], sigma, &rng));
    base_of_row.push_back(k);
  }
  for (int k = 0; k < twins; ++k) {
    b_rows.push_back(Noisy(b_rows[k], 0.002f, &rng));
    base_of_row.push_back(-1);
  }
  for (int k = 0; k < distractors + 100; ++k) {
    b_rows.push_back(RandomDescriptor(&rng));
    base_of_row.push_back(-1);
  }
  std::vector<int> order(b_rows.size());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  for (int r = 0; r < static_cast<int>(order.size()); ++r) {
    s.b.push_back(b_rows[order[r]]);
    if (base_of_row[order[r]] >= 0) s.truth[base_of_row[order[r]]] = r;
  }
  return s;
}

struct Score {
  int correct = 0;
  int wrong = 0;
  int twins_matched = 0;
};

Score Evaluate(const Synthetic& s, const std::vector<Match>& matches) {
  Score score;
  for (const Match& m : matches) {
    if (s.truth[m.i] == m.j) {
      ++score.correct;
    } else {
      ++score.wrong;
    }
    if (s.twinned[m.i]) ++score.twins_matched;
  }
  return score;
}

// Exact Lowe ratio of row `q` of `queries` against `data`, in double.
double ExactRatio(const cv::Mat& queries, int q, const cv::Mat& data, int* nearest) {
  double d1 = 1e300, d2 = 1e300;
  for (int r = 0; r < data.rows; ++r) {
    const double d = cv::norm(queries.row(q), data.row(r), cv::NORM_L2);
    if (d < d1) {
      d2 = d1;
      d1 = d;
      *nearest = r;
    } else if (d < d2) {
      d2 = d;
    }
  }
  return d1 / d2;
}

TEST(MatchOptions, Check) {
  EXPECT_EQ(MatchOptions().Check(), "");
  MatchOptions o;
  o.max_ratio = 0.0f;
  EXPECT_NE(o.Check(), "");
  o = MatchOptions();
  o.max_ratio = 1.5f;
  EXPECT_NE(o.Check(), "");
  o = MatchOptions();
  o.flann_checks = 0;
  EXPECT_NE(o.Check(), "");
  o = MatchOptions();
  o.min_matches = -1;
  EXPECT_NE(o.Check(), "");
  EXPECT_EQ(PairSelectionOptions().Check(), "");
  PairSelectionOptions p;
  p.window = 0;
  EXPECT_NE(p.Check(), "");
}

TEST(MatchDescriptors, BruteForceFindsTheTrueCorrespondences) {
  // Noisier than the FLANN test below: uniform random vectors are a kd-tree's worst case, while
  // the exact search should cope.
  const Synthetic s = MakeSynthetic(1500, 500, 200, 7, 0.03f);
  MatchOptions options;
  options.method = Method::kBruteForce;
  const std::vector<Match> matches = MatchDescriptors(s.a, s.b, options);
  const Score score = Evaluate(s, matches);
  const int matched = static_cast<int>(matches.size());
  EXPECT_GT(score.correct, 0.99 * matched);      // Precision.
  EXPECT_GT(score.correct, 0.9 * (1500 - 200));  // Recall of the unambiguous ones (~97%).
  EXPECT_LT(score.twins_matched, 10);            // The ratio test rejects ambiguous ones.

  // Sorted by i, one match per i and per j, ratios exactly Lowe's (the larger of both ways).
  std::vector<char> used_j(s.b.rows, 0);
  for (int k = 0; k < matched; ++k) {
    const Match& m = matches[k];
    if (k > 0) {
      EXPECT_LT(matches[k - 1].i, m.i);
    }
    EXPECT_FALSE(used_j[m.j]);
    used_j[m.j] = 1;
    EXPECT_GE(m.ratio, 0.0f);
    EXPECT_LT(m.ratio, options.max_ratio);
    if (k % 50 == 0) {  // Exact check on a sample (it is quadratic).
      int nn_ab = -1, nn_ba = -1;
      const double r_ab = ExactRatio(s.a, m.i, s.b, &nn_ab);
      const double r_ba = ExactRatio(s.b, m.j, s.a, &nn_ba);
      EXPECT_EQ(nn_ab, m.j);
      EXPECT_EQ(nn_ba, m.i);
      EXPECT_NEAR(m.ratio, std::max(r_ab, r_ba), 1e-4);
    }
  }

  // The portable kernel finds the same matches (ratios equal to float rounding).
  options.simd = false;
  const std::vector<Match> portable = MatchDescriptors(s.a, s.b, options);
  ASSERT_EQ(portable.size(), matches.size());
  for (size_t k = 0; k < matches.size(); ++k) {
    EXPECT_EQ(portable[k].i, matches[k].i);
    EXPECT_EQ(portable[k].j, matches[k].j);
    EXPECT_NEAR(portable[k].ratio, matches[k].ratio, 1e-5f);
  }
  options.simd = true;

  // A stricter ratio keeps a subset, all below it.
  options.max_ratio = 0.5f;
  const std::vector<Match> strict = MatchDescriptors(s.a, s.b, options);
  EXPECT_LT(strict.size(), matches.size());
  for (const Match& m : strict) EXPECT_LT(m.ratio, 0.5f);
}

// Mutual nearest neighbours with the ratio test, in double, straight from the definition.
std::vector<Match> ReferenceMatches(const cv::Mat& a, const cv::Mat& b, double max_ratio) {
  std::vector<int> nn_ab(a.rows), nn_ba(b.rows);
  std::vector<double> ratio_ab(a.rows), ratio_ba(b.rows);
  for (int i = 0; i < a.rows; ++i) ratio_ab[i] = ExactRatio(a, i, b, &nn_ab[i]);
  for (int j = 0; j < b.rows; ++j) ratio_ba[j] = ExactRatio(b, j, a, &nn_ba[j]);
  std::vector<Match> out;
  for (int i = 0; i < a.rows; ++i) {
    const int j = nn_ab[i];
    const double ratio = std::max(ratio_ab[i], ratio_ba[j]);
    if (nn_ba[j] == i && ratio < max_ratio) out.push_back({i, j, static_cast<float>(ratio)});
  }
  return out;
}

TEST(MatchDescriptors, BruteForceEqualsTheDefinition) {
  // Sizes off every tile and vector width, to cover the kernels' edges.
  const Synthetic s = MakeSynthetic(251, 50, 30, 17, 0.03f);
  ASSERT_EQ(s.a.rows, 301);
  const cv::Mat b = s.b.rowRange(0, 397);
  const std::vector<Match> expected = ReferenceMatches(s.a, b, 0.8);
  ASSERT_GT(expected.size(), 150u);
  for (bool simd : {true, false}) {
    MatchOptions options;
    options.method = Method::kBruteForce;
    options.simd = simd;
    const std::vector<Match> matches = MatchDescriptors(s.a, b, options);
    ASSERT_EQ(matches.size(), expected.size()) << simd;
    for (size_t k = 0; k < matches.size(); ++k) {
      EXPECT_EQ(matches[k].i, expected[k].i);
      EXPECT_EQ(matches[k].j, expected[k].j);
      EXPECT_NEAR(matches[k].ratio, expected[k].ratio, 1e-4f);
    }
  }
}

TEST(MatchDescriptors, FlannAgreesWithBruteForceAndIsDeterministic) {
  const Synthetic s = MakeSynthetic(3000, 1000, 300, 11);
  MatchOptions options;
  options.method = Method::kBruteForce;
  const std::vector<Match> exact = MatchDescriptors(s.a, s.b, options);
  options.method = Method::kFlann;
  const std::uint64_t rng_state = cv::theRNG().state;
  const std::vector<Match> approx = MatchDescriptors(s.a, s.b, options);
  EXPECT_EQ(cv::theRNG().state, rng_state);  // The caller's generator is left as it was.

  const Score score = Evaluate(s, approx);
  EXPECT_GT(score.correct, 0.99 * approx.size());
  std::map<int, int> exact_j;
  for (const Match& m : exact) exact_j[m.i] = m.j;
  int agree = 0;
  for (const Match& m : approx) {
    const auto it = exact_j.find(m.i);
    if (it != exact_j.end() && it->second == m.j) ++agree;
  }
  EXPECT_GT(agree, 0.95 * exact.size());

  // Same matches again, whatever state the thread's generator is in.
  cv::theRNG().state = 12345;
  const std::vector<Match> again = MatchDescriptors(s.a, s.b, options);
  ASSERT_EQ(again.size(), approx.size());
  for (size_t k = 0; k < again.size(); ++k) {
    EXPECT_EQ(again[k].i, approx[k].i);
    EXPECT_EQ(again[k].j, approx[k].j);
    EXPECT_EQ(again[k].ratio, approx[k].ratio);
  }
}

TEST(MatchDescriptors, AutoPicksByDescriptorCount) {
  const Synthetic s = MakeSynthetic(600, 100, 0, 3);
  MatchOptions options;
  options.method = Method::kBruteForce;
  const std::vector<Match> brute = MatchDescriptors(s.a, s.b, options);
  options.method = Method::kAuto;
  const std::vector<Match> automatic = MatchDescriptors(s.a, s.b, options);  // Small: exact.
  ASSERT_EQ(automatic.size(), brute.size());
  for (size_t k = 0; k < brute.size(); ++k) {
    EXPECT_EQ(automatic[k].i, brute[k].i);
    EXPECT_EQ(automatic[k].j, brute[k].j);
    EXPECT_EQ(automatic[k].ratio, brute[k].ratio);
  }
  // With the crossover set below the set sizes, kAuto is FLANN.
  options.method = Method::kFlann;
  const std::vector<Match> flann = MatchDescriptors(s.a, s.b, options);
  options.method = Method::kAuto;
  options.flann_min_descriptors = 500;
  const std::vector<Match> large = MatchDescriptors(s.a, s.b, options);
  ASSERT_EQ(large.size(), flann.size());
  for (size_t k = 0; k < flann.size(); ++k) {
    EXPECT_EQ(large[k].i, flann[k].i);
    EXPECT_EQ(large[k].j, flann[k].j);
    EXPECT_EQ(large[k].ratio, flann[k].ratio);
  }
}

TEST(MatchDescriptors, DegenerateInputs) {
  const Synthetic s = MakeSynthetic(10, 0, 0, 5);
  MatchOptions options;
  EXPECT_TRUE(MatchDescriptors(s.a.rowRange(0, 1), s.b, options).empty());  // No 2nd neighbour.
  EXPECT_TRUE(MatchDescriptors(s.a, cv::Mat(), options).empty());
  cv::Mat as_double;
  s.a.convertTo(as_double, CV_64F);
  EXPECT_TRUE(MatchDescriptors(as_double, s.b, options).empty());
  // Exact duplicates in B are ambiguous: no match.
  cv::Mat twice;
  cv::vconcat(s.a.rowRange(0, 1), s.a.rowRange(0, 1), twice);
  EXPECT_TRUE(MatchDescriptors(s.a, twice, options).empty());
  // Non-continuous rows (a column range) work too.
  cv::Mat wide;
  cv::hconcat(s.a, s.a, wide);
  cv::Mat wide_b;
  cv::hconcat(s.b, s.b, wide_b);
  EXPECT_EQ(MatchDescriptors(wide.colRange(0, 128), wide_b.colRange(0, 128), options).size(),
            MatchDescriptors(s.a, s.b, options).size());
}

// The same photo and its warp by a known homography: matched keypoints must agree with it.
TEST(MatchFeatures, RealImageUnderKnownHomography) {
  const cv::Mat image = testing::LoadPixels("../shared/data/sequences/vlfeat_river/river1.jpg");
  ASSERT_FALSE(image.empty());
  // Rotate 12 degrees about the centre, scale by 0.85, shift, and tilt a little.
  const double a = 12.0 * M_PI / 180.0, s = 0.85;
  const double cx = (image.cols - 1) / 2.0, cy = (image.rows - 1) / 2.0;
  Eigen::Matrix3d T_to_centre, T_back, RS, P;
  T_to_centre << 1, 0, -cx, 0, 1, -cy, 0, 0, 1;
  T_back << 1, 0, cx + 20, 0, 1, cy - 15, 0, 0, 1;
  RS << s * std::cos(a), -s * std::sin(a), 0, s * std::sin(a), s * std::cos(a), 0, 0, 0, 1;
  P << 1, 0, 0, 0, 1, 0, 1e-4, -5e-5, 1;
  const Eigen::Matrix3d H_2_from_1 = T_back * P * RS * T_to_centre;
  cv::Mat H(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) H.at<double>(r, c) = H_2_from_1(r, c);
  }
  cv::Mat warped;
  // OpenCV's warp maps pixel centres at integer coordinates, as plumb's convention does.
  cv::warpPerspective(image, warped, H, image.size(), cv::INTER_LINEAR);

  features::ExtractOptions extract;
  extract.max_keypoints = 4000;
  const std::vector<ImageFeatures> f = features::Extract({image, warped}, extract);
  ASSERT_GT(f[0].size(), 3000);
  ASSERT_GT(f[1].size(), 3000);

  for (Method method : {Method::kBruteForce, Method::kFlann, Method::kAuto}) {
    MatchOptions options;
    options.method = method;
    const std::vector<Match> matches = MatchFeatures(f[0], f[1], options);
    int inliers = 0;
    for (const Match& m : matches) {
      const Eigen::Vector3d x2 = H_2_from_1 * f[0].keypoints_px[m.i].homogeneous();
      if ((x2.hnormalized() - f[1].keypoints_px[m.j]).norm() < 2.0) ++inliers;
    }
    EXPECT_GT(matches.size(), 500u) << static_cast<int>(method);
    EXPECT_GT(inliers, 0.9 * matches.size()) << static_cast<int>(method);
  }
}

TEST(SelectPairs, AllSequentialAndWrap) {
  PairSelectionOptions options;
  EXPECT_TRUE(SelectPairs(0, options).empty());
  EXPECT_TRUE(SelectPairs(1, options).empty());
  EXPECT_EQ(SelectPairs(8, options).size(), 28u);  // 8 * 7 / 2.
  const std::vector<std::pair<int, int>> all = SelectPairs(4, options);
  const std::vector<std::pair<int, int>> expected_all = {{0, 1}, {0, 2}, {0, 3},
                                                         {1, 2}, {1, 3}, {2, 3}};
  EXPECT_EQ(all, expected_all);

  options.mode = PairSelectionOptions::Mode::kSequential;
  options.window = 2;
  const std::vector<std::pair<int, int>> seq = SelectPairs(5, options);
  const std::vector<std::pair<int, int>> expected_seq = {{0, 1}, {0, 2}, {1, 2}, {1, 3},
                                                         {2, 3}, {2, 4}, {3, 4}};
  EXPECT_EQ(seq, expected_seq);
  EXPECT_EQ(SelectPairs(8, options).size(), 13u);  // 7 + 6.
  options.window = 1;
  EXPECT_EQ(SelectPairs(8, options).size(), 7u);

  options.wrap = true;
  const std::vector<std::pair<int, int>> ring = SelectPairs(5, options);
  const std::vector<std::pair<int, int>> expected_ring = {{0, 1}, {0, 4}, {1, 2}, {2, 3}, {3, 4}};
  EXPECT_EQ(ring, expected_ring);
  options.window = 2;
  EXPECT_EQ(SelectPairs(8, options).size(), 16u);  // 8 per step, 2 steps.
  EXPECT_EQ(SelectPairs(5, options).size(), 10u);  // Window covers the whole ring: all pairs.
  EXPECT_EQ(SelectPairs(2, options).size(), 1u);   // No duplicate (0,1) from wrapping.
  options.window = 100;
  options.wrap = false;
  EXPECT_EQ(SelectPairs(6, options).size(), 15u);
}

// A multi-row set rendered in memory: kRows rows of kPerRow 320x240 views at 60 degrees, rows 35
// degrees apart in pitch (about a quarter of each view overlaps the next row), yaw 22.5 degrees
// apart (two neighbours overlap on each side), with their features and true cameras.
struct RowSet {
  static constexpr int kRows = 3, kPerRow = 16;
  std::vector<camera::Camera> cameras;
  std::vector<ImageFeatures> features;
  int Row(int image) const { return image / kPerRow; }
};

const RowSet& MultiRowSet() {
  static const RowSet set = [] {
    RowSet s;
    const cv::Mat equirect = testing::LoadPixels("../shared/data/equirect/lowres/machu-picchu.jpg");
    const synth::EquirectPyramid pyramid = synth::BuildEquirectPyramid(equirect);
    std::vector<cv::Mat> views;
    for (int r = 0; r < RowSet::kRows; ++r) {
      for (int k = 0; k < RowSet::kPerRow; ++k) {
        const double yaw = (k * 22.5 + r * 7.0) * M_PI / 180, pitch = (r - 1) * 35.0 * M_PI / 180;
        const Mat3 R =
            (Eigen::AngleAxisd(yaw, Vec3::UnitY()) * Eigen::AngleAxisd(pitch, Vec3::UnitX()))
                .toRotationMatrix();
        s.cameras.push_back(synth::MakeViewCamera(320, 240, 60.0, 0.0, R));
        views.push_back(synth::RenderView(pyramid, s.cameras.back(), synth::RenderOptions()));
      }
    }
    features::ExtractOptions extract;
    extract.max_keypoints = 1000;
    s.features = features::Extract(views, extract);
    return s;
  }();
  return set;
}

// Fraction of a 16-pixel grid of image a whose ray lands inside image b.
double TrueOverlap(const camera::Camera& a, const camera::Camera& b) {
  int inside = 0, total = 0;
  for (int y = 8; y < a.height; y += 16) {
    for (int x = 8; x < a.width; x += 16) {
      ++total;
      const Vec3 ray = b.R_world_from_camera.transpose() * a.R_world_from_camera *
                       camera::RayInCameraFromPixel(a, Vec2(x, y));
      Vec2 p;
      inside += camera::PixelFromRayInCamera(b, ray, &p) && p.x() >= 0 && p.y() >= 0 &&
                p.x() <= b.width - 1 && p.y() <= b.height - 1;
    }
  }
  return static_cast<double>(inside) / total;
}

// kCoarse keeps a fraction of the pairs, nearly all of them true overlaps, and among them links
// every image and every two neighbouring rows along their length; the same for any thread count.
TEST(SelectPairs, CoarseKeepsTheOverlapsOfAMultiRowSet) {
  const RowSet& set = MultiRowSet();
  const int n = static_cast<int>(set.features.size());
  // The views straight up see sky: few keypoints, but some.
  for (const ImageFeatures& f : set.features) ASSERT_GT(f.size(), 30);
  PairSelectionOptions options;
  options.mode = PairSelectionOptions::Mode::kCoarse;
  options.threads = 1;
  const std::vector<std::pair<int, int>> pairs = SelectPairs(set.features, options, MatchOptions());
  options.threads = 2;
  EXPECT_EQ(SelectPairs(set.features, options, MatchOptions()), pairs);

  const int all = n * (n - 1) / 2;
  EXPECT_LT(pairs.size(), all / 5u);
  EXPECT_TRUE(std::is_sorted(pairs.begin(), pairs.end()));
  int overlapping = 0;
  std::map<std::pair<int, int>, int> row_links;
  std::vector<int> component(n);
  std::iota(component.begin(), component.end(), 0);
  std::function<int(int)> find = [&](int i) {
    return component[i] == i ? i : component[i] = find(component[i]);
  };
  for (const auto& [i, j] : pairs) {
    ASSERT_LT(i, j);
    const double overlap = std::max(TrueOverlap(set.cameras[i], set.cameras[j]),
                                    TrueOverlap(set.cameras[j], set.cameras[i]));
    if (overlap < 0.05) continue;
    ++overlapping;
    component[find(i)] = find(j);
    if (set.Row(i) != set.Row(j)) ++row_links[{set.Row(i), set.Row(j)}];
  }
  EXPECT_GT(overlapping, 0.9 * pairs.size()) << pairs.size() << " pairs";
  for (int i = 1; i < n; ++i) EXPECT_EQ(find(i), find(0)) << "image " << i << " is cut off";
  EXPECT_GE(row_links[std::make_pair(0, 1)], RowSet::kPerRow / 2);
  EXPECT_GE(row_links[std::make_pair(1, 2)], RowSet::kPerRow / 2);
  EXPECT_EQ(row_links[std::make_pair(0, 2)], 0);  // The top and bottom rows do not overlap.

  // Small sets match every pair.
  options.coarse_min_images = n + 1;
  EXPECT_EQ(SelectPairs(set.features, options, MatchOptions()).size(), static_cast<size_t>(all));
  // Other modes ignore the features.
  options.mode = PairSelectionOptions::Mode::kSequential;
  EXPECT_EQ(SelectPairs(set.features, options, MatchOptions()), SelectPairs(n, options));
}

TEST(SelectPairs, CoarseChecksItsOptionsAndNeedsFeatures) {
  PairSelectionOptions options;
  options.mode = PairSelectionOptions::Mode::kCoarse;
  EXPECT_EQ(options.Check(), "");
  EXPECT_EQ(SelectPairs(5, options).size(), 10u);  // Without features: every pair.
  options.coarse_keypoints = 1;
  EXPECT_NE(options.Check(), "");
  options = PairSelectionOptions();
  options.coarse_min_matches = 0;
  EXPECT_NE(options.Check(), "");
  options = PairSelectionOptions();
  options.threads = -1;
  EXPECT_NE(options.Check(), "");
}

// Features holding unit rows as SIFT-like 8-bit histograms (plain SIFT, so that UnitDescriptors'
// L2 normalisation gives them back to within 1/255 of the largest coordinate).
ImageFeatures FeaturesFrom(const cv::Mat& descriptors) {
  ImageFeatures f;
  f.width = 100;
  f.height = 100;
  f.root_sift = false;
  f.descriptors.create(descriptors.rows, descriptors.cols, CV_8U);
  for (int r = 0; r < descriptors.rows; ++r) {
    double max_value = 0;
    cv::minMaxLoc(descriptors.row(r), nullptr, &max_value);
    descriptors.row(r).convertTo(f.descriptors.row(r), CV_8U, 255.0 / max_value);
  }
  f.keypoints_px.assign(descriptors.rows, Eigen::Vector2d::Zero());
  return f;
}

TEST(MatchPairs, DropsWeakPairsKeepsOrderAndIsThreadCountIndependent) {
  // Images 0, 1 and 3 share content (3 is a noisier copy of 1); 2 is unrelated.
  const Synthetic s01 = MakeSynthetic(400, 100, 0, 21);
  std::mt19937 rng(99);
  cv::Mat unrelated;
  for (int k = 0; k < 500; ++k) unrelated.push_back(RandomDescriptor(&rng));
  cv::Mat noisier;
  for (int r = 0; r < s01.b.rows; ++r) noisier.push_back(Noisy(s01.b.row(r), 0.01f, &rng));
  const std::vector<ImageFeatures> f = {FeaturesFrom(s01.a), FeaturesFrom(s01.b),
                                        FeaturesFrom(unrelated), FeaturesFrom(noisier)};

  const std::vector<std::pair<int, int>> pairs = SelectPairs(4, PairSelectionOptions());
  MatchOptions options;
  options.min_matches = 30;
  for (Method method : {Method::kBruteForce, Method::kFlann}) {
    options.method = method;
    options.threads = 1;
    const std::vector<PairMatches> one = MatchPairs(f, pairs, options);
    options.threads = 2;
    const std::vector<PairMatches> two = MatchPairs(f, pairs, options);

    // Every pair not involving image 2 survives, in the input order.
    ASSERT_EQ(one.size(), 3u);
    EXPECT_EQ(std::make_pair(one[0].image_a, one[0].image_b), std::make_pair(0, 1));
    EXPECT_EQ(std::make_pair(one[1].image_a, one[1].image_b), std::make_pair(0, 3));
    EXPECT_EQ(std::make_pair(one[2].image_a, one[2].image_b), std::make_pair(1, 3));
    EXPECT_GT(one[0].matches.size(), 350u);
    ASSERT_EQ(two.size(), one.size());
    for (size_t p = 0; p < one.size(); ++p) {
      EXPECT_EQ(two[p].image_a, one[p].image_a);
      EXPECT_EQ(two[p].image_b, one[p].image_b);
      ASSERT_EQ(two[p].matches.size(), one[p].matches.size());
      for (size_t k = 0; k < one[p].matches.size(); ++k) {
        EXPECT_EQ(two[p].matches[k].i, one[p].matches[k].i);
        EXPECT_EQ(two[p].matches[k].j, one[p].matches[k].j);
        EXPECT_EQ(two[p].matches[k].ratio, one[p].matches[k].ratio);
      }
    }
  }
  options.method = Method::kAuto;
  // Without a threshold every pair comes back; those with the unrelated image are the weak ones.
  options.min_matches = 0;
  const std::vector<PairMatches> everything = MatchPairs(f, pairs, options);
  ASSERT_EQ(everything.size(), 6u);
  for (const PairMatches& p : everything) {
    if (p.image_a == 2 || p.image_b == 2) {
      EXPECT_LT(p.matches.size(), 30u);
    }
  }
  // A pair naming a missing image is skipped, not a crash.
  EXPECT_TRUE(MatchPairs(f, {{0, 7}, {-1, 1}}, options).empty());
}

TEST(MatchPairs, ReportsProgressPerPairFromEveryWorker) {
  const Synthetic s = MakeSynthetic(200, 50, 0, 22);
  const std::vector<ImageFeatures> f = {FeaturesFrom(s.a), FeaturesFrom(s.b), FeaturesFrom(s.a)};
  const std::vector<std::pair<int, int>> pairs = SelectPairs(3, PairSelectionOptions());
  std::mutex mutex;
  std::vector<int> done;
  MatchOptions options;
  options.threads = 2;
  options.progress = [&](std::string_view stage, int n, int total) {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_EQ(stage, "matching");
    EXPECT_EQ(total, 3);
    done.push_back(n);
  };
  MatchPairs(f, pairs, options);
  std::sort(done.begin(), done.end());
  EXPECT_EQ(done, (std::vector<int>{0, 1, 2, 3}));  // The start, then each pair once.
}

}  // namespace
}  // namespace plumb::matching
