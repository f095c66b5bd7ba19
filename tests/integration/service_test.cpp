// The gRPC API of a real probebaked, over 127.0.0.1 port 0 and unix sockets: content-addressed
// uploads, bakes as event streams, cancellation, deadlines, the bounded queue, re-attaching, health
// and reflection, metrics.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <barrier>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include "harness.h"
#include "health.grpc.pb.h"
#include "reflection.grpc.pb.h"

namespace probebake::it {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

class ServiceTest : public ::testing::Test {
 protected:
  // A small probe file, read into memory.
  static std::string SmallProbe() {
    TempDir d;
    WriteLatLongProbe(d / "p.exr", 64, 32);
    return ReadFile(d / "p.exr");
  }
};

// Files of the daemon's on-disk blob store (cas/blobs/<xx>/<hash>-<size>).
std::vector<std::string> StoredBlobs(const std::string& cache_dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(cache_dir + "/cas/blobs", ec))
    if (e.is_regular_file()) out.push_back(e.path().filename().string());
  return out;
}

// Every file below the daemon's work folder (bakes write there before storing).
std::vector<std::string> WorkFiles(const Daemon& d) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(d.dir() / "work", ec))
    if (!e.is_directory()) out.push_back(e.path().string());
  return out;
}

// A scene bake's `started.stage_count` is the number of stages it runs (its plan's jobs and
// LUTs), and every progress event counts the same.
TEST_F(ServiceTest, SceneBakeStartsWithItsStageCount) {
  TempDir sock;
  Daemon d({"unix:" + (sock / "d.sock")});
  auto stub = d.Stub(0);
  const std::string probe = SmallProbe();
  ASSERT_TRUE(Upload(*stub, probe).ok());
  const StreamOutcome r = BakeStream(*stub, MakeRequest(probe, R"({"scene": {"materials": [
      {"name": "Floor", "lobe": "ggx", "roughness": [0.4, 0.9]},
      {"name": "Chrome", "lobe": "ggx", "roughness": [0.0]}],
      "diffuse": "irradiance", "error_budget": 0.05, "profile": "reference"}})"));
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  ASSERT_GE(r.events.size(), 3u);
  ASSERT_TRUE(r.events[1].has_started());
  const std::uint32_t count = r.events[1].started().stage_count();
  EXPECT_GT(count, 1u);
  std::uint32_t last_stage = 0;
  for (const auto& e : r.events) {
    if (!e.has_progress()) continue;
    EXPECT_EQ(e.progress().stage_count(), count);
    last_stage = std::max(last_stage, e.progress().stage_index());
  }
  EXPECT_EQ(last_stage, count);
  ASSERT_TRUE(r.Last()->has_done());
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, HappyPathOverUnixSocketAndTcp) {
  TempDir sock;
  Daemon d({"127.0.0.1:0", "unix:" + (sock / "d.sock")});
  ASSERT_EQ(d.addresses().size(), 2u);
  EXPECT_NE(d.addresses()[0], "127.0.0.1:0");  // the picked port is reported
  const std::string probe = SmallProbe();
  for (std::size_t i = 0; i < 2; ++i) {
    SCOPED_TRACE(d.addresses()[i]);
    auto stub = d.Stub(i);
    if (i == 0) {
      EXPECT_TRUE(IsMissing(*stub, DigestOf(probe)));
      ASSERT_TRUE(Upload(*stub, probe).ok());
    }
    EXPECT_FALSE(IsMissing(*stub, DigestOf(probe)));  // one store behind both addresses

    const StreamOutcome r = BakeStream(*stub, MakeRequest(probe, kSmallSpec));
    ASSERT_TRUE(r.status.ok()) << r.status.error_message();
    ASSERT_GE(r.events.size(), 4u);
    EXPECT_TRUE(r.events.front().has_queued());
    EXPECT_TRUE(r.events[1].has_started());
    EXPECT_EQ(r.events[1].started().stage_count(), 5u);
    std::uint32_t seq = 0;
    for (const auto& e : r.events) {
      EXPECT_EQ(e.job_id(), r.job_id);
      EXPECT_GT(e.seq(), seq);
      seq = e.seq();
      if (e.has_progress()) {
        EXPECT_GE(e.progress().stage_index(), 1u);
        EXPECT_LE(e.progress().stage_index(), 5u);
        EXPECT_GE(e.progress().fraction(), 0.0);
        EXPECT_LE(e.progress().fraction(), 1.0);
      }
    }
    ASSERT_TRUE(r.Last()->has_done());
    const v1::Done& done = r.Last()->done();
    EXPECT_EQ(done.key().size(), 64u);
    // Every output can be fetched and matches its digest; manifest.json is the Done's manifest.
    std::vector<std::string> names;
    for (const v1::OutputFile& f : done.outputs()) {
      std::string bytes;
      ASSERT_TRUE(Download(*stub, f.digest(), &bytes).ok());
      EXPECT_EQ(DigestOf(bytes).hash(), f.digest().hash());
      EXPECT_EQ(static_cast<std::int64_t>(bytes.size()), f.digest().size_bytes());
      if (f.path() == "manifest.json") {
        EXPECT_EQ(bytes, done.manifest_json());
      }
      names.push_back(f.path());
    }
    EXPECT_EQ(names, (std::vector<std::string>{"irradiance.exr", "manifest.json", "specular_0.exr",
                                               "specular_1.exr", "specular_2.exr"}));

    grpc::ClientContext ctx;
    v1::GetJobRequest get;
    get.set_job_id(r.job_id);
    v1::JobStatus status;
    ASSERT_TRUE(stub->GetJob(&ctx, get, &status).ok());
    EXPECT_EQ(status.state(), v1::JOB_STATE_SUCCEEDED);
    EXPECT_TRUE(status.last_event().has_done());
  }
  EXPECT_TRUE(WorkFiles(d).empty());
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, ProbeOver4MiBIsUploadedInChunks) {
  TempDir t;
  WriteNoiseProbe(t / "big.exr", 1024, 512, 7);
  const std::string probe = ReadFile(t / "big.exr");
  // gRPC's default receive limit is 4 MiB per message: this probe only fits in chunks.
  ASSERT_GT(probe.size(), std::size_t{4} << 20);
  Daemon d({"127.0.0.1:0"});
  auto stub = d.Stub();
  ASSERT_TRUE(IsMissing(*stub, DigestOf(probe)));
  v1::UploadBlobResponse response;
  const grpc::Status s = Upload(*stub, probe, 1 << 20, nullptr, &response);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_FALSE(response.already_present());
  EXPECT_FALSE(IsMissing(*stub, DigestOf(probe)));
  // A second upload is not needed, and the server says so after the first chunk.
  v1::UploadBlobResponse again;
  ASSERT_TRUE(Upload(*stub, probe, 1 << 20, nullptr, &again).ok());
  EXPECT_TRUE(again.already_present());
  // The whole probe comes back intact, in chunks of at most 1 MiB.
  std::string back;
  ASSERT_TRUE(Download(*stub, DigestOf(probe), &back).ok());
  EXPECT_EQ(back, probe);

  const StreamOutcome r = BakeStream(*stub, MakeRequest(probe, kSmallSpec));
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  ASSERT_TRUE(r.Last()->has_done());
  EXPECT_NE(r.Last()->done().manifest_json().find("\"width\": 1024"), std::string::npos);
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, CorruptChunkIsRefusedAndNothingIsStored) {
  TempDir cache;
  Daemon d({"127.0.0.1:0"}, {"--cache", cache.path()});
  auto stub = d.Stub();
  TempDir t;
  WriteNoiseProbe(t / "p.exr", 512, 256, 3);
  const std::string probe = ReadFile(t / "p.exr");
  ASSERT_GT(probe.size(), std::size_t{1} << 20);  // several chunks

  // One flipped byte in the second chunk: the SHA-256 check at the end refuses the blob.
  const grpc::Status flipped = Upload(*stub, probe, 1 << 20, [](v1::UploadBlobRequest& r) {
    if (r.offset() == (1 << 20)) (*r.mutable_data())[100] ^= 0x40;
  });
  EXPECT_EQ(flipped.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(flipped.error_message().find("hash to sha256:"), std::string::npos)
      << flipped.error_message();
  // A chunk at the wrong offset.
  const grpc::Status offset = Upload(*stub, probe, 1 << 20, [](v1::UploadBlobRequest& r) {
    if (r.offset() == (1 << 20)) r.set_offset(r.offset() + 1);
  });
  EXPECT_EQ(offset.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(offset.error_message().find("expected offset"), std::string::npos)
      << offset.error_message();
  // A chunk over 1 MiB.
  const grpc::Status big = Upload(*stub, probe, (1 << 20) + 1);
  EXPECT_EQ(big.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  // A truncated upload (the last chunk never sent).
  const std::size_t last = probe.size() - probe.size() % (1 << 20);
  const grpc::Status truncated = Upload(*stub, probe, 1 << 20, [&](v1::UploadBlobRequest& r) {
    if (r.offset() == static_cast<std::int64_t>(last)) r.clear_data();
  });
  EXPECT_EQ(truncated.error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  EXPECT_TRUE(IsMissing(*stub, DigestOf(probe)));
  EXPECT_TRUE(StoredBlobs(cache.path()).empty());
  EXPECT_TRUE(ListDir(cache / "cas/tmp").empty());
  // The intact upload then works and is the one stored blob.
  ASSERT_TRUE(Upload(*stub, probe).ok());
  EXPECT_EQ(StoredBlobs(cache.path()).size(), 1u);
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, WrongDigestIsRefused) {
  Daemon d({"127.0.0.1:0"}, {"--max-blob-bytes", "1000000"});
  auto stub = d.Stub();
  const std::string bytes(1000, 'x');
  const auto with = [&](const std::function<void(v1::Digest&)>& change) {
    return Upload(*stub, bytes, 1 << 20, [&](v1::UploadBlobRequest& r) {
      if (r.has_digest()) change(*r.mutable_digest());
    });
  };
  const grpc::Status wrong_hash = with([](v1::Digest& g) { g.set_hash(std::string(64, 'a')); });
  EXPECT_EQ(wrong_hash.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const grpc::Status short_size = with([](v1::Digest& g) { g.set_size_bytes(999); });
  EXPECT_EQ(short_size.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const grpc::Status long_size = with([](v1::Digest& g) { g.set_size_bytes(1001); });
  EXPECT_EQ(long_size.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const grpc::Status not_hex = with([](v1::Digest& g) { g.set_hash("sha256:xyz"); });
  EXPECT_EQ(not_hex.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(not_hex.error_message().find("digest.hash"), std::string::npos)
      << not_hex.error_message();
  const grpc::Status too_big = with([](v1::Digest& g) { g.set_size_bytes(2000000); });
  EXPECT_EQ(too_big.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(IsMissing(*stub, DigestOf(bytes)));
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, SpecErrorNamesTheField) {
  Daemon d({"127.0.0.1:0"});
  auto stub = d.Stub();
  const std::string probe = SmallProbe();
  ASSERT_TRUE(Upload(*stub, probe).ok());
  const StreamOutcome bad = BakeStream(
      *stub,
      MakeRequest(
          probe,
          R"({"specular": {"lobe": "ggx", "levels": [{"roughness": 0.2}, {"roughness": 1.5}]}})"));
  EXPECT_EQ(bad.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad.status.error_message().rfind("specular.levels[1].roughness", 0), 0u)
      << bad.status.error_message();
  EXPECT_TRUE(bad.events.empty());  // refused before a job exists

  const StreamOutcome lobe =
      BakeStream(*stub, MakeRequest(probe, R"({"specular": {"lobe": "cook", "levels": [{}]}})"));
  EXPECT_EQ(lobe.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(lobe.status.error_message().rfind("specular.lobe", 0), 0u)
      << lobe.status.error_message();

  // A probe the server does not hold.
  const StreamOutcome missing = BakeStream(*stub, MakeRequest("not uploaded", kSmallSpec));
  EXPECT_EQ(missing.status.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_NE(missing.status.error_message().find("upload it first"), std::string::npos);

  // A blob that is not an image: refused on submission (admission reads the probe's header),
  // naming the probe.
  const std::string junk = "this is not an EXR file at all";
  ASSERT_TRUE(Upload(*stub, junk).ok());
  const StreamOutcome undecodable = BakeStream(*stub, MakeRequest(junk, kSmallSpec));
  EXPECT_EQ(undecodable.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_TRUE(undecodable.events.empty());
  EXPECT_NE(undecodable.status.error_message().find("test-probe.exr"), std::string::npos)
      << undecodable.status.error_message();
  EXPECT_NE(undecodable.status.error_message().find("not an OpenEXR or Radiance HDR file"),
            std::string::npos)
      << undecodable.status.error_message();
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, CancelMidBakeLeavesNothingBehind) {
  TempDir cache;
  Daemon d({"127.0.0.1:0"}, {"--cache", cache.path()});
  auto stub = d.Stub();
  const std::string probe = SmallProbe();
  ASSERT_TRUE(Upload(*stub, probe).ok());
  std::atomic<bool> cancelled{false};
  grpc::Status cancel_status;
  const StreamOutcome r = BakeStream(
      *stub, MakeRequest(probe, kSlowSpec), 60s, [&](const v1::BakeEvent& e, grpc::ClientContext&) {
        if (e.has_progress() && e.progress().fraction() > 0 && !cancelled.exchange(true)) {
          grpc::ClientContext ctx;
          v1::CancelJobRequest request;
          request.set_job_id(e.job_id());
          v1::CancelJobResponse response;
          cancel_status = stub->CancelJob(&ctx, request, &response);
          EXPECT_EQ(response.state(), v1::JOB_STATE_RUNNING);
        }
      });
  ASSERT_TRUE(cancelled);
  EXPECT_TRUE(cancel_status.ok());
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::CANCELLED) << r.status.error_message();
  ASSERT_TRUE(r.Last()->has_failed());
  EXPECT_EQ(r.Last()->failed().code_name(), "CANCELLED");
  EXPECT_EQ(r.Last()->failed().engine_error(), "cancelled");
  // Stopped at a kernel dispatch, long before the last stage.
  for (const auto& e : r.events) EXPECT_FALSE(e.has_progress() && e.progress().stage_index() == 6);
  EXPECT_EQ(StoredBlobs(cache.path()),
            std::vector<std::string>{DigestOf(probe).hash() + "-" + std::to_string(probe.size())});
  EXPECT_TRUE(WorkFiles(d).empty());
  // Cancelling an unknown job.
  grpc::ClientContext ctx;
  v1::CancelJobRequest unknown;
  unknown.set_job_id("job-0000000000000000");
  v1::CancelJobResponse response;
  EXPECT_EQ(stub->CancelJob(&ctx, unknown, &response).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, DeadlineShorterThanTheBake) {
  TempDir cache;
  Daemon d({"127.0.0.1:0"}, {"--cache", cache.path()});
  auto stub = d.Stub();
  const std::string probe = SmallProbe();
  ASSERT_TRUE(Upload(*stub, probe).ok());
  const StreamOutcome r = BakeStream(*stub, MakeRequest(probe, kSlowSpec), 700ms);
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << r.status.error_message();
  ASSERT_FALSE(r.job_id.empty());
  // The job itself stops at its next dispatch after the deadline and fails the same way.
  grpc::Status job_status;
  v1::JobStatus status;
  EXPECT_TRUE(WaitFor(
      [&] {
        grpc::ClientContext ctx;
        v1::GetJobRequest get;
        get.set_job_id(r.job_id);
        return stub->GetJob(&ctx, get, &status).ok() && status.state() == v1::JOB_STATE_FAILED;
      },
      10s));
  ASSERT_TRUE(status.last_event().has_failed());
  EXPECT_EQ(status.last_event().failed().code_name(), "DEADLINE_EXCEEDED");
  EXPECT_EQ(StoredBlobs(cache.path()).size(), 1u);  // only the probe
  EXPECT_TRUE(WorkFiles(d).empty());
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, WatchJobReattachesAfterADisconnect) {
  TempDir sock;
  Daemon d({"unix:" + (sock / "d.sock")});
  auto stub = d.Stub();
  const std::string probe = SmallProbe();
  ASSERT_TRUE(Upload(*stub, probe).ok());
  // Two levels of the slow spec: long enough to disconnect in the middle.
  const std::string spec =
      R"({"input": {"face_size": 32}, "specular": {"lobe": "ggx", "profile": "reference",
      "levels": [{"roughness": 0.5, "size": 32}, {"roughness": 0.7, "size": 32}]}})";
  std::uint32_t last_seq = 0;
  const StreamOutcome first = BakeStream(
      *stub, MakeRequest(probe, spec), 60s, [&](const v1::BakeEvent& e, grpc::ClientContext& ctx) {
        last_seq = e.seq();
        if (e.has_started()) ctx.TryCancel();  // the client goes away; the job does not
      });
  EXPECT_EQ(first.status.error_code(), grpc::StatusCode::CANCELLED);
  ASSERT_FALSE(first.job_id.empty());
  const StreamOutcome rest = WatchStream(*stub, first.job_id, last_seq);
  ASSERT_TRUE(rest.status.ok()) << rest.status.error_message();
  ASSERT_FALSE(rest.events.empty());
  EXPECT_GT(rest.events.front().seq(), last_seq);
  EXPECT_TRUE(rest.Last()->has_done());
  // A replay from the start gives the compressed history: Queued, Started, the latest progress
  // of each stage, Done.
  const StreamOutcome replay = WatchStream(*stub, first.job_id, 0);
  ASSERT_TRUE(replay.status.ok());
  ASSERT_EQ(replay.events.size(), 5u);
  EXPECT_TRUE(replay.events[0].has_queued());
  EXPECT_TRUE(replay.events[1].has_started());
  EXPECT_EQ(replay.events[2].progress().stage_index(), 1u);
  EXPECT_EQ(replay.events[3].progress().stage_index(), 2u);
  EXPECT_TRUE(replay.events[4].has_done());
  const StreamOutcome unknown = WatchStream(*stub, "job-nope", 0);
  EXPECT_EQ(unknown.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(d.Stop(), 0);
}

// A metric's value in the Prometheus text format ("name{labels} value"), or -1.
double Metric(const std::string& text, const std::string& series) {
  const auto at = text.find("\n" + series + " ");
  if (at == std::string::npos) return -1;
  return std::stod(text.substr(at + series.size() + 2));
}

TEST_F(ServiceTest, EightClientsAgainstAQueueOfTwo) {
  Daemon d({"127.0.0.1:0"}, {"--max-concurrent-bakes", "1", "--max-queued-jobs", "2",
                             "--metrics-listen", "127.0.0.1:0"});
  ASSERT_GT(d.metrics_port(), 0);
  auto stub = d.Stub();
  const std::string probe = SmallProbe();
  ASSERT_TRUE(Upload(*stub, probe).ok());

  // A slow job holds the only slot, so of the eight that follow at most two can queue.
  std::mutex mutex;
  std::string slow_id;
  std::thread slow([&] {
    BakeStream(*stub, MakeRequest(probe, kSlowSpec), 60s,
               [&](const v1::BakeEvent& e, grpc::ClientContext&) {
                 if (e.has_started()) {
                   std::lock_guard lock(mutex);
                   slow_id = e.job_id();
                 }
               });
  });
  ASSERT_TRUE(WaitFor(
      [&] {
        std::lock_guard lock(mutex);
        return !slow_id.empty();
      },
      20s));

  constexpr int kClients = 8;
  std::vector<grpc::Status> results(kClients);
  std::atomic<int> answered{0};
  std::barrier start(kClients);
  std::vector<std::thread> clients;
  for (int i = 0; i < kClients; ++i) {
    clients.emplace_back([&, i] {
      auto own = d.Stub();  // one channel per client
      start.arrive_and_wait();
      bool counted = false;
      // A different spec per client: identical requests would share one job (single flight).
      std::string spec = kSmallSpec;
      spec.replace(spec.find(R"("size": 8})"), 10, R"("size": )" + std::to_string(2 + i) + "}");
      const StreamOutcome r = BakeStream(*own, MakeRequest(probe, spec), 60s,
                                         [&](const v1::BakeEvent&, grpc::ClientContext&) {
                                           if (!counted) answered++, counted = true;
                                         });
      if (!counted) answered++;
      results[i] = r.status;
    });
  }
  // Everyone has an answer (a Queued event or a refusal) while the slow job still runs.
  ASSERT_TRUE(WaitFor([&] { return answered.load() == kClients; }, 20s));
  {
    grpc::ClientContext ctx;
    v1::CancelJobRequest cancel;
    std::lock_guard lock(mutex);
    cancel.set_job_id(slow_id);
    v1::CancelJobResponse response;
    ASSERT_TRUE(stub->CancelJob(&ctx, cancel, &response).ok());
  }
  for (auto& c : clients) c.join();
  slow.join();
  int ok = 0, exhausted = 0;
  for (const grpc::Status& s : results) {
    if (s.ok()) ++ok;
    if (s.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      ++exhausted;
      EXPECT_NE(s.error_message().find("queue is full"), std::string::npos);
    }
  }
  EXPECT_EQ(ok, 2);
  EXPECT_EQ(exhausted, 6);

  // Outcomes are counted just after the last event is posted: wait until the counts settle.
  std::string metrics;
  EXPECT_TRUE(WaitFor(
      [&] {
        metrics = HttpGet(d.metrics_port(), "/metrics");
        return Metric(metrics, "probebake_jobs_total{outcome=\"ok\"}") == 2 &&
               Metric(metrics, "probebake_jobs_total{outcome=\"cancelled\"}") == 1;
      },
      10s))
      << metrics;
  EXPECT_EQ(Metric(metrics, "probebake_jobs_total{outcome=\"ok\"}"), 2);
  EXPECT_EQ(Metric(metrics, "probebake_jobs_total{outcome=\"rejected\"}"), 6);
  EXPECT_EQ(Metric(metrics, "probebake_jobs_total{outcome=\"cancelled\"}"), 1);
  EXPECT_EQ(Metric(metrics, "probebake_queue_depth"), 0);
  EXPECT_EQ(Metric(metrics, "probebake_received_bytes_total"), static_cast<double>(probe.size()));
  EXPECT_GT(Metric(metrics, "probebake_stage_duration_seconds_count{stage=\"specular\"}"), 0);
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, HealthPerServiceName) {
  Daemon d({"127.0.0.1:0"});
  auto health = grpc::health::v1::Health::NewStub(d.Channel());
  const auto check = [&](const std::string& service, grpc::health::v1::HealthCheckResponse* r) {
    grpc::ClientContext ctx;
    grpc::health::v1::HealthCheckRequest request;
    request.set_service(service);
    return health->Check(&ctx, request, r);
  };
  grpc::health::v1::HealthCheckResponse r;
  ASSERT_TRUE(check("probebake.v1.ProbeBake", &r).ok());
  EXPECT_EQ(r.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  ASSERT_TRUE(check("", &r).ok());
  EXPECT_EQ(r.status(), grpc::health::v1::HealthCheckResponse::SERVING);
  EXPECT_EQ(check("no.such.Service", &r).error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, ReflectionListsTheService) {
  Daemon d({"127.0.0.1:0"});
  auto reflection = grpc::reflection::v1alpha::ServerReflection::NewStub(d.Channel());
  grpc::ClientContext ctx;
  auto stream = reflection->ServerReflectionInfo(&ctx);
  grpc::reflection::v1alpha::ServerReflectionRequest list;
  list.set_list_services("");
  ASSERT_TRUE(stream->Write(list));
  grpc::reflection::v1alpha::ServerReflectionResponse response;
  ASSERT_TRUE(stream->Read(&response));
  std::vector<std::string> names;
  for (const auto& s : response.list_services_response().service()) names.push_back(s.name());
  EXPECT_NE(std::find(names.begin(), names.end(), "probebake.v1.ProbeBake"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "grpc.health.v1.Health"), names.end());
  // The service's file descriptor is served too (what grpcurl needs to call it).
  grpc::reflection::v1alpha::ServerReflectionRequest symbol;
  symbol.set_file_containing_symbol("probebake.v1.ProbeBake");
  ASSERT_TRUE(stream->Write(symbol));
  ASSERT_TRUE(stream->Read(&response));
  ASSERT_TRUE(response.has_file_descriptor_response());
  EXPECT_GE(response.file_descriptor_response().file_descriptor_proto_size(), 1);
  stream->WritesDone();
  EXPECT_TRUE(stream->Finish().ok());
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(ServiceTest, ServerInfoReportsLimitsAndProfiles) {
  Daemon d({"127.0.0.1:0"}, {"--max-concurrent-bakes", "2", "--max-queued-jobs", "5"});
  auto stub = d.Stub();
  grpc::ClientContext ctx;
  v1::ServerInfoResponse info;
  ASSERT_TRUE(stub->ServerInfo(&ctx, v1::ServerInfoRequest(), &info).ok());
  EXPECT_FALSE(info.version().empty());
  EXPECT_FALSE(info.engine_version().empty());
  EXPECT_EQ(info.kernel_digest().size(), 64u);
  EXPECT_FALSE(info.device().empty());
  EXPECT_EQ(info.limits().max_chunk_bytes(), 1 << 20);
  EXPECT_EQ(info.limits().max_concurrent_bakes(), 2u);
  EXPECT_EQ(info.limits().max_queued_jobs(), 5u);
  // Every profile the spec accepts that the daemon runs: all seven with an OpenCL device, the
  // CPU ones without.
  const std::set<std::string> all = {"reference",  "hierarchical", "brute_force", "phong",
                                     "bent_phong", "box",          "gaussian"};
  EXPECT_EQ(std::set<std::string>(info.profiles().begin(), info.profiles().end()), all);
  EXPECT_TRUE(info.accepting_jobs());
  EXPECT_EQ(d.Stop(), 0);
  Daemon cpu({"127.0.0.1:0"}, {"--no-opencl"});
  grpc::ClientContext cpu_ctx;
  v1::ServerInfoResponse cpu_info;
  ASSERT_TRUE(cpu.Stub()->ServerInfo(&cpu_ctx, v1::ServerInfoRequest(), &cpu_info).ok());
  EXPECT_EQ(std::set<std::string>(cpu_info.profiles().begin(), cpu_info.profiles().end()),
            (std::set<std::string>{"reference", "box", "gaussian"}));
  EXPECT_EQ(cpu.Stop(), 0);
}

}  // namespace
}  // namespace probebake::it
