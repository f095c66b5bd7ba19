// Every bake path behaves the same (cache/cached_bake.h is the one flow): `probebaked bake`,
// `probebaked bake --batch`, the daemon behind `probebake bake` and the daemon `probebake` starts
// by itself. Checked with the real binaries: the auto-started daemon caches, the manifest's
// warnings reach stderr on every path, an incomplete folder of faces is exit 3 in every command,
// and an interrupted caller is told whether the job was cancelled or it only detached.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cache/result_cache.h"
#include "harness.h"

namespace probebake::it {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

class BakePaths : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteLatLongProbe(work_ / "probe.exr", 64, 32);
    WriteFile(work_ / "small.json", kSmallSpec);
    WriteFile(work_ / "slow.json", kSlowSpec);
  }
  ProcessResult Run(const char* bin, std::vector<std::string> args, const EnvChanges& env = {}) {
    args.insert(args.begin(), bin);
    return RunProcess(args, env);
  }
  TempDir work_;
};

// The daemon `probebake bake` starts when no server is configured keeps the user's result cache:
// the second identical bake is a hit, and --no-cache bakes again.
TEST_F(BakePaths, AutoStartedDaemonServesTheSecondBakeFromItsCache) {
  TempDir runtime, user_cache;
  const EnvChanges env = {{"XDG_RUNTIME_DIR", runtime.path()},
                          {"XDG_CACHE_HOME", user_cache.path()},
                          {"PROBEBAKE_SERVER", std::nullopt},
                          {"PROBEBAKED", std::nullopt},
                          {"PROBEBAKE_IDLE_EXIT_SECONDS", "2"}};
  const auto bake = [&](const std::string& out, bool no_cache) {
    std::vector<std::string> args = {"bake",  work_ / "probe.exr", "--spec", work_ / "small.json",
                                     "--out", work_ / out,         "--json"};
    if (no_cache) args.push_back("--no-cache");
    const ProcessResult r = Run(PROBEBAKE_BIN, args, env);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const std::vector<json> events = JsonLines(r.out);
    EXPECT_FALSE(events.empty()) << r.out;
    return events.empty() ? json() : events.back().value("done", json());
  };
  const json first = bake("a", false);
  const json second = bake("b", false);
  const json third = bake("c", true);
  EXPECT_FALSE(first.value("cache_hit", false));
  EXPECT_TRUE(second.value("cache_hit", false)) << second.dump();
  EXPECT_FALSE(third.value("cache_hit", false)) << third.dump();
  EXPECT_EQ(first.at("key"), second.at("key"));
  EXPECT_EQ(ReadFile(work_ / "a/irradiance.exr"), ReadFile(work_ / "b/irradiance.exr"));
  EXPECT_EQ(ReadFile(work_ / "a/irradiance.exr"), ReadFile(work_ / "c/irradiance.exr"));
  // The cache is the user's cache folder.
  EXPECT_TRUE(fs::is_directory(user_cache / "probebake/ac"));
  const std::string log = ReadFile(runtime / "probebake/probebaked.log");
  EXPECT_NE(log.find(user_cache / "probebake"), std::string::npos) << log;
  // Idle for 2 s, it stops by itself.
  EXPECT_TRUE(WaitFor([&] { return !fs::exists(runtime / "probebake/probebaked.sock"); }, 30s));
}

// The daemon `probebake` starts asks for the user's cache with --cache-optional: a cache folder
// that cannot be opened then costs the cache, not the daemon. Without it the daemon refuses to
// start, as an operator's misconfigured daemon should.
TEST_F(BakePaths, OptionalCacheFolderThatCannotBeOpenedServesFromMemory) {
  WriteFile(work_ / "not_a_folder", "x");
  const std::string cache = work_ / "not_a_folder/cache";
  EXPECT_THROW(Daemon({"127.0.0.1:0"}, {"--cache", cache}), std::exception);
  Daemon d({"127.0.0.1:0"}, {"--cache", cache, "--cache-optional"});
  const ProcessResult r =
      Run(PROBEBAKE_BIN, {"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out",
                          work_ / "out", "--server", d.addresses()[0]});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(work_ / "out/manifest.json"));
  EXPECT_NE(d.Log().find("serving from memory"), std::string::npos) << d.Log();
  EXPECT_EQ(d.Stop(), 0);
  // work_dir is no longer used, but an older command line with it still starts the daemon.
  Daemon old({"127.0.0.1:0"}, {"--work-dir", work_ / "work"});
  EXPECT_NE(old.Log().find("work_dir is no longer used"), std::string::npos) << old.Log();
  EXPECT_EQ(old.Stop(), 0);
}

