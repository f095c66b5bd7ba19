#include "cache/redis_tier.h"

#include <algorithm>
#include <memory>
#include <random>
#include <utility>

#include "cache/action_cache.h"

namespace probebake::cache {

namespace {

constexpr std::chrono::milliseconds kFirstBackoff{100};
constexpr std::chrono::milliseconds kMaxBackoff{5000};

}  // namespace

RedisTier::RedisTier(RedisTierOptions options, CacheCounters& counters, SharedTierLog log)
    : options_(std::move(options)),
      address_(RedisAddress::Parse(options_.address)),
      counters_(counters),
      log_(std::move(log)) {
  worker_ = std::thread([this] { WorkerLoop(); });
}

RedisTier::~RedisTier() {
  {
    std::lock_guard lock(queue_mutex_);
    stop_ = true;
  }
  queue_cv_.notify_all();
  worker_.join();
}

bool RedisTier::available() const {
  std::lock_guard lock(health_mutex_);
  return !down_;
}

std::uint64_t& RedisTier::SeenOutages(RedisConnection& conn) {
  return &conn == &reader_   ? reader_outages_
         : &conn == &writer_ ? writer_outages_
                             : leaser_outages_;
}

bool RedisTier::Ready(RedisConnection& conn) {
  std::uint64_t outages = 0;
  {
    std::lock_guard lock(health_mutex_);
    if (down_ && Clock::now() < retry_at_) return false;
    outages = outages_;
  }
  std::uint64_t& seen = SeenOutages(conn);
  if (conn.connected() && seen == outages) return true;
  try {
    conn.Close();
    conn.Connect(address_, options_.timeout);
    seen = outages;
    return true;
  } catch (const RedisError& e) {
    Failed(e);
    return false;
  }
}

void RedisTier::Failed(const std::exception& e) {
  counters_.shared_errors.fetch_add(1);
  bool first = false;
  {
    std::lock_guard lock(health_mutex_);
    if (!down_) {
      down_ = true;
      ++outages_;
      first = true;
      backoff_ = kFirstBackoff;
    } else {
      backoff_ = std::min(backoff_ * 2, kMaxBackoff);
    }
    retry_at_ = Clock::now() + backoff_;
  }
  if (first && log_) {
    log_(true, "shared cache tier unavailable: serving from the local tier only until it answers",
         e.what());
  }
}

void RedisTier::Succeeded() {
  bool back = false;
  {
    std::lock_guard lock(health_mutex_);
    back = down_;
    down_ = false;
    backoff_ = kFirstBackoff;
  }
  if (back && log_) log_(false, "shared cache tier reachable again", address_.ToString());
}

std::optional<std::vector<CachedFile>> RedisTier::Fetch(const std::string& key) {
  std::lock_guard lock(read_mutex_);
  if (!Ready(reader_)) return std::nullopt;
  try {
    const std::string entry_key = EntryKey(key);
    const RedisReply reply = reader_.Command({"GET", entry_key});
    Succeeded();
    if (reply.type == RedisReply::Type::kNil) return std::nullopt;
    const std::optional<ActionEntry> entry =
        reply.type == RedisReply::Type::kString ? ParseEntry(key, reply.str) : std::nullopt;
    if (!entry) {
      counters_.corrupt.fetch_add(1);
      reader_.Command({"DEL", entry_key});
      if (log_) log_(true, "damaged entry in the shared cache tier deleted", entry_key);
      return std::nullopt;
    }
    std::vector<std::string> keys;
    for (const OutputRef& o : entry->outputs) keys.push_back(BlobKey(o.digest));
    std::vector<std::string_view> mget{"MGET"};
    mget.insert(mget.end(), keys.begin(), keys.end());
    RedisReply blobs = reader_.Command(mget);
    if (blobs.type != RedisReply::Type::kArray || blobs.elements.size() != keys.size()) {
      throw RedisError("redis " + address_.ToString() + ": MGET: unexpected reply");
    }
    std::vector<CachedFile> files;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      RedisReply& b = blobs.elements[i];
      // Expired or evicted (Redis maxmemory policy): the result cannot be served.
      if (b.type == RedisReply::Type::kNil) return std::nullopt;
      const OutputRef& o = entry->outputs[i];
      auto bytes = std::make_shared<const std::string>(std::move(b.str));
      if (b.type != RedisReply::Type::kString || DigestOf(*bytes) != o.digest) {
        counters_.corrupt.fetch_add(1);
        reader_.Command({"DEL", keys[i]});
        if (log_) log_(true, "damaged blob in the shared cache tier deleted", keys[i]);
        return std::nullopt;
      }
      files.push_back({o.path, o.digest, std::move(bytes)});
    }
    return files;
  } catch (const RedisError& e) {
    Failed(e);
    return std::nullopt;
  }
}

