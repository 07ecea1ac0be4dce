#include "lib/pipeline/align_pipeline.h"

#include <algorithm>
#include <atomic>
#include <thread>

#include "lib/io/metadata.h"
#include "lib/pipeline/pair_data.h"
#include "lib/timing.h"

namespace plumb::pipeline {
namespace {

int Workers(int threads) {
  return threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

// Runs fn(0 .. count - 1) on Workers(threads) threads, which claim indices in order.
template <class Fn>
void ForEachIndex(int count, int threads, const Fn& fn) {
  std::atomic<int> next{0};
  auto work = [&]() {
    for (int k = next++; k < count; k = next++) fn(k);
  };
  std::vector<std::thread> pool;
  for (int w = 1; w < std::min(Workers(threads), count); ++w) pool.emplace_back(work);
  work();
  for (std::thread& thread : pool) thread.join();
}

// Each camera model samples with its own minimal solver (minimal_camera left unset): on real
// distorted pairs (results/pairs/table2.md) undistorted samples whose lambda comes from the least
// squares fail on 5-20% of the pairs, H1λ(G) and H2λf(G) on none, in about the same time.
robust::PairOptions PairOptionsFor(const RunAlignOptions& options, robust::CameraModel camera) {
  robust::PairOptions pair = options.pair;
  pair.camera = camera;
  pair.use_gravity = options.use_gravity && pair.use_gravity;
  return pair;
}

alignment::VerifiedPair ToVerifiedPair(const matching::PairMatches& matches,
                                       const robust::PairData& data,
                                       const robust::PairGeometry& geometry, const InputImage& a,
                                       const InputImage& b) {
  alignment::VerifiedPair pair;
  pair.image_a = matches.image_a;
  pair.image_b = matches.image_b;
  pair.model = geometry.model;
  pair.used_gravity = geometry.used_gravity;
  pair.num_matches = geometry.num_matches;
  pair.num_inliers = geometry.num_inliers;
  const Vec2 centre_a((a.info.width - 1) / 2.0, (a.info.height - 1) / 2.0);
  const Vec2 centre_b((b.info.width - 1) / 2.0, (b.info.height - 1) / 2.0);
  for (size_t k = 0; k < geometry.inliers.size(); ++k) {
    if (!geometry.inliers[k]) continue;
    pair.inliers_a_px.push_back(data.x1[k] + centre_a);
    pair.inliers_b_px.push_back(data.x2[k] + centre_b);
  }
  return pair;
}

// Alignment uses gravity for a panorama only when every image of it has some (its priors and
// initialisation are per panorama), so a folder mixing images with and without gravity would be
// levelled by a horizon guess. Instead: level each such panorama by the gravity of the images that
// have it (the rotation taking their mean down direction to world y), give the others the down
// direction that implies, at inferred_sigma_deg, and return true when any image got one (the
// caller aligns again, now with gravity).
bool InferMissingGravity(const alignment::Alignment& first, double inferred_sigma_deg,
                         std::vector<alignment::AlignmentImage>* images) {
  bool inferred = false;
  for (const alignment::AlignedPanorama& pano : first.panoramas) {
    if (pano.used_gravity) continue;
    Vec3 down_in_world = Vec3::Zero();
    for (size_t k = 0; k < pano.images.size(); ++k) {
      const auto& g = (*images)[pano.images[k]].gravity_in_camera;
      if (g) down_in_world += pano.cameras[k].R_world_from_camera * g->normalized();
    }
    if (down_in_world.norm() < 1e-6) continue;  // No image of it has gravity.
    const Mat3 R_level_from_world =
        Eigen::Quaterniond::FromTwoVectors(down_in_world, Vec3::UnitY()).toRotationMatrix();
    for (size_t k = 0; k < pano.images.size(); ++k) {
      alignment::AlignmentImage& image = (*images)[pano.images[k]];
      if (image.gravity_in_camera) continue;
      image.gravity_in_camera =
          (R_level_from_world * pano.cameras[k].R_world_from_camera).transpose() * Vec3::UnitY();
      image.gravity_sigma_deg = inferred_sigma_deg;
      inferred = true;
    }
  }
  return inferred;
}

}  // namespace

std::string RunAlignOptions::Check() const {
  if (std::string e = features.Check(); !e.empty()) return e;
  if (std::string e = matching.Check(); !e.empty()) return e;
  if (std::string e = pairs.Check(); !e.empty()) return e;
  if (std::string e = pair.Check(); !e.empty()) return e;
  if (std::string e = align.Check(); !e.empty()) return e;
  if (focal_px && !(*focal_px > 0)) return "focal must be positive";
  if (focal_35mm && !(*focal_35mm > 0)) return "focal_35mm must be positive";
  if (focal_px && focal_35mm) return "give the focal in pixels or as 35 mm equivalent, not both";
  if (threads < 0) return "threads must be >= 0";
  if (!(inferred_gravity_sigma_deg > 0)) return "inferred_gravity_sigma_deg must be positive";
  if (std::string e = gravity_check.Check(); !e.empty()) return e;
  return "";
}

std::vector<alignment::AlignmentImage> AlignmentImagesOf(const std::vector<InputImage>& inputs) {
  std::vector<alignment::AlignmentImage> images(inputs.size());
  for (size_t i = 0; i < inputs.size(); ++i) {
    images[i].width = inputs[i].info.width;
    images[i].height = inputs[i].info.height;
    if (inputs[i].gravity) {
      images[i].gravity_in_camera = inputs[i].gravity->gravity_in_camera;
      images[i].gravity_sigma_deg = inputs[i].gravity->sigma_deg;
    }
    images[i].known_focal_px = inputs[i].known_focal_px;
  }
  return images;
}

RunAlignResult RunAlign(const std::vector<std::filesystem::path>& images,
                        const RunAlignOptions& options) {
  const auto start = Clock::now();
  RunAlignResult result;
  LoadInputsOptions load;
  load.features = options.features;
  load.features.threads = options.threads;
  load.strict = options.strict;
  load.progress = options.progress;
  LoadedInputs loaded;
  const io::IoStatus loaded_status = LoadInputs(images, load, &loaded);
  result.inputs = std::move(loaded.inputs);
  result.skipped = std::move(loaded.skipped);
  if (!loaded_status.ok) {
    result.input_error = loaded_status.error;
    return result;
  }
  result.timings.load = loaded.load_s;
  result.timings.features = loaded.features_s;
  std::vector<InputImage>& inputs = result.inputs;
  const int n = static_cast<int>(inputs.size());
  bool all_focals_given = true;
  for (InputImage& input : inputs) {
    if (options.focal_px) input.known_focal_px = *options.focal_px;
    if (options.focal_35mm) {
      input.known_focal_px =
          io::FocalPxFrom35mm(*options.focal_35mm, input.info.width, input.info.height);
    }
    all_focals_given = all_focals_given &&
                       (options.focal_px || options.focal_35mm || input.focal_source == "sidecar");
    if (!options.use_gravity) input.gravity.reset();
  }
  result.camera = options.camera;
  if (options.auto_camera) {
    result.camera =
        all_focals_given ? robust::CameraModel::kDistortion : robust::CameraModel::kFocalDistortion;
  }
  if (!robust::HasUnknownFocal(result.camera)) {
    for (const InputImage& input : inputs) {
      if (input.known_focal_px <= 0) {
        result.input_error = input.path.string() + ": camera model '" +
                             robust::CameraModelName(result.camera) +
                             "' needs a known focal: give --focal or \"focal_px\" in its sidecar";
        return result;
      }
    }
  }

  auto t = Clock::now();
  matching::MatchOptions match = options.matching;
  match.threads = options.threads;
  match.progress = options.progress;
  matching::PairSelectionOptions pairs = options.pairs;
  pairs.threads = options.threads;
  pairs.progress = options.progress;
  const std::vector<matching::PairMatches> matches = matching::MatchPairs(
      loaded.features, matching::SelectPairs(loaded.features, pairs, match), match);
  result.timings.match = SecondsSince(t);

  // Pairs are independent: workers claim them in order and write their own slot.
  t = Clock::now();
  const robust::PairOptions pair_options = PairOptionsFor(options, result.camera);
  robust::PairOptions free_options = pair_options;
  free_options.use_gravity = false;
  const int num_pairs = static_cast<int>(matches.size());
  const auto pair_data = [&](int k) {
    const matching::PairMatches& m = matches[k];
    return MakePairData(loaded.features[m.image_a], loaded.features[m.image_b], m.matches,
                        PairCameraOf(inputs[m.image_a]), PairCameraOf(inputs[m.image_b]));
  };
  // Per pair: the estimate used by default, and where the gravity check ran, its verdict and the
  // free fit's estimate (used when one of the two images' gravity is rejected).
  std::vector<std::optional<alignment::VerifiedPair>> verified(num_pairs), free_verified(num_pairs);
  std::vector<std::optional<PairGravityVerdict>> verdicts(num_pairs);
  std::vector<char> free_fitted(num_pairs, 0);
  std::atomic<int> done{0};
  if (options.progress) options.progress("pairs", 0, num_pairs);
  ForEachIndex(num_pairs, options.threads, [&](int k) {
    const matching::PairMatches& m = matches[k];
    const InputImage& a = inputs[m.image_a];
    const InputImage& b = inputs[m.image_b];
    const robust::PairData data = pair_data(k);
    const robust::PairGeometry geometry = robust::EstimatePairGeometry(data, pair_options);
    if (geometry.success) verified[k] = ToVerifiedPair(m, data, geometry, a, b);
    if (options.check_gravity && geometry.used_gravity) {
      const PairGravityCheck check =
          CheckPairGravity(m.image_a, m.image_b, data, geometry, pair_options, a.gravity->sigma_deg,
                           b.gravity->sigma_deg, options.gravity_check);
      verdicts[k] = check.verdict;
      free_fitted[k] = check.free_fit.has_value();
      if (check.free_fit && check.free_fit->success)
        free_verified[k] = ToVerifiedPair(m, data, *check.free_fit, a, b);
    }
    if (options.progress) options.progress("pairs", ++done, num_pairs);
  });
  std::vector<PairGravityVerdict> all_verdicts;
  for (const std::optional<PairGravityVerdict>& v : verdicts)
    if (v) all_verdicts.push_back(*v);
  result.gravity_rejected = DistrustedImages(n, all_verdicts, options.gravity_check);
  std::vector<char> rejected(n, 0);
  for (const DistrustedGravity& d : result.gravity_rejected) rejected[d.image] = 1;
  // The pairs of a rejected image take the free fit, fitted now where the screen skipped it.
  std::vector<int> refit;
  for (int k = 0; k < num_pairs; ++k) {
    if (!verdicts[k] || !(rejected[matches[k].image_a] || rejected[matches[k].image_b])) continue;
    if (!free_fitted[k]) refit.push_back(k);
    verified[k] = std::move(free_verified[k]);
  }
  ForEachIndex(static_cast<int>(refit.size()), options.threads, [&](int r) {
    const int k = refit[r];
    const matching::PairMatches& m = matches[k];
    const robust::PairData data = pair_data(k);
    const robust::PairGeometry geometry = robust::EstimatePairGeometry(data, free_options);
    if (geometry.success)
      verified[k] = ToVerifiedPair(m, data, geometry, inputs[m.image_a], inputs[m.image_b]);
  });
  for (std::optional<alignment::VerifiedPair>& v : verified) {
    if (v) result.pairs.push_back(std::move(*v));
  }
  result.timings.pairwise = SecondsSince(t);

  t = Clock::now();
  alignment::AlignOptions align = options.align;
  align.camera = result.camera;
  align.threads = options.threads;
  if (options.progress) options.progress("alignment", 0, 1);
  std::vector<alignment::AlignmentImage> alignment_images = AlignmentImagesOf(inputs);
  for (const DistrustedGravity& d : result.gravity_rejected)
    alignment_images[d.image].gravity_in_camera.reset();
  result.alignment = alignment::AlignCameras(alignment_images, result.pairs, align);
  if (result.alignment.error.empty() &&
      InferMissingGravity(result.alignment, options.inferred_gravity_sigma_deg,
                          &alignment_images)) {
    result.alignment = alignment::AlignCameras(alignment_images, result.pairs, align);
  }
  if (options.progress) options.progress("alignment", 1, 1);
  result.timings.bundle = SecondsSince(t);
  result.timings.total = SecondsSince(start);
  return result;
}

report::Report MakeReport(const RunAlignResult& result) {
  report::Report out;
  for (const alignment::AlignedPanorama& pano : result.alignment.panoramas) {
    report::ReportPanorama panorama;
    for (size_t k = 0; k < pano.images.size(); ++k) {
      const InputImage& input = result.inputs[pano.images[k]];
      report::ReportImage image;
      image.file = input.name;
      image.camera = pano.cameras[k];
      image.gravity = input.gravity ? input.gravity_kind : "none";
      for (const DistrustedGravity& d : result.gravity_rejected) {
        if (d.image == pano.images[k]) image.gravity_rejected = image.gravity + " " + d.reason;
      }
      panorama.images.push_back(std::move(image));
    }
    panorama.used_gravity = pano.used_gravity;
    panorama.bundle = pano.bundle;
    out.panoramas.push_back(std::move(panorama));
  }
  for (const alignment::UnregisteredImage& u : result.alignment.unregistered) {
    out.unregistered.push_back({result.inputs[u.image].name, u.reason});
  }
  for (const SkippedInput& skipped : result.skipped) {
    out.unregistered.push_back({skipped.name, "unreadable: " + skipped.reason});
  }
  out.timings_s = result.timings;
  return out;
}

}  // namespace plumb::pipeline
