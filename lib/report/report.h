// report.json (../shared/CONVENTIONS.md, "Report"): what a run registered and how long it took.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "lib/alignment/alignment.h"
#include "lib/io/status.h"
#include "solvers/types.h"

namespace plumb::report {

struct ReportImage {
  std::string file;  // As the user named it (relative to the input folder when one was given).
  camera::Camera camera;
  std::string gravity = "none";  // "sidecar" | "xmp" | "none": the source it came from.
  // Why that gravity was not used, written only when set: "sidecar disagrees with 3 of 3
  // overlapping images by 3.1 deg" (lib/pipeline/gravity_check.h).
  std::string gravity_rejected;
};

struct ReportPanorama {
  std::vector<ReportImage> images;
  std::string output;      // Panorama file written, empty for `plumb align`.
  std::string projection;  // "equirectangular", ..., empty for `plumb align`.
  bool used_gravity = false;
  alignment::BundleSummary bundle;
};

struct ReportUnregistered {
  std::string file;
  std::string reason;
};

struct Timings {
  double load = 0, features = 0, match = 0, pairwise = 0, bundle = 0, compose = 0,
         total = 0;  // [s]
  // compose split by stage, summed over panoramas (written as compose_* keys beside the
  // CONVENTIONS ones; 0 for `plumb align`).
  double compose_low_resolution = 0, compose_exposure = 0, compose_seams = 0, compose_warp = 0,
         compose_blend = 0, compose_output = 0;  // [s]
};

struct Report {
  std::vector<ReportPanorama> panoramas;  // Largest first.
  std::vector<ReportUnregistered> unregistered;
  Timings timings_s;
};

// Writes through a temporary file renamed onto path; refuses an existing file unless overwrite.
io::IoStatus WriteReport(const std::filesystem::path& path, const Report& report, bool overwrite);
// Reads what WriteReport wrote (the CONVENTIONS fields; extra keys are ignored).
io::IoStatus ReadReport(const std::filesystem::path& path, Report* report);

}  // namespace plumb::report
