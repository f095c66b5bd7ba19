// probebake_cache_bench PROBE [--repeat N] [--probebaked PATH] [--spec SPEC]: what a result-cache
// hit costs next to the bake it replaces, measured in one run on a probe baked at face size 256
// with the outputs of examples/default.json (irradiance 32, SH order 3, four GGX levels, half
// floats).
//
// 1. `probebaked bake` (in-process baking, one process per command): a cold bake into an empty
//    cache folder, then N warm hits, then N warm hits with --no-device-cache (the OpenCL device
//    is opened before the lookup, as it was before the device identity was recorded in the cache
//    folder). Reported: the command's own figure (stderr "baked in" / "cache hit (X ms)": from
//    reading the spec to the published folder) and the wall time of the process, beside the wall
//    time of `probebaked --help` (process start-up: dynamic linking of ~300 libraries).
// 2. The daemon (`probebaked serve` on a unix socket in a private folder, real gRPC): the probe
//    is uploaded once, then the Bake stream to its Done event plus GetBlob of every output, cold
//    (first bake of the key) and N times warm (served from the cache).
// Also the floor a hit is bounded by: reading the output bytes and hashing them (SHA-256, as the
// cache verifies every blob it serves).
// Medians of the warm runs; the ratio is cold / warm. A timing tool: nothing here passes or fails.
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "engine/base/digest.h"
#include "probebake/v1/service.grpc.pb.h"

namespace {

namespace fs = std::filesystem;
namespace v1 = probebake::v1;
using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

struct Run {
  int exit_code = -1;
  double wall_ms = 0;
  std::string err;
};

// Runs argv with stdout and stderr in files under `dir`; the wall time of the whole process.
Run RunProcess(const std::vector<std::string>& argv, const fs::path& dir) {
  const std::string out = (dir / "run.out").string(), err = (dir / "run.err").string();
  std::fflush(stdout);  // the child's freopen would write out what is buffered here
  const auto t0 = Clock::now();
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    if (!std::freopen(out.c_str(), "w", stdout) || !std::freopen(err.c_str(), "w", stderr))
      ::_exit(127);
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  Run r;
  r.wall_ms = MsSince(t0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.err = ReadFile(err);
  return r;
}

// The number in "...<marker>...(X ms)" or "...<marker> X ms" of the command's stderr, or -1.
double ReportedMs(const std::string& err, const std::string& marker) {
  const auto at = err.find(marker);
  if (at == std::string::npos) return -1;
  const auto ms = err.find(" ms", at);
  if (ms == std::string::npos) return -1;
  auto start = err.find_last_of(" (", ms - 1);
  return std::atof(err.c_str() + start + 1);
}

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "probebake_cache_bench: %s\n", what.c_str());
  std::exit(1);
}

v1::Digest DigestOf(const std::string& bytes) {
  v1::Digest d;
  d.set_hash(probebake::engine::Sha256Hex(bytes));
  d.set_size_bytes(static_cast<std::int64_t>(bytes.size()));
  return d;
}

void Upload(v1::ProbeBake::Stub& stub, const std::string& bytes) {
  grpc::ClientContext context;
  v1::UploadBlobResponse response;
  auto writer = stub.UploadBlob(&context, &response);
  constexpr std::size_t kChunk = 1 << 20;
  std::size_t offset = 0;
  do {
    v1::UploadBlobRequest r;
    if (offset == 0) *r.mutable_digest() = DigestOf(bytes);
    const std::size_t n = std::min(kChunk, bytes.size() - offset);
    r.set_offset(static_cast<std::int64_t>(offset));
    r.set_data(bytes.data() + offset, n);
    offset += n;
    if (!writer->Write(r)) break;
  } while (offset < bytes.size());
  writer->WritesDone();
  const grpc::Status s = writer->Finish();
  if (!s.ok()) Die("UploadBlob: " + s.error_message());
}

