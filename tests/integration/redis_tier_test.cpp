// The shared cache tier on a real redis-server (cache/redis_tier.h): two daemons with one Redis
// (a bake on the first is a hit on the second, with the same bytes), damaged values in Redis are
// misses that are counted and repaired, a Redis killed (or frozen) mid-run never fails a bake and
// is counted, writes resume once it is back, and a blob over the size limit stays local.
// Daemons bake with --no-opencl: the tier does not depend on the device, and it keeps each
// daemon's start-up short (no kernel builds).
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <thread>

#include "cache/redis_tier.h"
#include "harness.h"
#include "redis_harness.h"

namespace probebake::it {
namespace {

using namespace std::chrono_literals;

// The value of one series on the metrics page, or -1 when it is absent.
double MetricValue(const std::string& text, const std::string& series) {
  const auto at = text.find("\n" + series + " ");
  if (at == std::string::npos) return -1;
  return std::stod(text.substr(at + series.size() + 2));
}

double Metric(const Daemon& d, const std::string& series) {
  return MetricValue(HttpGet(d.metrics_port(), "/metrics"), series);
}

// Bakes that actually ran: every bake records its "load" stage, a cache hit does not.
double BakesRun(const Daemon& d) {
  return std::max(0.0, Metric(d, "probebake_stage_duration_seconds_count{stage=\"load\"}"));
}

bool WaitForMetric(const Daemon& d, const std::string& series, double at_least) {
  return WaitFor([&] { return Metric(d, series) >= at_least; }, 20s);
}

std::string SmallProbe() {
  TempDir d;
  WriteLatLongProbe(d / "p.exr", 64, 32);
  return ReadFile(d / "p.exr");
}

// kSmallSpec with another irradiance size: a different key per `n`.
std::string SpecNumber(int n) {
  return R"({"input": {"face_size": 16}, "irradiance": {"size": )" + std::to_string(4 + n) +
         R"(}, "sh": {"order": 3}, "specular": {"lobe": "ggx", "levels": [{"roughness": 0.0},
         {"roughness": 0.5, "size": 8}]}})";
}

std::unique_ptr<Daemon> StartDaemon(const TempDir& cache, const std::string& redis,
                                    std::vector<std::string> more = {}) {
  std::vector<std::string> flags = {
      "--cache", cache.path(),         "--no-opencl", "--metrics-listen", "127.0.0.1:0", "--redis",
      redis,     "--redis-timeout-ms", "200"};
  flags.insert(flags.end(), more.begin(), more.end());
  return std::make_unique<Daemon>(std::vector<std::string>{"127.0.0.1:0"}, flags);
}

struct Baked {
  std::string key;
  std::map<std::string, std::string> files;  // path -> bytes (manifest.json left out)
  std::map<std::string, v1::Digest> digests;
};

// Uploads the probe, bakes, downloads every output.
Baked BakeOn(const Daemon& d, const std::string& probe, const std::string& spec) {
  auto stub = d.Stub();
  EXPECT_TRUE(Upload(*stub, probe).ok());
  const StreamOutcome r = BakeStream(*stub, MakeRequest(probe, spec), 60s);
  EXPECT_TRUE(r.status.ok()) << r.status.error_message();
  Baked b;
  if (!r.status.ok() || !r.Last() || !r.Last()->has_done()) return b;
  b.key = r.Last()->done().key();
  for (const auto& o : r.Last()->done().outputs()) {
    if (o.path() == "manifest.json") continue;
    std::string bytes;
    EXPECT_TRUE(Download(*stub, o.digest(), &bytes).ok()) << o.path();
    b.files[o.path()] = bytes;
    b.digests[o.path()] = o.digest();
  }
  return b;
}

