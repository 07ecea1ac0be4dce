#include "lib/io/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <system_error>

namespace plumb::io {

namespace fs = std::filesystem;

namespace {

IoStatus AlreadyExists(const fs::path& target) {
  return IoStatus::Error(target.string() + " already exists (not overwriting it)");
}

}  // namespace

PendingFile::~PendingFile() { Discard(); }

IoStatus PendingFile::Create(const fs::path& target, bool overwrite) {
  Discard();
  target_ = target;
  overwrite_ = overwrite;
  error_number_ = 0;
  std::error_code ec;
  if (!overwrite && fs::exists(target, ec)) return AlreadyExists(target);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  fd_ = ::open(folder.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0666);
  if (fd_ >= 0) return IoStatus::Ok();
  // No unnamed files on this file system (or an older kernel): a hidden named one.
  temporary_ = TemporaryPathFor(target);
  fd_ = ::open(temporary_.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd_ >= 0) return IoStatus::Ok();
  const int error = errno;
  temporary_.clear();
  return IoStatus::Error("cannot create " + target.string() + ": " + std::strerror(error));
}

size_t PendingFile::Write(const void* data, size_t size, int64_t offset) {
  const char* bytes = static_cast<const char*>(data);
  size_t done = 0;
  while (done < size) {
    const ssize_t n = fd_ < 0 ? -1 : ::pwrite(fd_, bytes + done, size - done, offset + done);
    if (n > 0) {
      done += static_cast<size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (error_number_ == 0) error_number_ = fd_ < 0 ? EBADF : n < 0 ? errno : ENOSPC;
    break;
  }
  return done;
}

size_t PendingFile::Read(void* data, size_t size, int64_t offset) const {
  char* bytes = static_cast<char*>(data);
  size_t done = 0;
  while (done < size && fd_ >= 0) {
    const ssize_t n = ::pread(fd_, bytes + done, size - done, offset + done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    done += static_cast<size_t>(n);
  }
  return done;
}

int64_t PendingFile::Size() const {
  struct stat st;
  return fd_ >= 0 && ::fstat(fd_, &st) == 0 ? static_cast<int64_t>(st.st_size) : 0;
}

IoStatus PendingFile::Commit() {
  if (fd_ < 0) return IoStatus::Error(target_.string() + ": no file being written");
  // Some file systems (NFS, delayed allocation) report a full disk only when flushing.
  if (error_number_ == 0 && ::fsync(fd_) != 0) error_number_ = errno;
  if (error_number_ != 0) {
    const std::string message = WriteFailure(target_, error_number_);
    Discard();
    return IoStatus::Error(message);
  }
  if (!temporary_.empty()) {
    const int closed = ::close(fd_);
    const int close_error = errno;
    fd_ = -1;
    const fs::path temporary = temporary_;
    temporary_.clear();
    if (closed != 0) {
      std::error_code ec;
      fs::remove(temporary, ec);
      return IoStatus::Error(WriteFailure(target_, close_error));
    }
    return CommitTemporary(temporary, target_, overwrite_);
  }

  // The unnamed file gets its name: link() never replaces, so without overwrite the existence
  // check and the naming are one atomic step; with overwrite it is linked under a temporary name
  // and renamed over the target (a kill in that microsecond window leaves the hidden name).
  const std::string self = "/proc/self/fd/" + std::to_string(fd_);
  const auto link_as = [&](const fs::path& name) {
    if (::linkat(AT_FDCWD, self.c_str(), AT_FDCWD, name.c_str(), AT_SYMLINK_FOLLOW) == 0) return 0;
    const int error = errno;
    // Without /proc: linking the descriptor itself (needs CAP_DAC_READ_SEARCH).
    if (error == ENOENT && ::linkat(fd_, "", AT_FDCWD, name.c_str(), AT_EMPTY_PATH) == 0) return 0;
    return error;
  };
  IoStatus status;
  if (!overwrite_) {
    const int error = link_as(target_);
    if (error == EEXIST) {
      status = AlreadyExists(target_);
    } else if (error != 0) {
      status = IoStatus::Error("cannot create " + target_.string() + ": " + std::strerror(error));
    }
  } else {
    const fs::path temporary = TemporaryPathFor(target_);
    if (const int error = link_as(temporary); error != 0) {
      status = IoStatus::Error("cannot create " + target_.string() + ": " + std::strerror(error));
    } else if (::rename(temporary.c_str(), target_.c_str()) != 0) {
      const int rename_error = errno;
      ::unlink(temporary.c_str());
      status = IoStatus::Error("cannot move the finished file onto " + target_.string() + ": " +
                               std::strerror(rename_error));
    }
  }
  Discard();  // Closes the descriptor; the linked name stays.
  return status;
}

void PendingFile::Discard() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!temporary_.empty()) {
    std::error_code ec;
    fs::remove(temporary_, ec);
    temporary_.clear();
  }
}

std::string WriteFailure(const fs::path& path, int error_number) {
  const std::string reason = std::strerror(error_number);
  if (error_number == ENOSPC) return path.string() + ": the disk is full (" + reason + ")";
  if (error_number == EDQUOT) return path.string() + ": over the disk quota (" + reason + ")";
  return path.string() + ": cannot write the file (" + reason + ")";
}

fs::path TemporaryPathFor(const fs::path& target) {
  // A random token rather than a process-wide counter: no global state, and distinct across
  // threads and processes writing into one folder.
  std::random_device device;
  const unsigned long long token = (static_cast<unsigned long long>(device()) << 32) ^ device();
  std::ostringstream name;
  name << "." << target.filename().string().substr(0, 64) << ".tmp-" << ::getpid() << "-"
       << std::hex << token << target.extension().string().substr(0, 16);
  return target.parent_path() / name.str();
}

IoStatus CommitTemporary(const fs::path& temporary, const fs::path& target, bool overwrite) {
  std::error_code ec;
  const auto rename_onto_target = [&] {
    fs::rename(temporary, target, ec);
    if (!ec) return IoStatus::Ok();
    const std::string reason = ec.message();
    fs::remove(temporary, ec);
    return IoStatus::Error("cannot move the finished file onto " + target.string() + ": " + reason);
  };
  if (overwrite) return rename_onto_target();
  // link() fails with EEXIST instead of replacing: the existence check and the move are atomic.
  if (::link(temporary.c_str(), target.c_str()) == 0) {
    fs::remove(temporary, ec);
    return IoStatus::Ok();
  }
  const int link_errno = errno;
  if (link_errno == EEXIST) {
    fs::remove(temporary, ec);
    return AlreadyExists(target);
  }
  // File systems without hard links: check, then rename (a small race window remains).
  if (fs::exists(target, ec)) {
    fs::remove(temporary, ec);
    return AlreadyExists(target);
  }
  return rename_onto_target();
}

IoStatus WriteFileAtomically(const fs::path& path, const std::string& contents, bool overwrite) {
  PendingFile file;
  if (const IoStatus s = file.Create(path, overwrite); !s.ok) return s;
  file.Write(contents.data(), contents.size(), 0);
  return file.Commit();  // Reports a failed write (a full disk) and then leaves path as it was.
}

IoStatus ReadTextFile(const fs::path& path, std::string* contents) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return IoStatus::Error(path.string() + " is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoStatus::Error("cannot open " + path.string() + ": " + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return IoStatus::Error("cannot read " + path.string());
  *contents = buffer.str();
  return IoStatus::Ok();
}

}  // namespace plumb::io
