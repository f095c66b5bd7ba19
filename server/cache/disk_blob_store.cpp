#include "cache/disk_blob_store.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>
#include <utility>

#include "engine/base/errors.h"

namespace probebake::cache {

namespace fs = std::filesystem;
using engine::EngineError;
using engine::ErrorCode;

bool IsTemporaryName(const std::string& filename) { return filename.rfind(".tmp-", 0) == 0; }

namespace {

// A failed write of the store: a full file system is kStorageFull (retryable: RESOURCE_EXHAUSTED
// for a client), anything else kIo. The message names the file within the store, never the
// store's own path (a client sees it).
[[noreturn]] void ThrowWriteError(const fs::path& target, const char* what, int err) {
  const std::string file = target.parent_path().filename().string() + "/" +
                           target.filename().string();
  if (err == ENOSPC || err == EDQUOT) {
    throw EngineError(ErrorCode::kStorageFull,
                      std::string("the server's cache storage is full (") + std::strerror(err) +
                          " writing " + file + "); nothing was stored: retry later or elsewhere");
  }
  throw EngineError(ErrorCode::kIo,
                    "cache store: " + std::string(what) + " " + file + ": " + std::strerror(err));
}

}  // namespace

void WriteFileAtomic(const fs::path& target, std::string_view bytes, std::uint64_t unique) {
  std::error_code ec;
  fs::create_directories(target.parent_path(), ec);
  const fs::path tmp =
      target.parent_path() / (".tmp-" + target.filename().string() + "-" +
                              std::to_string(::getpid()) + "-" + std::to_string(unique));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) ThrowWriteError(target, "cannot create", errno);
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  int err = 0;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : ENOSPC;
      break;
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  ::close(fd);
  if (err != 0) {
    fs::remove(tmp, ec);
    ThrowWriteError(target, "cannot write", err);
  }
  if (::rename(tmp.c_str(), target.c_str()) != 0) {
    err = errno;
    fs::remove(tmp, ec);
    ThrowWriteError(target, "cannot rename into place", err);
  }
  // The rename itself is durable once the folder is synced.
  const int dir = ::open(target.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

DiskBlobStore::DiskBlobStore(const std::string& dir, std::int64_t max_bytes,
                             CacheCounters* counters)
    : root_(fs::absolute(dir)), max_bytes_(max_bytes), counters_(counters) {
  std::error_code ec;
  fs::create_directories(root_ / "blobs", ec);
  if (ec) throw EngineError(ErrorCode::kIo, root_.string() + ": cannot create: " + ec.message());
  Recover();
}

void DiskBlobStore::Recover() {
  std::error_code ec;
  // A tmp/ folder of earlier versions holds nothing but incomplete writes.
  fs::remove_all(root_ / "tmp", ec);
  struct Found {
    BlobDigest digest;
    fs::file_time_type mtime;
  };
  std::vector<Found> found;
  for (const auto& shard : fs::directory_iterator(root_ / "blobs", ec)) {
    if (!shard.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(shard.path(), ec)) {
      const std::string name = f.path().filename().string();
      const std::size_t dash = name.find('-');
      BlobDigest d;
      bool ok = !IsTemporaryName(name) && dash == 64 && f.is_regular_file();
      if (ok) {
        d.hash = name.substr(0, 64);
        try {
          std::size_t used = 0;
          d.size_bytes = std::stoll(name.substr(65), &used);
          ok = used == name.size() - 65 && IsValidHash(d.hash) &&
               d.hash.substr(0, 2) == shard.path().filename().string();
        } catch (const std::exception&) {
          ok = false;
        }
      }
      std::error_code fec;
      ok = ok && f.file_size(fec) == static_cast<std::uintmax_t>(d.size_bytes) && !fec;
      if (!ok) {
        fs::remove(f.path(), fec);
        ++recovered_files_;
        continue;
      }
      found.push_back({d, f.last_write_time(fec)});
    }
  }
  std::sort(found.begin(), found.end(),
            [](const Found& a, const Found& b) { return a.mtime < b.mtime; });
  std::lock_guard lock(mutex_);
  for (const Found& f : found) InsertLocked(f.digest);
}

fs::path DiskBlobStore::PathOf(const BlobDigest& d) const {
  return root_ / "blobs" / d.hash.substr(0, 2) / Key(d);
}

void DiskBlobStore::InsertLocked(const BlobDigest& digest) {
  const std::string key = Key(digest);
  if (const auto it = index_.find(key); it != index_.end()) {
    lru_.splice(lru_.end(), lru_, it->second);
    return;
  }
  lru_.push_back(Entry{digest});
  index_[key] = std::prev(lru_.end());
  bytes_ += digest.size_bytes;
}

void DiskBlobStore::EraseLocked(const std::string& key) {
  const auto it = index_.find(key);
  if (it == index_.end()) return;
  bytes_ -= it->second->digest.size_bytes;
  lru_.erase(it->second);
  index_.erase(it);
}

BlobBytes DiskBlobStore::Get(const BlobDigest& digest) {
  if (!IsValidHash(digest.hash) || digest.size_bytes < 0) return nullptr;
  const fs::path path = PathOf(digest);
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    std::lock_guard lock(mutex_);
    EraseLocked(Key(digest));
    return nullptr;
  }
  auto bytes = std::make_shared<std::string>();
  bytes->resize(static_cast<std::size_t>(digest.size_bytes));
  in.read(bytes->data(), static_cast<std::streamsize>(bytes->size()));
  // A file of the wrong length is damage from outside: drop it so the blob is stored again.
  if (in.gcount() != static_cast<std::streamsize>(bytes->size()) || in.peek() != EOF) {
    Remove(digest);
    return nullptr;
  }
  {
    std::lock_guard lock(mutex_);
    InsertLocked(digest);  // most recently used (also adopts a blob another process wrote)
  }
  ::utimensat(AT_FDCWD, path.c_str(), nullptr, 0);  // best effort: the LRU order on disk
  return bytes;
}

void DiskBlobStore::Put(const BlobDigest& digest, BlobBytes bytes) {
  if (!IsValidHash(digest.hash) || !bytes ||
      static_cast<std::int64_t>(bytes->size()) != digest.size_bytes) {
    throw EngineError(ErrorCode::kInternal, digest.ToString() + ": Put with mismatched bytes");
  }
  if (max_bytes_ > 0 && digest.size_bytes > max_bytes_) {
    throw EngineError(ErrorCode::kLimitExceeded,
                      digest.ToString() + ": " + std::to_string(digest.size_bytes) +
                          " bytes exceed the cache's byte cap of " + std::to_string(max_bytes_) +
                          " bytes (" + root_.string() + ")");
  }
  const fs::path target = PathOf(digest);
  std::vector<BlobDigest> evicted;
  {
    std::lock_guard lock(mutex_);
    std::error_code ec;
    if (index_.contains(Key(digest)) && fs::exists(target, ec)) {
      InsertLocked(digest);
      return;
    }
    // Reserve the space first, so concurrent writers together stay under the cap.
    while (max_bytes_ > 0 && bytes_ + reserved_ + digest.size_bytes > max_bytes_ && !lru_.empty()) {
      evicted.push_back(lru_.front().digest);
      EraseLocked(Key(lru_.front().digest));
    }
    if (max_bytes_ > 0 && bytes_ + reserved_ + digest.size_bytes > max_bytes_) {
      throw EngineError(ErrorCode::kLimitExceeded,
                        digest.ToString() + ": no room in the cache under its byte cap of " +
                            std::to_string(max_bytes_) + " bytes: other writes hold the space");
    }
    reserved_ += digest.size_bytes;
  }
  std::error_code ec;
  for (const BlobDigest& d : evicted) {
    fs::remove(PathOf(d), ec);
    if (counters_) counters_->evictions.fetch_add(1);
  }
  try {
    WriteFileAtomic(target, *bytes, tmp_counter_.fetch_add(1));
  } catch (...) {
    std::lock_guard lock(mutex_);
    reserved_ -= digest.size_bytes;
    throw;
  }
  std::lock_guard lock(mutex_);
  reserved_ -= digest.size_bytes;
  InsertLocked(digest);
}

std::vector<BlobDigest> DiskBlobStore::FindMissing(std::span<const BlobDigest> digests) {
  std::vector<BlobDigest> missing;
  for (const BlobDigest& d : digests) {
    std::error_code ec;
    if (!IsValidHash(d.hash) || d.size_bytes < 0) {
      missing.push_back(d);
      continue;
    }
    const std::uintmax_t size = fs::file_size(PathOf(d), ec);
    if (ec || size != static_cast<std::uintmax_t>(d.size_bytes)) missing.push_back(d);
  }
  return missing;
}

bool DiskBlobStore::Remove(const BlobDigest& digest) {
  if (!IsValidHash(digest.hash) || digest.size_bytes < 0) return false;
  {
    std::lock_guard lock(mutex_);
    EraseLocked(Key(digest));
  }
  std::error_code ec;
  return fs::remove(PathOf(digest), ec);
}

int DiskBlobStore::TrimTo(std::int64_t max_bytes) {
  std::vector<BlobDigest> evicted;
  {
    std::lock_guard lock(mutex_);
    while (bytes_ > max_bytes && !lru_.empty()) {
      evicted.push_back(lru_.front().digest);
      EraseLocked(Key(lru_.front().digest));
    }
  }
  std::error_code ec;
  for (const BlobDigest& d : evicted) {
    fs::remove(PathOf(d), ec);
    if (counters_) counters_->evictions.fetch_add(1);
  }
  return static_cast<int>(evicted.size());
}

std::int64_t DiskBlobStore::bytes_held() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

std::vector<BlobDigest> DiskBlobStore::List() const {
  std::lock_guard lock(mutex_);
  std::vector<BlobDigest> out;
  for (const Entry& e : lru_) out.push_back(e.digest);
  return out;
}

}  // namespace probebake::cache