TEST(RedisTier, BakeOnOneDaemonIsACacheHitOnAnother) {
  TempDir dir, cache_a, cache_b;
  RedisServer redis(dir.path());
  ASSERT_EQ(redis.Start(), "");
  auto a = StartDaemon(cache_a, redis.address());
  auto b = StartDaemon(cache_b, redis.address());
  const std::string probe = SmallProbe();

  const Baked on_a = BakeOn(*a, probe, kSmallSpec);
  ASSERT_FALSE(on_a.key.empty());
  EXPECT_EQ(BakesRun(*a), 1);
  // Write-behind: the result lands in Redis shortly after the bake, under namespaced keys.
  ASSERT_TRUE(WaitForMetric(*a, "probebake_cache_shared_stored_total", 1)) << a->Log();
  const auto conn = redis.Connect();
  EXPECT_EQ(conn->Command({"EXISTS", "probebake:ac:" + on_a.key}).integer, 1);
  for (const auto& [path, digest] : on_a.digests) {
    const cache::RedisReply blob = conn->Command({"GET", "probebake:cas:" + digest.hash()});
    EXPECT_EQ(blob.str, on_a.files.at(path)) << path;
  }
  EXPECT_EQ(conn->Command({"TTL", "probebake:ac:" + on_a.key}).integer, -1);  // no ttl asked

  // B has never baked it: served from Redis, no bake, the same bytes and key.
  const Baked on_b = BakeOn(*b, probe, kSmallSpec);
  EXPECT_EQ(on_b.key, on_a.key);
  EXPECT_EQ(on_b.files, on_a.files);
  EXPECT_EQ(BakesRun(*b), 0);
  EXPECT_EQ(Metric(*b, "probebake_cache_shared_hits_total"), 1);
  EXPECT_EQ(Metric(*b, "probebake_cache_hits_total"), 1);
  EXPECT_EQ(Metric(*b, "probebake_cache_shared_errors_total"), 0);
  // Read-through copied it into B's local tier: the next hit does not ask Redis.
  const Baked again = BakeOn(*b, probe, kSmallSpec);
  EXPECT_EQ(again.files, on_a.files);
  EXPECT_EQ(Metric(*b, "probebake_cache_hits_total"), 2);
  EXPECT_EQ(Metric(*b, "probebake_cache_shared_hits_total"), 1);
  // B did not write back what it read.
  EXPECT_EQ(Metric(*b, "probebake_cache_shared_stored_total"), 0);
  EXPECT_EQ(a->Stop(), 0);
  EXPECT_EQ(b->Stop(), 0);
}

TEST(RedisTier, DamagedValuesInRedisAreVerifiedMissesAndRepaired) {
  TempDir dir, cache_a, cache_b;
  RedisServer redis(dir.path());
  ASSERT_EQ(redis.Start(), "");
  auto a = StartDaemon(cache_a, redis.address(), {"--redis-ttl-seconds", "3600"});
  auto b = StartDaemon(cache_b, redis.address());
  const std::string probe = SmallProbe();
  const auto conn = redis.Connect();

  // 1. A flipped byte in a blob.
  const Baked first = BakeOn(*a, probe, SpecNumber(1));
  ASSERT_TRUE(WaitForMetric(*a, "probebake_cache_shared_stored_total", 1)) << a->Log();
  const v1::Digest irradiance = first.digests.at("irradiance.exr");
  const std::string blob_key = "probebake:cas:" + irradiance.hash();
  const std::string good = conn->Command({"GET", blob_key}).str;
  ASSERT_EQ(good, first.files.at("irradiance.exr"));
  // The ttl option is set on every key written.
  const std::int64_t ttl = conn->Command({"TTL", blob_key}).integer;
  EXPECT_GT(ttl, 3000);
  EXPECT_LE(ttl, 3600);
  std::string flipped(1, static_cast<char>(good[100] ^ 0x01));
  conn->Command({"SETRANGE", blob_key, "100", flipped});

  const Baked second = BakeOn(*b, probe, SpecNumber(1));
  EXPECT_EQ(second.files, first.files);  // B baked it itself: the same bytes
  EXPECT_EQ(BakesRun(*b), 1);
  EXPECT_EQ(Metric(*b, "probebake_cache_corrupt_total"), 1);
  EXPECT_EQ(Metric(*b, "probebake_cache_shared_hits_total"), 0);
  // The damaged blob was deleted; B's write-behind stored its own result, so Redis holds the
  // right bytes again.
  ASSERT_TRUE(WaitForMetric(*b, "probebake_cache_shared_stored_total", 1)) << b->Log();
  EXPECT_EQ(conn->Command({"GET", blob_key}).str, good);

  // 2. A damaged entry (the check line no longer matches).
  const Baked third = BakeOn(*a, probe, SpecNumber(2));
  ASSERT_TRUE(WaitForMetric(*a, "probebake_cache_shared_stored_total", 2)) << a->Log();
  const std::string entry_key = "probebake:ac:" + third.key;
  std::string text = conn->Command({"GET", entry_key}).str;
  ASSERT_NE(text.find("file "), std::string::npos) << text;
  text[text.find("file ") + 5] ^= 0x20;  // a path's first letter changes case
  conn->Command({"SET", entry_key, text});
  const Baked fourth = BakeOn(*b, probe, SpecNumber(2));
  EXPECT_EQ(fourth.files, third.files);
  EXPECT_EQ(BakesRun(*b), 2);
  EXPECT_EQ(Metric(*b, "probebake_cache_corrupt_total"), 2);
  EXPECT_EQ(Metric(*b, "probebake_cache_shared_hits_total"), 0);
  EXPECT_EQ(Metric(*b, "probebake_cache_shared_errors_total"), 0);
  EXPECT_EQ(a->Stop(), 0);
  EXPECT_EQ(b->Stop(), 0);
}

