// Process exit codes of every plumb subcommand (also listed in `plumb --help` and the README).
#pragma once

namespace plumb::app {

constexpr int kExitSuccess = 0;
constexpr int kExitStitchFailed = 1;  // Ran, but the stitching or estimation did not succeed.
constexpr int kExitUsage = 2;         // Bad usage or configuration.
constexpr int kExitInput = 3;         // Unreadable or malformed input files.

// The table above for --help.
constexpr const char* kExitCodesHelp =
    "Exit codes: 0 success, 1 stitching failed, 2 bad usage or configuration, 3 input errors.";

}  // namespace plumb::app
