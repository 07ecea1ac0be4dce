#include "lib/pipeline/pair_pipeline.h"

#include <algorithm>
#include <numeric>

#include "lib/pipeline/inputs.h"
#include "lib/pipeline/pair_data.h"
#include "lib/timing.h"

namespace plumb::pipeline {
std::string RunPairOptions::Check() const {
  if (std::string e = features.Check(); !e.empty()) return e;
  if (std::string e = matching.Check(); !e.empty()) return e;
  if (std::string e = pair.Check(); !e.empty()) return e;
  if (focal_px && !(*focal_px > 0)) return "focal must be positive";
  return "";
}

RunPairResult RunPair(const std::filesystem::path& image1, const std::filesystem::path& image2,
                      const RunPairOptions& options) {
  const auto start = Clock::now();
  RunPairResult result;
  LoadInputsOptions load;
  load.features = options.features;
  load.strict = true;  // Two images: nothing to go on with.
  LoadedInputs loaded;
  if (const io::IoStatus s = LoadInputs({image1, image2}, load, &loaded); !s.ok) {
    result.input_error = s.error;
    return result;
  }
  std::vector<InputImage>& inputs = loaded.inputs;
  const std::vector<features::ImageFeatures>& features = loaded.features;
  for (int k = 0; k < 2; ++k) {
    PairImage& image = result.images[k];
    image.path = inputs[k].path;
    image.width = inputs[k].info.width;
    image.height = inputs[k].info.height;
    if (inputs[k].gravity) {
      image.gravity_source = inputs[k].gravity->source;
      image.gravity_in_camera = inputs[k].gravity->gravity_in_camera;
    }
    if (options.focal_px) inputs[k].known_focal_px = *options.focal_px;
  }
  const robust::CameraModel camera = options.pair.camera;
  if (!robust::HasUnknownFocal(camera) &&
      (inputs[0].known_focal_px <= 0 || inputs[1].known_focal_px <= 0)) {
    result.input_error = std::string("camera model '") + robust::CameraModelName(camera) +
                         "' needs a known focal: give --focal or \"focal_px\" in both sidecars";
    return result;
  }

  result.timings.load_s = loaded.load_s;
  result.timings.features_s = loaded.features_s;
  for (int k = 0; k < 2; ++k) result.images[k].keypoints = features[k].size();

  auto t = Clock::now();
  std::vector<matching::Match> matches =
      matching::MatchFeatures(features[0], features[1], options.matching);
  result.timings.match_s = SecondsSince(t);
  result.matches = static_cast<int>(matches.size());

  t = Clock::now();
  const robust::PairData data = MakePairData(features[0], features[1], std::move(matches),
                                             PairCameraOf(inputs[0]), PairCameraOf(inputs[1]));
  result.geometry = robust::EstimatePairGeometry(data, options.pair);
  result.timings.pairwise_s = SecondsSince(t);
  result.timings.total_s = SecondsSince(start);
  return result;
}

}  // namespace plumb::pipeline
