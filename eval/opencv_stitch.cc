// `opencv_stitch DIR -o pano.jpg --json cameras.json [--sift]`: OpenCV's cv::Stitcher in PANORAMA
// mode on a folder of images, the peer that scripts/eval/peers.py compares plumb against. Stitcher
// defaults (ORB features) unless --sift. The JSON holds what cameras() estimated, scaled back to
// the input images' pixels, for scoring against ground truth:
//   {"status": "ok" | OpenCV's status name, "files": [all inputs], "kept": [input indices],
//    "cameras": [{"file", "width", "height", "focal_px", "aspect", "principal_point": [x, y],
//                 "R_world_from_camera": 3x3}], "registration_scale", "time_s": {...}}
// R is OpenCV's CameraParams::R, which its warpers apply to K^-1 (pixel, 1): a world-from-camera
// rotation in our camera frame (x right, y down, z forward); its world is wave-corrected, not
// gravity-levelled.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/stitching.hpp>
#include <string>
#include <vector>

#include "lib/io/atomic_file.h"
#include "lib/io/json_text.h"
#include "lib/pipeline/inputs.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Options {
  std::string input_dir;
  std::string output_pano;  // Panorama image; its extension picks the format.
  std::string output_json;  // Cameras and timings.
  bool sift = false;        // SIFT instead of the Stitcher's default ORB finder.
  bool overwrite = false;   // Replace existing outputs.

  std::string Check() const {
    if (input_dir.empty()) return "an input folder is required";
    if (output_json.empty()) return "--json is required";
    return "";
  }
};

double Seconds(Clock::time_point from) {
  return std::chrono::duration<double>(Clock::now() - from).count();
}

const char* StatusName(cv::Stitcher::Status status) {
  switch (status) {
    case cv::Stitcher::OK:
      return "ok";
    case cv::Stitcher::ERR_NEED_MORE_IMGS:
      return "ERR_NEED_MORE_IMGS";
    case cv::Stitcher::ERR_HOMOGRAPHY_EST_FAIL:
      return "ERR_HOMOGRAPHY_EST_FAIL";
    case cv::Stitcher::ERR_CAMERA_PARAMS_ADJUST_FAIL:
      return "ERR_CAMERA_PARAMS_ADJUST_FAIL";
  }
  return "unknown";
}

// The factor from the Stitcher's camera units to input pixels. Registration runs at
// registrationResol megapixels, where the estimator puts the principal point at the image centre
// (and the ray bundle adjuster leaves it there): the ratio of the input's half width to ppx tells
// whether cameras() are still at that scale, whichever way this OpenCV version returns them.
double InputFromCameraScale(const cv::detail::CameraParams& camera, const cv::Size& size,
                            double registration_megapixels) {
  const double work_scale = std::min(1.0, std::sqrt(registration_megapixels * 1e6 / size.area()));
  const double half_width = 0.5 * size.width;
  const bool at_work_scale =
      std::abs(camera.ppx - half_width * work_scale) < std::abs(camera.ppx - half_width);
  return at_work_scale ? 1.0 / work_scale : 1.0;
}

