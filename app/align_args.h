// The options `plumb align` and `plumb stitch` share: inputs, camera model, gravity, features.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lib/compose/compose.h"
#include "lib/pipeline/align_pipeline.h"
#include "lib/pipeline/progress_display.h"
#include "lib/report/report.h"

namespace plumb::app {

struct AlignArgs {
  std::vector<std::string> inputs;
  std::string report;
  std::string pto;
  std::string camera = "auto";
  double focal_px = 0;
  double focal_35mm = 0;
  bool quiet = false;
  bool verbose = false;
  bool strict = false;
  bool no_gravity = false;
  bool trust_gravity = false;
  double threshold_px = 3.0;
  int keypoints = 4000;
  int threads = 0;
  std::uint64_t seed = 1;
  bool force = false;
};

void AddAlignArgs(CLI::App* cmd, AlignArgs* args);

// Empty when the arguments make valid options, else the message for the user.
std::string MakeAlignOptions(const AlignArgs& args, pipeline::RunAlignOptions* options);

// "plumb CMD: PATH exists (use --force to replace it)" when an output would be overwritten, or
// the message naming its folder when that does not exist; empty when path can be written.
std::string CheckOutputFree(const std::string& command, const std::string& path, bool force);

// The progress of a run on stderr: none with --quiet, a bar redrawn in place when stderr is a
// terminal, else a line per stage start and finish. Sets options->progress to it.
std::unique_ptr<pipeline::ProgressDisplay> AttachProgress(const AlignArgs& args,
                                                          pipeline::RunAlignOptions* options);

// "no two images overlap enough to register", then each image and why it stayed unregistered.
std::string NoOverlapMessage(const pipeline::RunAlignResult& result);

// Writes the largest panorama's Hugin project to path (image paths relative to its folder); the
// error message, empty on success.
std::string WriteLargestPto(const pipeline::RunAlignResult& result, const std::string& path,
                            bool force);

// One line per panorama and per unregistered image, on stdout; the inputs' warnings (no gravity,
// unused metadata, skipped unreadable images, gravity the overlap contradicts) on stderr.
void PrintAlignment(const pipeline::RunAlignResult& result);

// --verbose: the time of every stage, one per line on stderr. compose: the stitch's composition
// timings summed over its panoramas, null for `plumb align`.
void PrintStageTimings(const report::Timings& timings, const compose::ComposeTimings* compose);

}  // namespace plumb::app
