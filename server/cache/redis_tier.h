// The shared tier of the result cache on Redis (Debian redis-server, client hiredis), in the shape
// of bazel-remote's / Bazel's remote cache: an action entry per result key and a content-addressed
// blob per output, under namespaced keys
//   <prefix>ac:<result key>    the action entry's canonical text (SerializeEntry, with its check
//                              line), so a damaged entry is detected like a local one
//   <prefix>cas:<sha256 hex>   the blob's bytes
//   <prefix>lease:<result key> the lease of the daemon baking that key now (its random token),
//                              with an expiry of lease_ms that the holder renews every third of it
// with the default prefix "probebake:", and an optional expiry (ttl_seconds) set on every write.
//
// Reads (Fetch) are read-through: the entry, then all its blobs in one MGET; every blob is checked
// against its digest (size and SHA-256). A damaged entry or blob is a miss, is deleted from Redis
// and is counted in CacheCounters::corrupt.
// Writes (Offer) are write-behind: a bounded queue drained by one worker thread on its own
// connection; a full queue drops the result (counted in shared_dropped). Blobs are written first
// (only those Redis lacks: EXISTS), then the entry, so a reader never finds an entry before its
// blobs. A result with any blob larger than max_blob_bytes stays local altogether (counted in
// shared_skipped): an entry is only useful when every blob it names is there.
// Outages: every failed connect or command (refused, reset, or no answer within timeout_ms) counts
// in shared_errors; the first one of an outage logs one warning and the tier is off (reads are
// misses, writes are dropped) until a reconnect succeeds. Reconnects are tried after a backoff
// that doubles from 100 ms to 5 s, and the first success logs that the tier is back. So a dead
// Redis never fails a bake and costs a lookup at most one timeout per backoff period.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "cache/cache_counters.h"
#include "cache/redis_client.h"
#include "cache/tiered_cache.h"

namespace probebake::cache {

struct RedisTierOptions {
  std::string address;                     // "unix:PATH" or "HOST:PORT"
  std::int64_t max_blob_bytes = 64 << 20;  // larger blobs (and their results) stay local
  std::uint32_t queue = 64;                // results waiting to be written
  std::chrono::milliseconds timeout{250};  // connect and command timeout
  std::uint32_t ttl_seconds = 0;           // expiry of written keys; 0 = none
  std::string prefix = "probebake:";
  std::chrono::milliseconds lease{10000};  // expiry of a bake's lease; 0 = no single flight
};

// Log lines of the tier: `warning` false is an informational line.
using SharedTierLog =
    std::function<void(bool warning, const std::string& message, const std::string& detail)>;

class RedisTier final : public SharedTier {
 public:
  // Does not connect yet (the first use does). Throws EngineError(kInvalidSpec) for a bad address.
  // `counters` must outlive the tier; `log` may be empty.
  RedisTier(RedisTierOptions options, CacheCounters& counters, SharedTierLog log);
  // Writes what is queued while Redis answers, then stops the worker.
  ~RedisTier() override;
  RedisTier(const RedisTier&) = delete;
  RedisTier& operator=(const RedisTier&) = delete;

  std::optional<std::vector<CachedFile>> Fetch(const std::string& key) override;
  void Offer(const std::string& key, const std::vector<CachedFile>& files) override;
  Flight TryLease(const std::string& key) override;
  bool Has(const std::string& key) override;
  bool StoreNow(const std::string& key, const std::vector<CachedFile>& files) override;

  // Waits until every queued result was written or dropped; false after `timeout`.
  bool Drain(std::chrono::milliseconds timeout);
  // Whether the last operation reached Redis.
  bool available() const;

  std::string EntryKey(const std::string& key) const { return options_.prefix + "ac:" + key; }
  std::string BlobKey(const BlobDigest& d) const { return options_.prefix + "cas:" + d.hash; }
  std::string LeaseKey(const std::string& key) const { return options_.prefix + "lease:" + key; }

 private:
  struct Pending {
    std::string key;
    std::vector<CachedFile> files;
  };
  using Clock = std::chrono::steady_clock;

  // Connects `conn` if needed; false while the tier is off and the backoff has not passed. A
  // connection made before the last outage began is made again: its socket may be the dead
  // server's, and its first use would fail and start a new outage.
  bool Ready(RedisConnection& conn);
  std::uint64_t& SeenOutages(RedisConnection& conn);
  void Failed(const std::exception& e);
  void Succeeded();
  void Write(RedisConnection& conn, const Pending& p);
  void WorkerLoop();
  class Lease;
  // The lease commands on their own connection: false when the tier is off or the call failed.
  bool RenewLease(const std::string& key, const std::string& token);
  void ReleaseLease(const std::string& key, const std::string& token);

  const RedisTierOptions options_;
  const RedisAddress address_;
  CacheCounters& counters_;
  const SharedTierLog log_;

  // Each connection with the outage count when it was made (guarded as the connection is).
  std::mutex read_mutex_;  // guards reader_
  RedisConnection reader_;
  std::uint64_t reader_outages_ = 0;
  RedisConnection writer_;  // the worker's
  std::uint64_t writer_outages_ = 0;
  std::mutex lease_mutex_;  // guards leaser_
  RedisConnection leaser_;
  std::uint64_t leaser_outages_ = 0;

  mutable std::mutex health_mutex_;  // guards the outage state below
  bool down_ = false;
  std::uint64_t outages_ = 0;  // outages begun
  Clock::time_point retry_at_{};
  std::chrono::milliseconds backoff_{100};

  std::mutex queue_mutex_;  // guards the queue fields below
  std::condition_variable queue_cv_;
  std::deque<Pending> queue_;
  bool writing_ = false;
  bool stop_ = false;
  std::thread worker_;
};

}  // namespace probebake::cache
