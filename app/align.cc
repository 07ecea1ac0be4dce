// `plumb align DIR|IMAGES... --report report.json [--pto project.pto]`: cameras only.
#include <iostream>

#include "app/align_args.h"
#include "app/commands.h"
#include "app/exit_codes.h"
#include "lib/report/report.h"

namespace plumb::app {
namespace {

int RunAlignCommand(const AlignArgs& args) {
  pipeline::RunAlignOptions options;
  if (const std::string error = MakeAlignOptions(args, &options); !error.empty()) {
    std::cerr << "plumb align: " << error << "\n";
    return kExitUsage;
  }
  if (args.report.empty() && args.pto.empty()) {
    std::cerr << "plumb align: nothing to write: give --report and/or --pto\n";
    return kExitUsage;
  }
  for (const std::string& path : {args.report, args.pto}) {
    if (const std::string error = CheckOutputFree("align", path, args.force); !error.empty()) {
      std::cerr << error << "\n";
      return kExitUsage;
    }
  }
  std::vector<std::filesystem::path> inputs(args.inputs.begin(), args.inputs.end());
  std::unique_ptr<pipeline::ProgressDisplay> progress = AttachProgress(args, &options);
  const pipeline::RunAlignResult result = pipeline::RunAlign(inputs, options);
  progress.reset();  // Ends its last line before the summary.
  if (!result.input_error.empty()) {
    std::cerr << "plumb align: " << result.input_error << "\n";
    return kExitInput;
  }
  if (!args.quiet) PrintAlignment(result);
  if (args.verbose) PrintStageTimings(result.timings, nullptr);
  if (!args.pto.empty()) {
    if (const std::string e = WriteLargestPto(result, args.pto, args.force); !e.empty()) {
      std::cerr << "plumb align: " << e << "\n";
      return kExitInput;
    }
  }
  if (!args.report.empty()) {
    const io::IoStatus s =
        report::WriteReport(args.report, pipeline::MakeReport(result), args.force);
    if (!s.ok) {
      std::cerr << "plumb align: " << s.error << "\n";
      return kExitInput;
    }
  }
  if (result.alignment.panoramas.empty()) {
    std::cerr << "plumb align: " << NoOverlapMessage(result) << "\n";
    return kExitStitchFailed;
  }
  return kExitSuccess;
}

}  // namespace

void AddAlignCommand(CLI::App& root, int* exit_code) {
  auto args = std::make_shared<AlignArgs>();
  CLI::App* cmd = root.add_subcommand(
      "align", "Register the cameras of one or more panoramas (no pixels are composed).");
  AddAlignArgs(cmd, args.get());
  cmd->callback([args, exit_code] { *exit_code = RunAlignCommand(*args); });
}

}  // namespace plumb::app
