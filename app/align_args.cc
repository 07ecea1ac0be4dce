#include "app/align_args.h"

#include <unistd.h>

#include <filesystem>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "app/exit_codes.h"
#include "lib/report/pto.h"

namespace plumb::app {

void AddAlignArgs(CLI::App* cmd, AlignArgs* args) {
  cmd->add_option("INPUTS", args->inputs,
                  "A folder of images with their gravity sidecars, or image files")
      ->required();
  cmd->add_option("--report", args->report, "Write the cameras and timings as report.json");
  cmd->add_option("--pto", args->pto, "Write a Hugin project (opens in Hugin, renders with nona)");
  cmd->add_option(
         "--camera", args->camera,
         "Camera model: auto|calibrated|focal|distortion|focal+distortion|varying-focal|varying "
         "(auto: distortion when every focal is known from a sidecar or --focal, else "
         "focal+distortion)")
      ->capture_default_str();
  cmd->add_option("--focal,--focal-px", args->focal_px, "Known focal length of every image [px]");
  cmd->add_option("--focal-35mm", args->focal_35mm,
                  "Known focal length of every image, 35 mm equivalent [mm]");
  cmd->add_flag("--quiet", args->quiet, "Print nothing but errors (no progress, no warnings)");
  cmd->add_flag("--verbose", args->verbose, "Also print the time of every stage (on stderr)");
  cmd->add_flag("--strict", args->strict,
                "An unreadable or corrupt image is an error (exit 3) instead of being skipped");
  cmd->add_flag("--no-gravity", args->no_gravity, "Ignore the sidecars' gravity");
  cmd->add_flag("--trust-gravity", args->trust_gravity,
                "Use every image's gravity as given (no check against the overlapping images)");
  cmd->add_option("--threshold", args->threshold_px, "Pairwise inlier threshold [px]")
      ->capture_default_str();
  cmd->add_option("--keypoints", args->keypoints, "SIFT keypoints per image")
      ->capture_default_str();
  cmd->add_option("--threads", args->threads, "Worker threads (0: all cores)")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "Random seed")->capture_default_str();
  cmd->add_flag("--force", args->force, "Replace existing output files");
  cmd->footer(kExitCodesHelp);
}

std::string MakeAlignOptions(const AlignArgs& args, pipeline::RunAlignOptions* options) {
  options->auto_camera = args.camera == "auto";
  if (!options->auto_camera && !robust::ParseCameraModel(args.camera, &options->camera)) {
    return "unknown --camera '" + args.camera + "'";
  }
  if (args.focal_px != 0) options->focal_px = args.focal_px;
  if (args.focal_35mm != 0) options->focal_35mm = args.focal_35mm;
  options->use_gravity = !args.no_gravity;
  options->check_gravity = !args.trust_gravity;
  options->pair.ransac.threshold_px = args.threshold_px;
  options->pair.ransac.seed = args.seed;
  options->features.max_keypoints = args.keypoints;
  options->threads = args.threads;
  options->strict = args.strict;
  if (args.quiet && args.verbose) return "give --quiet or --verbose, not both";
  return options->Check();
}

std::string CheckOutputFree(const std::string& command, const std::string& path, bool force) {
  std::error_code ec;
  if (path.empty()) return "";
  const std::filesystem::path folder = std::filesystem::absolute(path).parent_path();
  if (!std::filesystem::is_directory(folder, ec)) {
    return "plumb " + command + ": " + path + ": the output folder " + folder.string() +
           " does not exist";
  }
  if (force || !std::filesystem::exists(path, ec)) return "";
  return "plumb " + command + ": " + path + " exists (use --force to replace it)";
}

std::unique_ptr<pipeline::ProgressDisplay> AttachProgress(const AlignArgs& args,
                                                          pipeline::RunAlignOptions* options) {
  if (args.quiet) return nullptr;
  pipeline::ProgressDisplayOptions display;
  display.terminal = isatty(STDERR_FILENO) != 0;
  auto progress = std::make_unique<pipeline::ProgressDisplay>(&std::cerr, display);
  options->progress = progress->Callback();
  return progress;
}

