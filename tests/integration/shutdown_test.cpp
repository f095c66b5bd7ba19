// Graceful shutdown of a real probebaked: SIGTERM / SIGINT turn health to NOT_SERVING, refuse new
// jobs, give running jobs the grace period, then cancel them with a clear status, and exit 0
// leaving no partial output anywhere.
#include <gtest/gtest.h>
#include <signal.h>

#include <filesystem>
#include <mutex>
#include <thread>

#include "harness.h"
#include "health.grpc.pb.h"

namespace probebake::it {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

std::string SmallProbeFile(const TempDir& dir) {
  WriteLatLongProbe(dir / "probe.exr", 64, 32);
  return dir / "probe.exr";
}

TEST(Shutdown, SigtermMidBakeCancelsAfterTheGracePeriod) {
  TempDir cache, work;
  Daemon d({"127.0.0.1:0"}, {"--cache", cache.path(), "--shutdown-grace-seconds", "0.3"});
  const std::string probe = SmallProbeFile(work);
  WriteFile(work / "slow.json", kSlowSpec);
  Process cli({PROBEBAKE_BIN, "bake", probe, "--spec", work / "slow.json", "--out", work / "out",
               "--server", d.addresses()[0], "--json"},
              {}, work / "cli.out", work / "cli.err");
  ASSERT_TRUE(WaitFor([&] { return cli.Stdout().find("\"fraction\"") != std::string::npos; }, 30s))
      << cli.Stderr();
  d.process().Signal(SIGTERM);
  const auto cli_code = cli.Wait(30s);
  ASSERT_TRUE(cli_code.has_value());
  EXPECT_EQ(*cli_code, 4) << cli.Stderr();  // UNAVAILABLE: retry elsewhere or later
  EXPECT_NE(cli.Stderr().find("shutting down"), std::string::npos) << cli.Stderr();
  // The job's last event is the Failed event with the same status, and the CLI's exit event
  // (client/cli/README.md, "--json") follows it.
  const std::vector<nlohmann::json> events = JsonLines(cli.Stdout());
  ASSERT_GE(events.size(), 2u) << cli.Stdout();
  EXPECT_EQ(events[events.size() - 2].at("failed").at("code_name"), "UNAVAILABLE") << cli.Stdout();
  EXPECT_EQ(events.back().at("exit").at("code"), 4) << cli.Stdout();
  EXPECT_EQ(events.back().at("exit").at("status"), "UNAVAILABLE") << cli.Stdout();
  const auto code = d.process().Wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0) << d.Log();
  // No partial output anywhere: not in the output folder's place, not beside it, not in the
  // daemon's work folder, not in its store (only the uploaded probe).
  EXPECT_FALSE(fs::exists(work / "out"));
  for (const std::string& name : ListDir(work.path()))
    EXPECT_EQ(name.find(".out."), std::string::npos) << name;
  EXPECT_TRUE(ListDir(d.dir() / "work").empty());
  std::size_t blobs = 0;
  for (const auto& e : fs::recursive_directory_iterator(cache / "cas/blobs"))
    blobs += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(blobs, 1u);
  EXPECT_NE(d.Log().find("grace period over"), std::string::npos);
}

TEST(Shutdown, RunningJobsFinishWithinTheGracePeriod) {
  TempDir sock;
  Daemon d({"unix:" + (sock / "d.sock")}, {"--shutdown-grace-seconds", "60"});
  auto stub = d.Stub();
  TempDir t;
  const std::string probe = ReadFile(SmallProbeFile(t));
  ASSERT_TRUE(Upload(*stub, probe).ok());
  // About a second or two of reference filtering: long enough to watch the shutdown steps.
  const std::string spec =
      R"({"input": {"face_size": 64}, "specular": {"lobe": "ggx", "profile": "reference",
      "levels": [{"roughness": 0.5, "size": 64}, {"roughness": 0.8, "size": 48}]}})";
  std::mutex mutex;
  bool started = false;
  StreamOutcome running;
  std::thread job([&] {
    running = BakeStream(*stub, MakeRequest(probe, spec), 60s,
                         [&](const v1::BakeEvent& e, grpc::ClientContext&) {
                           std::lock_guard lock(mutex);
                           started = started || e.has_started();
                         });
  });
  ASSERT_TRUE(WaitFor(
      [&] {
        std::lock_guard lock(mutex);
        return started;
      },
      20s));
  d.process().Signal(SIGTERM);

  // While the job finishes: health says NOT_SERVING and new jobs are refused as UNAVAILABLE.
  auto health = grpc::health::v1::Health::NewStub(d.Channel());
  grpc::health::v1::HealthCheckResponse h;
  EXPECT_TRUE(WaitFor(
      [&] {
        grpc::ClientContext ctx;
        grpc::health::v1::HealthCheckRequest request;
        request.set_service("probebake.v1.ProbeBake");
        return health->Check(&ctx, request, &h).ok() &&
               h.status() == grpc::health::v1::HealthCheckResponse::NOT_SERVING;
      },
      10s));
  const StreamOutcome refused = BakeStream(*stub, MakeRequest(probe, kSmallSpec));
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << refused.status.error_message();

  job.join();
  EXPECT_TRUE(running.status.ok()) << running.status.error_message();
  ASSERT_NE(running.Last(), nullptr);
  EXPECT_TRUE(running.Last()->has_done());
  const auto code = d.process().Wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0);
  EXPECT_FALSE(fs::exists(sock / "d.sock"));  // the socket is removed at exit
}

TEST(Shutdown, SigintWhenIdleExitsZero) {
  Daemon d({"127.0.0.1:0"});
  d.process().Signal(SIGINT);
  const auto code = d.process().Wait(20s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 0);
  EXPECT_NE(d.Log().find("SIGINT"), std::string::npos);
}

}  // namespace
}  // namespace probebake::it
