// The images of a run: a folder or a list of files expanded into images with their headers,
// gravity and known focal, then their features, loaded one image at a time per worker so that
// memory holds features, not pixels.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "lib/features/features.h"
#include "lib/io/image.h"
#include "lib/io/metadata.h"
#include "lib/io/sidecar.h"
#include "lib/io/status.h"
#include "lib/progress.h"

namespace plumb::pipeline {

// Gravity, first found wins: NAME.json, the folder's gravity.csv (both in the camera frame of the
// image as displayed, EXIF orientation applied), the image's metadata (lib/io/metadata.h, in the
// stored frame, turned here by the EXIF orientation), else none: the image goes the non-gravity
// path, with a warning.
struct InputImage {
  std::filesystem::path path;
  std::string name;  // As reported: relative to the folder when a folder was given, else as given.
  io::ImageInfo info;  // Size as displayed (EXIF orientation applied).
  // gravity_in_camera in the displayed frame; source names the sidecar, the CSV line, or the
  // metadata ("xmp:drone-dji", "makernote:apple", ...). None: no gravity.
  std::optional<io::GravityReading> gravity;
  // For the report: "sidecar" (NAME.json or gravity.csv), "xmp" (any image metadata: CONVENTIONS
  // has the one word for XMP and maker notes alike), "none".
  std::string gravity_kind = "none";
  double known_focal_px = 0;          // The sidecar's focal_px or focal_35mm, else EXIF's; 0: none.
  std::string focal_source;           // "sidecar", "exif:35mm", "exif:focal-plane"; empty: none.
  std::vector<std::string> warnings;  // No gravity, metadata present but not used: each names it.
};

// True for the extensions plumb reads as images (jpg, jpeg, png, tif, tiff, exr, heic, heif; any
// case). HEIF needs OpenImageIO built with libheif; otherwise reading it fails naming the file.
bool IsImageFile(const std::filesystem::path& path);

// An image left out of the run: it could not be opened or decoded. reason names the file.
struct SkippedInput {
  std::filesystem::path path;
  std::string name;    // As InputImage::name.
  std::string reason;  // E.g. "a/IMG_3.jpg: cannot decode pixels (...)".
};

struct LoadInputsOptions {
  // The extractor, loading at its max_dimension; features.threads: workers across images (0 = all
  // cores).
  features::ExtractOptions features;
  int min_images = 2;   // Fewer readable images than this is an error.
  bool strict = false;  // An unreadable or corrupt image fails the run instead of being skipped.
  Progress progress;    // Stage "features": one unit per image (opened, decoded, extracted).

  std::string Check() const;  // Empty when valid.
};

struct LoadedInputs {
  std::vector<InputImage> inputs;                 // The readable images, in input order.
  std::vector<features::ImageFeatures> features;  // Per input; keypoints in full-resolution px.
  std::vector<SkippedInput> skipped;              // Unreadable images (none when strict), in order.
  double load_s = 0, features_s = 0;              // Summed over workers' wall time per stage.
};

// The images of one folder (its image files, sorted by name; sidecars and other files skipped) or
// a list of image files, each opened once (lib/io/image.h OpenedImage: header, metadata, pixels)
// by one of options.features.threads workers, which then extracts its features at the working
// size: memory holds features, not pixels. Always errors, naming the file: a missing argument, a
// folder without images, a malformed sidecar or gravity.csv, fewer than min_images readable
// images. An image that cannot be opened or decoded is skipped (listed in out->skipped), or with
// strict is an error.
io::IoStatus LoadInputs(const std::vector<std::filesystem::path>& args,
                        const LoadInputsOptions& options, LoadedInputs* out);

}  // namespace plumb::pipeline
