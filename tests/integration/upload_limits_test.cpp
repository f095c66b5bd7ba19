// Bounds on unfinished uploads (service/uploads.h): many streams that declare large blobs and then
// stall cannot grow the daemon past its upload budget, are ended after the idle timeout (and their
// bytes released), and one client cannot hold more than its share of streams.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "harness.h"

namespace probebake::it {
namespace {

using namespace std::chrono_literals;

std::int64_t RssBytes(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stoll(line.substr(6)) * 1024;
  }
  return -1;
}

// An upload that declares `declared` bytes and sends `sent` of them in 1 MiB chunks, then stops.
struct StalledUpload {
  grpc::ClientContext context;
  v1::UploadBlobResponse response;
  std::unique_ptr<grpc::ClientWriter<v1::UploadBlobRequest>> writer;
  bool writes_ok = true;
};

std::unique_ptr<StalledUpload> StartStalled(v1::ProbeBake::Stub& stub, std::int64_t declared,
                                            std::int64_t sent, int seed) {
  auto u = std::make_unique<StalledUpload>();
  u->writer = stub.UploadBlob(&u->context, &u->response);
  const std::string chunk(1 << 20, static_cast<char>('a' + seed % 26));
  std::int64_t offset = 0;
  do {
    v1::UploadBlobRequest r;
    if (offset == 0) {
      // A digest no upload will match: the stream can never be committed.
      r.mutable_digest()->set_hash(std::string(63, '0') + static_cast<char>('0' + seed % 10));
      r.mutable_digest()->set_size_bytes(declared);
    }
    r.set_offset(offset);
    if (sent > 0) r.set_data(chunk);
    if (!u->writer->Write(r)) {
      u->writes_ok = false;
      break;
    }
    offset += sent > 0 ? static_cast<std::int64_t>(chunk.size()) : 0;
  } while (offset < sent);
  return u;
}

TEST(Uploads, StalledStreamsStayWithinTheBudgetAndAreEndedWhenIdle) {
  TempDir sock;
  constexpr std::int64_t kBudget = std::int64_t{64} << 20;
  Daemon d({"unix:" + (sock / "d.sock")},
           {"--max-upload-buffer-bytes", std::to_string(kBudget), "--max-uploads-per-client", "100",
            "--upload-idle-seconds", "3"});
  auto stub = d.Stub();
  // The daemon's own size once it has served an upload (gRPC's buffers are allocated).
  TempDir t;
  WriteNoiseProbe(t / "p.exr", 256, 128, 1);
  ASSERT_TRUE(Upload(*stub, ReadFile(t / "p.exr")).ok());
  const std::int64_t before = RssBytes(d.pid());
  // 50 streams that declare 1000 MiB each and send 4 MiB: 200 MiB of data against 64 MiB.
  std::vector<std::unique_ptr<StalledUpload>> streams;
  for (int i = 0; i < 50; ++i) streams.push_back(StartStalled(*stub, 1000 << 20, 4 << 20, i));
  std::this_thread::sleep_for(1s);
  const std::int64_t during = RssBytes(d.pid());
  std::printf("[ uploads ] RSS %lld MiB before, %lld MiB with 50 stalled streams (budget %lld MiB)\n",
              static_cast<long long>(before >> 20), static_cast<long long>(during >> 20),
              static_cast<long long>(kBudget >> 20));
  // gRPC keeps up to a flow-control window per stream besides the budgeted buffers.
  EXPECT_LT(during - before, kBudget + (std::int64_t{64} << 20));
  // The streams within the budget are ended by the server once idle for 3 s.
  EXPECT_TRUE(WaitFor([&] { return d.Log().find("idle uploads ended") != std::string::npos; }, 10s))
      << d.Log();
  // The streams refused for the budget, and those ended when idle, all fail; none is stored.
  int exhausted = 0, ended = 0;
  for (auto& s : streams) {
    const grpc::Status status = s->writer->Finish();
    EXPECT_FALSE(status.ok());
    if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      ++exhausted;
      EXPECT_NE(status.error_message().find("max_upload_buffer_bytes"), std::string::npos)
          << status.error_message();
    } else {
      ++ended;
    }
  }
  std::printf("[ uploads ] %d refused over the budget, %d ended otherwise\n", exhausted, ended);
  EXPECT_GE(exhausted, 50 - static_cast<int>(kBudget / (4 << 20)));
  // The budget is free again: a whole upload goes through.
  WriteNoiseProbe(t / "q.exr", 512, 256, 2);
  EXPECT_TRUE(Upload(*stub, ReadFile(t / "q.exr")).ok());
  EXPECT_EQ(d.Stop(), 0);
}

TEST(Uploads, IdleStreamIsEndedAfterTheTimeout) {
  TempDir sock;
  Daemon d({"unix:" + (sock / "d.sock")}, {"--upload-idle-seconds", "1"});
  auto stub = d.Stub();
  auto stalled = StartStalled(*stub, 8 << 20, 1 << 20, 3);
  ASSERT_TRUE(stalled->writes_ok);
  const auto t0 = std::chrono::steady_clock::now();
  // The server ends the stream by itself: Finish returns without the client closing it.
  const grpc::Status status = stalled->writer->Finish();
  const double waited =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_FALSE(status.ok());
  EXPECT_LT(waited, 10.0);
  EXPECT_TRUE(WaitFor([&] { return d.Log().find("idle uploads ended") != std::string::npos; }, 5s))
      << d.Log();
  EXPECT_EQ(d.Stop(), 0);
}

TEST(Uploads, OneClientCannotOpenMoreThanItsStreams) {
  TempDir sock;
  Daemon d({"unix:" + (sock / "d.sock")}, {"--max-uploads-per-client", "4"});
  auto stub = d.Stub();
  std::vector<std::unique_ptr<StalledUpload>> open;
  for (int i = 0; i < 4; ++i) open.push_back(StartStalled(*stub, 8 << 20, 1 << 20, i));
  auto fifth = StartStalled(*stub, 8 << 20, 1 << 20, 9);
  const grpc::Status refused = fifth->writer->Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_NE(refused.error_message().find("max_uploads_per_client"), std::string::npos);
  // Closing one frees its place.
  open[0]->writer->WritesDone();
  EXPECT_FALSE(open[0]->writer->Finish().ok());  // incomplete: nothing stored
  TempDir t;
  WriteNoiseProbe(t / "p.exr", 128, 64, 5);
  EXPECT_TRUE(WaitFor([&] { return Upload(*stub, ReadFile(t / "p.exr")).ok(); }, 5s));
  for (std::size_t i = 1; i < open.size(); ++i) {
    open[i]->writer->WritesDone();
    open[i]->writer->Finish();
  }
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace probebake::it
