// `plumb align`: images in, registered cameras per panorama out (features, matching, robust pairs,
// global alignment), plus the report of the run.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "lib/alignment/alignment.h"
#include "lib/features/features.h"
#include "lib/matching/matching.h"
#include "lib/pipeline/gravity_check.h"
#include "lib/pipeline/inputs.h"
#include "lib/progress.h"
#include "lib/report/report.h"
#include "lib/robust/pair_geometry.h"

namespace plumb::pipeline {

struct RunAlignOptions {
  // The camera model of pairs and bundle adjustment (align.camera is overwritten by it).
  robust::CameraModel camera = robust::CameraModel::kFocalDistortion;
  // Choose the model from the inputs instead: kDistortion (known focal, shared lambda) when every
  // image's focal is given by its sidecar or the options, else kFocalDistortion. A focal from EXIF
  // alone does not count as known: EXIF rounds focal lengths to whole millimetres (about 2 % at
  // phone focals), more than the pairwise threshold tolerates at the image borders.
  bool auto_camera = false;
  std::optional<double> focal_px;    // Known focal of every image [px]; else the sidecars'.
  std::optional<double> focal_35mm;  // The same as a 35 mm equivalent [mm].
  bool use_gravity = true;           // False: ignore sidecars' gravity (the non-gravity path).
  // Check every image's gravity against the images overlapping it (lib/pipeline/gravity_check.h)
  // and align without the gravity of those it contradicts; false: trust every gravity (an IMU
  // known to be good; saves the second fit of the pairs that look poor).
  bool check_gravity = true;
  GravityCheckOptions gravity_check;
  // A panorama of images with and without gravity is levelled by those with it, and the others
  // get the gravity their registration implies, trusted to this accuracy in the second
  // alignment [deg].
  double inferred_gravity_sigma_deg = 1.0;
  features::ExtractOptions features;
  matching::MatchOptions matching;
  // Candidate pairs by a coarse match for large folders (below pairs.coarse_min_images images:
  // every pair).
  matching::PairSelectionOptions pairs = [] {
    matching::PairSelectionOptions coarse;
    coarse.mode = matching::PairSelectionOptions::Mode::kCoarse;
    return coarse;
  }();
  robust::PairOptions pair;
  alignment::AlignOptions align;
  int threads = 0;      // Workers for every stage; 0 = all cores.
  bool strict = false;  // An unreadable or corrupt image fails the run instead of being skipped.
  // Stages "features" (per image), "matching" (per pair, in batches), "pairs" (per pair, robust
  // geometry) and "alignment" (one unit).
  Progress progress;

  std::string Check() const;  // Empty when valid.
};

struct RunAlignResult {
  // Malformed sidecar, missing focal, too few readable images, with strict an unreadable image:
  // nothing ran.
  std::string input_error;
  std::vector<InputImage> inputs;     // The readable images.
  std::vector<SkippedInput> skipped;  // Unreadable images, left out (reported as unregistered).
  robust::CameraModel camera = robust::CameraModel::kFocalDistortion;  // The model used.
  std::vector<alignment::VerifiedPair> pairs;                          // Successful pair estimates.
  // Images whose gravity the overlapping images contradict (check_gravity), ascending by image:
  // aligned as if without gravity (their pairs with the free rotation), then given the down
  // direction the others imply. Their inputs keep the gravity as read.
  std::vector<DistrustedGravity> gravity_rejected;
  alignment::Alignment alignment;
  report::Timings timings;  // compose stays 0.
};

// What global alignment needs of each input: size, gravity and its accuracy, known focal.
std::vector<alignment::AlignmentImage> AlignmentImagesOf(const std::vector<InputImage>& inputs);

RunAlignResult RunAlign(const std::vector<std::filesystem::path>& images,
                        const RunAlignOptions& options);

// The report of an alignment (no output, no projection yet); skipped images are unregistered, the
// reason saying why; an image whose gravity was rejected says so ("gravity_rejected").
report::Report MakeReport(const RunAlignResult& result);

}  // namespace plumb::pipeline