void RedisTier::Offer(const std::string& key, const std::vector<CachedFile>& files) {
  {
    std::lock_guard lock(queue_mutex_);
    if (stop_ || queue_.size() >= options_.queue) {
      counters_.shared_dropped.fetch_add(1);
      return;
    }
    queue_.push_back({key, files});
  }
  queue_cv_.notify_all();
}

bool RedisTier::Drain(std::chrono::milliseconds timeout) {
  std::unique_lock lock(queue_mutex_);
  return queue_cv_.wait_for(lock, timeout, [&] { return queue_.empty() && !writing_; });
}

void RedisTier::Write(RedisConnection& conn, const Pending& p) {
  for (const CachedFile& f : p.files) {
    if (f.digest.size_bytes > options_.max_blob_bytes) {
      counters_.shared_skipped.fetch_add(1);
      return;
    }
  }
  if (!Ready(conn)) {
    counters_.shared_dropped.fetch_add(1);
    return;
  }
  try {
    std::vector<std::string> blob_keys;
    std::vector<std::vector<std::string_view>> exists;
    for (const CachedFile& f : p.files) blob_keys.push_back(BlobKey(f.digest));
    for (const std::string& k : blob_keys) exists.push_back({"EXISTS", k});
    const std::vector<RedisReply> present = conn.Pipeline(exists);

    const std::string ttl = std::to_string(options_.ttl_seconds);
    const auto with_ttl = [&](std::vector<std::string_view> command) {
      if (options_.ttl_seconds > 0) {
        command.push_back("EX");
        command.push_back(ttl);
      }
      return command;
    };
    // Blobs first, the entry last: a reader never sees an entry whose blobs are still on the way.
    std::vector<std::vector<std::string_view>> writes;
    for (std::size_t i = 0; i < p.files.size(); ++i) {
      if (present[i].integer == 0) {
        writes.push_back(with_ttl({"SET", blob_keys[i], *p.files[i].bytes}));
      } else if (options_.ttl_seconds > 0) {
        writes.push_back({"EXPIRE", blob_keys[i], ttl});
      }
    }
    ActionEntry entry;
    for (const CachedFile& f : p.files) entry.outputs.push_back({f.path, f.digest});
    std::sort(entry.outputs.begin(), entry.outputs.end(),
              [](const OutputRef& a, const OutputRef& b) { return a.path < b.path; });
    const std::string entry_key = EntryKey(p.key);
    const std::string text = SerializeEntry(p.key, entry);
    writes.push_back(with_ttl({"SET", entry_key, text}));
    conn.Pipeline(writes);
    Succeeded();
    counters_.shared_stored.fetch_add(1);
  } catch (const RedisError& e) {
    Failed(e);
  }
}

void RedisTier::WorkerLoop() {
  std::unique_lock lock(queue_mutex_);
  for (;;) {
    queue_cv_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, nothing left to write
    Pending p = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    lock.unlock();
    Write(writer_, p);
    lock.lock();
    writing_ = false;
    queue_cv_.notify_all();
  }
}

}  // namespace probebake::cache