// One client bake over gRPC: the Bake stream to Done, then every output downloaded. Returns the
// bytes received.
std::int64_t BakeAndFetch(v1::ProbeBake::Stub& stub, const v1::BakeRequest& request) {
  grpc::ClientContext context;
  auto reader = stub.Bake(&context, request);
  v1::BakeEvent e, last;
  while (reader->Read(&e)) last = e;
  const grpc::Status s = reader->Finish();
  if (!s.ok() || !last.has_done()) Die("Bake: " + s.error_message());
  std::int64_t bytes = 0;
  for (const auto& o : last.done().outputs()) {
    grpc::ClientContext c;
    v1::GetBlobRequest g;
    *g.mutable_digest() = o.digest();
    auto blob = stub.GetBlob(&c, g);
    v1::BlobChunk chunk;
    while (blob->Read(&chunk)) bytes += static_cast<std::int64_t>(chunk.data().size());
    if (!blob->Finish().ok()) Die("GetBlob " + o.path());
  }
  return bytes;
}

}  // namespace

int main(int argc, char** argv) {
  std::string probe, probebaked = PROBEBAKED_BIN,
                     spec_path = std::string(PROBEBAKE_SOURCE_DIR) + "/examples/default.json";
  int repeat = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (a == "--probebaked" && i + 1 < argc) {
      probebaked = argv[++i];
    } else if (a == "--spec" && i + 1 < argc) {
      spec_path = argv[++i];
    } else if (!a.empty() && a[0] != '-') {
      probe = a;
    } else {
      Die("usage: probebake_cache_bench PROBE [--repeat N] [--probebaked PATH] [--spec SPEC]");
    }
  }
  if (probe.empty()) Die("usage: probebake_cache_bench PROBE [--repeat N] [--probebaked PATH]");
  nlohmann::json spec = nlohmann::json::parse(ReadFile(spec_path));
  spec["input"]["face_size"] = 256;

  std::random_device rd;
  const fs::path tmp =
      fs::temp_directory_path() /
      ("probebake-cache-bench-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
  fs::create_directories(tmp);
  { std::ofstream(tmp / "spec.json") << spec.dump(); }
  const std::string pocl = (tmp / "pocl").string();
  const std::string cache = (tmp / "cache").string();
  std::printf("probe %s, face size 256, outputs of %s\n", probe.c_str(), spec_path.c_str());

  // --- 1. probebaked bake ---
  const auto bake = [&](const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> a = {probebaked,
                                  "bake",
                                  probe,
                                  "--spec",
                                  (tmp / "spec.json").string(),
                                  "--out",
                                  (tmp / out).string(),
                                  "--cache",
                                  cache,
                                  "--cl-cache-dir",
                                  pocl};
    a.insert(a.end(), extra.begin(), extra.end());
    Run r = RunProcess(a, tmp);
    if (r.exit_code != 0) Die("probebaked bake failed: " + r.err);
    return r;
  };
  std::vector<double> help;
  for (int i = 0; i < repeat; ++i) help.push_back(RunProcess({probebaked, "--help"}, tmp).wall_ms);
  // Fills PoCL's kernel cache, so the cold bake below is a bake, not a kernel compile.
  const Run compile = bake("warmup", {"--no-cache"});
  const Run cold = bake("cold", {});
  const double cold_ms = ReportedMs(cold.err, "baked in");
  std::vector<double> hit, hit_wall, hit_nodev, hit_nodev_wall;
  for (int i = 0; i < repeat; ++i) {
    const Run r = bake("warm", {});
    if (r.err.find("cache hit") == std::string::npos) Die("expected a cache hit: " + r.err);
    hit.push_back(ReportedMs(r.err, "cache hit"));
    hit_wall.push_back(r.wall_ms);
  }
  for (int i = 0; i < repeat; ++i) {
    const Run r = bake("warm", {"--no-device-cache"});
    if (r.err.find("cache hit") == std::string::npos) Die("expected a cache hit: " + r.err);
    hit_nodev.push_back(ReportedMs(r.err, "cache hit"));
    hit_nodev_wall.push_back(r.wall_ms);
  }
  // The floor: read every output file and hash it.
  std::vector<double> floor;
  std::int64_t output_bytes = 0;
  for (int i = 0; i < repeat; ++i) {
    const auto t0 = Clock::now();
    output_bytes = 0;
    for (const auto& f : fs::directory_iterator(tmp / "cold")) {
      const std::string bytes = ReadFile(f.path());
      output_bytes += static_cast<std::int64_t>(bytes.size());
      if (probebake::engine::Sha256Hex(bytes).empty()) Die("hash");
    }
    floor.push_back(MsSince(t0));
  }
  std::printf(
      "\n`probebaked bake` (one process per command; command figure = spec read to "
      "published folder)\n");
  std::printf("  process start-up (--help), wall         %8.1f ms\n", Median(help));
  std::printf("  first bake incl. kernel compile, wall   %8.1f ms\n", compile.wall_ms);
  std::printf("  cold bake (cache miss)                  %8.1f ms   wall %8.1f ms\n", cold_ms,
              cold.wall_ms);
  std::printf("  warm hit                                %8.1f ms   wall %8.1f ms\n", Median(hit),
              Median(hit_wall));
  std::printf("  warm hit, --no-device-cache             %8.1f ms   wall %8.1f ms\n",
              Median(hit_nodev), Median(hit_nodev_wall));
  std::printf("  floor: read + SHA-256 of %lld output bytes %6.1f ms\n",
              static_cast<long long>(output_bytes), Median(floor));
  std::printf("  ratio cold / warm hit: %.1fx (command figures), %.1fx (wall)\n",
              cold_ms / Median(hit), cold.wall_ms / Median(hit_wall));

  // --- 2. the daemon over gRPC on a unix socket ---
  const std::string socket = (tmp / "d.sock").string();
  std::fflush(stdout);
  const pid_t daemon = ::fork();
  if (daemon == 0) {
    const std::string log = (tmp / "daemon.log").string();
    if (!std::freopen(log.c_str(), "w", stderr)) ::_exit(127);
    const std::string ready = (tmp / "ready.json").string();
    const std::string dcache = (tmp / "dcache").string();
    ::execl(probebaked.c_str(), probebaked.c_str(), "serve", "--listen", ("unix:" + socket).c_str(),
            "--cache", dcache.c_str(), "--cl-cache-dir", pocl.c_str(), "--ready-file",
            ready.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  const auto started = Clock::now();
  while (!fs::exists(tmp / "ready.json")) {
    int status = 0;
    if (::waitpid(daemon, &status, WNOHANG) == daemon)
      Die("daemon exited: " + ReadFile(tmp / "daemon.log"));
    if (MsSince(started) > 120000) Die("daemon did not start");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  auto stub = v1::ProbeBake::NewStub(
      grpc::CreateChannel("unix:" + socket, grpc::InsecureChannelCredentials()));
  const std::string probe_bytes = ReadFile(probe);
  Upload(*stub, probe_bytes);
  v1::BakeRequest request;
  *request.mutable_probe() = DigestOf(probe_bytes);
  if (!google::protobuf::util::JsonStringToMessage(spec.dump(), request.mutable_spec()).ok())
    Die("spec does not convert");
  request.set_probe_name(fs::path(probe).filename().string());
  auto t0 = Clock::now();
  const std::int64_t fetched = BakeAndFetch(*stub, request);
  const double daemon_cold = MsSince(t0);
  std::vector<double> daemon_hit;
  for (int i = 0; i < repeat; ++i) {
    t0 = Clock::now();
    BakeAndFetch(*stub, request);
    daemon_hit.push_back(MsSince(t0));
  }
  ::kill(daemon, SIGTERM);
  int status = 0;
  ::waitpid(daemon, &status, 0);
  std::printf("\ndaemon (gRPC on a unix socket; Bake stream to Done + GetBlob of %lld bytes)\n",
              static_cast<long long>(fetched));
  std::printf("  cold bake (cache miss)                  %8.1f ms\n", daemon_cold);
  std::printf("  warm hit                                %8.1f ms\n", Median(daemon_hit));
  std::printf("  ratio cold / warm hit: %.1fx\n", daemon_cold / Median(daemon_hit));
  std::error_code ec;
  fs::remove_all(tmp, ec);
  return 0;
}
