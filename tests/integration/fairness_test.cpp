// Scheduling under load (service/scheduler.h): one client cannot hold more than its share of the
// queue, and a client arriving behind another's batch gets the next free slot instead of waiting
// for the whole batch. Clients are told apart by their bearer tokens.
#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "harness.h"

namespace probebake::it {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

constexpr const char* kTokenA = "batch-team-token-0123456789";
constexpr const char* kTokenB = "artist-token-0123456789abcd";

// A short job, distinct per `roughness` (no two share a result key).
std::string ShortSpec(double roughness) {
  return R"({"input": {"face_size": 16}, "specular": {"lobe": "ggx", "levels": [{"roughness": )" +
         std::to_string(roughness) + R"(, "size": 8}]}})";
}

struct Submission {
  std::thread thread;
  StreamOutcome outcome;
  Clock::time_point started{};
};

void Submit(Submission& s, v1::ProbeBake::Stub& stub, const std::string& probe,
            const std::string& spec, const char* token, std::mutex& mutex) {
  s.thread = std::thread([&s, &stub, probe, spec, token, &mutex] {
    v1::BakeRequest request = MakeRequest(probe, spec);
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + token);
    ctx.set_deadline(std::chrono::system_clock::now() + 120s);
    auto reader = stub.Bake(&ctx, request);
    v1::BakeEvent e;
    while (reader->Read(&e)) {
      std::lock_guard lock(mutex);
      if (e.has_started() && s.started == Clock::time_point{}) s.started = Clock::now();
      s.outcome.events.push_back(e);
    }
    s.outcome.status = reader->Finish();
  });
}

TEST(Fairness, AnotherClientIsServedBeforeABatchEndsAndABatchHasItsShare) {
  TempDir dir;
  WriteFile(dir / "tokens.txt",
            std::string("batch ") + kTokenA + "\nartist " + kTokenB + "\n");
  Daemon d({"127.0.0.1:0"}, {"--auth-tokens-file", dir / "tokens.txt", "--max-concurrent-bakes",
                             "1", "--max-jobs-per-client", "3"});
  auto channel = d.Channel();
  auto stub = v1::ProbeBake::NewStub(channel);
  WriteLatLongProbe(dir / "probe.exr", 128, 64);
  const std::string probe = ReadFile(dir / "probe.exr");
  for (const char* token : {kTokenA, kTokenB}) {
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + token);
    v1::UploadBlobResponse response;
    auto writer = stub->UploadBlob(&ctx, &response);
    v1::UploadBlobRequest r;
    *r.mutable_digest() = DigestOf(probe);
    r.set_data(probe);
    ASSERT_TRUE(writer->Write(r));
    writer->WritesDone();
    ASSERT_TRUE(writer->Finish().ok());
  }
  std::mutex mutex;
  std::vector<Submission> batch(3);
  // The batch: a job of seconds first, then two short ones.
  Submit(batch[0], *stub, probe, kSlowSpec, kTokenA, mutex);
  ASSERT_TRUE(WaitFor(
      [&] {
        std::lock_guard lock(mutex);
        return batch[0].started != Clock::time_point{};
      },
      30s));
  // One after the other (each queued before the next is sent), so their order is known.
  for (int i : {1, 2}) {
    Submit(batch[i], *stub, probe, ShortSpec(0.3 + 0.01 * i), kTokenA, mutex);
    ASSERT_TRUE(WaitFor(
        [&] {
          std::lock_guard lock(mutex);
          return !batch[i].outcome.events.empty();
        },
        30s));
  }
  // A fourth job of the batch is over its share.
  const StreamOutcome over = [&] {
    StreamOutcome o;
    grpc::ClientContext ctx;
    ctx.AddMetadata("authorization", std::string("Bearer ") + kTokenA);
    auto reader = stub->Bake(&ctx, MakeRequest(probe, ShortSpec(0.33)));
    v1::BakeEvent e;
    while (reader->Read(&e)) o.events.push_back(e);
    o.status = reader->Finish();
    return o;
  }();
  EXPECT_EQ(over.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
      << over.status.error_message();
  EXPECT_NE(over.status.error_message().find("max_jobs_per_client"), std::string::npos);
  // The artist arrives last and is served next.
  Submission artist;
  Submit(artist, *stub, probe, ShortSpec(0.5), kTokenB, mutex);
  for (Submission* s : {&batch[0], &batch[1], &batch[2], &artist}) s->thread.join();
  for (Submission* s : {&batch[0], &batch[1], &batch[2], &artist})
    EXPECT_TRUE(s->outcome.status.ok()) << s->outcome.status.error_message();
  EXPECT_LT(artist.started, batch[1].started);
  EXPECT_LT(artist.started, batch[2].started);
  EXPECT_LT(batch[1].started, batch[2].started);  // within a client, in submission order
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace probebake::it