// A client's probe name cannot forge a line of the daemon's text log: control characters are
// escaped and a value with spaces or '=' is quoted.
TEST_F(BakePaths, ProbeNameCannotForgeALogLine) {
  Daemon d({"127.0.0.1:0"}, {"--log-format", "text"});
  auto stub = d.Stub();
  const std::string probe = ReadFile(work_ / "probe.exr");
  ASSERT_TRUE(Upload(*stub, probe).ok());
  v1::BakeRequest request = MakeRequest(probe, kSmallSpec);
  request.set_probe_name("a.exr\n2030-01-01T00:00:00.000Z error forged=line");
  const StreamOutcome r = BakeStream(*stub, request, 60s);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(d.Stop(), 0);
  const std::string log = d.Log();
  EXPECT_EQ(log.find("\n2030-01-01"), std::string::npos) << log;
  EXPECT_NE(log.find(R"(probe="a.exr\n2030-01-01T00:00:00.000Z error forged=line")"),
            std::string::npos)
      << log;
}

TEST_F(BakePaths, ProbeNameCannotForgeAJsonLogLine) {
  Daemon d({"127.0.0.1:0"}, {"--log-format", "json"});
  auto stub = d.Stub();
  const std::string probe = ReadFile(work_ / "probe.exr");
  ASSERT_TRUE(Upload(*stub, probe).ok());
  v1::BakeRequest request = MakeRequest(probe, kSmallSpec);
  const std::string name = "a.exr\n{\"level\":\"error\",\"msg\":\"forged\"}";
  request.set_probe_name(name);
  const StreamOutcome r = BakeStream(*stub, request, 60s);
  ASSERT_TRUE(r.status.ok()) << r.status.error_message();
  EXPECT_EQ(d.Stop(), 0);
  // Every line is one JSON object; the name is a field of one, never a line of its own.
  std::istringstream lines(d.Log());
  std::string line;
  bool seen = false;
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    const json event = json::parse(line, nullptr, /*allow_exceptions=*/false);
    ASSERT_TRUE(event.is_object()) << line;
    EXPECT_NE(event.value("msg", ""), "forged") << line;
    seen = seen || event.value("probe", "") == name;
  }
  EXPECT_TRUE(seen) << d.Log();
}

// A result whose manifest carries warnings (an output measured over its bound) prints them on
// stderr wherever it is baked or served from. The entry is planted in a cache folder that every
// path then reads: the one-shot bake, the batch, and the daemon behind `probebake bake`.
TEST_F(BakePaths, ManifestWarningsReachStderrOnEveryPath) {
  TempDir cache;
  const ProcessResult first =
      Run(PROBEBAKED_BIN, {"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out",
                           work_ / "first", "--cache", cache.path(), "--quiet"});
  ASSERT_EQ(first.exit_code, 0) << first.err;
  const std::string key = json::parse(ReadFile(work_ / "first/manifest.json")).at("key");
  const std::string planted = "specular.levels[1]: planted warning for the test";
  {
    cache::ResultCache results(cache.path(), 0);
    std::optional<std::vector<cache::CachedFile>> files = results.Lookup(key);
    ASSERT_TRUE(files.has_value());
    for (cache::CachedFile& f : *files) {
      if (f.path != "manifest.json") continue;
      json m = json::parse(*f.bytes);
      m["warnings"] = {planted};
      f.bytes = std::make_shared<const std::string>(m.dump(2) + "\n");
      f.digest = cache::DigestOf(*f.bytes);
    }
    results.actions().Remove(key);
    results.Store(key, *files);
  }
  const ProcessResult one_shot =
      Run(PROBEBAKED_BIN, {"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out",
                           work_ / "one_shot", "--cache", cache.path()});
  ASSERT_EQ(one_shot.exit_code, 0) << one_shot.err;
  EXPECT_NE(one_shot.err.find("cache hit"), std::string::npos) << one_shot.err;
  EXPECT_NE(one_shot.err.find("probebaked: warning: " + planted), std::string::npos)
      << one_shot.err;

  WriteFile(work_ / "batch.json",
            json{{"spec_file", "small.json"}, {"probes", {{{"name", "p"}, {"file", "probe.exr"}}}}}
                .dump());
  const ProcessResult batch = Run(PROBEBAKED_BIN, {"bake", "--batch", work_ / "batch.json", "--out",
                                                   work_ / "batch", "--cache", cache.path()});
  ASSERT_EQ(batch.exit_code, 0) << batch.err;
  EXPECT_NE(batch.err.find("probebaked: [p] warning: " + planted), std::string::npos) << batch.err;

  Daemon d({"127.0.0.1:0"}, {"--cache", cache.path()});
  const ProcessResult cli =
      Run(PROBEBAKE_BIN, {"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out",
                          work_ / "cli", "--server", d.addresses()[0]});
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  EXPECT_NE(cli.err.find("probebake: warning: " + planted), std::string::npos) << cli.err;
  // The daemon logs it too.
  EXPECT_NE(d.Log().find(planted), std::string::npos);
  EXPECT_EQ(d.Stop(), 0);
}

