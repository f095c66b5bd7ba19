// A decorator that checks every blob it reads against its digest (size and SHA-256). A blob that
// does not match is corrupt: it is removed from the inner store, counted, and reported as missing,
// so a damaged file is never served and the next writer stores it again.
#pragma once

#include "cache/blob_store.h"
#include "cache/cache_counters.h"

namespace probebake::cache {

class VerifyingBlobStore final : public BlobStore {
 public:
  // `inner` and `counters` must outlive the decorator.
  VerifyingBlobStore(BlobStore& inner, CacheCounters& counters)
      : inner_(inner), counters_(counters) {}

  BlobBytes Get(const BlobDigest& digest) override;
  void Put(const BlobDigest& digest, BlobBytes bytes) override {
    inner_.Put(digest, std::move(bytes));
  }
  std::vector<BlobDigest> FindMissing(std::span<const BlobDigest> digests) override {
    return inner_.FindMissing(digests);
  }
  bool Remove(const BlobDigest& digest) override { return inner_.Remove(digest); }

 private:
  BlobStore& inner_;
  CacheCounters& counters_;
};

}  // namespace probebake::cache
