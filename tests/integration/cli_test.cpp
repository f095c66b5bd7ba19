// The probebake CLI against a real daemon: outputs and manifest, equality with the in-process
// bake, exit codes, interruption and deadlines, fetch / status / cancel / info / validate, the
// auto-started per-user daemon, and probebaked serve's configuration.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "contract/exit_codes.h"
#include "engine/image/image.h"
#include "harness.h"

namespace probebake::it {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;

// Removes what legitimately differs between two bakes of the same job: the timings.
json WithoutTimings(json m) {
  m.erase("timings_ms");
  return m;
}

// No temporary or old folders of an atomic publish next to the output folder.
void ExpectNoLeftovers(const std::string& parent) {
  for (const std::string& name : ListDir(parent)) {
    EXPECT_EQ(name.find(".tmp-"), std::string::npos) << name;
    EXPECT_EQ(name.find(".old-"), std::string::npos) << name;
  }
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    WriteLatLongProbe(work_ / "probe.exr", 64, 32);
    WriteFile(work_ / "small.json", kSmallSpec);
    WriteFile(work_ / "slow.json", kSlowSpec);
  }
  ProcessResult Cli(std::vector<std::string> args, const EnvChanges& env = {}) {
    args.insert(args.begin(), PROBEBAKE_BIN);
    return RunProcess(args, env);
  }
  TempDir work_;
};

