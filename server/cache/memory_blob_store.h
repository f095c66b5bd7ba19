// A bounded in-memory blob store with least-recently-used eviction.
#pragma once

#include <cstdint>
#include <list>
#include <mutex>
#include <string>
#include <unordered_map>

#include "cache/blob_store.h"

namespace probebake::cache {

class MemoryBlobStore final : public BlobStore {
 public:
  // Holds at most `max_bytes` bytes of blobs; older blobs are evicted to make room.
  explicit MemoryBlobStore(std::int64_t max_bytes);

  BlobBytes Get(const BlobDigest& digest) override;
  void Put(const BlobDigest& digest, BlobBytes bytes) override;
  std::vector<BlobDigest> FindMissing(std::span<const BlobDigest> digests) override;
  bool Remove(const BlobDigest& digest) override;

  std::int64_t bytes_held() const;

 private:
  struct Entry {
    BlobDigest digest;
    BlobBytes bytes;
  };
  static std::string Key(const BlobDigest& d) {
    return d.hash + "/" + std::to_string(d.size_bytes);
  }

  const std::int64_t max_bytes_;
  mutable std::mutex mutex_;
  std::list<Entry> lru_;  // most recently used first
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
  std::int64_t bytes_ = 0;
};

}  // namespace probebake::cache
