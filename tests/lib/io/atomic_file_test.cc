#include "lib/io/atomic_file.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/small_disk.h"
#include "tests/support/temp_dir.h"

namespace plumb::io {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public testing::TempDirTest {
 protected:
  // Every entry of a folder (hidden ones included).
  static std::vector<std::string> Entries(const fs::path& folder) {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(folder)) {
      names.push_back(entry.path().filename().string());
    }
    return names;
  }
  static void Write(const fs::path& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
  }
};

TEST_F(AtomicFileTest, WritesRefusesAndOverwrites) {
  const fs::path path = dir_ / "a.txt";
  ASSERT_TRUE(WriteFileAtomically(path, "first", false).ok);
  EXPECT_EQ(testing::ReadTextFile(path), "first");
  const IoStatus refused = WriteFileAtomically(path, "second", false);
  EXPECT_FALSE(refused.ok);
  EXPECT_EQ(refused.error, path.string() + " already exists (not overwriting it)");
  EXPECT_EQ(testing::ReadTextFile(path), "first");
  ASSERT_TRUE(WriteFileAtomically(path, "third", true).ok);
  EXPECT_EQ(testing::ReadTextFile(path), "third");
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"a.txt"});  // No temporary left behind.
}

// While being written the file has no name at all; discarded (or destroyed) nothing appears.
TEST_F(AtomicFileTest, PendingFileIsInvisibleUntilCommitted) {
  const fs::path path = dir_ / "b.bin";
  {
    PendingFile file;
    ASSERT_TRUE(file.Create(path, false).ok);
    ASSERT_EQ(file.Write("hello world", 11, 0), 11u);
    EXPECT_EQ(file.Size(), 11);
    char back[5] = {};
    EXPECT_EQ(file.Read(back, 5, 6), 5u);
    EXPECT_EQ(std::string(back, 5), "world");
    EXPECT_TRUE(Entries(dir_).empty());
  }
  EXPECT_TRUE(Entries(dir_).empty());

  PendingFile file;
  ASSERT_TRUE(file.Create(path, false).ok);
  file.Write("abc", 3, 0);
  file.Discard();
  EXPECT_TRUE(Entries(dir_).empty());
  EXPECT_FALSE(file.Commit().ok);  // Nothing left to commit.

  ASSERT_TRUE(file.Create(path, false).ok);
  file.Write("abc", 3, 0);
  ASSERT_TRUE(file.Commit().ok);
  EXPECT_EQ(testing::ReadTextFile(path), "abc");
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"b.bin"});
}

// A target created by someone else while the file was written is not replaced.
TEST_F(AtomicFileTest, TargetAppearingMeanwhileIsKept) {
  const fs::path path = dir_ / "c.txt";
  PendingFile file;
  ASSERT_TRUE(file.Create(path, false).ok);
  file.Write("mine", 4, 0);
  Write(path, "theirs");
  const IoStatus s = file.Commit();
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.error, path.string() + " already exists (not overwriting it)");
  EXPECT_EQ(testing::ReadTextFile(path), "theirs");
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"c.txt"});

  // With overwrite it is replaced, and no temporary name stays.
  ASSERT_TRUE(file.Create(path, true).ok);
  file.Write("mine", 4, 0);
  ASSERT_TRUE(file.Commit().ok);
  EXPECT_EQ(testing::ReadTextFile(path), "mine");
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"c.txt"});
}

// A writer killed with SIGKILL halfway leaves nothing, and the previous file as it was.
TEST_F(AtomicFileTest, KilledWriterLeavesNothing) {
  for (const bool previous : {false, true}) {
    SCOPED_TRACE(previous ? "with a previous file" : "without");
    const fs::path path = dir_ / "d.txt";
    if (previous) Write(path, "previous");
    int ready[2];
    ASSERT_EQ(::pipe(ready), 0);
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      PendingFile file;
      if (!file.Create(path, true).ok) ::_exit(1);
      const std::string block(1 << 16, 'x');
      file.Write(block.data(), block.size(), 0);
      const char byte = 1;
      if (::write(ready[1], &byte, 1) != 1) ::_exit(1);
      for (int64_t offset = block.size();; offset += block.size()) {
        file.Write(block.data(), block.size(), offset % (1 << 24));
      }
    }
    ::close(ready[1]);
    char byte = 0;
    ASSERT_EQ(::read(ready[0], &byte, 1), 1);  // The child is writing.
    ::close(ready[0]);
    ::kill(child, SIGKILL);
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    EXPECT_TRUE(WIFSIGNALED(status));
    if (previous) {
      EXPECT_EQ(testing::ReadTextFile(path), "previous");
      EXPECT_EQ(Entries(dir_), std::vector<std::string>{"d.txt"});
      fs::remove(path);
    } else {
      EXPECT_TRUE(Entries(dir_).empty());
    }
  }
}

