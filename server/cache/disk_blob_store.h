// A blob store in a folder: one file per blob at blobs/<first two hex digits>/<hash>-<size>, with a
// byte cap and least-recently-used eviction (bazel-remote's disk cache).
// - Writes are atomic: a temporary file ".tmp-*" in the blob's own folder -> fsync -> rename ->
//   fsync of the folder, so a crash at any point leaves either the whole blob or no blob under
//   its name. Space is reserved (evicting the least recently used blobs) before the write starts.
// - Start-up recovery deletes every temporary file and every file whose length differs from the
//   size in its name, and rebuilds the index (LRU order from the files' modification times; a
//   hit sets the time, so the order survives a restart).
// - Reads do not verify the SHA-256 (VerifyingBlobStore does); a file of the wrong length is
//   removed and reported missing.
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <list>
#include <mutex>
#include <string>
#include <unordered_map>

#include "cache/blob_store.h"
#include "cache/cache_counters.h"

namespace probebake::cache {

class DiskBlobStore final : public BlobStore {
 public:
  // Creates `dir` if needed and recovers it. `max_bytes` <= 0: no cap. `counters` (may be null)
  // counts evictions. Throws EngineError(kIo).
  explicit DiskBlobStore(const std::string& dir, std::int64_t max_bytes = 0,
                         CacheCounters* counters = nullptr);

  BlobBytes Get(const BlobDigest& digest) override;
  // Throws EngineError(kLimitExceeded) for a blob larger than the cap, kIo when it cannot write.
  void Put(const BlobDigest& digest, BlobBytes bytes) override;
  std::vector<BlobDigest> FindMissing(std::span<const BlobDigest> digests) override;
  bool Remove(const BlobDigest& digest) override;

  // Evicts least recently used blobs until at most `max_bytes` are held; returns how many.
  int TrimTo(std::int64_t max_bytes);
  std::int64_t bytes_held() const;
  std::int64_t max_bytes() const { return max_bytes_; }
  // Every blob held, least recently used first.
  std::vector<BlobDigest> List() const;
  // Files removed by start-up recovery (temporary and truncated files).
  int recovered_files() const { return recovered_files_; }

 private:
  struct Entry {
    BlobDigest digest;
  };
  static std::string Key(const BlobDigest& d) {
    return d.hash + "-" + std::to_string(d.size_bytes);
  }
  std::filesystem::path PathOf(const BlobDigest& digest) const;
  void Recover();
  // Under mutex_: adds a blob as the most recently used.
  void InsertLocked(const BlobDigest& digest);
  void EraseLocked(const std::string& key);

  const std::filesystem::path root_;
  const std::int64_t max_bytes_;
  CacheCounters* const counters_;
  std::atomic<std::uint64_t> tmp_counter_{0};
  int recovered_files_ = 0;

  mutable std::mutex mutex_;  // guards the fields below
  std::list<Entry> lru_;      // least recently used first
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
  std::int64_t bytes_ = 0;     // held
  std::int64_t reserved_ = 0;  // being written
};

// Writes `bytes` to `target` atomically: a temporary file ".tmp-<name>-<pid>-<n>" in the same
// folder, fsync, rename, fsync of the folder. Throws EngineError(kIo). Shared by the stores.
void WriteFileAtomic(const std::filesystem::path& target, std::string_view bytes,
                     std::uint64_t unique);

// True for a name WriteFileAtomic uses for its temporary files.
bool IsTemporaryName(const std::string& filename);

}  // namespace probebake::cache
