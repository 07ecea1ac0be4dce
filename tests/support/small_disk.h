// A full disk for tests: a small tmpfs mounted at a folder for the object's lifetime.
#pragma once

#include <filesystem>
#include <string>

namespace plumb::testing {

class SmallDisk {
 public:
  // size as mount(8) takes it ("64k", "2m"); mounting needs root or CAP_SYS_ADMIN.
  SmallDisk(const std::filesystem::path& folder, const std::string& size);
  ~SmallDisk();  // Unmounts, also when the test failed.
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;

  const std::filesystem::path folder;
  bool mounted = false;
  std::string error;  // Why mounting failed.
};

}  // namespace plumb::testing
