// A temporary file for pixels that do not fit the memory budget (warped images and blended strips
// of a large canvas): written once by appending, read back by offset, gone when the object is
// (created unnamed where the file system allows, else named and unlinked at once, so a crash
// leaves nothing behind either). Reads and writes go through pread/pwrite, not a mapping, so
// the data lives in the page cache and not in the process' resident memory.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>

namespace plumb::compose {

class ScratchFile {
 public:
  // In dir (empty: std::filesystem::temp_directory_path()). Error() says why when it failed.
  explicit ScratchFile(const std::filesystem::path& dir);
  ~ScratchFile();
  ScratchFile(const ScratchFile&) = delete;
  ScratchFile& operator=(const ScratchFile&) = delete;

  const std::string& Error() const { return error_; }  // "" when usable.

  // Appends a matrix's bytes (any type; views are copied row by row); returns its offset, or -1
  // with Error() set. Thread-safe.
  int64_t Append(const cv::Mat& data);
  // Reads into *data, which must be continuous and already have the written matrix' size and
  // type. false (and Error() set) on failure. Thread-safe.
  bool Read(int64_t offset, cv::Mat* data) const;

 private:
  std::filesystem::path dir_;
  int fd_ = -1;
  mutable std::mutex mutex_;  // Guards end_ and error_.
  int64_t end_ = 0;
  mutable std::string error_;
};

}  // namespace plumb::compose
