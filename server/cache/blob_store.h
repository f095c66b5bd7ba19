// Content-addressed blob storage (probes and bake outputs), Remote-Execution-API style: a blob is
// named by the SHA-256 of its bytes and its size. One small interface; each store is one file.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace probebake::cache {

struct BlobDigest {
  std::string hash;  // lowercase hex SHA-256, 64 characters
  std::int64_t size_bytes = 0;

  bool operator==(const BlobDigest&) const = default;
  // "sha256:<hash>/<size>", for messages and logs.
  std::string ToString() const;
};

// True for exactly 64 lowercase hex digits.
bool IsValidHash(std::string_view hash);

// The digest of `bytes`.
BlobDigest DigestOf(std::string_view bytes);

// Blob bytes are immutable and shared: a queued job holds its probe without copying it, and an
// evicted blob stays alive for whoever still holds it.
using BlobBytes = std::shared_ptr<const std::string>;

class BlobStore {
 public:
  virtual ~BlobStore() = default;
  // The blob, or nullptr if the store does not hold it.
  virtual BlobBytes Get(const BlobDigest& digest) = 0;
  // Stores a blob. The caller has verified that `bytes` match `digest` (size and SHA-256).
  // Storing a blob that is present is a no-op. Throws EngineError (kLimitExceeded when the blob
  // can never fit, kIo when it cannot be written).
  virtual void Put(const BlobDigest& digest, BlobBytes bytes) = 0;
  // The digests the store does not hold, in the order given.
  virtual std::vector<BlobDigest> FindMissing(std::span<const BlobDigest> digests) = 0;
  // Deletes the blob if the store holds it (a corrupt entry found by a reader). Returns whether
  // anything was removed.
  virtual bool Remove(const BlobDigest& digest) = 0;
};

// One output file of a cached result: its name in the output folder and its blob.
struct CachedFile {
  std::string path;
  BlobDigest digest;
  BlobBytes bytes;
};

}  // namespace probebake::cache
