// Writing files so that nobody ever sees a half-written one, not even after the writer was killed
// (kill -9) or the disk filled up: the bytes go to an unnamed file (O_TMPFILE) in the target's
// directory, which is linked onto the target only when complete. Where the file system has no
// unnamed files, a hidden temporary file beside the target is renamed onto it instead (a process
// killed mid-write then leaves that hidden file behind).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "lib/io/status.h"

namespace plumb::io {

// A file being written for target: invisible until Commit(), gone if never committed.
class PendingFile {
 public:
  PendingFile() = default;
  ~PendingFile();  // Discards the file unless committed.
  PendingFile(const PendingFile&) = delete;
  PendingFile& operator=(const PendingFile&) = delete;

  // Starts the file in target's directory. Without overwrite, an existing target is refused here
  // and again, atomically, by Commit(). Errors name target.
  IoStatus Create(const std::filesystem::path& target, bool overwrite);

  // Writes size bytes at offset; returns how many were written (size unless it failed, the
  // failure's errno then kept in error_number()).
  size_t Write(const void* data, size_t size, int64_t offset);
  // Reads up to size bytes at offset (formats like TIFF read back what they wrote).
  size_t Read(void* data, size_t size, int64_t offset) const;
  int64_t Size() const;  // [bytes]

  int error_number() const { return error_number_; }  // errno of the first failed write; 0: none.
  const std::filesystem::path& target() const { return target_; }

  // Flushes the file to disk and puts it at target (replacing an existing one only with
  // overwrite); fails, leaving target as it was, after a write error (see WriteFailure).
  IoStatus Commit();
  // Drops the file: target stays as it was.
  void Discard();

 private:
  std::filesystem::path target_;
  std::filesystem::path temporary_;  // The named fallback's hidden file; empty when unnamed.
  bool overwrite_ = false;
  int fd_ = -1;
  int error_number_ = 0;
};

// The message for a write to path that failed with errno error_number, e.g.
// "out/pano.jpg: the disk is full (No space left on device)".
std::string WriteFailure(const std::filesystem::path& path, int error_number);

// A fresh, hidden name in target's directory that keeps target's extension (so that format
// detection by extension still works), e.g. "out/.pano.jpg.tmp-1234-0.jpg"; at most 64 bytes of
// target's name are kept, so that the name stays valid beside a 255-byte target.
std::filesystem::path TemporaryPathFor(const std::filesystem::path& target);

// Moves the finished temporary file onto target. Without overwrite, fails (and removes
// temporary) when target exists; the check and the move are one atomic step where the file system
// supports hard links. On failure temporary is removed.
IoStatus CommitTemporary(const std::filesystem::path& temporary,
                         const std::filesystem::path& target, bool overwrite);

// Writes contents to path through a PendingFile (see above).
IoStatus WriteFileAtomically(const std::filesystem::path& path, const std::string& contents,
                             bool overwrite);

// Reads a whole file (byte for byte: text or not).
IoStatus ReadTextFile(const std::filesystem::path& path, std::string* contents);

}  // namespace plumb::io