TEST(RedisTier, RedisKilledMidRunNeverFailsABakeAndWritesResumeWhenItIsBack) {
  TempDir dir, cache_a, cache_b;
  RedisServer redis(dir.path());
  ASSERT_EQ(redis.Start(), "");
  auto a = StartDaemon(cache_a, redis.address());
  const std::string probe = SmallProbe();
  BakeOn(*a, probe, SpecNumber(1));
  ASSERT_TRUE(WaitForMetric(*a, "probebake_cache_shared_stored_total", 1)) << a->Log();

  redis.Kill();
  // Bakes go on from the local tier and by baking; each failed Redis call is counted.
  for (int n = 2; n <= 4; ++n) {
    const Baked r = BakeOn(*a, probe, SpecNumber(n));
    EXPECT_FALSE(r.key.empty()) << n;
  }
  EXPECT_EQ(BakesRun(*a), 4);
  EXPECT_GE(Metric(*a, "probebake_cache_shared_errors_total"), 1);
  // A result that was cached before the outage is still a local hit.
  BakeOn(*a, probe, SpecNumber(1));
  EXPECT_EQ(BakesRun(*a), 4);
  // One warning for the whole outage.
  const std::string log = a->Log();
  const std::string warning = "shared cache tier unavailable";
  ASSERT_NE(log.find(warning), std::string::npos) << log;
  EXPECT_EQ(log.find(warning, log.find(warning) + 1), std::string::npos) << log;

  // Redis is back (empty: it keeps nothing on disk). The tier reconnects after its backoff (at
  // most 5 s): bake new keys until one is written again.
  ASSERT_EQ(redis.Start(), "");
  bool resumed = false;
  for (int n = 5; n <= 25 && !resumed; ++n) {
    BakeOn(*a, probe, SpecNumber(n));
    resumed = WaitFor([&] { return Metric(*a, "probebake_cache_shared_stored_total") >= 2; }, 1s);
  }
  ASSERT_TRUE(resumed) << a->Log();
  EXPECT_NE(a->Log().find("shared cache tier reachable again"), std::string::npos) << a->Log();
  // Writes go on: a second daemon gets A's next result from Redis.
  BakeOn(*a, probe, SpecNumber(40));
  ASSERT_TRUE(WaitForMetric(*a, "probebake_cache_shared_stored_total", 3)) << a->Log();
  auto b = StartDaemon(cache_b, redis.address());
  BakeOn(*b, probe, SpecNumber(40));
  EXPECT_EQ(BakesRun(*b), 0);
  EXPECT_EQ(Metric(*b, "probebake_cache_shared_hits_total"), 1);

  // Freeze Redis: lookups and writes time out (200 ms) instead of stalling the bake.
  redis.Stop(SIGSTOP);
  const double frozen_errors = Metric(*b, "probebake_cache_shared_errors_total");
  const Baked frozen = BakeOn(*b, probe, SpecNumber(30));
  EXPECT_FALSE(frozen.key.empty());
  EXPECT_GT(Metric(*b, "probebake_cache_shared_errors_total"), frozen_errors);
  redis.Stop(SIGCONT);
  EXPECT_EQ(a->Stop(), 0);
  EXPECT_EQ(b->Stop(), 0);
}

TEST(RedisTier, ResultWithABlobOverTheLimitStaysLocal) {
  TempDir dir, cache_a, cache_b;
  RedisServer redis(dir.path());
  ASSERT_EQ(redis.Start(), "");
  // The EXR outputs of this spec are several kilobytes; 1000 bytes keeps every result local.
  auto a = StartDaemon(cache_a, redis.address(), {"--redis-max-blob-bytes", "1000"});
  auto b = StartDaemon(cache_b, redis.address());
  const std::string probe = SmallProbe();
  const Baked on_a = BakeOn(*a, probe, kSmallSpec);
  bool any_over = false;
  for (const auto& [path, digest] : on_a.digests) any_over |= digest.size_bytes() > 1000;
  ASSERT_TRUE(any_over);
  ASSERT_TRUE(WaitForMetric(*a, "probebake_cache_shared_skipped_total", 1)) << a->Log();
  EXPECT_EQ(Metric(*a, "probebake_cache_shared_stored_total"), 0);
  EXPECT_EQ(redis.Connect()->Command({"DBSIZE"}).integer, 0);
  // Still a local hit on A; a miss (a bake) on B.
  EXPECT_EQ(BakeOn(*a, probe, kSmallSpec).files, on_a.files);
  EXPECT_EQ(BakesRun(*a), 1);
  EXPECT_EQ(Metric(*a, "probebake_cache_hits_total"), 1);
  EXPECT_EQ(BakeOn(*b, probe, kSmallSpec).files, on_a.files);
  EXPECT_EQ(BakesRun(*b), 1);
  EXPECT_EQ(Metric(*b, "probebake_cache_shared_hits_total"), 0);
  EXPECT_EQ(a->Stop(), 0);
  EXPECT_EQ(b->Stop(), 0);
}

