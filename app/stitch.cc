// `plumb stitch DIR|IMAGES... -o pano.{jpg,png,tif,exr}`: align, compose, write.
#include <iostream>

#include "app/align_args.h"
#include "app/commands.h"
#include "app/exit_codes.h"
#include "lib/pipeline/stitch_pipeline.h"
#include "lib/report/report.h"

namespace plumb::app {
namespace {

struct StitchArgs {
  AlignArgs align;
  std::string output;
  std::string projection;  // Empty: chosen from the extent.
  int width = 0;
  bool crop = false;
  std::string blend = "multiband";
  std::string seams = "graphcut";
  bool no_exposure = false;
  bool block_gains = false;
  int quality = 95;
};

int RunStitchCommand(const StitchArgs& args) {
  pipeline::RunStitchOptions options;
  std::string error = MakeAlignOptions(args.align, &options.align);
  compose::Projection projection;
  if (error.empty() && !args.projection.empty()) {
    if (compose::ParseProjection(args.projection, &projection)) {
      options.compose.canvas.projection = projection;
    } else {
      error = "unknown --projection '" + args.projection + "'";
    }
  }
  if (error.empty() && !compose::ParseBlendMethod(args.blend, &options.compose.blend)) {
    error = "unknown --blend '" + args.blend + "'";
  }
  if (error.empty() && !compose::ParseSeamMethod(args.seams, &options.compose.seams.method)) {
    error = "unknown --seams '" + args.seams + "'";
  }
  if (error.empty() && args.width < 0) error = "--width must be positive";
  if (error.empty()) {
    options.compose.canvas.width = args.width;
    options.compose.crop = args.crop;
    options.compose.exposure = !args.no_exposure;
    options.compose.gains.block_gains = args.block_gains;
    options.compose.seams.threads = args.align.threads;
    options.write.jpeg_quality = args.quality;
    options.write.overwrite = args.align.force;
    error = options.Check();
  }
  if (error.empty() && !pipeline::IsImageFile(args.output)) {
    error = "-o " + args.output + ": the extension must be .jpg, .png, .tif or .exr";
  }
  if (!error.empty()) {
    std::cerr << "plumb stitch: " << error << "\n";
    return kExitUsage;
  }
  for (const std::string& path : {args.align.report, args.align.pto}) {
    if (const std::string e = CheckOutputFree("stitch", path, args.align.force); !e.empty()) {
      std::cerr << e << "\n";
      return kExitUsage;
    }
  }

  const std::vector<std::filesystem::path> inputs(args.align.inputs.begin(),
                                                  args.align.inputs.end());
  std::unique_ptr<pipeline::ProgressDisplay> progress = AttachProgress(args.align, &options.align);
  const pipeline::RunStitchResult result = pipeline::RunStitch(inputs, args.output, options);
  progress.reset();  // Ends its last line before the summary.
  if (!result.output_error.empty()) {
    std::cerr << "plumb stitch: " << result.output_error << "\n";
    return kExitUsage;
  }
  if (!result.align.input_error.empty()) {
    std::cerr << "plumb stitch: " << result.align.input_error << "\n";
    return kExitInput;
  }
  if (!args.align.quiet) PrintAlignment(result.align);
  for (const pipeline::StitchedPanorama& pano : result.panoramas) {
    if (args.align.quiet) break;
    const compose::ComposeResult& c = pano.compose;
    std::cout << "wrote " << pano.output.string() << ": " << c.crop.width << "x" << c.crop.height
              << " " << compose::ProjectionName(c.canvas.projection) << ", " << c.levels
              << " bands; compose [s]: low resolution " << c.timings.low_resolution << ", exposure "
              << c.timings.exposure << ", seams " << c.timings.seams << ", warp "
              << c.timings.full_resolution << ", blend " << c.timings.blend << "\n";
  }

  if (args.align.verbose) {
    const compose::ComposeTimings compose = pipeline::SumComposeTimings(result);
    PrintStageTimings(result.align.timings, &compose);
  }

  if (!args.align.pto.empty()) {
    if (const std::string e = WriteLargestPto(result.align, args.align.pto, args.align.force);
        !e.empty()) {
      std::cerr << "plumb stitch: " << e << "\n";
      return kExitInput;
    }
  }
  if (!args.align.report.empty()) {
    const io::IoStatus s = report::WriteReport(
        args.align.report, pipeline::MakeStitchReport(result), args.align.force);
    if (!s.ok) {
      std::cerr << "plumb stitch: " << s.error << "\n";
      return kExitInput;
    }
  }
  if (!result.compose_error.empty()) {
    std::cerr << "plumb stitch: " << result.compose_error << "\n";
    return kExitStitchFailed;
  }
  if (result.panoramas.empty()) {
    std::cerr << "plumb stitch: " << NoOverlapMessage(result.align) << "\n";
    return kExitStitchFailed;
  }
  return kExitSuccess;
}

}  // namespace

void AddStitchCommand(CLI::App& root, int* exit_code) {
  auto args = std::make_shared<StitchArgs>();
  CLI::App* cmd = root.add_subcommand(
      "stitch", "Stitch a folder of photos (with gravity sidecars) into a level panorama.");
  AddAlignArgs(cmd, &args->align);
  cmd->add_option("-o,--output", args->output, "Panorama file: .jpg, .png, .tif (16-bit) or .exr")
      ->required();
  cmd->add_option("--projection", args->projection,
                  "equirectangular|cylindrical|rectilinear|stereographic (default: equirectangular "
                  "for a full 360, else the least stretch for the extent)");
  cmd->add_option("--width", args->width, "Output width [px] (default: native resolution)");
  cmd->add_flag("--crop", args->crop, "Cut to the largest rectangle of valid pixels");
  cmd->add_option("--blend", args->blend, "multiband|feather|none")->capture_default_str();
  cmd->add_option("--seams", args->seams, "graphcut|voronoi")->capture_default_str();
  cmd->add_flag("--no-exposure", args->no_exposure, "No gain compensation between images");
  cmd->add_flag("--block-gains", args->block_gains, "Gains per image block (vignetting, skies)");
  cmd->add_option("--quality", args->quality, "JPEG quality [1, 100]")->capture_default_str();
  cmd->callback([args, exit_code] { *exit_code = RunStitchCommand(*args); });
}

}  // namespace plumb::app
