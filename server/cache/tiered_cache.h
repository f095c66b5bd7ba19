// The tiers of the result cache: the local tier (ResultCache: a folder on this machine) and an
// optional shared tier several daemons read and write (RedisTier). ResultCache::Lookup reads
// through: a local miss asks the shared tier, whose answer is verified there and copied into the
// local tier. ResultCache::Store writes behind: a result stored locally for the first time is
// offered to the shared tier, which writes it later, best effort, and may drop it.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cache/blob_store.h"

namespace probebake::cache {

// The right to bake one key among all the daemons that share a tier: held while the object lives
// (its holder renews it), released when it is destroyed, and lost by itself after the tier's lease
// expiry when the holder dies, so a dead holder never blocks a key.
class FlightLease {
 public:
  virtual ~FlightLease() = default;
};

// The answer to SharedTier::TryLease.
struct Flight {
  enum class State {
    kHeld,  // `lease` is ours: bake, then StoreNow, then drop the lease
    kBusy,  // another daemon holds the key's lease: wait for its result (Has), then ask again
    kNone,  // no single flight (no leases on this tier, or it is unreachable): bake
  };
  State state = State::kNone;
  std::unique_ptr<FlightLease> lease;
};

class SharedTier {
 public:
  virtual ~SharedTier() = default;
  // Single flight across daemons (never throws, never blocks longer than the tier's timeout).
  virtual Flight TryLease(const std::string& /*key*/) { return {}; }
  // Whether the tier has an entry for `key` (unverified; Fetch verifies). False when unreachable.
  virtual bool Has(const std::string& /*key*/) { return false; }
  // Writes the outputs of `key` now, for the daemons waiting on its lease; true once written.
  // Never throws.
  virtual bool StoreNow(const std::string& key, const std::vector<CachedFile>& files) {
    Offer(key, files);
    return false;
  }
  // The outputs of `key`, every blob verified against its digest, or nullopt (absent, damaged,
  // or the tier is unreachable). Never throws; never blocks longer than the tier's timeout.
  virtual std::optional<std::vector<CachedFile>> Fetch(const std::string& key) = 0;
  // Queues the outputs of `key` to be written; returns at once. Never throws.
  virtual void Offer(const std::string& key, const std::vector<CachedFile>& files) = 0;
};

}  // namespace probebake::cache
