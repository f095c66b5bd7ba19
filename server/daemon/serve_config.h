// Configuration of `probebaked serve`: a JSON file (--config FILE), the environment and flags. Every
// key of the file is also a variable and a flag ("max_queued_jobs" <-> PROBEBAKED_MAX_QUEUED_JOBS
// <-> --max-queued-jobs); the environment overrides the file and flags override both; an unknown
// key or variable, or a value of the wrong type, is an error naming it.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace probebake::daemon {

struct ServeConfig {
  // Addresses to serve: "HOST:PORT" (TCP; port 0 picks a free port) or "unix:PATH". Empty: the
  // per-user unix socket the CLI uses by default (contract/user_paths.h).
  std::vector<std::string> listen;
  // Folder of the on-disk blob store; empty keeps blobs in memory (memory_store_bytes).
  std::string cache_dir;
  // Byte cap of the on-disk cache's blobs (probes and bake outputs); 0 = no cap. A bake whose
  // result key is in the cache is served from it without baking (README, "Cache").
  std::int64_t cache_max_bytes = std::int64_t{8} << 30;
  // When cache_dir cannot be opened: false fails to start (an operator's daemon), true serves
  // from memory with a warning (the daemon `probebake` starts with the user's cache folder).
  bool cache_optional = false;
  // Capacity of the in-memory blob store, in bytes (least recently used blobs are evicted).
  std::int64_t memory_store_bytes = std::int64_t{2} << 30;
  // No longer used: bakes encode their outputs in memory and nothing is written before they are
  // stored. Accepted (with a warning in the log) so that older config files and command lines
  // still start the daemon.
  std::string work_dir;
  // Bakes that run at the same time (>= 1): two by default, so a short job need not wait for a
  // long one (fair queueing, service/scheduler.h); with max_job_bytes each, they fit 24 GiB.
  std::uint32_t max_concurrent_bakes = 2;
  // Worker threads per bake; 0 = the machine's cores (a bake alone runs at full speed; two
  // share the cores).
  std::uint32_t threads_per_bake = 0;
  // Jobs one client may have queued or running (0 = no limit); see service/auth.h for who a
  // client is.
  std::uint32_t max_jobs_per_client = 8;
  // Jobs that may wait besides the running ones; one more is RESOURCE_EXHAUSTED.
  std::uint32_t max_queued_jobs = 16;
  // Longest a job may take from submission, in seconds; 0 = only the client's deadline.
  double max_job_seconds = 900;
  // Admission by cost (engine/pipeline/cost.h): a job whose estimated peak memory or work is over
  // these is refused before it is queued (RESOURCE_EXHAUSTED naming the field); 0 = no limit.
  // The defaults let max_concurrent_bakes jobs and the blob stores fit a 24 GiB machine.
  std::int64_t max_job_bytes = std::int64_t{4} << 30;
  double max_job_work_seconds = 300;
  // How long finished jobs stay visible to WatchJob / GetJob / fetch, in seconds.
  double job_retention_seconds = 600;
  // Largest blob an upload may be, in bytes (also the largest probe file).
  std::int64_t max_blob_bytes = std::int64_t{1} << 30;
  // Unfinished uploads (service/uploads.h): the bytes they may hold together, the streams one
  // client may have open, and the longest wait for a stream's next chunk (0 = no limit).
  std::int64_t max_upload_buffer_bytes = std::int64_t{1} << 30;
  std::uint32_t max_uploads_per_client = 8;
  double upload_idle_seconds = 30;
  // Largest probe in pixels.
  std::int64_t max_pixels = std::int64_t{1} << 28;
  // On SIGTERM / SIGINT: seconds running jobs may still take before they are cancelled.
  double shutdown_grace_seconds = 10;
  // Exit after this many seconds without RPCs or jobs; 0 = never (the auto-started daemon uses it).
  double idle_exit_seconds = 0;
  // Authentication and TLS (README, "Authentication and TLS"; service/auth.h). TCP listeners
  // serve TLS with tls_cert_file / tls_key_file (PEM, re-read when they change), and require a
  // client certificate signed by tls_client_ca_file when it is set (mutual TLS). With
  // auth_tokens_file ("<client> <token> [admin]" per line, re-read when it changes) every call over
  // TCP needs a known bearer token and sees only its own jobs and blobs. Unix sockets keep their
  // per-user permissions and need neither.
  std::string tls_cert_file;
  std::string tls_key_file;
  std::string tls_client_ca_file;
  std::string auth_tokens_file;
  // "HOST:PORT" for Prometheus metrics at /metrics over HTTP; empty = off; port 0 picks one.
  std::string metrics_listen;
  // "text" or "json" (one JSON object per line).
  std::string log_format = "text";
  // "debug", "info", "warn" or "error".
  std::string log_level = "info";
  // Path of a JSON file written once the daemon serves: {"pid", "listen": [...], "metrics_port"}.
  std::string ready_file;
  // OpenCL (README, "OpenCL"): bake on the CPU reference only; else the device picked by
  // cl_platform / cl_device (name part or 0-based index; PROBEBAKE_CL_* override them), with
  // PoCL's kernel cache in cl_cache_dir (default: <cache_dir>/pocl with a cache folder, else
  // PoCL's own). Without a usable device (none named) the daemon bakes on the CPU.
  bool no_opencl = false;
  std::string cl_platform;
  std::string cl_device;
  std::string cl_cache_dir;
  // Shared cache tier (README, "Shared tier: Redis"; needs cache_dir): a Redis at "unix:PATH" or
  // "HOST:PORT" that several daemons read through and write behind; empty = none. Blobs larger
  // than redis_max_blob_bytes (and the results that hold them) stay local; redis_queue results
  // may wait to be written (more are dropped and counted); redis_timeout_ms bounds every connect
  // and command; written keys expire after redis_ttl_seconds (0 = never).
  std::string redis;
  std::int64_t redis_max_blob_bytes = std::int64_t{64} << 20;
  std::uint32_t redis_queue = 64;
  std::uint32_t redis_timeout_ms = 250;
  std::uint32_t redis_ttl_seconds = 0;
  // Single flight across daemons (cache/cached_bake.h): a bake holds its key's lease in Redis
  // with this expiry, renewed while it runs; the other daemons asked for the key wait for its
  // result. A daemon that dies loses its leases within this time. 0 = no single flight.
  double redis_lease_seconds = 10;
};

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Applies the keys of a JSON object to `config`. Throws ConfigError naming `source` and the key.
void ApplyConfigJson(const nlohmann::json& json, ServeConfig& config, const std::string& source);
// Reads and applies a JSON config file. Throws ConfigError.
void ApplyConfigFile(const std::string& path, ServeConfig& config);
// Applies the PROBEBAKED_<KEY> variables of `environment` (a null-terminated "NAME=value" array,
// e.g. environ): KEY is a config key in upper case (PROBEBAKED_CACHE_DIR); a list is
// comma-separated, a boolean true or false. Applied after the file and before the flags. An
// unknown PROBEBAKED_ variable or a bad value is a ConfigError naming the variable.
void ApplyConfigEnvironment(ServeConfig& config, const char* const* environment);
std::string EnvironmentName(const std::string& key);
// Range checks across fields. Throws ConfigError naming the key.
void CheckConfig(const ServeConfig& config);

// Adds one flag per config key to `command`. After parsing, `apply(config)` copies the values of
// the flags that were given onto `config`.
std::function<void(ServeConfig&)> AddServeFlags(CLI::App& command);

}  // namespace probebake::daemon
