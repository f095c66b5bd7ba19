// One UploadBlob stream's bytes as they arrive, without the network: the first message's digest
// checked, every chunk's digest, offset and size checked against it, the SHA-256 computed as the
// bytes come, and the blob handed over only when its size and hash match what was declared. The
// gRPC reactor (grpc_service.cpp) feeds it; the upload fuzz target (tests/fuzz) feeds it
// arbitrary message sequences.
#pragma once

#include <grpcpp/support/status.h>

#include <cstdint>
#include <functional>
#include <string>

#include "cache/blob_store.h"
#include "engine/base/digest.h"
#include "probebake/v1/service.pb.h"

namespace probebake::service {

class UploadAssembler {
 public:
  // `grow(bytes)` is asked before the buffer grows by `bytes` (the daemon's upload budget);
  // false refuses the chunk. `present(digest)` tells whether the store has the blob already.
  UploadAssembler(std::int64_t max_blob_bytes, std::function<bool(std::int64_t)> grow,
                  std::function<bool(const cache::BlobDigest&)> present);

  // The next message of the stream. An error ends the stream (nothing is stored).
  grpc::Status Accept(const v1::UploadBlobRequest& request);
  // The blob was already present (after the first message): the stream ends without its bytes.
  bool already_present() const { return already_present_; }
  // The stream ended: OK with the blob's digest and its bytes when it is complete and its hash
  // matches; else the error, and nothing is handed over.
  grpc::Status Finish(cache::BlobDigest* digest, std::string* bytes);

  const cache::BlobDigest& digest() const { return digest_; }
  // Bytes the buffer holds room for (what `grow` has granted).
  std::int64_t reserved() const { return reserved_; }

 private:
  grpc::Status Grow(std::size_t more);

  const std::int64_t max_blob_bytes_;
  const std::function<bool(std::int64_t)> grow_;
  const std::function<bool(const cache::BlobDigest&)> present_;
  bool started_ = false;
  bool already_present_ = false;
  cache::BlobDigest digest_;
  std::string bytes_;
  std::int64_t reserved_ = 0;
  engine::Sha256 hash_;
};

// Checks a digest from a request; `field` names it in the message (INVALID_ARGUMENT).
grpc::Status CheckDigest(const v1::Digest& digest, const std::string& field,
                         std::int64_t max_blob_bytes);
cache::BlobDigest FromProto(const v1::Digest& digest);

}  // namespace probebake::service
