#include "cache/memory_blob_store.h"

#include "engine/base/errors.h"

namespace probebake::cache {

MemoryBlobStore::MemoryBlobStore(std::int64_t max_bytes) : max_bytes_(max_bytes) {}

BlobBytes MemoryBlobStore::Get(const BlobDigest& digest) {
  std::lock_guard lock(mutex_);
  const auto it = index_.find(Key(digest));
  if (it == index_.end()) return nullptr;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->bytes;
}

void MemoryBlobStore::Put(const BlobDigest& digest, BlobBytes bytes) {
  if (digest.size_bytes > max_bytes_) {
    throw engine::EngineError(engine::ErrorCode::kLimitExceeded,
                              digest.ToString() + ": larger than the memory store (" +
                                  std::to_string(max_bytes_) + " bytes)");
  }
  std::lock_guard lock(mutex_);
  const std::string key = Key(digest);
  if (const auto it = index_.find(key); it != index_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second);
    return;
  }
  while (bytes_ + digest.size_bytes > max_bytes_ && !lru_.empty()) {
    bytes_ -= lru_.back().digest.size_bytes;
    index_.erase(Key(lru_.back().digest));
    lru_.pop_back();
  }
  lru_.push_front(Entry{digest, std::move(bytes)});
  index_[key] = lru_.begin();
  bytes_ += digest.size_bytes;
}

std::vector<BlobDigest> MemoryBlobStore::FindMissing(std::span<const BlobDigest> digests) {
  std::lock_guard lock(mutex_);
  std::vector<BlobDigest> missing;
  for (const BlobDigest& d : digests)
    if (!index_.contains(Key(d))) missing.push_back(d);
  return missing;
}

bool MemoryBlobStore::Remove(const BlobDigest& digest) {
  std::lock_guard lock(mutex_);
  const auto it = index_.find(Key(digest));
  if (it == index_.end()) return false;
  bytes_ -= it->second->digest.size_bytes;
  lru_.erase(it->second);
  index_.erase(it);
  return true;
}

std::int64_t MemoryBlobStore::bytes_held() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

}  // namespace probebake::cache
