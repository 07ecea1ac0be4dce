// End-to-end RunAlign on image files made by lib/synth from a real equirectangular panorama
// (issue 4): views with gravity sidecars and ground_truth.json are written to a temporary folder,
// aligned from the files, and scored against the truth read back (tests/support/synth_sets.h).
// The yaw gauge of the alignment is its own (its first image at yaw 0), so only what does not
// depend on it is compared: relative rotations, focal, and each camera's 'down'.
#include "lib/pipeline/align_pipeline.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "lib/io/sidecar.h"
#include "tests/support/real_pairs.h"
#include "tests/support/synth_sets.h"
#include "tests/support/temp_dir.h"

namespace plumb::pipeline {
namespace {

namespace fs = std::filesystem;
using testing::PanoramaScore;
using testing::SynthSet;

class AlignPipelineTest : public testing::TempDirTest {
 protected:
  void SetUp() override {
    panorama_ = testing::EquirectPanorama("pannellum_examplepano.jpg");
    if (!fs::exists(panorama_))
      GTEST_SKIP() << panorama_ << " not found (run from the project root)";
    TempDirTest::SetUp();
  }
  void TearDown() override {
    if (!dir_.empty()) TempDirTest::TearDown();
  }

  // The protocol: 80 degree field of view, 30 degree steps, pitch within 10 and roll
  // within 5 degrees, gravity noise 0.06 degrees.
  static synth::SynthOptions Views(int views, double yaw0_deg, int width, int height,
                                   std::uint64_t seed) {
    synth::SynthOptions options;
    options.views = views;
    options.yaw0_deg = yaw0_deg;
    options.step_deg = 30;
    options.width = width;
    options.height = height;
    options.seed = seed;
    return options;
  }

  void AddViews(const std::string& folder, const synth::SynthOptions& options, SynthSet* set) {
    std::string error;
    ASSERT_TRUE(testing::AddSynthViews(panorama_, dir_ / folder, options, set, &error)) << error;
  }

  // Undistorted views: the focal-only model, with a keypoint budget that keeps the test short.
  static RunAlignOptions Options(int max_keypoints) {
    RunAlignOptions options;
    options.camera = robust::CameraModel::kFocal;
    options.features.max_keypoints = max_keypoints;
    return options;
  }

  static PanoramaScore Score(const SynthSet& set, const RunAlignResult& result, int panorama) {
    PanoramaScore score;
    std::string error;
    EXPECT_TRUE(
        testing::ScorePanorama(set, result, panorama, testing::ScoreOptions(), &score, &error))
        << error;
    const alignment::AlignedPanorama& p = result.alignment.panoramas[panorama];
    std::printf(
        "panorama %d: %zu images, rotation %.4f deg, down max %.4f deg, focal max %.4f %%, "
        "transfer median %.3f p95 %.3f px over %d pairs; bundle rms %.3f px\n",
        panorama, p.images.size(), score.errors.max_relative_rotation_deg,
        score.errors.max_down_deg, 100 * score.errors.max_focal_rel, score.transfer_median_px,
        score.transfer_p95_px, score.overlapping_pairs, p.bundle.final_rms_px);
    return score;
  }

  // The set's indices of a panorama's images.
  static std::vector<int> SetIndices(const SynthSet& set, const RunAlignResult& result,
                                     const alignment::AlignedPanorama& panorama) {
    const std::vector<int> in_set = testing::SetIndexOfInputs(set, result);
    std::vector<int> indices;
    for (const int image : panorama.images) indices.push_back(in_set[image]);
    std::sort(indices.begin(), indices.end());
    return indices;
  }