TEST(RedisTier, RedisWithoutALocalCacheFolderIsAConfigError) {
  TempDir dir;
  const ProcessResult r = RunProcess({PROBEBAKED_BIN, "serve", "--listen", "127.0.0.1:0", "--redis",
                                      "unix:" + dir / "none.sock", "--no-opencl"},
                                     {}, std::chrono::seconds(20));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("redis: the shared tier needs a local tier"), std::string::npos) << r.err;
}

// The single-flight lease in-process, on two tiers (two daemons) sharing one real Redis: one holds
// a key, the other is told it is busy while the holder renews the lease past its expiry, the lease
// is free once dropped, and a lease left by a holder that died (no renewals) expires by itself.
TEST(RedisTier, LeasesAreExclusiveRenewedAndExpireWhenTheirHolderDies) {
  ::signal(SIGPIPE, SIG_IGN);  // as the daemon does: a Redis gone is an error, not a signal
  TempDir dir;
  RedisServer redis(dir.path());
  ASSERT_EQ(redis.Start(), "");
  cache::CacheCounters counters_a, counters_b;
  cache::RedisTierOptions options;
  options.address = redis.address();
  options.lease = 3000ms;  // renewed every second
  cache::RedisTier a(options, counters_a, nullptr), b(options, counters_b, nullptr);
  const std::string key(64, 'a');
  {
    cache::Flight held = a.TryLease(key);
    ASSERT_EQ(held.state, cache::Flight::State::kHeld);
    ASSERT_NE(held.lease, nullptr);
    // Two and a half expiries later the holder's renewals keep it: still busy for the other.
    for (int i = 0; i < 15; ++i) {
      std::this_thread::sleep_for(500ms);
      EXPECT_EQ(b.TryLease(key).state, cache::Flight::State::kBusy) << "after " << (i + 1) * 500
                                                                    << " ms";
    }
    EXPECT_EQ(a.TryLease(key).state, cache::Flight::State::kBusy);  // not re-entrant
  }
  // Dropped: free at once.
  cache::Flight next = b.TryLease(key);
  EXPECT_EQ(next.state, cache::Flight::State::kHeld);
  next.lease.reset();
  EXPECT_EQ(counters_a.flight_leases.load(), 1u);
  EXPECT_EQ(counters_b.flight_leases.load(), 1u);

  // A holder that died leaves its lease without renewals: it expires within the lease time.
  auto conn = redis.Connect();
  conn->Command({"SET", a.LeaseKey(key), "dead-holder", "PX", "1500"});
  EXPECT_EQ(b.TryLease(key).state, cache::Flight::State::kBusy);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_TRUE(WaitFor([&] { return b.TryLease(key).state == cache::Flight::State::kHeld; }, 5s));
  const auto waited = std::chrono::steady_clock::now() - t0;
  EXPECT_LE(waited, 1500ms + 1000ms);  // its expiry, and the polls' spacing under load
  // A lease that is not ours is never deleted by our release: the dead holder's key expired; put
  // another daemon's lease in place and drop ours, then that lease must still be there.
  {
    cache::Flight ours = a.TryLease(std::string(64, 'b'));
    ASSERT_EQ(ours.state, cache::Flight::State::kHeld);
    conn->Command({"SET", a.LeaseKey(std::string(64, 'b')), "someone-else", "PX", "5000"});
  }
  EXPECT_EQ(conn->Command({"GET", a.LeaseKey(std::string(64, 'b'))}).str, "someone-else");

  // Without Redis there is no single flight: bakes go on (kNone), never blocked.
  redis.Kill();
  EXPECT_EQ(b.TryLease(std::string(64, 'c')).state, cache::Flight::State::kNone);
}

}  // namespace
}  // namespace probebake::it