// The fallback's temporary name stays a valid name beside a 255-byte target name.
TEST_F(AtomicFileTest, TemporaryNamesFitBesideLongNames) {
  const fs::path target = dir_ / (std::string(251, 'n') + ".txt");
  const fs::path temporary = TemporaryPathFor(target);
  EXPECT_EQ(temporary.parent_path(), dir_);
  EXPECT_LE(temporary.filename().string().size(), 255u);
  EXPECT_EQ(temporary.extension(), ".txt");
  EXPECT_EQ(temporary.filename().string()[0], '.');
  ASSERT_TRUE(WriteFileAtomically(target, "long", false).ok);
  EXPECT_EQ(testing::ReadTextFile(target), "long");
  ASSERT_TRUE(WriteFileAtomically(target, "longer", true).ok);
  EXPECT_EQ(testing::ReadTextFile(target), "longer");
  EXPECT_EQ(Entries(dir_).size(), 1u);
}

TEST_F(AtomicFileTest, CommitTemporaryRefusesAnExistingTarget) {
  const fs::path target = dir_ / "e.txt", temporary = TemporaryPathFor(target);
  Write(target, "old");
  Write(temporary, "new");
  EXPECT_FALSE(CommitTemporary(temporary, target, false).ok);
  EXPECT_EQ(testing::ReadTextFile(target), "old");
  EXPECT_FALSE(fs::exists(temporary));
  Write(temporary, "new");
  ASSERT_TRUE(CommitTemporary(temporary, target, true).ok);
  EXPECT_EQ(testing::ReadTextFile(target), "new");
  EXPECT_EQ(Entries(dir_), std::vector<std::string>{"e.txt"});
}

TEST(WriteFailureTest, SaysWhatWentWrong) {
  EXPECT_EQ(WriteFailure("out/pano.jpg", ENOSPC),
            "out/pano.jpg: the disk is full (" + std::string(std::strerror(ENOSPC)) + ")");
  EXPECT_EQ(WriteFailure("r.json", EIO),
            "r.json: cannot write the file (" + std::string(std::strerror(EIO)) + ")");
}

// A full disk (a 64 KiB tmpfs): the write fails naming the file and the reason, the previous file
// stays, and nothing else is left.
TEST_F(AtomicFileTest, FullDiskKeepsThePreviousFile) {
  const plumb::testing::SmallDisk disk(dir_ / "disk", "64k");
  if (!disk.mounted) {
    GTEST_SKIP() << "cannot mount a tmpfs at " << disk.folder << " (" << disk.error
                 << "): needs root or CAP_SYS_ADMIN";
  }
  const fs::path path = disk.folder / "report.json";
  ASSERT_TRUE(WriteFileAtomically(path, "previous", false).ok);
  const std::string big(1 << 20, 'x');
  const IoStatus s = WriteFileAtomically(path, big, true);
  EXPECT_FALSE(s.ok);
  EXPECT_EQ(s.error, WriteFailure(path, ENOSPC));
  EXPECT_EQ(testing::ReadTextFile(path), "previous");
  EXPECT_EQ(Entries(disk.folder), std::vector<std::string>{"report.json"});
  const IoStatus fresh = WriteFileAtomically(disk.folder / "new.json", big, false);
  EXPECT_FALSE(fresh.ok);
  EXPECT_NE(fresh.error.find("new.json: the disk is full"), std::string::npos) << fresh.error;
  EXPECT_EQ(Entries(disk.folder), std::vector<std::string>{"report.json"});
}

}  // namespace
}  // namespace plumb::io
