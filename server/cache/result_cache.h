// The result cache of bakes: an action cache (key -> output list) over a content-addressed blob
// store whose reads are verified. The local tier of a folder:
//   <dir>/ac/     action entries (DiskActionCache)
//   <dir>/cas/    blobs (DiskBlobStore with the byte cap), read through VerifyingBlobStore
// A lookup is a hit only when the entry and every blob it names are present and intact; anything
// less is a miss (and the dangling entry is dropped). Failures are never stored: only Store()
// writes, and the callers call it after a bake succeeded.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cache/action_cache.h"
#include "cache/blob_store.h"
#include "cache/cache_counters.h"
#include "cache/disk_blob_store.h"
#include "cache/verifying_blob_store.h"

namespace probebake::cache {

class SharedTier;  // cache/tiered_cache.h

class ResultCache {
 public:
  // Opens (creating and recovering) the cache in `dir`. `max_bytes` caps the blobs (<= 0: none).
  // Throws EngineError(kIo).
  ResultCache(const std::string& dir, std::int64_t max_bytes);
  // Adds this process's counts to <dir>/counters.txt (see TotalCounts).
  ~ResultCache();
  ResultCache(const ResultCache&) = delete;
  ResultCache& operator=(const ResultCache&) = delete;

  // The outputs of `key`, verified, or nullopt (counted as hit or miss).
  std::optional<std::vector<CachedFile>> Lookup(const std::string& key);
  // Stores the outputs of a successful bake: the blobs first, then the entry that names them, so
  // a crash in between leaves unreferenced blobs, never an entry without its blobs.
  // Throws EngineError (kLimitExceeded for a result larger than the cap, kIo).
  // `shared_now`: the bake held the key's lease (tiered_cache.h), so the shared tier is written
  // first and at once (StoreNow) instead of behind.
  PutOutcome Store(const std::string& key, const std::vector<CachedFile>& files,
                   bool shared_now = false);

  // Adds a shared tier (not owned; null: none): Lookup reads through it on a local miss and
  // copies what it finds into the local tier; Store offers newly stored results to it.
  void SetSharedTier(SharedTier* tier) { shared_ = tier; }
  SharedTier* shared_tier() { return shared_; }

  // The verified blob store (for the daemon's uploads and downloads).
  BlobStore& blobs() { return verified_; }
  DiskBlobStore& disk_blobs() { return disk_; }
  DiskActionCache& actions() { return actions_; }
  CacheCounters& counters() { return counters_; }

 private:
  const std::string dir_;
  CacheCounters counters_;
  DiskBlobStore disk_;
  VerifyingBlobStore verified_;
  DiskActionCache actions_;
  SharedTier* shared_ = nullptr;

  // A local miss: the shared tier's verified result, stored locally (best effort), or nullopt.
  std::optional<std::vector<CachedFile>> LookupShared(const std::string& key);
  PutOutcome StoreLocal(const std::string& key, const std::vector<CachedFile>& files);
};

// Counts of every process that used the cache folder (hits, misses, evictions, corrupt,
// nondeterministic, store_errors, shared_errors), from <dir>/counters.txt; empty if none.
std::map<std::string, std::uint64_t> TotalCounts(const std::string& dir);

// The default folder of the local cache: $XDG_CACHE_HOME/probebake, else $HOME/.cache/probebake.
std::string DefaultCacheDir();

}  // namespace probebake::cache