  fs::path panorama_;
};

TEST_F(AlignPipelineTest, RegistersARingOfViewsAccuratelyAndLevel) {
  SynthSet set;
  AddViews("ring", Views(12, 0, 1024, 768, 7), &set);
  const RunAlignResult result = RunAlign({dir_ / "ring"}, Options(2000));
  ASSERT_TRUE(result.input_error.empty()) << result.input_error;
  ASSERT_TRUE(result.alignment.error.empty()) << result.alignment.error;
  EXPECT_TRUE(result.alignment.unregistered.empty());
  ASSERT_EQ(result.alignment.panoramas.size(), 1u);
  const alignment::AlignedPanorama& p = result.alignment.panoramas[0];
  ASSERT_EQ(p.images.size(), 12u);
  EXPECT_TRUE(p.used_gravity);
  EXPECT_TRUE(p.bundle.success) << p.bundle.termination;
  EXPECT_TRUE(result.gravity_rejected.empty());  // Honest sidecars.
  const PanoramaScore score = Score(set, result, 0);
  EXPECT_LT(score.errors.max_relative_rotation_deg, 0.05);
  EXPECT_LT(score.errors.max_focal_rel, 0.002);
  EXPECT_LT(score.errors.max_down_deg, 0.15);
  // The closed ring: every view overlaps at least its two neighbours, both ways.
  EXPECT_GE(score.overlapping_pairs, 2 * 12);
  EXPECT_LT(score.transfer_median_px, 0.5);
}

TEST_F(AlignPipelineTest, DisconnectedGroupsBecomeTwoPanoramasLargestFirst) {
  SynthSet set;
  AddViews("a", Views(4, 0, 640, 480, 11), &set);    // Yaws 0 to 90: sees -40 to 130 degrees.
  AddViews("b", Views(3, 200, 640, 480, 12), &set);  // Yaws 200 to 260: sees 160 to 300.
  // Listed smaller group first, so that largest-first is the alignment's doing.
  std::vector<fs::path> files(set.images.begin() + 4, set.images.end());
  files.insert(files.end(), set.images.begin(), set.images.begin() + 4);
  const RunAlignResult result = RunAlign(files, Options(1500));
  ASSERT_TRUE(result.input_error.empty()) << result.input_error;
  ASSERT_EQ(result.inputs.size(), 7u);
  EXPECT_TRUE(result.alignment.unregistered.empty());
  EXPECT_TRUE(result.gravity_rejected.empty());
  ASSERT_EQ(result.alignment.panoramas.size(), 2u);
  EXPECT_EQ(SetIndices(set, result, result.alignment.panoramas[0]), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(SetIndices(set, result, result.alignment.panoramas[1]), (std::vector<int>{4, 5, 6}));
  for (int k = 0; k < 2; ++k) {
    const PanoramaScore score = Score(set, result, k);
    EXPECT_LT(score.errors.max_relative_rotation_deg, 0.1);
    EXPECT_LT(score.errors.max_focal_rel, 0.005);
    EXPECT_LT(score.errors.max_down_deg, 0.15);
  }
}

TEST_F(AlignPipelineTest, BlankViewsAreUnregisteredNotMisplaced) {
  SynthSet set;
  AddViews("set", Views(6, 0, 640, 480, 13), &set);
  std::string error;
  ASSERT_TRUE(testing::AddBlankImage(dir_ / "set" / "sky_0.png", 640, 480, Vec3(0.45, 0.6, 0.9),
                                     &set, &error))
      << error;
  ASSERT_TRUE(
      testing::AddBlankImage(dir_ / "set" / "sky_1.png", 640, 480, Vec3(1, 1, 1), &set, &error))
      << error;
  const RunAlignResult result = RunAlign({dir_ / "set"}, Options(1500));
  ASSERT_TRUE(result.input_error.empty()) << result.input_error;
  ASSERT_EQ(result.inputs.size(), 8u);
  ASSERT_EQ(result.alignment.panoramas.size(), 1u);
  EXPECT_EQ(SetIndices(set, result, result.alignment.panoramas[0]),
            (std::vector<int>{0, 1, 2, 3, 4, 5}));
  const std::vector<int> in_set = testing::SetIndexOfInputs(set, result);
  std::vector<int> unregistered;
  for (const alignment::UnregisteredImage& u : result.alignment.unregistered) {
    unregistered.push_back(in_set[u.image]);
    EXPECT_FALSE(u.reason.empty()) << result.inputs[u.image].name;
  }
  std::sort(unregistered.begin(), unregistered.end());
  EXPECT_EQ(unregistered, (std::vector<int>{6, 7}));
  // The report lists them by file name.
  const report::Report report = MakeReport(result);
  ASSERT_EQ(report.unregistered.size(), 2u);
  for (const report::ReportUnregistered& u : report.unregistered)
    EXPECT_EQ(u.file.rfind("sky_", 0), 0u) << u.file;
  const PanoramaScore score = Score(set, result, 0);
  EXPECT_LT(score.errors.max_relative_rotation_deg, 0.1);
  EXPECT_LT(score.errors.max_down_deg, 0.15);
}

TEST_F(AlignPipelineTest, AMissingImageIsReportedByName) {
  const RunAlignResult result =
      RunAlign({dir_ / "nothing.jpg", dir_ / "missing.jpg"}, Options(1500));
  EXPECT_NE(result.input_error.find("nothing.jpg"), std::string::npos) << result.input_error;
  EXPECT_TRUE(result.alignment.panoramas.empty());
}

// Gravity that lies (issue 9): sidecars turned by a few degrees, or upside down, on some views of
// a ring whose other sidecars are honest at the top of the usual noise (0.2 degrees RMS). The
// liars are named, and every camera still comes out level, the liars' down direction implied by
// the honest ones.
// A sidecar's gravity turned by deg about the axis across it and the optical axis (180: upside
// down).
void TiltGravity(double deg, io::GravityReading* reading) {
  const Vec3 axis = reading->gravity_in_camera.cross(Vec3::UnitZ()).normalized();
  reading->gravity_in_camera =
      Eigen::AngleAxisd(deg * M_PI / 180, axis) * reading->gravity_in_camera;
}

TEST_F(AlignPipelineTest, LyingSidecarsAreRejectedAndEveryCameraStaysLevel) {
  SynthSet set;
  synth::SynthOptions views = Views(12, 0, 640, 480, 21);
  views.gravity_noise_deg = 0.2;
  AddViews("ring", views, &set);
  std::vector<io::GravityReading> honest(set.images.size());
  for (size_t i = 0; i < set.images.size(); ++i) {
    std::optional<io::GravityReading> reading;
    ASSERT_TRUE(io::ReadGravitySidecar(set.images[i], &reading).ok);
    ASSERT_TRUE(reading.has_value());
    honest[i] = *reading;
  }
  // Lie of each view [deg]; 180: the sidecar says upside down.
  const std::vector<std::vector<std::pair<int, double>>> cases = {
      {{3, 2.0}, {8, 3.0}},  // Apart.
      {{5, 5.0}, {6, 5.0}},  // Side by side: their shared pair disagrees too.
      {{5, 180.0}},
  };
  for (const auto& lies : cases) {
    for (size_t i = 0; i < set.images.size(); ++i) {
      io::GravityReading reading = honest[i];
      for (const auto& [view, deg] : lies) {
        if (view != static_cast<int>(i)) continue;
        TiltGravity(deg, &reading);
      }
      ASSERT_TRUE(
          io::WriteGravitySidecar(io::SidecarPathFor(set.images[i]), reading, /*overwrite=*/true)
              .ok);
    }
    const RunAlignResult result = RunAlign({dir_ / "ring"}, Options(1000));
    ASSERT_TRUE(result.input_error.empty()) << result.input_error;
    EXPECT_TRUE(result.alignment.unregistered.empty());
    ASSERT_EQ(result.alignment.panoramas.size(), 1u);
    EXPECT_EQ(result.alignment.panoramas[0].images.size(), 12u);
    EXPECT_TRUE(result.alignment.panoramas[0].used_gravity);
    const std::vector<int> in_set = testing::SetIndexOfInputs(set, result);
    ASSERT_EQ(result.gravity_rejected.size(), lies.size());
    for (size_t k = 0; k < lies.size(); ++k) {
      const DistrustedGravity& d = result.gravity_rejected[k];
      EXPECT_EQ(in_set[d.image], lies[k].first);
      // The disagreement measured is the lie, give or take the noise of both sidecars.
      EXPECT_NEAR(d.disagreement_deg, lies[k].second, lies[k].second < 90 ? 0.8 : 20)
          << result.inputs[d.image].name;
      std::printf("%s: %s\n", result.inputs[d.image].name.c_str(), d.reason.c_str());
    }
    const PanoramaScore score = Score(set, result, 0);
    EXPECT_LT(score.errors.max_down_deg, 0.3);
    EXPECT_LT(score.errors.max_relative_rotation_deg, 0.1);
    // The report keeps where the gravity came from and says it was not used.
    const report::Report report = MakeReport(result);
    int rejected = 0;
    for (const report::ReportImage& image : report.panoramas[0].images) {
      EXPECT_EQ(image.gravity, "sidecar");
      if (image.gravity_rejected.empty()) continue;
      ++rejected;
      EXPECT_EQ(image.gravity_rejected.rfind("sidecar disagrees with ", 0), 0u)
          << image.gravity_rejected;
    }
    EXPECT_EQ(rejected, static_cast<int>(lies.size()));
  }
}

// A sidecar off by a little less than the gravity check calls a lie (1 degree) tilts the yaw-only
// model by 6 to 10 px across these views (f 381 px), beyond the 3 px threshold: the fit's final
// polish frees the rotation, so the view keeps every pair it has with honest gravity, and nobody is
// blamed.
TEST_F(AlignPipelineTest, AGravitySlightlyOffKeepsItsPairs) {
  SynthSet set;
  AddViews("ring", Views(12, 0, 640, 480, 22), &set);
  const int view = 4;
  const auto pairs_of_view = [&](const RunAlignResult& result) {
    const std::vector<int> in_set = testing::SetIndexOfInputs(set, result);
    std::vector<std::pair<int, int>> out;
    for (const alignment::VerifiedPair& p : result.pairs) {
      const int a = in_set[p.image_a], b = in_set[p.image_b];
      if (a == view || b == view) out.emplace_back(std::min(a, b), std::max(a, b));
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  const RunAlignResult honest = RunAlign({dir_ / "ring"}, Options(1000));
  ASSERT_TRUE(honest.input_error.empty()) << honest.input_error;
  ASSERT_GE(pairs_of_view(honest).size(), 2u);

  std::optional<io::GravityReading> reading;
  ASSERT_TRUE(io::ReadGravitySidecar(set.images[view], &reading).ok);
  ASSERT_TRUE(reading.has_value());
  TiltGravity(0.9, &*reading);
  ASSERT_TRUE(io::WriteGravitySidecar(io::SidecarPathFor(set.images[view]), *reading, true).ok);
  const RunAlignResult tilted = RunAlign({dir_ / "ring"}, Options(1000));
  ASSERT_TRUE(tilted.input_error.empty()) << tilted.input_error;
  EXPECT_EQ(pairs_of_view(tilted), pairs_of_view(honest));
  EXPECT_EQ(tilted.pairs.size(), honest.pairs.size());
  EXPECT_TRUE(tilted.gravity_rejected.empty());
  EXPECT_TRUE(tilted.alignment.unregistered.empty());
}

}  // namespace
}  // namespace plumb::pipeline
