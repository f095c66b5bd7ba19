// Test harness of the integration suite: temporary folders, child processes, a real probebaked
// started on 127.0.0.1 port 0 and/or a unix socket (and stopped with SIGTERM), test probes, and
// small gRPC helpers.
#pragma once

#include <grpcpp/grpcpp.h>
#include <sys/types.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "probebake/v1/service.grpc.pb.h"

namespace probebake::it {

// A fresh folder under /tmp (short: unix socket paths are limited to 107 bytes), removed with
// everything in it at destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Environment changes for a child process: a value sets the variable, nullopt removes it.
using EnvChanges = std::map<std::string, std::optional<std::string>>;

// A child process with stdout and stderr going to files.
class Process {
 public:
  Process(const std::vector<std::string>& argv, const EnvChanges& env, std::string stdout_path,
          std::string stderr_path);
  ~Process();  // SIGKILL if still running
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  void Signal(int sig);
  // The exit code (128 + signal if killed), or nullopt if it still runs after `timeout`.
  std::optional<int> Wait(std::chrono::milliseconds timeout);
  std::string Stdout() const;
  std::string Stderr() const;
  // The process's peak resident set (getrusage ru_maxrss) once it has exited, else 0.
  std::int64_t max_rss_bytes() const { return max_rss_bytes_; }

 private:
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
  std::int64_t max_rss_bytes_ = 0;
  std::string stdout_path_, stderr_path_;
};

struct ProcessResult {
  int exit_code = -1;  // -1: killed after the timeout
  std::int64_t max_rss_bytes = 0;  // peak resident set of the process
  std::string out;
  std::string err;
};

// Runs a command to its end (killed after `timeout`).
ProcessResult RunProcess(const std::vector<std::string>& argv, const EnvChanges& env = {},
                         std::chrono::seconds timeout = std::chrono::seconds(120));

// `probebaked serve` in a private folder, with a ready file the harness waits for.
class Daemon {
 public:
  // `listen`: addresses such as "127.0.0.1:0" or "unix:" + path; `flags`: further flags.
  Daemon(const std::vector<std::string>& listen, const std::vector<std::string>& flags = {});
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // The bound addresses, in the order given ("127.0.0.1:PORT", "unix:PATH").
  const std::vector<std::string>& addresses() const { return addresses_; }
  int metrics_port() const { return metrics_port_; }
  pid_t pid() const { return process_->pid(); }
  const TempDir& dir() const { return dir_; }
  std::string Log() const { return process_->Stderr(); }

  std::shared_ptr<grpc::Channel> Channel(std::size_t i = 0) const;
  std::unique_ptr<v1::ProbeBake::Stub> Stub(std::size_t i = 0) const;

  // Sends SIGTERM and waits up to `timeout`; the exit code, or -1 if it did not exit.
  int Stop(std::chrono::seconds timeout = std::chrono::seconds(60));
  Process& process() { return *process_; }

 private:
  TempDir dir_;
  std::unique_ptr<Process> process_;
  std::vector<std::string> addresses_;
  int metrics_port_ = 0;
};

// Files and digests.
std::string ReadFile(const std::string& path);
void WriteFile(const std::string& path, const std::string& bytes);
std::string Sha256Hex(const std::string& bytes);
v1::Digest DigestOf(const std::string& bytes);

// A smooth lat-long test probe (sky gradient, ground, a small bright sun), float EXR, 2:1.
void WriteLatLongProbe(const std::string& path, int width, int height);
// A lat-long probe of uniform random values in [0, 1): incompressible, so the file is about
// 12 bytes per pixel.
void WriteNoiseProbe(const std::string& path, int width, int height, unsigned seed);

// Uploads bytes with UploadBlob in chunks of `chunk` bytes; `corrupt` (optional) may alter each
// chunk's request before it is sent.
grpc::Status Upload(v1::ProbeBake::Stub& stub, const std::string& bytes,
                    std::size_t chunk = 1 << 20,
                    const std::function<void(v1::UploadBlobRequest&)>& corrupt = nullptr,
                    v1::UploadBlobResponse* response = nullptr);
// FindMissingBlobs for one digest.
bool IsMissing(v1::ProbeBake::Stub& stub, const v1::Digest& digest);
// GetBlob into memory.
grpc::Status Download(v1::ProbeBake::Stub& stub, const v1::Digest& digest, std::string* bytes);

// A Bake (or WatchJob) stream read to its end; `on_event` sees each event as it arrives.
struct StreamOutcome {
  grpc::Status status;
  std::vector<v1::BakeEvent> events;
  std::string job_id;
  const v1::BakeEvent* Last() const { return events.empty() ? nullptr : &events.back(); }
};
StreamOutcome BakeStream(
    v1::ProbeBake::Stub& stub, const v1::BakeRequest& request,
    std::optional<std::chrono::milliseconds> deadline = std::nullopt,
    const std::function<void(const v1::BakeEvent&, grpc::ClientContext&)>& on_event = nullptr);
StreamOutcome WatchStream(v1::ProbeBake::Stub& stub, const std::string& job_id,
                          std::uint32_t after_seq);

// A BakeRequest for `probe` with the spec given as JSON (protobuf JSON mapping).
v1::BakeRequest MakeRequest(const std::string& probe_bytes, const std::string& spec_json);

// GET http://127.0.0.1:port/path (the metrics endpoint); the body.
std::string HttpGet(int port, const std::string& path);

// Polls `condition` every 20 ms until it holds or `timeout` passes.
bool WaitFor(const std::function<bool()>& condition, std::chrono::milliseconds timeout);

// Specs used by the tests. Small: 16-texel faces, five stages, well under a second (default
// profiles). Slow: six 64-texel GGX levels from a 64-texel cube with the float64 reference
// profile, seconds on two cores, so a cancel, a deadline or a signal surely arrives mid-bake (the
// reference checks for cancellation 64 times per level).
inline constexpr const char* kSmallSpec = R"({
  "input": {"face_size": 16}, "irradiance": {"size": 8}, "sh": {"order": 3},
  "specular": {"lobe": "ggx", "levels": [{"roughness": 0.0}, {"roughness": 0.5, "size": 8},
                                         {"roughness": 1.0, "size": 4}]}})";
inline constexpr const char* kSlowSpec = R"({
  "input": {"face_size": 64},
  "specular": {"lobe": "ggx", "profile": "reference", "levels": [
    {"roughness": 0.4, "size": 64}, {"roughness": 0.5, "size": 64}, {"roughness": 0.6, "size": 64},
    {"roughness": 0.7, "size": 64}, {"roughness": 0.8, "size": 64}, {"roughness": 0.9, "size": 64}]}})";

// The JSON objects of a JSON-lines text (`--json` output), one a line; other lines are skipped.
std::vector<nlohmann::json> JsonLines(const std::string& text);

// Files in a folder (names only, sorted); empty if it does not exist.
std::vector<std::string> ListDir(const std::string& dir);

}  // namespace probebake::it
