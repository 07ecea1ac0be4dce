// Running the built plumb binary (or a script) from tests, as a user's shell would.
#pragma once

#include <filesystem>
#include <string>

namespace plumb::testing {

struct CommandOutcome {
  int code = -1;  // Exit code; -1 when killed by a signal.
  std::string out, err;
};

// s in single quotes for the shell.
std::string ShellQuote(const std::string& s);

// Runs `command` through the shell with stdin empty and stdout/stderr captured in files under dir
// (not terminals: progress shows its plain lines).
CommandOutcome RunShell(const std::string& command, const std::filesystem::path& dir);

bool Contains(const std::string& text, const std::string& part);

// A copy of a `plumb synth` set's images and sidecars (not its ground truth) in the folder copy,
// created; returns copy.
std::filesystem::path CopyImagesAndSidecars(const std::filesystem::path& set,
                                            const std::filesystem::path& copy);

}  // namespace plumb::testing
