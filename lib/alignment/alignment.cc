#include "lib/alignment/alignment.h"

#include <cmath>
#include <string>

#include "lib/alignment/bundle_adjust.h"
#include "lib/alignment/initialize.h"
#include "lib/alignment/view_graph.h"

namespace plumb::alignment {
namespace {

// Empty when the images and pairs are consistent; otherwise what is wrong with which.
std::string CheckInput(const std::vector<AlignmentImage>& images,
                       const std::vector<VerifiedPair>& pairs) {
  const int n = static_cast<int>(images.size());
  for (int i = 0; i < n; ++i) {
    const AlignmentImage& image = images[i];
    if (image.width <= 0 || image.height <= 0)
      return "image " + std::to_string(i) + ": width and height must be > 0";
    if (image.gravity_in_camera &&
        !(image.gravity_in_camera->allFinite() && image.gravity_in_camera->norm() > 0))
      return "image " + std::to_string(i) + ": gravity must be finite and non-zero";
    if (image.gravity_in_camera && !(image.gravity_sigma_deg > 0))
      return "image " + std::to_string(i) + ": gravity_sigma_deg must be > 0";
  }
  for (size_t p = 0; p < pairs.size(); ++p) {
    const VerifiedPair& pair = pairs[p];
    const std::string name = "pair " + std::to_string(p) + " (" + std::to_string(pair.image_a) +
                             ", " + std::to_string(pair.image_b) + ")";
    if (pair.image_a < 0 || pair.image_b < 0 || pair.image_a >= n || pair.image_b >= n ||
        pair.image_a == pair.image_b)
      return name + ": image indices must be distinct and within the images";
    if (pair.inliers_a_px.size() != pair.inliers_b_px.size())
      return name + ": inliers_a_px and inliers_b_px differ in length";
    if (!pair.model.R_2_from_1.allFinite()) return name + ": non-finite rotation";
  }
  return "";
}

}  // namespace

std::string AlignOptions::Check() const {
  ViewGraphOptions graph{min_inliers, inlier_ratio};
  if (std::string error = graph.Check(); !error.empty()) return error;
  BundleOptions bundle{camera,  loss_scale_px, outlier_threshold_px,     max_iterations,
                       threads, reproducible,  max_observations_per_pair};
  return bundle.Check();
}

Alignment AlignCameras(const std::vector<AlignmentImage>& images,
                       const std::vector<VerifiedPair>& pairs, const AlignOptions& options) {
  Alignment out;
  out.error = options.Check();
  if (out.error.empty()) out.error = CheckInput(images, pairs);
  if (!out.error.empty()) return out;

  const ViewGraph graph =
      BuildViewGraph(static_cast<int>(images.size()), pairs,
                     ViewGraphOptions{options.min_inliers, options.inlier_ratio});
  out.unregistered = graph.unregistered;
  InitializeOptions initialize;
  initialize.camera = options.camera;
  const BundleOptions bundle{options.camera,
                             options.loss_scale_px,
                             options.outlier_threshold_px,
                             options.max_iterations,
                             options.threads,
                             options.reproducible,
                             options.max_observations_per_pair};
  for (const ViewComponent& component : graph.components) {
    ComponentCameras cameras = InitializeCameras(images, pairs, component, initialize);
    AlignedPanorama panorama;
    panorama.images = component.images;
    panorama.used_gravity = cameras.used_gravity;
    panorama.bundle =
        BundleAdjust(images, pairs, component, cameras.used_gravity, bundle, &cameras);
    if (!cameras.used_gravity) LevelByHorizon(&cameras.R_world_from_camera);
    ZeroYawOf(0, &cameras.R_world_from_camera);
    for (size_t i = 0; i < component.images.size(); ++i) {
      const AlignmentImage& image = images[component.images[i]];
      panorama.cameras.push_back(camera::MakeCamera(image.width, image.height, cameras.focal_px[i],
                                                    cameras.lambda[i],
                                                    cameras.R_world_from_camera[i]));
    }
    out.panoramas.push_back(std::move(panorama));
  }
  return out;
}

}  // namespace plumb::alignment
