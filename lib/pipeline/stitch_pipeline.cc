#include "lib/pipeline/stitch_pipeline.h"

#include <cmath>

#include "lib/compose/projection.h"
#include "lib/io/colour.h"
#include "lib/io/image_stream.h"
#include "lib/timing.h"

namespace plumb::pipeline {
namespace {

// Float formats (EXR) hold linear light; integer ones sRGB-encoded values (lib/io/image.h).
bool HoldsLinearLight(const std::filesystem::path& path, const io::WriteOptions& options) {
  OIIO::TypeDesc type;
  return io::OutputFileType(path, options, &type).ok && type == OIIO::TypeDesc::HALF;
}

// The horizontal angle the columns of crop span, from the canvas plane's extent [deg].
double HorizontalFovDeg(const compose::Canvas& canvas, const cv::Rect& crop) {
  const double a0 = canvas.plane_origin.x() + (crop.x - 0.5) / canvas.pixels_per_radian;
  const double a1 = a0 + crop.width / canvas.pixels_per_radian;
  double radians = a1 - a0;  // Equirectangular and cylindrical: a is the longitude.
  if (canvas.projection == compose::Projection::kRectilinear) {
    radians = std::atan(a1) - std::atan(a0);
  } else if (canvas.projection == compose::Projection::kStereographic) {
    radians = 2.0 * (std::atan(0.5 * a1) - std::atan(0.5 * a0));
  }
  return radians * 180.0 / M_PI;
}

// Composes one panorama straight into its file, rows as they are finished.
std::string ComposeToFile(const std::vector<compose::ComposeImage>& images,
                          const RunStitchOptions& options, StitchedPanorama* stitched) {
  io::ImageStreamWriter writer;
  const bool linear = HoldsLinearLight(stitched->output, options.write);
  compose::ComposeOptions compose = options.compose;
  if (!compose.progress) compose.progress = options.align.progress;
  // The warped pieces of a large panorama (~8 bytes per canvas pixel) go beside the output:
  // where the panorama fits, so do they, while /tmp may be a small tmpfs.
  if (compose.scratch_directory.empty())
    compose.scratch_directory = std::filesystem::absolute(stitched->output).parent_path();
  stitched->compose = compose::ComposePanorama(
      images, compose, [&](const compose::ComposedRows& rows) -> std::string {
        if (rows.first_row == 0) {
          io::PanoramaMetadata metadata;
          metadata.projection = compose::ProjectionName(rows.canvas->projection);
          metadata.hfov_deg = HorizontalFovDeg(*rows.canvas, rows.crop);
          const io::IoStatus s =
              writer.Open(stitched->output, rows.crop.size(), 3, options.write, metadata);
          if (!s.ok) return s.error;
        }
        // Integer formats hold sRGB-encoded values; EXR keeps linear light (values above 1 too).
        cv::Mat pixels = rows.pixels;
        if (!linear) io::EncodeSrgb(&pixels);
        return writer.WriteRows(pixels).error;
      });
  if (!stitched->compose.error.empty()) return stitched->compose.error;
  return writer.Commit().error;
}

}  // namespace

std::string RunStitchOptions::Check() const {
  if (std::string e = align.Check(); !e.empty()) return e;
  if (std::string e = compose.Check(); !e.empty()) return e;
  return write.Check();
}

std::filesystem::path PanoramaOutputPath(const std::filesystem::path& output, int k) {
  if (k == 0) return output;
  std::filesystem::path path = output;
  path.replace_filename(output.stem().string() + "-" + std::to_string(k + 1) +
                        output.extension().string());
  return path;
}

RunStitchResult RunStitch(const std::vector<std::filesystem::path>& images,
                          const std::filesystem::path& output, const RunStitchOptions& options) {
  const auto start = Clock::now();
  RunStitchResult result;
  std::error_code ec;
  const std::filesystem::path folder = std::filesystem::absolute(output).parent_path();
  if (!std::filesystem::is_directory(folder, ec)) {
    result.output_error =
        output.string() + ": the output folder " + folder.string() + " does not exist";
    return result;
  }
  if (!options.write.overwrite && std::filesystem::exists(output, ec)) {
    result.output_error = output.string() + ": exists (use --force to replace it)";
    return result;
  }
  result.align = RunAlign(images, options.align);
  if (!result.align.input_error.empty()) return result;
  const auto compose_start = Clock::now();
  const auto& panoramas = result.align.alignment.panoramas;
  for (size_t k = 0; k < panoramas.size(); ++k) {
    std::vector<compose::ComposeImage> compose_images;
    for (size_t i = 0; i < panoramas[k].images.size(); ++i) {
      compose_images.push_back(
          {result.align.inputs[panoramas[k].images[i]].path, panoramas[k].cameras[i]});
    }
    StitchedPanorama stitched;
    stitched.output = PanoramaOutputPath(output, static_cast<int>(k));
    if (std::string e = ComposeToFile(compose_images, options, &stitched); !e.empty()) {
      result.compose_error = e;
      return result;
    }
    result.panoramas.push_back(std::move(stitched));
  }
  result.align.timings.compose = SecondsSince(compose_start);
  result.align.timings.total = SecondsSince(start);
  return result;
}

report::Report MakeStitchReport(const RunStitchResult& result) {
  report::Report out = MakeReport(result.align);
  for (size_t k = 0; k < result.panoramas.size() && k < out.panoramas.size(); ++k) {
    out.panoramas[k].output = result.panoramas[k].output.string();
    out.panoramas[k].projection =
        compose::ProjectionName(result.panoramas[k].compose.canvas.projection);
  }
  const compose::ComposeTimings c = SumComposeTimings(result);
  report::Timings& t = out.timings_s;
  t.compose_low_resolution = c.low_resolution;
  t.compose_exposure = c.exposure;
  t.compose_seams = c.seams;
  t.compose_warp = c.full_resolution;
  t.compose_blend = c.blend;
  t.compose_output = c.output;
  return out;
}

compose::ComposeTimings SumComposeTimings(const RunStitchResult& result) {
  compose::ComposeTimings sum;
  for (const StitchedPanorama& panorama : result.panoramas) {
    const compose::ComposeTimings& t = panorama.compose.timings;
    sum.low_resolution += t.low_resolution;
    sum.exposure += t.exposure;
    sum.seams += t.seams;
    sum.full_resolution += t.full_resolution;
    sum.blend += t.blend;
    sum.output += t.output;
  }
  return sum;
}

}  // namespace plumb::pipeline
