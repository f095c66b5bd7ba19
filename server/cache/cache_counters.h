// Event counts of the result cache, shared by its tiers and read by the daemon's metrics
// (service/metrics.h exports them) and by `probebaked cache stats`. Lock-free counters.
#pragma once

#include <atomic>
#include <cstdint>

namespace probebake::cache {

struct CacheCounters {
  std::atomic<std::uint64_t> hits{0};              // results served from the cache
  std::atomic<std::uint64_t> misses{0};            // lookups that found no usable result
  std::atomic<std::uint64_t> evictions{0};         // blobs evicted to stay under the byte cap
  std::atomic<std::uint64_t> corrupt{0};           // entries that failed verification (deleted)
  std::atomic<std::uint64_t> nondeterministic{0};  // a second put of a key with other outputs
  std::atomic<std::uint64_t> store_errors{0};      // results that could not be stored
  std::atomic<std::uint64_t> shared_errors{0};     // shared-tier (Redis) failures
  // The shared tier (cache/redis_tier.h): results served from it (also counted in `hits`),
  // results written to it, results dropped (write queue full, or the tier off), and results kept
  // local because a blob exceeds its size limit.
  std::atomic<std::uint64_t> shared_hits{0};
  std::atomic<std::uint64_t> shared_stored{0};
  std::atomic<std::uint64_t> shared_dropped{0};
  std::atomic<std::uint64_t> shared_skipped{0};
  // Single flight across daemons (cache/tiered_cache.h): leases taken to bake a key, and bakes
  // that waited for another daemon's lease instead (served from its result, or baked after it let
  // the lease go without one).
  std::atomic<std::uint64_t> flight_leases{0};
  std::atomic<std::uint64_t> flight_waits{0};
};

}  // namespace probebake::cache
