#include "service/upload_assembler.h"

#include <algorithm>

#include "contract/protocol.h"

namespace probebake::service {

using grpc::Status;
using grpc::StatusCode;

cache::BlobDigest FromProto(const v1::Digest& digest) {
  return cache::BlobDigest{digest.hash(), digest.size_bytes()};
}

Status CheckDigest(const v1::Digest& digest, const std::string& field,
                   std::int64_t max_blob_bytes) {
  if (!cache::IsValidHash(digest.hash())) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  field + ".hash: \"" + digest.hash().substr(0, 80) +
                      "\" is not a SHA-256 in lowercase hex (64 characters)");
  }
  if (digest.size_bytes() < 0) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  field + ".size_bytes: " + std::to_string(digest.size_bytes()) + " is negative");
  }
  if (digest.size_bytes() > max_blob_bytes) {
    return Status(StatusCode::RESOURCE_EXHAUSTED,
                  field + ".size_bytes: " + std::to_string(digest.size_bytes()) +
                      " is over the server's max_blob_bytes " + std::to_string(max_blob_bytes));
  }
  return Status::OK;
}

UploadAssembler::UploadAssembler(std::int64_t max_blob_bytes,
                                 std::function<bool(std::int64_t)> grow,
                                 std::function<bool(const cache::BlobDigest&)> present)
    : max_blob_bytes_(max_blob_bytes), grow_(std::move(grow)), present_(std::move(present)) {}

Status UploadAssembler::Grow(std::size_t more) {
  const std::int64_t need = static_cast<std::int64_t>(bytes_.size() + more);
  if (need <= reserved_) return Status::OK;
  // At least doubling (amortised copies), never past the declared size: the declared size is
  // not trusted until the bytes arrive, so nothing is reserved before they do.
  const std::int64_t grown = std::min<std::int64_t>(
      digest_.size_bytes, std::max({need, 2 * reserved_, std::int64_t{1} << 20}));
  if (grow_ && !grow_(grown - reserved_)) {
    return Status(StatusCode::RESOURCE_EXHAUSTED,
                  "UploadBlob: the server holds its limit of unfinished upload bytes "
                  "(max_upload_buffer_bytes); retry later");
  }
  bytes_.reserve(static_cast<std::size_t>(grown));
  reserved_ = grown;
  return Status::OK;
}

Status UploadAssembler::Accept(const v1::UploadBlobRequest& request) {
  if (already_present_) {
    return Status(StatusCode::INVALID_ARGUMENT, "UploadBlob: the blob is already present");
  }
  if (!started_) {
    if (!request.has_digest()) {
      return Status(StatusCode::INVALID_ARGUMENT,
                    "UploadBlob: the first message must carry the digest");
    }
    if (Status s = CheckDigest(request.digest(), "digest", max_blob_bytes_); !s.ok()) return s;
    digest_ = FromProto(request.digest());
    started_ = true;
    if (present_ && present_(digest_)) {
      already_present_ = true;
      return Status::OK;
    }
  } else if (request.has_digest() && FromProto(request.digest()) != digest_) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  "UploadBlob: chunk at offset " + std::to_string(request.offset()) +
                      " names another digest than the first message");
  }
  const std::string& data = request.data();
  if (data.size() > static_cast<std::size_t>(contract::kChunkBytes)) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  "UploadBlob: chunk at offset " + std::to_string(request.offset()) + " has " +
                      std::to_string(data.size()) + " bytes, more than the " +
                      std::to_string(contract::kChunkBytes) + " allowed");
  }
  if (request.offset() != static_cast<std::int64_t>(bytes_.size())) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  "UploadBlob: chunk at offset " + std::to_string(request.offset()) +
                      ", expected offset " + std::to_string(bytes_.size()));
  }
  if (static_cast<std::int64_t>(bytes_.size() + data.size()) > digest_.size_bytes) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  "UploadBlob: " + digest_.ToString() + ": more bytes than digest.size_bytes (" +
                      std::to_string(bytes_.size() + data.size()) + ")");
  }
  if (Status s = Grow(data.size()); !s.ok()) return s;
  hash_.Update(data);
  bytes_ += data;
  return Status::OK;
}

Status UploadAssembler::Finish(cache::BlobDigest* digest, std::string* bytes) {
  if (!started_) {
    return Status(StatusCode::INVALID_ARGUMENT, "UploadBlob: empty stream (no digest was sent)");
  }
  if (static_cast<std::int64_t>(bytes_.size()) != digest_.size_bytes) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  "UploadBlob: " + digest_.ToString() + ": received " +
                      std::to_string(bytes_.size()) + " bytes, digest.size_bytes is " +
                      std::to_string(digest_.size_bytes) + "; nothing was stored");
  }
  const std::string actual = hash_.FinishHex();
  if (actual != digest_.hash) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  "UploadBlob: " + digest_.ToString() + ": the bytes received hash to sha256:" +
                      actual + "; nothing was stored");
  }
  *digest = digest_;
  *bytes = std::move(bytes_);
  bytes_.clear();
  return Status::OK;
}

}  // namespace probebake::service
