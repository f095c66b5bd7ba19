#include "contract/user_paths.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace probebake::contract {

std::string LocalSocketPath(bool create_folder) {
  std::string dir;
  if (const char* xdg = std::getenv("XDG_RUNTIME_DIR"); xdg && *xdg) {
    dir = std::string(xdg) + "/probebake";
  } else {
    dir = "/tmp/probebake-" + std::to_string(::getuid());
  }
  struct stat st {};
  if (!create_folder) {
    if (::lstat(dir.c_str(), &st) != 0 && errno == ENOENT) return dir + "/probebaked.sock";
  } else if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) {
    throw LocalSocketError(dir + ": cannot create: " + std::strerror(errno));
  }
  if (::lstat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    throw LocalSocketError(dir + ": not a folder");
  }
  if (st.st_uid != ::getuid() || (st.st_mode & 077) != 0) {
    throw LocalSocketError(dir + ": belongs to another user or is open to others (mode " +
                           std::to_string(st.st_mode & 0777) + "); refusing to use it");
  }
  return dir + "/probebaked.sock";
}

std::string DefaultCacheDir() {
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/probebake";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/probebake";
  return "/tmp/probebake-cache";
}

}  // namespace probebake::contract
