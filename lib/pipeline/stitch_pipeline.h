// `plumb stitch`: align, then compose each panorama and write it (the largest to the output
// path, further ones beside it as NAME-2.EXT, NAME-3.EXT, ...).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "lib/compose/compose.h"
#include "lib/io/image.h"
#include "lib/pipeline/align_pipeline.h"

namespace plumb::pipeline {

struct RunStitchOptions {
  RunAlignOptions align;
  // compose.progress empty: align.progress hears the composition's stages too (warp, blend, ...).
  compose::ComposeOptions compose;
  io::WriteOptions write;  // write.overwrite: replace existing outputs.

  std::string Check() const;  // Empty when valid.
};

struct StitchedPanorama {
  std::filesystem::path output;
  compose::ComposeResult compose;  // Pixels and mask empty: the rows went to the file.
};

struct RunStitchResult {
  // The output cannot be written (it exists without write.overwrite, or its folder is missing):
  // checked before anything runs.
  std::string output_error;
  RunAlignResult align;
  std::vector<StitchedPanorama> panoramas;  // In the order of align.alignment.panoramas.
  std::string compose_error;  // An image unreadable at composition, or a write failed.
};

// Output path of panorama k (0-based): the path itself for k = 0, else NAME-(k+1).EXT.
std::filesystem::path PanoramaOutputPath(const std::filesystem::path& output, int k);

RunStitchResult RunStitch(const std::vector<std::filesystem::path>& images,
                          const std::filesystem::path& output, const RunStitchOptions& options);

// The report of a stitch: the alignment's, plus each panorama's output and projection.
report::Report MakeStitchReport(const RunStitchResult& result);
// Each compose stage's time summed over the panoramas.
compose::ComposeTimings SumComposeTimings(const RunStitchResult& result);

}  // namespace plumb::pipeline
