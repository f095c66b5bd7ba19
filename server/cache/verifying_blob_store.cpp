#include "cache/verifying_blob_store.h"

namespace probebake::cache {

BlobBytes VerifyingBlobStore::Get(const BlobDigest& digest) {
  BlobBytes bytes = inner_.Get(digest);
  if (!bytes) return nullptr;
  if (DigestOf(*bytes) == digest) return bytes;
  inner_.Remove(digest);
  counters_.corrupt.fetch_add(1);
  return nullptr;
}

}  // namespace probebake::cache
