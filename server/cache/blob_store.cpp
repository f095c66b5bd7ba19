#include "cache/blob_store.h"

#include <algorithm>

#include "engine/base/digest.h"

namespace probebake::cache {

std::string BlobDigest::ToString() const {
  return "sha256:" + hash + "/" + std::to_string(size_bytes);
}

bool IsValidHash(std::string_view hash) {
  return hash.size() == 64 && std::all_of(hash.begin(), hash.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

BlobDigest DigestOf(std::string_view bytes) {
  return {engine::Sha256Hex(bytes), static_cast<std::int64_t>(bytes.size())};
}

}  // namespace probebake::cache