int Run(const Options& options) {
  const Clock::time_point start = Clock::now();
  std::vector<fs::path> files;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(options.input_dir, error)) {
    if (entry.is_regular_file() && plumb::pipeline::IsImageFile(entry.path())) {
      files.push_back(entry.path());
    }
  }
  if (error) {
    std::cerr << "opencv_stitch: " << options.input_dir << ": " << error.message() << "\n";
    return 3;
  }
  std::sort(files.begin(), files.end());
  std::vector<cv::Mat> images;
  for (const fs::path& file : files) {
    cv::Mat image = cv::imread(file.string(), cv::IMREAD_COLOR);
    if (image.empty()) {
      std::cerr << "opencv_stitch: " << file << ": cannot read the image\n";
      return 3;
    }
    images.push_back(std::move(image));
  }
  const double load_s = Seconds(start);

  cv::Ptr<cv::Stitcher> stitcher = cv::Stitcher::create(cv::Stitcher::PANORAMA);
  if (options.sift) stitcher->setFeaturesFinder(cv::SIFT::create());
  const Clock::time_point stitch_start = Clock::now();
  cv::Mat pano;
  const cv::Stitcher::Status status = stitcher->stitch(images, pano);
  const double stitch_s = Seconds(stitch_start);

  nlohmann::ordered_json root;
  root["status"] = StatusName(status);
  root["features"] = options.sift ? "sift" : "orb";
  root["files"] = nlohmann::ordered_json::array();
  for (const fs::path& file : files) root["files"].push_back(file.filename().string());
  root["kept"] = nlohmann::ordered_json::array();
  root["cameras"] = nlohmann::ordered_json::array();
  root["registration_scale"] = nullptr;
  if (status == cv::Stitcher::OK) {
    const std::vector<int> kept = stitcher->component();
    const std::vector<cv::detail::CameraParams> cameras = stitcher->cameras();
    for (size_t k = 0; k < kept.size() && k < cameras.size(); ++k) {
      const cv::detail::CameraParams& camera = cameras[k];
      const cv::Size size = images[kept[k]].size();
      const double scale = InputFromCameraScale(camera, size, stitcher->registrationResol());
      root["registration_scale"] = 1.0 / scale;
      cv::Mat_<double> R;
      camera.R.convertTo(R, CV_64F);
      nlohmann::ordered_json rows = nlohmann::ordered_json::array();
      for (int r = 0; r < 3; ++r) rows.push_back({R(r, 0), R(r, 1), R(r, 2)});
      root["kept"].push_back(kept[k]);
      root["cameras"].push_back({{"file", files[kept[k]].filename().string()},
                                 {"width", size.width},
                                 {"height", size.height},
                                 {"focal_px", camera.focal * scale},
                                 {"aspect", camera.aspect},
                                 {"principal_point", {camera.ppx * scale, camera.ppy * scale}},
                                 {"R_world_from_camera", rows}});
    }
  }
  const Clock::time_point write_start = Clock::now();
  if (status == cv::Stitcher::OK && !options.output_pano.empty()) {
    const fs::path temporary = plumb::io::TemporaryPathFor(options.output_pano);
    if (!cv::imwrite(temporary.string(), pano)) {
      std::cerr << "opencv_stitch: " << options.output_pano << ": cannot write the panorama\n";
      fs::remove(temporary, error);
      return 2;
    }
    const plumb::io::IoStatus committed =
        plumb::io::CommitTemporary(temporary, options.output_pano, options.overwrite);
    if (!committed.ok) {
      std::cerr << "opencv_stitch: " << committed.error << "\n";
      return 2;
    }
  }
  root["panorama_size"] = {pano.cols, pano.rows};
  root["time_s"] = {{"load", load_s},
                    {"stitch", stitch_s},
                    {"write", Seconds(write_start)},
                    {"total", Seconds(start)}};
  const plumb::io::IoStatus written = plumb::io::WriteFileAtomically(
      options.output_json, plumb::io::PrettyJson(root) + "\n", options.overwrite);
  if (!written.ok) {
    std::cerr << "opencv_stitch: " << written.error << "\n";
    return 2;
  }
  std::cout << "opencv_stitch: " << StatusName(status) << ", " << root["kept"].size() << " of "
            << files.size() << " images, " << stitch_s << " s\n";
  return status == cv::Stitcher::OK ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  CLI::App app("cv::Stitcher (PANORAMA mode) on a folder: panorama and estimated cameras");
  app.add_option("DIR", options.input_dir, "Folder of images (sorted by name)")->required();
  app.add_option("-o,--output", options.output_pano, "Panorama image (optional)");
  app.add_option("--json", options.output_json, "Cameras, kept images and timings")->required();
  app.add_flag("--sift", options.sift, "SIFT features instead of the default ORB");
  app.add_flag("--force", options.overwrite, "Replace existing outputs");
  CLI11_PARSE(app, argc, argv);
  if (const std::string problem = options.Check(); !problem.empty()) {
    std::cerr << "opencv_stitch: " << problem << "\n";
    return 2;
  }
  return Run(options);
}