std::string NoOverlapMessage(const pipeline::RunAlignResult& result) {
  std::string message = "no two images overlap enough to register";
  for (const alignment::UnregisteredImage& u : result.alignment.unregistered) {
    message += "\n  " + result.inputs[u.image].name + ": " + u.reason;
  }
  return message;
}

std::string WriteLargestPto(const pipeline::RunAlignResult& result, const std::string& path,
                            bool force) {
  if (result.alignment.panoramas.empty()) return "";
  const std::filesystem::path folder = std::filesystem::absolute(path).parent_path();
  std::vector<std::string> files;
  for (const pipeline::InputImage& input : result.inputs) {
    files.push_back(
        std::filesystem::relative(std::filesystem::absolute(input.path), folder).string());
  }
  const report::PtoProject project =
      report::MakePtoProject(result.alignment.panoramas.front(), files, result.pairs);
  const io::IoStatus s = report::WritePto(path, project, force);
  return s.ok ? "" : s.error;
}

void PrintAlignment(const pipeline::RunAlignResult& result) {
  for (const pipeline::InputImage& input : result.inputs) {
    for (const std::string& warning : input.warnings) std::cerr << "warning: " << warning << "\n";
  }
  for (const pipeline::SkippedInput& skipped : result.skipped) {
    std::cerr << "warning: skipped " << skipped.reason << " (--strict makes this an error)\n";
  }
  for (const pipeline::DistrustedGravity& d : result.gravity_rejected) {
    const pipeline::InputImage& input = result.inputs[d.image];
    std::cerr << "warning: " << input.name << ": gravity " << input.gravity_kind << " ignored: it "
              << d.reason << " (--trust-gravity keeps it)\n";
  }
  std::cout << std::fixed << std::setprecision(2);
  const auto& panoramas = result.alignment.panoramas;
  std::cout << result.inputs.size() << " images, camera model "
            << robust::CameraModelName(result.camera) << ", " << result.pairs.size()
            << " verified pairs, " << panoramas.size() << " panorama"
            << (panoramas.size() == 1 ? "" : "s") << "\n";
  for (size_t p = 0; p < panoramas.size(); ++p) {
    const alignment::AlignedPanorama& pano = panoramas[p];
    std::cout << "panorama " << p + 1 << ": " << pano.images.size() << " images, "
              << (pano.used_gravity ? "gravity" : "no gravity (levelled by a horizon estimate)")
              << ", reprojection RMS " << pano.bundle.initial_rms_px << " -> "
              << pano.bundle.final_rms_px << " px, focal " << pano.cameras.front().focal_px
              << " px\n";
  }
  for (const alignment::UnregisteredImage& u : result.alignment.unregistered) {
    std::cout << "unregistered: " << result.inputs[u.image].name << ": " << u.reason << "\n";
  }
  const report::Timings& t = result.timings;
  std::cout << "time [s]: load " << t.load << ", features " << t.features << ", match " << t.match
            << ", pairwise " << t.pairwise << ", bundle " << t.bundle << ", total " << t.total
            << "\n";
}

void PrintStageTimings(const report::Timings& timings, const compose::ComposeTimings* compose) {
  std::vector<std::pair<const char*, double>> stages = {{"load", timings.load},
                                                        {"features", timings.features},
                                                        {"matching", timings.match},
                                                        {"pairs", timings.pairwise},
                                                        {"alignment", timings.bundle}};
  if (compose != nullptr) {
    stages.insert(stages.end(), {{"low resolution", compose->low_resolution},
                                 {"exposure", compose->exposure},
                                 {"seams", compose->seams},
                                 {"warp", compose->full_resolution},
                                 {"blend", compose->blend},
                                 {"output", compose->output},
                                 {"compose", timings.compose}});
  }
  stages.push_back({"total", timings.total});
  std::ostringstream text;
  text << std::fixed << std::setprecision(3);
  for (const auto& [name, seconds] : stages) {
    text << "time " << std::left << std::setw(15) << name << std::right << std::setw(9) << seconds
         << " s\n";
  }
  std::cerr << text.str();
}

}  // namespace plumb::app
