#include "tests/support/small_disk.h"

#include <sys/mount.h>

#include <cerrno>
#include <cstring>

namespace plumb::testing {

SmallDisk::SmallDisk(const std::filesystem::path& folder, const std::string& size)
    : folder(folder) {
  std::filesystem::create_directories(folder);
  mounted = ::mount("tmpfs", folder.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0;
  if (!mounted) error = std::strerror(errno);
}

SmallDisk::~SmallDisk() {
  if (mounted) ::umount2(folder.c_str(), MNT_DETACH);
}

}  // namespace plumb::testing
