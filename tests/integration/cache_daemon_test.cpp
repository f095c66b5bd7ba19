// The result cache in the daemon and in `probebaked bake`: single flight (16 identical requests
// run one bake), a caller's cancel does not stop a job another caller waits for, a restarted
// daemon serves a result from its cache folder, and the local cache of `probebaked bake` with
// `probebaked cache verify` catching a flipped byte.
#include <gtest/gtest.h>

#include <atomic>
#include <barrier>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "harness.h"

namespace probebake::it {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string SmallProbe() {
  TempDir d;
  WriteLatLongProbe(d / "p.exr", 64, 32);
  return ReadFile(d / "p.exr");
}

// The value of one series on the metrics page, or -1.
double MetricValue(const std::string& text, const std::string& series) {
  const auto at = text.find("\n" + series + " ");
  if (at == std::string::npos) return -1;
  return std::stod(text.substr(at + series.size() + 2));
}

// Bakes that actually ran: every bake records its "load" stage, a cache hit does not.
double BakesRun(const Daemon& d) {
  return MetricValue(HttpGet(d.metrics_port(), "/metrics"),
                     "probebake_stage_duration_seconds_count{stage=\"load\"}");
}

std::vector<std::string> OutputDigests(const v1::BakeEvent& last) {
  std::vector<std::string> out;
  for (const auto& o : last.done().outputs())
    if (o.path() != "manifest.json") out.push_back(o.path() + "=" + o.digest().hash());
  return out;
}

TEST(CacheDaemon, SixteenIdenticalRequestsRunOneBake) {
  TempDir cache;
  Daemon d({"127.0.0.1:0"}, {"--cache", cache.path(), "--max-concurrent-bakes", "2",
                             "--metrics-listen", "127.0.0.1:0"});
  ASSERT_GT(d.metrics_port(), 0);
  const std::string probe = SmallProbe();
  ASSERT_TRUE(Upload(*d.Stub(), probe).ok());

  constexpr int kClients = 16;
  std::vector<StreamOutcome> results(kClients);
  std::barrier start(kClients);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      auto stub = d.Stub();
      start.arrive_and_wait();
      results[i] = BakeStream(*stub, MakeRequest(probe, kSlowSpec), 120s);
    });
  }
  for (auto& c : clients) c.join();
  for (int i = 0; i < kClients; ++i) {
    ASSERT_TRUE(results[i].status.ok()) << i << ": " << results[i].status.error_message();
    ASSERT_TRUE(results[i].Last()->has_done());
    // Every caller attached to the one job and saw its progress.
    EXPECT_EQ(results[i].job_id, results[0].job_id);
    EXPECT_EQ(OutputDigests(*results[i].Last()), OutputDigests(*results[0].Last()));
    bool progress = false;
    for (const auto& e : results[i].events) progress |= e.has_progress();
    EXPECT_TRUE(progress) << i;
  }
  const std::string metrics = HttpGet(d.metrics_port(), "/metrics");
  EXPECT_EQ(BakesRun(d), 1) << metrics;
  EXPECT_EQ(MetricValue(metrics, "probebake_jobs_attached_total"), kClients - 1) << metrics;

  // Once it is done, the same request is a cache hit: a new job, no bake, the same outputs.
  const StreamOutcome again = BakeStream(*d.Stub(), MakeRequest(probe, kSlowSpec), 60s);
  ASSERT_TRUE(again.status.ok()) << again.status.error_message();
  EXPECT_NE(again.job_id, results[0].job_id);
  EXPECT_EQ(OutputDigests(*again.Last()), OutputDigests(*results[0].Last()));
  EXPECT_EQ(again.Last()->done().key(), results[0].Last()->done().key());
  EXPECT_EQ(BakesRun(d), 1);
  EXPECT_EQ(MetricValue(HttpGet(d.metrics_port(), "/metrics"), "probebake_cache_hits_total"), 1);
  EXPECT_EQ(d.Stop(), 0);
}

TEST(CacheDaemon, CancelByOneCallerDoesNotStopTheJobAnotherWaitsFor) {
  TempDir cache;
  Daemon d({"127.0.0.1:0"}, {"--cache", cache.path()});
  const std::string probe = SmallProbe();
  auto stub = d.Stub();
  ASSERT_TRUE(Upload(*stub, probe).ok());
  std::atomic<bool> cancelled{false};
  std::atomic<bool> attached{false};
  v1::CancelJobResponse cancel_response;
  grpc::Status cancel_status;
  StreamOutcome second;
  std::thread other;
  const StreamOutcome first = BakeStream(
      *stub, MakeRequest(probe, kSlowSpec), 120s,
      [&](const v1::BakeEvent& e, grpc::ClientContext&) {
        if (e.has_started() && !other.joinable()) {
          // A second caller attaches; once it streams the job's events the first one cancels.
          other = std::thread([&] {
            second =
                BakeStream(*d.Stub(), MakeRequest(probe, kSlowSpec), 120s,
                           [&](const v1::BakeEvent&, grpc::ClientContext&) { attached = true; });
          });
        }
        if (e.has_progress() && e.progress().fraction() > 0 && !cancelled.exchange(true)) {
          EXPECT_TRUE(WaitFor([&] { return attached.load(); }, 20s));
          grpc::ClientContext ctx;
          v1::CancelJobRequest request;
          request.set_job_id(e.job_id());
          cancel_status = stub->CancelJob(&ctx, request, &cancel_response);
        }
      });
  other.join();
  ASSERT_TRUE(cancelled);
  // The first caller was detached, not cancelled: it too gets the result.
  EXPECT_TRUE(first.status.ok()) << first.status.error_message();
  EXPECT_TRUE(cancel_status.ok());
  EXPECT_EQ(cancel_response.state(), v1::JOB_STATE_RUNNING);
  ASSERT_TRUE(second.status.ok()) << second.status.error_message();
  EXPECT_EQ(second.job_id, first.job_id);
  EXPECT_TRUE(second.Last()->has_done());
  EXPECT_EQ(d.Stop(), 0);
}

