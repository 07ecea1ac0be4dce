// Synthetic image sets with exact ground truth: perspective views cut out of an equirectangular
// panorama (the seed paper's SUN360 protocol, ../shared/paper/), with gravity sidecars and
// ground_truth.json (lib/io/ground_truth.h).
//
// Panoramas are full-sphere equirectangular images in the mapping of lib/compose/projection.h
// (EquirectFromDirection): the level camera at yaw 0 looks at the centre column, positive yaw
// (RotationY, turning from +z towards +x) moves right, and the top row is straight up.
//
// Views: view i has yaw = yaw0 + i * step, pitch ~ U[-pitch_deg, pitch_deg], roll ~ U[-roll_deg,
// roll_deg], R_world_from_camera = Ry(yaw) Rx(pitch) Rz(roll); focal f = (w/2) / tan(fov/2),
// principal point ((w-1)/2, (h-1)/2), division-model lambda in the CONVENTIONS scale. Its sidecar
// holds the true gravity R^T [0,1,0] turned by angle |N(0, G)| (G = gravity_noise_deg) about a
// uniformly random axis perpendicular to it, and sigma_deg = max(G, 0.001) (G is the RMS angle).
// Random draws, per view in this order: pitch, roll, noise axis, noise angle (two uniforms, Box-
// Muller), all from one std::mt19937_64 seeded with `seed` and owned by the call, uniforms built
// from its raw 64-bit output, so a seed gives the same set on every platform.
//
// Resampling is anti-aliased: the panorama is downscaled once (area averaging) to the finest
// footprint any output pixel has, then a Gaussian pyramid is built on the sphere (longitude wraps,
// rows continue across the poles), and each output pixel is sampled trilinearly at the level of
// its footprint, with up to max_anisotropy taps along the footprint's long axis (towards the poles
// one output pixel covers a long, thin strip of the panorama). Taps are placed through the exact
// view-to-panorama mapping, and lookups past a pole continue on its far side, so views that contain
// a pole are right there too.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "lib/camera/camera.h"
#include "lib/io/ground_truth.h"
#include "solvers/types.h"

namespace plumb::synth {

// Horizontal field of view fov_deg (lib/camera/camera.h for the model and its ray mapping).
camera::Camera MakeViewCamera(int width, int height, double fov_deg, double lambda,
                              const Mat3& R_world_from_camera);

// A Gaussian pyramid of an equirectangular panorama: levels[0] is the finest, each next level about
// half the size; every level covers the whole sphere (sampled through normalised coordinates, so
// odd sizes are fine).
struct EquirectPyramid {
  std::vector<cv::Mat> levels;  // CV_32FC1/3, same channel order as the input.
};

// equirect: CV_32FC1 or CV_32FC3. Stops before a level would be narrower than min_width pixels.
EquirectPyramid BuildEquirectPyramid(const cv::Mat& equirect, int min_width = 8);

struct RenderOptions {
  int max_anisotropy = 8;  // Taps along the long axis of an elongated footprint, [1, 64].

  std::string Check() const;  // Empty when valid.
};

// The view of camera (CV_32F, channels of the pyramid), each pixel anti-aliased as described above.
cv::Mat RenderView(const EquirectPyramid& pyramid, const camera::Camera& camera,
                   const RenderOptions& options);

// The smallest footprint (pixels of a pano_width x pano_height panorama, the pyramid's level-
// selection measure) of any output pixel of camera, estimated on a grid every `stride` pixels.
double FinestFootprint(const camera::Camera& camera, int pano_width, int pano_height,
                       const RenderOptions& options, int stride = 8);

struct SynthOptions {
  int views = 12;                   // Number of views.
  double step_deg = 30.0;           // Yaw step between consecutive views [deg].
  double yaw0_deg = 0.0;            // Yaw of view 0 [deg].
  double fov_deg = 80.0;            // Horizontal field of view [deg], (0, 170].
  int width = 1024;                 // [px]
  int height = 768;                 // [px]
  double pitch_deg = 10.0;          // Pitch ~ pitch0 + U[-pitch_deg, pitch_deg] [deg], [0, 90].
  double pitch0_deg = 0.0;          // Centre of the pitches (a row of views above or below the
                                    // horizon) [deg], with |pitch0| + pitch_deg <= 90.
  double roll_deg = 5.0;            // Roll ~ U[-roll_deg, roll_deg] [deg], [0, 180].
  double lambda = 0.0;              // Division-model distortion (CONVENTIONS scale).
  double gravity_noise_deg = 0.06;  // G: sidecar gravity error ~ |N(0, G)| [deg], [0, 45].
  std::uint64_t seed = 1;
  std::string extension = "jpg";  // View format: "jpg", "png", "tif" (16-bit) or "exr".
  int jpeg_quality = 95;          // [1, 100]
  bool overwrite = false;         // Replace existing output files (the CLI's --force).
  RenderOptions render;

  // Empty when valid, else names the field (the CLI flag with '-' for '_') and the valid range.
  std::string Check() const;
};

struct SynthView {
  std::string image_file;    // Relative to the output folder, e.g. "view_000.jpg".
  std::string sidecar_file;  // "view_000.json".
  double yaw_deg = 0.0, pitch_deg = 0.0, roll_deg = 0.0;
  camera::Camera camera;
  Vec3 gravity_true_in_camera = Vec3(0, 1, 0);     // R_world_from_camera^T [0, 1, 0].
  Vec3 gravity_sidecar_in_camera = Vec3(0, 1, 0);  // What the sidecar says (perturbed).
};

struct SynthResult {
  enum class Failure { kNone, kBadOptions, kOutputExists, kBadInput, kWriteFailed };
  Failure failure = Failure::kNone;
  std::string error;  // When failure != kNone: names the option or file.
  bool ok() const { return failure == Failure::kNone; }

  std::vector<SynthView> views;
  io::GroundTruth truth;
  int panorama_width = 0, panorama_height = 0;  // Full resolution of the file [px].
  double panorama_scale = 1.0;                  // Scale at which it was loaded (pyramid base).
  double load_seconds = 0.0, render_seconds = 0.0, write_seconds = 0.0;
};

// The views (no pixels) and ground truth Synthesize writes: cameras and sidecar
// gravities from the options and seed.
std::vector<SynthView> PlanViews(const SynthOptions& options);

// Writes view_NNN.<ext>, view_NNN.json and ground_truth.json into out_dir (created if needed).
// Refuses, before writing anything, when one of them exists and !options.overwrite.
SynthResult Synthesize(const std::filesystem::path& panorama_path,
                       const std::filesystem::path& out_dir, const SynthOptions& options);

// A panorama made in memory instead of read from a file (e.g. procedural.h's).
struct PanoramaSource {
  std::string name;  // ground_truth.json's "source" and the generator line, e.g. "procedural:7".
  // Returns a CV_32FC1/3 equirectangular image of 2 * height x height pixels.
  std::function<cv::Mat(int height)> render;
  int min_height = 64;    // [px]
  int max_height = 4096;  // [px]
};

// As above, with the panorama rendered at the smallest height (a multiple of 8, clamped to
// [min_height, max_height]) at which no output pixel is finer than a panorama pixel.
SynthResult Synthesize(const PanoramaSource& source, const std::filesystem::path& out_dir,
                       const SynthOptions& options);

}  // namespace plumb::synth
