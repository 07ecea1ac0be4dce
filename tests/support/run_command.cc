#include "tests/support/run_command.h"

#include <sys/wait.h>

#include <cstdlib>

#include "tests/support/temp_dir.h"

namespace plumb::testing {

std::string ShellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

CommandOutcome RunShell(const std::string& command, const std::filesystem::path& dir) {
  const std::filesystem::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  const std::string line =
      command + " </dev/null >" + ShellQuote(out.string()) + " 2>" + ShellQuote(err.string());
  const int status = std::system(line.c_str());
  CommandOutcome run;
  run.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.out = ReadTextFile(out);
  run.err = ReadTextFile(err);
  return run;
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::filesystem::path CopyImagesAndSidecars(const std::filesystem::path& set,
                                            const std::filesystem::path& copy) {
  std::filesystem::create_directories(copy);
  for (const auto& entry : std::filesystem::directory_iterator(set)) {
    if (entry.path().filename() != "ground_truth.json") {
      std::filesystem::copy_file(entry.path(), copy / entry.path().filename());
    }
  }
  return copy;
}

}  // namespace plumb::testing