TEST(CacheDaemon, RestartedDaemonServesTheResultFromItsCacheFolder) {
  TempDir cache;
  const std::string probe = SmallProbe();
  std::vector<std::string> outputs;
  std::string key;
  {
    Daemon d({"127.0.0.1:0"}, {"--cache", cache.path()});
    ASSERT_TRUE(Upload(*d.Stub(), probe).ok());
    const StreamOutcome r = BakeStream(*d.Stub(), MakeRequest(probe, kSmallSpec), 60s);
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    outputs = OutputDigests(*r.Last());
    key = r.Last()->done().key();
    EXPECT_EQ(d.Stop(), 0);
  }
  Daemon d({"127.0.0.1:0"}, {"--cache", cache.path(), "--metrics-listen", "127.0.0.1:0"});
  auto stub = d.Stub();
  EXPECT_FALSE(IsMissing(*stub, DigestOf(probe)));  // the probe is still stored
  const StreamOutcome r = BakeStream(*stub, MakeRequest(probe, kSmallSpec), 60s);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(OutputDigests(*r.Last()), outputs);
  EXPECT_EQ(r.Last()->done().key(), key);
  EXPECT_EQ(BakesRun(d), -1);  // no bake at all (the series appears with the first one)
  for (const auto& o : r.Last()->done().outputs()) {
    std::string bytes;
    ASSERT_TRUE(Download(*stub, o.digest(), &bytes).ok()) << o.path();
    EXPECT_EQ(Sha256Hex(bytes), o.digest().hash());
  }
  EXPECT_EQ(d.Stop(), 0);
}

TEST(CacheDaemon, InProcessBakeUsesTheLocalCacheAndVerifyCatchesAFlippedByte) {
  TempDir work;
  WriteLatLongProbe(work / "p.exr", 64, 32);
  WriteFile(work / "spec.json", kSmallSpec);
  const auto bake = [&](const std::string& out) {
    return RunProcess({PROBEBAKED_BIN, "bake", work / "p.exr", "--spec", work / "spec.json",
                       "--out", work / out, "--cache", work / "cache", "--no-opencl"});
  };
  const ProcessResult cold = bake("cold");
  ASSERT_EQ(cold.exit_code, 0) << cold.err;
  EXPECT_NE(cold.err.find("baked in"), std::string::npos) << cold.err;
  const ProcessResult warm = bake("warm");
  ASSERT_EQ(warm.exit_code, 0) << warm.err;
  EXPECT_NE(warm.err.find("cache hit"), std::string::npos) << warm.err;
  const std::vector<std::string> files = ListDir(work / "cold");
  ASSERT_EQ(ListDir(work / "warm"), files);
  for (const std::string& f : files)
    EXPECT_EQ(ReadFile(work / "warm/" + f), ReadFile(work / "cold/" + f)) << f;

  ProcessResult verify = RunProcess({PROBEBAKED_BIN, "cache", "verify", "--cache", work / "cache"});
  EXPECT_EQ(verify.exit_code, 0) << verify.out << verify.err;
  // Flip one byte of the irradiance output's blob.
  const std::string irradiance = ReadFile(work / "cold/irradiance.exr");
  const std::string hash = Sha256Hex(irradiance);
  const fs::path blob = fs::path(work / "cache") / "cas/blobs" / hash.substr(0, 2) /
                        (hash + "-" + std::to_string(irradiance.size()));
  ASSERT_TRUE(fs::exists(blob));
  {
    std::fstream io(blob, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(100);
    io.put(static_cast<char>(irradiance[100] ^ 0x01));
  }
  verify = RunProcess({PROBEBAKED_BIN, "cache", "verify", "--cache", work / "cache"});
  EXPECT_EQ(verify.exit_code, 1) << verify.out << verify.err;
  EXPECT_NE(verify.out.find("1 corrupt blobs deleted"), std::string::npos) << verify.out;
  // The damaged result is gone: the next bake bakes again and gives the same bytes.
  const ProcessResult rebake = bake("rebake");
  ASSERT_EQ(rebake.exit_code, 0) << rebake.err;
  EXPECT_NE(rebake.err.find("baked in"), std::string::npos) << rebake.err;
  EXPECT_EQ(ReadFile(work / "rebake/irradiance.exr"), irradiance);
  const ProcessResult stats =
      RunProcess({PROBEBAKED_BIN, "cache", "stats", "--json", "--cache", work / "cache"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_NE(stats.out.find("\"entries\":1"), std::string::npos) << stats.out;
  EXPECT_NE(stats.out.find("\"hits\":1"), std::string::npos) << stats.out;
  EXPECT_NE(stats.out.find("\"misses\":2"), std::string::npos) << stats.out;
}

}  // namespace
}  // namespace probebake::it
