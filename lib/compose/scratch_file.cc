#include "lib/compose/scratch_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace plumb::compose {

ScratchFile::ScratchFile(const std::filesystem::path& dir) {
  std::error_code ec;
  dir_ = dir.empty() ? std::filesystem::temp_directory_path(ec) : dir;
  if (dir_.empty()) {
    error_ = "no temporary directory: " + ec.message();
    return;
  }
  fd_ = open(dir_.c_str(), O_TMPFILE | O_RDWR, 0600);
  if (fd_ < 0) {  // Unnamed files unsupported here: a named one, unlinked while open.
    const std::filesystem::path name = dir_ / ("plumb_scratch_" + std::to_string(getpid()) + "_" +
                                               std::to_string(reinterpret_cast<uintptr_t>(this)));
    fd_ = open(name.c_str(), O_RDWR | O_CREAT | O_EXCL, 0600);
    if (fd_ >= 0) unlink(name.c_str());
  }
  if (fd_ < 0) {
    error_ = dir_.string() + ": cannot create a temporary file: " + std::strerror(errno);
  }
}

ScratchFile::~ScratchFile() {
  if (fd_ >= 0) close(fd_);
}

int64_t ScratchFile::Append(const cv::Mat& data) {
  const size_t row_bytes = data.cols * data.elemSize();
  const int64_t bytes = static_cast<int64_t>(row_bytes) * data.rows;
  int64_t offset;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (fd_ < 0) return -1;
    offset = end_;
    end_ += bytes;
  }
  for (int y = 0; y < data.rows; ++y) {
    const char* row = reinterpret_cast<const char*>(data.ptr(y));
    size_t done = 0;
    while (done < row_bytes) {
      const ssize_t n =
          pwrite(fd_, row + done, row_bytes - done, offset + y * int64_t(row_bytes) + done);
      if (n <= 0) {
        std::lock_guard<std::mutex> lock(mutex_);
        error_ = dir_.string() + ": cannot write a temporary file: " + std::strerror(errno);
        return -1;
      }
      done += n;
    }
  }
  return offset;
}

bool ScratchFile::Read(int64_t offset, cv::Mat* data) const {
  CV_Assert(data->isContinuous());
  char* out = reinterpret_cast<char*>(data->data);
  const size_t bytes = data->total() * data->elemSize();
  size_t done = 0;
  while (done < bytes) {
    const ssize_t n = pread(fd_, out + done, bytes - done, offset + done);
    if (n <= 0) {
      std::lock_guard<std::mutex> lock(mutex_);
      error_ = dir_.string() + ": cannot read a temporary file: " +
               (n == 0 ? std::string("truncated") : std::strerror(errno));
      return false;
    }
    done += n;
  }
  return true;
}

}  // namespace plumb::compose