TEST_F(CliTest, BakeWritesTheFilesTheManifestNames) {
  Daemon d({"127.0.0.1:0"});
  const ProcessResult r = Cli({"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out",
                               work_ / "out", "--server", d.addresses()[0], "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<json> events = JsonLines(r.out);
  ASSERT_GE(events.size(), 3u);
  EXPECT_TRUE(events.front().contains("queued"));
  EXPECT_EQ(events.front()["queued"]["position"], 0);
  const json& done = events.back().at("done");

  // The folder holds exactly the outputs of the Done event, each with its digest.
  std::vector<std::string> names;
  for (const json& f : done.at("outputs")) {
    const std::string path = f.at("path");
    names.push_back(path);
    const std::string bytes = ReadFile(work_ / "out/" + path);
    EXPECT_EQ(Sha256Hex(bytes), f.at("digest").at("hash")) << path;
    EXPECT_EQ(std::to_string(bytes.size()), f.at("digest").at("size_bytes").get<std::string>())
        << path;
  }
  EXPECT_EQ(ListDir(work_ / "out"), names);
  ExpectNoLeftovers(work_.path());

  // The manifest describes the files: sizes match the images, every named file exists.
  const json m = json::parse(ReadFile(work_ / "out/manifest.json"));
  EXPECT_EQ(m.at("schema"), "probebake.manifest/1");
  EXPECT_EQ(m.at("key"), done.at("key"));
  EXPECT_EQ(m.at("probe").at("digest"), "sha256:" + Sha256Hex(ReadFile(work_ / "probe.exr")));
  EXPECT_EQ(m.at("probe").at("face_size"), 16);
  const auto check_cube = [&](const json& entry) {
    const std::string file = entry.at("file");
    const engine::Image img = engine::ReadImageFile(work_ / "out/" + file);
    EXPECT_EQ(img.width, entry.at("size").get<int>()) << file;
    EXPECT_EQ(img.height, 6 * entry.at("size").get<int>()) << file;
  };
  check_cube(m.at("irradiance"));
  EXPECT_EQ(m.at("irradiance").at("size"), 8);
  EXPECT_EQ(m.at("sh").at("order"), 3);
  EXPECT_EQ(m.at("sh").at("radiance").size(), 9u);
  const json& levels = m.at("specular").at("levels");
  ASSERT_EQ(levels.size(), 3u);
  for (const json& l : levels) check_cube(l);
  EXPECT_EQ(levels[0].at("kernel").at("type"), "mirror");
  EXPECT_EQ(levels[1].at("kernel").at("type"), "ggx");
  EXPECT_EQ(levels[1].at("kernel").at("alpha"), 0.25);
  std::size_t named = 2;  // manifest.json and irradiance.exr
  named += levels.size();
  EXPECT_EQ(names.size(), named);

  // Status and cancel of the finished job; fetch writes the same files again.
  const std::string id = events.back().at("job_id");
  const ProcessResult status = Cli({"status", id, "--server", d.addresses()[0], "--json"});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  EXPECT_EQ(json::parse(status.out).at("state"), "JOB_STATE_SUCCEEDED");
  const ProcessResult cancel = Cli({"cancel", id, "--server", d.addresses()[0]});
  EXPECT_EQ(cancel.exit_code, 0);
  EXPECT_NE(cancel.out.find("already succeeded"), std::string::npos);
  const ProcessResult fetch =
      Cli({"fetch", id, "--out", work_ / "again", "--server", d.addresses()[0]});
  ASSERT_EQ(fetch.exit_code, 0) << fetch.err;
  for (const std::string& n : names)
    EXPECT_EQ(ReadFile(work_ / "again/" + n), ReadFile(work_ / "out/" + n));
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(CliTest, SameBytesAsTheInProcessBake) {
  // A real CC0 probe (1024 x 512 lat-long), baked through the daemon and by probebaked bake.
  const std::string probe = std::string(PROBEBAKE_TEST_DATA) + "/studio.exr";
  WriteFile(work_ / "real.json", R"({"input": {"face_size": 32}, "irradiance": {"size": 16},
      "sh": {"order": 4}, "specular": {"lobe": "ggx", "levels": [{"roughness": 0.0},
      {"roughness": 0.3, "size": 16}, {"roughness": 0.8, "size": 8}]}, "pixel": "half"})");
  TempDir sock;
  Daemon d({"unix:" + (sock / "d.sock")});
  const auto t0 = std::chrono::steady_clock::now();
  const ProcessResult through = Cli({"bake", probe, "--spec", work_ / "real.json", "--out",
                                     work_ / "daemon", "--server", d.addresses()[0], "--quiet"});
  const auto t1 = std::chrono::steady_clock::now();
  const ProcessResult local =
      RunProcess({PROBEBAKED_BIN, "bake", probe, "--spec", work_ / "real.json", "--out",
                  work_ / "local", "--quiet", "--no-cache"});  // a real bake, not a cache hit
  const auto t2 = std::chrono::steady_clock::now();
  ASSERT_EQ(through.exit_code, 0) << through.err;
  ASSERT_EQ(local.exit_code, 0) << local.err;
  const std::vector<std::string> files = ListDir(work_ / "local");
  ASSERT_EQ(ListDir(work_ / "daemon"), files);
  for (const std::string& f : files) {
    if (f == "manifest.json") continue;
    EXPECT_EQ(ReadFile(work_ / "daemon/" + f), ReadFile(work_ / "local/" + f)) << f << " differs";
  }
  EXPECT_EQ(WithoutTimings(json::parse(ReadFile(work_ / "daemon/manifest.json"))),
            WithoutTimings(json::parse(ReadFile(work_ / "local/manifest.json"))));
  // Reported, not asserted (timings never decide a test).
  const double through_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  const double local_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  RecordProperty("through_daemon_ms", std::to_string(through_ms));
  RecordProperty("in_process_ms", std::to_string(local_ms));
  std::printf("round trip: probebake bake %.0f ms, probebaked bake %.0f ms, ratio %.2f\n",
              through_ms, local_ms, through_ms / local_ms);
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(CliTest, ExitCodes) {
  Daemon d({"127.0.0.1:0"});
  const std::string server = d.addresses()[0];
  // Bad spec: 3, and the message names the field.
  WriteFile(work_ / "bad.json", R"({"irradiance": {"size": 5000}})");
  ProcessResult r = Cli({"bake", work_ / "probe.exr", "--spec", work_ / "bad.json", "--out",
                         work_ / "o", "--server", server});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("irradiance.size"), std::string::npos) << r.err;
  WriteFile(work_ / "unknown.json", R"({"irradiance": {"sise": 8}})");
  r = Cli({"bake", work_ / "probe.exr", "--spec", work_ / "unknown.json", "--out", work_ / "o",
           "--server", server});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("sise"), std::string::npos) << r.err;
  // A probe that is not an image: 3.
  WriteFile(work_ / "junk.exr", "junk");
  r = Cli({"bake", work_ / "junk.exr", "--spec", work_ / "small.json", "--out", work_ / "o",
           "--server", server});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  // A missing probe: 3.
  r = Cli({"bake", work_ / "none.exr", "--spec", work_ / "small.json", "--out", work_ / "o",
           "--server", server});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  // No server: 4.
  r = Cli({"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out", work_ / "o",
           "--server", "unix:" + (work_ / "nobody.sock")});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  // Usage: 2.
  r = Cli({"bake", work_ / "probe.exr"});
  EXPECT_EQ(r.exit_code, 2);
  // An output folder that is not ours to replace: 7, and it is left alone.
  fs::create_directories(work_ / "taken");
  WriteFile(work_ / "taken/keep.txt", "mine");
  r = Cli({"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out", work_ / "taken",
           "--server", server});
  EXPECT_EQ(r.exit_code, 7) << r.err;
  EXPECT_EQ(ListDir(work_ / "taken"), std::vector<std::string>{"keep.txt"});
  // The server from $PROBEBAKE_SERVER, and --server over it.
  r = Cli({"info"}, {{"PROBEBAKE_SERVER", server}});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = Cli({"info", "--server", server}, {{"PROBEBAKE_SERVER", "unix:" + (work_ / "nobody.sock")}});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = Cli({"info"}, {{"PROBEBAKE_SERVER", "unix:" + (work_ / "nobody.sock")}});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  // An unknown job: 3.
  r = Cli({"status", "job-0123456789abcdef", "--server", server});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_FALSE(fs::exists(work_ / "o"));
  ExpectNoLeftovers(work_.path());
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(CliTest, InterruptCancelsTheJob) {
  Daemon d({"127.0.0.1:0"});
  Process cli({PROBEBAKE_BIN, "bake", work_ / "probe.exr", "--spec", work_ / "slow.json", "--out",
               work_ / "out", "--server", d.addresses()[0], "--json"},
              {}, work_ / "cli.out", work_ / "cli.err");
  ASSERT_TRUE(WaitFor([&] { return cli.Stdout().find("\"fraction\"") != std::string::npos; }, 30s));
  cli.Signal(SIGINT);
  const auto code = cli.Wait(30s);
  ASSERT_TRUE(code.has_value());
  EXPECT_EQ(*code, 5) << cli.Stderr();
  EXPECT_FALSE(fs::exists(work_ / "out"));
  ExpectNoLeftovers(work_.path());
  const std::string id = JsonLines(cli.Stdout()).front().at("job_id");
  auto stub = d.Stub();
  v1::JobStatus status;
  EXPECT_TRUE(WaitFor(
      [&] {
        grpc::ClientContext ctx;
        v1::GetJobRequest get;
        get.set_job_id(id);
        return stub->GetJob(&ctx, get, &status).ok() && status.state() == v1::JOB_STATE_FAILED;
      },
      10s));
  EXPECT_EQ(status.last_event().failed().code_name(), "CANCELLED");
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(CliTest, TimeoutShorterThanTheBake) {
  Daemon d({"127.0.0.1:0"});
  const ProcessResult r = Cli({"bake", work_ / "probe.exr", "--spec", work_ / "slow.json", "--out",
                               work_ / "out", "--server", d.addresses()[0], "--timeout", "0.5"});
  EXPECT_EQ(r.exit_code, 5) << r.err;
  EXPECT_NE(r.err.find("DEADLINE_EXCEEDED"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(work_ / "out"));
  ExpectNoLeftovers(work_.path());
  EXPECT_EQ(d.Stop(), 0);
}

TEST_F(CliTest, AutoStartsTheLocalDaemonAndItExitsWhenIdle) {
  TempDir runtime;  // mode 0700, as $XDG_RUNTIME_DIR is
  TempDir user_cache;
  const EnvChanges env = {{"XDG_RUNTIME_DIR", runtime.path()},
                          {"XDG_CACHE_HOME", user_cache.path()},
                          {"PROBEBAKE_SERVER", std::nullopt},
                          {"PROBEBAKED", std::nullopt},  // found next to the probebake binary
                          {"PROBEBAKE_IDLE_EXIT_SECONDS", "3"}};
  const std::string socket = runtime / "probebake/probebaked.sock";
  ASSERT_FALSE(fs::exists(socket));
  ProcessResult r = Cli(
      {"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out", work_ / "out"}, env);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(work_ / "out/manifest.json"));
  EXPECT_TRUE(fs::exists(socket));
  EXPECT_EQ((fs::status(runtime / "probebake").permissions() & fs::perms::all),
            fs::perms::owner_all);
  // The same daemon answers the next command (nothing else is started: its lock is held).
  r = Cli({"info"}, env);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("reference"), std::string::npos);
  const int lock = ::open((socket + ".lock").c_str(), O_RDWR);
  ASSERT_GE(lock, 0);
  EXPECT_NE(::flock(lock, LOCK_EX | LOCK_NB), 0);
  // Idle for 3 s, it exits and removes its socket and releases the lock.
  EXPECT_TRUE(WaitFor([&] { return !fs::exists(socket); }, 30s));
  EXPECT_TRUE(WaitFor([&] { return ::flock(lock, LOCK_EX | LOCK_NB) == 0; }, 10s));
  ::close(lock);
  EXPECT_NE(ReadFile(runtime / "probebake/probebaked.log").find("reason=idle"), std::string::npos);
}

TEST_F(CliTest, ServeDefaultsToThePerUserSocket) {
  TempDir runtime;
  const EnvChanges env = {{"XDG_RUNTIME_DIR", runtime.path()},
                          {"PROBEBAKE_SERVER", std::nullopt},
                          {"PROBEBAKED", "/bin/false"}};  // no auto-start: the daemon must answer
  Process daemon({PROBEBAKED_BIN, "serve", "--ready-file", runtime / "ready.json"}, env,
                 runtime / "d.out", runtime / "d.err");
  ASSERT_TRUE(WaitFor([&] { return fs::exists(runtime / "ready.json"); }, 20s)) << daemon.Stderr();
  const ProcessResult r = Cli({"status"}, env);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("accepting jobs"), std::string::npos);
  // A second daemon on the same socket refuses to start.
  const ProcessResult second = RunProcess({PROBEBAKED_BIN, "serve"}, env);
  EXPECT_EQ(second.exit_code, 4);
  EXPECT_NE(second.err.find("another probebaked"), std::string::npos) << second.err;
  daemon.Signal(SIGTERM);
  EXPECT_EQ(daemon.Wait(30s).value_or(-1), 0);
}

TEST_F(CliTest, ValidateUsesTheServersValidatorLocally) {
  ProcessResult r =
      Cli({"validate", work_ / "probe.exr", "--spec", work_ / "small.json", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json report = json::parse(r.out);
  EXPECT_TRUE(report.at("valid").get<bool>());
  EXPECT_EQ(report.at("probe").at("layout"), "latlong");
  EXPECT_EQ(report.at("probe").at("face_size"), 16);
  EXPECT_EQ(report.at("stages"), 5);
  WriteFile(work_ / "bad.json", R"({"specular": {"lobe": "ggx", "levels": [{"roughness": -1}]}})");
  r = Cli({"validate", work_ / "probe.exr", "--spec", work_ / "bad.json"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("specular.levels[0].roughness"), std::string::npos) << r.err;
  r = Cli({"validate", "--spec", work_ / "small.json"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  WriteFile(work_ / "junk.exr", "junk");
  r = Cli({"validate", work_ / "junk.exr", "--spec", work_ / "small.json"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("junk.exr"), std::string::npos) << r.err;
  // A scene's stages follow from its plan: validate reports the count its bake starts with.
  WriteFile(work_ / "scene.json", R"({"scene": {"materials": [
      {"name": "Floor", "lobe": "ggx", "roughness": [0.4, 0.9]}], "diffuse": "irradiance",
      "error_budget": 0.05, "profile": "reference"}})");
  r = Cli({"validate", work_ / "probe.exr", "--spec", work_ / "scene.json", "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const int scene_stages = json::parse(r.out).at("stages").get<int>();
  EXPECT_GT(scene_stages, 1);
  Daemon d({"127.0.0.1:0"});
  r = Cli({"bake", work_ / "probe.exr", "--spec", work_ / "scene.json", "--out", work_ / "scene",
           "--server", d.addresses()[0], "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  int started = -1;
  for (const json& e : JsonLines(r.out))
    if (e.contains("started")) started = e["started"].value("stage_count", 0);
  EXPECT_EQ(started, scene_stages);
}

TEST_F(CliTest, ServeConfigFileAndFlags) {
  // Unknown keys and wrong types are errors naming the key (exit 2).
  WriteFile(work_ / "unknown.json", R"({"max_queued_jobs": 3, "max_queue": 4})");
  ProcessResult r = RunProcess(
      {PROBEBAKED_BIN, "serve", "--config", work_ / "unknown.json", "--listen", "127.0.0.1:0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("max_queue: unknown key"), std::string::npos) << r.err;
  WriteFile(work_ / "type.json", R"({"max_queued_jobs": -3})");
  r = RunProcess(
      {PROBEBAKED_BIN, "serve", "--config", work_ / "type.json", "--listen", "127.0.0.1:0"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("max_queued_jobs"), std::string::npos) << r.err;
  r = RunProcess({PROBEBAKED_BIN, "serve", "--no-such-flag"});
  EXPECT_EQ(r.exit_code, 2);

  // Flags override the file; JSON logs are one object per line.
  WriteFile(work_ / "good.json",
            R"({"max_queued_jobs": 5, "max_concurrent_bakes": 2, "log_format": "json"})");
  {
    Daemon d({"127.0.0.1:0"}, {"--config", work_ / "good.json", "--max-queued-jobs", "3"});
    auto stub = d.Stub();
    grpc::ClientContext ctx;
    v1::ServerInfoResponse info;
    ASSERT_TRUE(stub->ServerInfo(&ctx, v1::ServerInfoRequest(), &info).ok());
    EXPECT_EQ(info.limits().max_queued_jobs(), 3u);
    EXPECT_EQ(info.limits().max_concurrent_bakes(), 2u);
    EXPECT_EQ(d.Stop(), 0);
    const std::vector<json> lines = JsonLines(d.Log());
    ASSERT_GE(lines.size(), 2u);
    for (const json& l : lines) {
      EXPECT_TRUE(l.contains("ts") && l.contains("level") && l.contains("msg")) << l.dump();
    }
    EXPECT_TRUE(std::any_of(lines.begin(), lines.end(),
                            [](const json& l) { return l.at("msg") == "serving"; }));
  }
}

TEST_F(CliTest, ServeConfigFromTheEnvironmentAndHealth) {
  // An unknown PROBEBAKED_ variable and a value of the wrong type name the variable (exit 2).
  ProcessResult r = RunProcess({PROBEBAKED_BIN, "serve", "--listen", "127.0.0.1:0"},
                               {{"PROBEBAKED_MAX_QUEUE", "4"}});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("PROBEBAKED_MAX_QUEUE: unknown variable"), std::string::npos) << r.err;
  r = RunProcess({PROBEBAKED_BIN, "serve", "--listen", "127.0.0.1:0"},
                 {{"PROBEBAKED_MAX_QUEUED_JOBS", "many"}});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("PROBEBAKED_MAX_QUEUED_JOBS"), std::string::npos) << r.err;

  // The file, then the environment, then the flags; a list is comma-separated.
  WriteFile(work_ / "env.json", R"({"max_queued_jobs": 5, "max_concurrent_bakes": 3})");
  const std::string socket = work_ / "env.sock";
  const std::string ready = work_ / "env-ready.json";
  Process daemon({PROBEBAKED_BIN, "serve", "--config", work_ / "env.json", "--max-concurrent-bakes",
                  "1", "--ready-file", ready},
                 {{"PROBEBAKED_MAX_QUEUED_JOBS", "7"},
                  {"PROBEBAKED_MAX_CONCURRENT_BAKES", "2"},
                  {"PROBEBAKED_LISTEN", "127.0.0.1:0,unix:" + socket}},
                 work_ / "env.out", work_ / "env.log");
  ASSERT_TRUE(WaitFor([&] { return fs::exists(ready); }, 20s)) << daemon.Stderr();
  const auto listen = json::parse(ReadFile(ready)).at("listen");
  ASSERT_EQ(listen.size(), 2u);
  EXPECT_EQ(listen[1], "unix:" + socket);
  auto stub = v1::ProbeBake::NewStub(
      grpc::CreateChannel(listen[0].get<std::string>(), grpc::InsecureChannelCredentials()));
  grpc::ClientContext ctx;
  v1::ServerInfoResponse info;
  ASSERT_TRUE(stub->ServerInfo(&ctx, v1::ServerInfoRequest(), &info).ok());
  EXPECT_EQ(info.limits().max_queued_jobs(), 7u);       // the environment over the file
  EXPECT_EQ(info.limits().max_concurrent_bakes(), 1u);  // the flag over both

  // `probebaked health`: SERVING is exit 0, on --server or on the config's first address.
  r = RunProcess({PROBEBAKED_BIN, "health", "--server", listen[0].get<std::string>()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "SERVING\n");
  r = RunProcess({PROBEBAKED_BIN, "health", "--service", "probebake.v1.ProbeBake"},
                 {{"PROBEBAKED_LISTEN", "unix:" + socket}});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  r = RunProcess({PROBEBAKED_BIN, "health", "--service", "no.such.Service", "--server",
                  "unix:" + socket});
  EXPECT_EQ(r.exit_code, 4) << r.out;  // unavailable
  daemon.Signal(SIGTERM);
  ASSERT_EQ(daemon.Wait(30s), 0);
  r = RunProcess({PROBEBAKED_BIN, "health", "--server", "unix:" + socket, "--timeout-seconds", "1"});
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_NE(r.err.find(socket), std::string::npos) << r.err;
}

TEST_F(CliTest, RetriesAndJobsFlagsAreChecked) {
  // --jobs belongs to --batch; --retries is 0..10. Each misuse is a usage error (exit 2) before
  // anything is read or sent.
  WriteFile(work_ / "spec.json", kSmallSpec);
  const std::string probe = work_ / "missing.exr";
  ProcessResult r = RunProcess({PROBEBAKE_BIN, "bake", probe, "--spec", work_ / "spec.json",
                                "--out", work_ / "out", "--jobs", "2"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--jobs is for --batch"), std::string::npos) << r.err;
  r = RunProcess({PROBEBAKE_BIN, "bake", probe, "--spec", work_ / "spec.json", "--out",
                  work_ / "out", "--retries", "11"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

// With --json every failure ends with one exit event on stdout, {"exit": {"code", "name",
// "status", "message"}} (client/cli/README.md, "--json"): the command line, an invalid spec, a
// probe the server refuses, no server, an output folder that is not ours, a deadline. A success
// ends with the Done event and no exit event.
TEST_F(CliTest, JsonFailuresEndWithAnExitEvent) {
  Daemon d({"127.0.0.1:0"});
  const std::string server = d.addresses()[0];
  const auto expect_exit = [](const ProcessResult& r, int code, const std::string& name,
                              const std::string& in_message) {
    EXPECT_EQ(r.exit_code, code) << r.err;
    const std::vector<json> events = JsonLines(r.out);
    ASSERT_FALSE(events.empty()) << r.out;
    const json& e = events.back();
    ASSERT_TRUE(e.contains("exit")) << e.dump();
    EXPECT_EQ(e["exit"].at("code"), code);
    EXPECT_EQ(e["exit"].at("name"), name);
    EXPECT_NE(e["exit"].at("message").get<std::string>().find(in_message), std::string::npos)
        << e.dump();
    EXPECT_EQ(std::count_if(events.begin(), events.end(),
                            [](const json& x) { return x.contains("exit"); }),
              1);
  };
  WriteFile(work_ / "bad.json", R"({"irradiance": {"size": 5000}})");
  expect_exit(Cli({"bake", work_ / "probe.exr", "--spec", work_ / "bad.json", "--out", work_ / "o",
                   "--server", server, "--json"}),
              3, "bad_input", "irradiance.size");
  WriteFile(work_ / "junk.exr", "junk");
  expect_exit(Cli({"bake", work_ / "junk.exr", "--spec", work_ / "small.json", "--out", work_ / "o",
                   "--server", server, "--json"}),
              3, "bad_input", "");
  expect_exit(Cli({"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out",
                   work_ / "o", "--server", "unix:" + (work_ / "nobody.sock"), "--json"}),
              4, "unavailable", "nobody.sock");
  // The command line: after parsing, and a flag CLI11 does not know.
  expect_exit(Cli({"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--preset", "web",
                   "--out", work_ / "o", "--json"}),
              2, "usage", "not both");
  expect_exit(Cli({"bake", work_ / "probe.exr", "--out", work_ / "o", "--json", "--no-such-flag"}),
              2, "usage", "no-such-flag");
  fs::create_directories(work_ / "taken");
  WriteFile(work_ / "taken/keep.txt", "mine");
  expect_exit(Cli({"bake", work_ / "probe.exr", "--spec", work_ / "small.json", "--out",
                   work_ / "taken", "--server", server, "--json"}),
              7, "io", "taken");
  expect_exit(Cli({"bake", work_ / "probe.exr", "--spec", work_ / "slow.json", "--out", work_ / "o",
                   "--server", server, "--json", "--timeout", "0.5"}),
              5, "cancelled", "");
  expect_exit(Cli({"status", "job-0123456789abcdef", "--server", server, "--json"}), 3, "bad_input",
              "");
  // plan and validate run probebaked's commands, which end a failure with the same event.
  expect_exit(Cli({"plan", work_ / "bad.json", "--json"}), 3, "bad_input", "irradiance.size");
  expect_exit(Cli({"validate", "--spec", work_ / "bad.json", "--json"}), 3, "bad_input",
              "irradiance.size");
  expect_exit(Cli({"plan", work_ / "missing.json", "--json"}), 3, "bad_input", "missing.json");
  const ProcessResult ok = Cli({"bake", work_ / "probe.exr", "--spec", work_ / "small.json",
                                "--out", work_ / "ok", "--server", server, "--json"});
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(JsonLines(ok.out).back().contains("done"));
  EXPECT_EQ(ok.out.find("\"exit\""), std::string::npos);
  EXPECT_FALSE(fs::exists(work_ / "o"));
  EXPECT_EQ(d.Stop(), 0);
}

// Without --spec a bake runs the "default" preset, whose sizes derive from the probe; --preset
// names another (examples/presets/*.json); `presets` lists them and prints one as a spec.
TEST_F(CliTest, DefaultChainAndPresets) {
  Daemon d({"127.0.0.1:0"});
  const std::string server = d.addresses()[0];
  ProcessResult r =
      Cli({"bake", work_ / "probe.exr", "--out", work_ / "default", "--server", server});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json m = json::parse(ReadFile(work_ / "default/manifest.json"));
  EXPECT_EQ(m.at("probe").at("face_size"), 16);
  EXPECT_EQ(m.at("irradiance").at("size"), 32);
  EXPECT_EQ(m.at("sh").at("order"), 3);
  ASSERT_EQ(m.at("specular").at("levels").size(), 5u);
  EXPECT_EQ(m.at("specular").at("levels")[0].at("size"), 16);  // the probe's own face size

  WriteLatLongProbe(work_ / "big.exr", 256, 128);  // face size 64: the web preset's top
  r = Cli(
      {"bake", work_ / "big.exr", "--preset", "web", "--out", work_ / "web", "--server", server});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  m = json::parse(ReadFile(work_ / "web/manifest.json"));
  ASSERT_EQ(m.at("specular").at("levels").size(), 4u);
  EXPECT_TRUE(fs::exists(work_ / "web/probe.gltf"));

  r = Cli({"bake", work_ / "probe.exr", "--preset", "no-such", "--out", work_ / "x"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--preset"), std::string::npos) << r.err;

  r = Cli({"presets"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"default", "filament", "ue4", "phong", "web"})
    EXPECT_NE(("\n" + r.out).find(std::string("\n") + name + " "), std::string::npos)
        << name << r.out;
  r = Cli({"presets", "filament"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(r.out).at("specular").at("lod_mapping"), "filament");

  // probebaked bake takes the same presets, in-process.
  r = RunProcess({PROBEBAKED_BIN, "bake", work_ / "probe.exr", "--out", work_ / "local",
                  "--no-cache", "--no-opencl", "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(json::parse(ReadFile(work_ / "local/manifest.json")).at("specular").at("levels").size(),
            5u);
  r = RunProcess({PROBEBAKED_BIN, "bake", work_ / "probe.exr", "--preset", "ue4", "--spec",
                  work_ / "small.json", "--out", work_ / "y"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(d.Stop(), 0);
}

// --version: both programs' versions; the CLI adds the server's when one answers and says so
// when none does (it starts none, and makes no folder for the per-user socket); probebaked adds the
// engine version, the cache key's encoding, the kernel digest and the device. --help lists every
// exit code of the table.
TEST_F(CliTest, VersionAndExitCodesInHelp) {
  Daemon d({"127.0.0.1:0"});
  ProcessResult r = Cli({"--version"}, {{"PROBEBAKE_SERVER", d.addresses()[0]}});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("probebake " PROBEBAKE_VERSION_TEXT " (protocol probebake.v1.ProbeBake)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("server " + d.addresses()[0] + ": probebaked"), std::string::npos) << r.out;
  const ProcessResult info = Cli({"info", "--server", d.addresses()[0], "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json i = json::parse(info.out);
  EXPECT_NE(r.out.find("kernel digest  " + i.at("kernel_digest").get<std::string>()),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("engine         " + i.at("engine_version").get<std::string>()),
            std::string::npos)
      << r.out;
  r = Cli({"--version"}, {{"PROBEBAKE_SERVER", "unix:" + (work_ / "nobody.sock")}});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("server: none answered"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(work_ / "nobody.sock"));
  // No server named: the per-user socket is asked, and neither its folder nor a daemon is made
  // (a daemon started there would have made the folder for its socket).
  fs::create_directories(work_ / "run");
  fs::permissions(work_ / "run", fs::perms::owner_all);
  r = Cli({"--version"}, {{"PROBEBAKE_SERVER", std::nullopt},
                          {"PROBEBAKE_CONFIG", std::nullopt},
                          {"XDG_RUNTIME_DIR", work_ / "run"}});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("server: none answered"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(work_ / "run/probebake/probebaked.sock"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_empty(work_ / "run"));

  r = RunProcess({PROBEBAKED_BIN, "--version"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("probebaked " PROBEBAKE_VERSION_TEXT), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("engine         " + i.at("engine_version").get<std::string>() +
                       " (cache key probebake.key/"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("kernel digest  " + i.at("kernel_digest").get<std::string>()),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("device "), std::string::npos) << r.out;

  for (const std::string& bin : {std::string(PROBEBAKE_BIN), std::string(PROBEBAKED_BIN)}) {
    r = RunProcess({bin, "--help"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    for (const contract::ExitCodeRow& row : contract::ExitCodeTable()) {
      EXPECT_NE(r.out.find("  " + std::to_string(static_cast<int>(row.code)) + "  " +
                           std::string(row.meaning)),
                std::string::npos)
          << bin << " " << row.name << "\n"
          << r.out;
    }
  }
  EXPECT_EQ(d.Stop(), 0);
}

}  // namespace
}  // namespace probebake::it