// A folder of faces without one face is an invalid probe (exit 3) in every command, in-process
// and through the daemon.
TEST_F(BakePaths, IncompleteFaceFolderIsExitThreeEverywhere) {
  fs::create_directories(work_ / "faces");
  const std::string one_face = ReadFile(work_ / "probe.exr");
  for (const char* f : {"px", "nx", "py", "ny", "pz"})
    WriteFile(work_ / "faces/" + f + ".exr", one_face);
  Daemon d({"127.0.0.1:0"});
  const std::vector<std::pair<const char*, std::vector<std::string>>> runs = {
      {PROBEBAKED_BIN,
       {"bake", work_ / "faces", "--spec", work_ / "small.json", "--out", work_ / "o1"}},
      {PROBEBAKED_BIN, {"validate", work_ / "faces", "--spec", work_ / "small.json"}},
      {PROBEBAKE_BIN,
       {"bake", work_ / "faces", "--spec", work_ / "small.json", "--out", work_ / "o2", "--server",
        d.addresses()[0]}},
      {PROBEBAKE_BIN, {"validate", work_ / "faces", "--spec", work_ / "small.json"}},
  };
  for (const auto& [bin, args] : runs) {
    const ProcessResult r = Run(bin, args);
    EXPECT_EQ(r.exit_code, 3) << bin << " " << args[0] << ": " << r.err;
    EXPECT_NE(r.err.find("no face file named nz"), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(work_ / "o1"));
  EXPECT_FALSE(fs::exists(work_ / "o2"));
  EXPECT_EQ(d.Stop(), 0);
}

// Two callers share one job. A leaves (its --timeout); B is interrupted: nobody else waits, so the
// job is cancelled, and B says so. With A still waiting, B's interrupt only detaches B, B says
// so, and A gets the result.
TEST_F(BakePaths, InterruptCancelsOnlyAJobNobodyElseWaitsFor) {
  Daemon d({"127.0.0.1:0"});
  const auto slow_bake = [&](const std::string& out, const std::vector<std::string>& extra,
                             const std::string& name) {
    std::vector<std::string> argv = {PROBEBAKE_BIN,       "bake",  work_ / "probe.exr", "--spec",
                                     work_ / "slow.json", "--out", work_ / out,         "--server",
                                     d.addresses()[0],    "--json"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, EnvChanges{}, work_ / (name + ".out"),
                                     work_ / (name + ".err"));
  };
  const auto started = [](Process& p) {
    return WaitFor([&] { return p.Stdout().find("\"started\"") != std::string::npos; }, 30s);
  };
  const auto job_state = [&](const std::string& id) {
    grpc::ClientContext ctx;
    v1::GetJobRequest get;
    get.set_job_id(id);
    v1::JobStatus status;
    return d.Stub()->GetJob(&ctx, get, &status).ok() ? status : v1::JobStatus();
  };

  {
    auto a = slow_bake("a1", {"--timeout", "1.5"}, "a1");
    ASSERT_TRUE(started(*a)) << a->Stderr();
    auto b = slow_bake("b1", {}, "b1");
    ASSERT_TRUE(started(*b)) << b->Stderr();
    const std::string id = JsonLines(b->Stdout()).front().at("job_id");
    EXPECT_EQ(JsonLines(a->Stdout()).front().at("job_id"), id);     // one job for both
    ASSERT_EQ(a->Wait(30s), std::optional<int>(5)) << a->Stderr();  // A's deadline passed
    b->Signal(SIGINT);
    ASSERT_EQ(b->Wait(30s), std::optional<int>(5)) << b->Stderr();
    EXPECT_NE(b->Stderr().find(id + " cancelled"), std::string::npos) << b->Stderr();
    EXPECT_TRUE(WaitFor([&] { return job_state(id).state() == v1::JOB_STATE_FAILED; }, 20s));
    EXPECT_EQ(job_state(id).last_event().failed().code_name(), "CANCELLED");
  }
  {
    auto a = slow_bake("a2", {}, "a2");
    ASSERT_TRUE(started(*a)) << a->Stderr();
    auto b = slow_bake("b2", {}, "b2");
    ASSERT_TRUE(started(*b)) << b->Stderr();
    const std::string id = JsonLines(b->Stdout()).front().at("job_id");
    b->Signal(SIGINT);
    ASSERT_EQ(b->Wait(30s), std::optional<int>(5)) << b->Stderr();
    EXPECT_NE(b->Stderr().find("detached from " + id), std::string::npos) << b->Stderr();
    EXPECT_NE(b->Stderr().find("1 other caller"), std::string::npos) << b->Stderr();
    ASSERT_EQ(a->Wait(120s), std::optional<int>(0)) << a->Stderr();
    EXPECT_TRUE(fs::exists(work_ / "a2/manifest.json"));
    EXPECT_FALSE(fs::exists(work_ / "b2"));
    EXPECT_EQ(job_state(id).state(), v1::JOB_STATE_SUCCEEDED);
  }
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace probebake::it