namespace probebake::cache {

namespace {

// KEYS[1] = the lease, ARGV[1] = the holder's token, ARGV[2] = the expiry in ms.
constexpr const char* kRenewScript =
    "if redis.call('GET', KEYS[1]) == ARGV[1] then "
    "return redis.call('PEXPIRE', KEYS[1], ARGV[2]) else return 0 end";
constexpr const char* kReleaseScript =
    "if redis.call('GET', KEYS[1]) == ARGV[1] then "
    "return redis.call('DEL', KEYS[1]) else return 0 end";

std::string RandomToken() {
  std::random_device random;
  std::string token;
  static constexpr char kHex[] = "0123456789abcdef";
  for (int i = 0; i < 8; ++i) {
    std::uint32_t r = random();
    for (int j = 0; j < 4; ++j, r >>= 4) token.push_back(kHex[r & 15]);
  }
  return token;
}

}  // namespace

// A held lease: renewed every third of its expiry by its own thread until it is dropped.
class RedisTier::Lease final : public FlightLease {
 public:
  Lease(RedisTier& tier, std::string key, std::string token)
      : tier_(tier), key_(std::move(key)), token_(std::move(token)) {
    renewer_ = std::thread([this] {
      std::unique_lock lock(mutex_);
      const auto period = std::max(std::chrono::milliseconds(1), tier_.options_.lease / 3);
      while (!cv_.wait_for(lock, period, [&] { return stop_; })) {
        lock.unlock();
        const bool kept = tier_.RenewLease(key_, token_);
        lock.lock();
        // Lost (expired while Redis did not answer, or taken over): say so once and stop.
        if (!kept && tier_.available()) {
          if (tier_.log_)
            tier_.log_(true,
                       "a bake's lease expired before it was renewed; another daemon may bake the "
                       "key too",
                       key_);
          return;
        }
      }
    });
  }
  ~Lease() override {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    renewer_.join();
    tier_.ReleaseLease(key_, token_);
  }

 private:
  RedisTier& tier_;
  const std::string key_;
  const std::string token_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread renewer_;
};

Flight RedisTier::TryLease(const std::string& key) {
  if (options_.lease.count() <= 0) return {};
  std::lock_guard lock(lease_mutex_);
  if (!Ready(leaser_)) return {};
  try {
    const std::string token = RandomToken();
    const std::string ms = std::to_string(options_.lease.count());
    const RedisReply reply = leaser_.Command({"SET", LeaseKey(key), token, "NX", "PX", ms});
    Succeeded();
    if (reply.type == RedisReply::Type::kNil) return {Flight::State::kBusy, nullptr};
    counters_.flight_leases.fetch_add(1);
    return {Flight::State::kHeld, std::make_unique<Lease>(*this, LeaseKey(key), token)};
  } catch (const RedisError& e) {
    Failed(e);
    return {};
  }
}

bool RedisTier::RenewLease(const std::string& lease_key, const std::string& token) {
  std::lock_guard lock(lease_mutex_);
  if (!Ready(leaser_)) return false;
  try {
    const std::string ms = std::to_string(options_.lease.count());
    const RedisReply reply = leaser_.Command({"EVAL", kRenewScript, "1", lease_key, token, ms});
    Succeeded();
    return reply.integer == 1;
  } catch (const RedisError& e) {
    Failed(e);
    return false;
  }
}

void RedisTier::ReleaseLease(const std::string& lease_key, const std::string& token) {
  std::lock_guard lock(lease_mutex_);
  if (!Ready(leaser_)) return;
  try {
    leaser_.Command({"EVAL", kReleaseScript, "1", lease_key, token});
    Succeeded();
  } catch (const RedisError& e) {
    Failed(e);  // the lease expires by itself
  }
}

bool RedisTier::Has(const std::string& key) {
  std::lock_guard lock(lease_mutex_);
  if (!Ready(leaser_)) return false;
  try {
    const RedisReply reply = leaser_.Command({"EXISTS", EntryKey(key)});
    Succeeded();
    return reply.integer == 1;
  } catch (const RedisError& e) {
    Failed(e);
    return false;
  }
}

bool RedisTier::StoreNow(const std::string& key, const std::vector<CachedFile>& files) {
  const std::uint64_t before = counters_.shared_stored.load();
  {
    // On the reader's connection: the lease connection stays free for the renewals, which must
    // not wait behind a write of many megabytes.
    std::lock_guard lock(read_mutex_);
    Write(reader_, Pending{key, files});
  }
  return counters_.shared_stored.load() > before;
}

}  // namespace probebake::cache
