#include "contract/output_folder.h"

#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <system_error>

namespace probebake::contract {

namespace fs = std::filesystem;

namespace {

std::string RandomSuffix() {
  std::random_device rd;
  static constexpr char kAlnum[] = "abcdefghijklmnopqrstuvwxyz0123456789";
  std::string s;
  for (int i = 0; i < 10; ++i) s += kAlnum[rd() % 36];
  return s;
}

void FsyncPath(const fs::path& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void CheckOutputFolder(const std::string& dir) {
  const fs::path target = fs::absolute(dir).lexically_normal();
  std::error_code ec;
  if (!fs::exists(target, ec)) return;
  if (!fs::is_directory(target, ec))
    throw OutputFolderError(target.string() + ": exists and is not a folder");
  if (!fs::is_empty(target, ec) && !fs::exists(target / "manifest.json", ec)) {
    throw OutputFolderError(
        target.string() +
        ": exists, is not empty and holds no manifest.json; refusing to replace it");
  }
}

void PublishOutputFolder(const std::string& dir,
                         const std::function<void(const std::string&)>& write) {
  const fs::path target = fs::absolute(dir).lexically_normal();
  const fs::path parent = target.parent_path();
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw OutputFolderError(parent.string() + ": cannot create: " + ec.message());
  CheckOutputFolder(dir);
  const fs::path tmp = parent / ("." + target.filename().string() + ".tmp-" + RandomSuffix());
  fs::create_directory(tmp, ec);
  if (ec) throw OutputFolderError(tmp.string() + ": cannot create: " + ec.message());
  try {
    write(tmp.string());
    for (const auto& entry : fs::directory_iterator(tmp)) FsyncPath(entry.path(), false);
    FsyncPath(tmp, true);
    if (fs::exists(target)) {
      const fs::path old = parent / ("." + target.filename().string() + ".old-" + RandomSuffix());
      fs::rename(target, old);
      fs::rename(tmp, target);
      fs::remove_all(old, ec);
    } else {
      fs::rename(tmp, target);
    }
    FsyncPath(parent, true);
  } catch (const fs::filesystem_error& e) {
    fs::remove_all(tmp, ec);
    throw OutputFolderError(std::string("publishing ") + target.string() + ": " + e.what());
  } catch (...) {
    fs::remove_all(tmp, ec);
    throw;
  }
}

}  // namespace probebake::contract
