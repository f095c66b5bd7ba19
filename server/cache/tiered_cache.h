// The tiers of the result cache: the local tier (ResultCache: a folder on this machine) and an
// optional shared tier several daemons read and write (RedisTier). ResultCache::Lookup reads
// through: a local miss asks the shared tier, whose answer is verified there and copied into the
// local tier. ResultCache::Store writes behind: a result stored locally for the first time is
// offered to the shared tier, which writes it later, best effort, and may drop it.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "cache/blob_store.h"

namespace probebake::cache {

class SharedTier {
 public:
  virtual ~SharedTier() = default;
  // The outputs of `key`, every blob verified against its digest, or nullopt (absent, damaged,
  // or the tier is unreachable). Never throws; never blocks longer than the tier's timeout.
  virtual std::optional<std::vector<CachedFile>> Fetch(const std::string& key) = 0;
  // Queues the outputs of `key` to be written; returns at once. Never throws.
  virtual void Offer(const std::string& key, const std::vector<CachedFile>& files) = 0;
};

}  // namespace probebake::cache
