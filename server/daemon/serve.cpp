#include "daemon/serve.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/security/server_credentials.h>
#include <grpcpp/security/tls_certificate_provider.h>
#include <grpcpp/security/tls_credentials_options.h>
#include <prometheus/exposer.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>
#include <vector>

#include "cache/memory_blob_store.h"
#include "cache/redis_tier.h"
#include "cache/result_cache.h"
#include "contract/user_paths.h"
#include "daemon/process.h"
#include "engine/base/errors.h"
#include "engine/opencl/filters.h"
#include "engine/opencl/kernel_sources.h"
#include "engine/opencl/runtime.h"
#include "service/engine_context.h"
#include "service/exit_codes.h"
#include "service/grpc_service.h"
#include "service/job_runner.h"
#include "service/logger.h"
#include "service/metrics.h"
#include "service/scheduler.h"
#include "service/spec_convert.h"

extern char** environ;

namespace probebake::daemon {

namespace {

namespace fs = std::filesystem;
using service::Logger;

constexpr const char* kServiceName = "probebake.v1.ProbeBake";

// One bake slot: a worker pool and the engine context that runs on it (the OpenCL runtime, if
// any, is the process's and shared: it is thread-safe, and each bake makes its own queues).
struct BakeSlot {
  BakeSlot(unsigned threads, engine::opencl::Runtime* opencl)
      : executor(threads), context(service::MakeEngineContext(executor, opencl)) {}
  engine::Executor executor;
  engine::EngineContext context;
};

Logger MakeLogger(const ServeConfig& config) {
  Logger::Level level = Logger::Level::kInfo;
  Logger::ParseLevel(config.log_level, &level);
  return Logger(config.log_format == "json" ? Logger::Format::kJson : Logger::Format::kText, level);
}

// Where blobs live: in memory, or in the disk cache (with its result cache and optional shared
// tier). Members are destroyed in reverse order: the shared tier before the cache whose counters
// it uses.
struct Stores {
  std::unique_ptr<cache::MemoryBlobStore> memory;
  std::unique_ptr<cache::ResultCache> results;
  std::unique_ptr<cache::RedisTier> shared;
  cache::BlobStore* blobs = nullptr;
};

cache::RedisTierOptions RedisOptionsOf(const ServeConfig& config) {
  cache::RedisTierOptions redis;
  redis.address = config.redis;
  redis.max_blob_bytes = config.redis_max_blob_bytes;
  redis.queue = config.redis_queue;
  redis.timeout = std::chrono::milliseconds(config.redis_timeout_ms);
  redis.ttl_seconds = config.redis_ttl_seconds;
  redis.lease = std::chrono::milliseconds(static_cast<std::int64_t>(config.redis_lease_seconds * 1000));
  return redis;
}

Stores OpenStores(const ServeConfig& config, Logger& logger) {
  Stores s;
  if (config.cache_dir.empty()) {
    s.memory = std::make_unique<cache::MemoryBlobStore>(config.memory_store_bytes);
    s.blobs = s.memory.get();
    return s;
  }
  try {
    s.results = std::make_unique<cache::ResultCache>(config.cache_dir, config.cache_max_bytes);
  } catch (const engine::EngineError& e) {
    if (!config.cache_optional) throw;
    logger.Warn("the cache folder cannot be opened: serving from memory, without a result cache",
                {{"cache_dir", config.cache_dir}, {"error", e.what()}});
    s.memory = std::make_unique<cache::MemoryBlobStore>(config.memory_store_bytes);
    s.blobs = s.memory.get();
    return s;
  }
  s.blobs = &s.results->blobs();
  if (!config.redis.empty()) {
    // hiredis writes with write(2): a Redis that went away must be an error, not SIGPIPE.
    ::signal(SIGPIPE, SIG_IGN);
    s.shared = std::make_unique<cache::RedisTier>(
        RedisOptionsOf(config), s.results->counters(),
        [&logger](bool warning, const std::string& message, const std::string& detail) {
          if (warning) {
            logger.Warn(message, {{"detail", detail}});
          } else {
            logger.Info(message, {{"detail", detail}});
          }
        });
    s.results->SetSharedTier(s.shared.get());
  }
  return s;
}

// The OpenCL device; null (CPU reference) when there is none and none was asked for by name. Its
// kernels are built by WarmDevice, beside serving.
std::unique_ptr<engine::opencl::Runtime> OpenDevice(const ServeConfig& config, Logger& logger) {
  if (config.no_opencl) return nullptr;
  engine::opencl::RuntimeConfig cl;
  cl.platform = config.cl_platform;
  cl.device = config.cl_device;
  cl.cache_dir = !config.cl_cache_dir.empty() ? config.cl_cache_dir
                 : !config.cache_dir.empty()  ? config.cache_dir + "/pocl"
                                              : "";
  cl = engine::opencl::WithEnvironment(cl);
  try {
    auto opencl = std::make_unique<engine::opencl::Runtime>(cl);
    logger.Info("opencl ready", {{"device", opencl->device_name()},
                                 {"driver", opencl->driver_version()},
                                 {"init_ms", opencl->init_ms()}});
    return opencl;
  } catch (const engine::EngineError& e) {
    if (!cl.platform.empty() || !cl.device.empty()) throw;
    logger.Warn("no OpenCL device: baking with the CPU reference", {{"error", e.what()}});
    return nullptr;
  }
}

// Builds and first-launches every kernel on a thread of its own while the daemon already serves
// (a cold PoCL cache takes seconds: on a machine that never ran probebake the first job would
// otherwise wait for kernels it does not use). The bake kernels come first (WarmUp, which also
// pays PoCL's per-launch compilation), then the rest; a job that needs a program before this
// thread reaches it builds it itself (Runtime::ProgramFor, one build per program).
std::jthread WarmDevice(engine::opencl::Runtime* opencl, Logger& logger) {
  if (!opencl) return {};
  return std::jthread([opencl, &logger](std::stop_token stop) {
    try {
      engine::Executor executor(1);
      const double warm_ms = engine::opencl::WarmUp(*opencl, executor);
      // The other kernels (previews) at a lower priority: they must not slow a running bake. A
      // shutdown stops between programs.
      ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 10);
      for (const engine::KernelSource& k : engine::EmbeddedKernelSources()) {
        if (stop.stop_requested()) return;
        if (k.name.ends_with(".cl")) opencl->ProgramFor(k.name.substr(0, k.name.size() - 3));
      }
      double build_ms = 0;
      for (const auto& b : opencl->build_records()) build_ms += b.build_ms;
      logger.Info("opencl kernels ready", {{"build_ms", build_ms}, {"warm_ms", warm_ms}});
    } catch (const std::exception& e) {
      logger.Warn("opencl kernel warm-up failed (jobs build what they need)",
                  {{"error", e.what()}});
    }
  });
}

service::ServiceInfo InfoFor(const ServeConfig& config, const std::string& version,
                             const engine::EngineIdentity& identity, bool opencl, unsigned threads,
                             const engine::LoadLimits& limits,
                             const engine::CostLimits& cost_limits) {
  service::ServiceInfo info;
  info.version = version;
  info.engine_version = identity.engine_version;
  info.kernel_digest = std::string(engine::EmbeddedKernelSetDigest());
  info.device = identity.device.empty()
                    ? "cpu (float64 reference, " + std::to_string(threads) + " threads per bake)"
                    : identity.device;
  info.driver = identity.driver;
  // Every profile the spec accepts (the specular list holds the irradiance one) that this
  // server can run.
  for (const engine::Profile p : service::SpecularProfiles()) {
    if (opencl || !engine::NeedsOpenCl(p)) info.profiles.emplace_back(engine::ProfileName(p));
  }
  info.max_blob_bytes = config.max_blob_bytes;
  info.uploads = service::UploadLimitOptions{config.max_upload_buffer_bytes,
                                             config.max_uploads_per_client,
                                             config.upload_idle_seconds};
  info.limits = limits;
  info.tokens_file = config.auth_tokens_file;
  info.cost_limits = cost_limits;
  info.opencl = opencl;
  return info;
}

// The credentials of the TCP listeners: TLS with the certificate and key files (re-read when they
// change, checked every 10 s), requiring and verifying a client certificate against
// tls_client_ca_file when it is set (mutual TLS); plaintext without tls_cert_file. Unix sockets
// are always plaintext: their file permissions admit only their owner.
std::shared_ptr<grpc::ServerCredentials> TcpCredentials(const ServeConfig& config) {
  if (config.tls_cert_file.empty()) return grpc::InsecureServerCredentials();
  auto provider = std::make_shared<grpc::experimental::FileWatcherCertificateProvider>(
      config.tls_key_file, config.tls_cert_file, config.tls_client_ca_file, 10);
  grpc::experimental::TlsServerCredentialsOptions options(provider);
  options.watch_identity_key_cert_pairs();
  if (!config.tls_client_ca_file.empty()) {
    options.watch_root_certs();
    options.set_cert_request_type(GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY);
  } else {
    options.set_cert_request_type(GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  }
  return grpc::experimental::TlsServerCredentials(options);
}

// Starts the gRPC server on every address; fills `bound` with them ("HOST:0" with the port
// picked). Null when an address cannot be bound.
std::unique_ptr<grpc::Server> StartServer(const ServeConfig& config, grpc::Service& service,
                                          Logger& logger, std::vector<std::string>& bound) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  std::vector<int> ports(config.listen.size(), 0);
  const std::shared_ptr<grpc::ServerCredentials> tcp = TcpCredentials(config);
  for (std::size_t i = 0; i < config.listen.size(); ++i) {
    const bool unix_socket = config.listen[i].rfind("unix:", 0) == 0;
    builder.AddListeningPort(config.listen[i],
                             unix_socket ? grpc::InsecureServerCredentials() : tcp, &ports[i]);
  }
  builder.RegisterService(&service);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (!server) {
    logger.Error("cannot listen", {{"listen", config.listen}});
    return nullptr;
  }
  for (std::size_t i = 0; i < config.listen.size(); ++i) {
    const std::string& a = config.listen[i];
    if (a.rfind("unix:", 0) == 0) {
      bound.push_back(a);
    } else if (ports[i] == 0) {
      logger.Error("cannot listen", {{"address", a}});
      server->Shutdown();
      return nullptr;
    } else {
      bound.push_back(a.substr(0, a.rfind(':') + 1) + std::to_string(ports[i]));
    }
  }
  server->GetHealthCheckService()->SetServingStatus(kServiceName, true);
  server->GetHealthCheckService()->SetServingStatus("", true);
  return server;
}

// Serves until SIGTERM / SIGINT, or until idle for idle_exit_seconds; returns why it stopped.
std::string ServeUntilStopped(const ServeConfig& config, service::Scheduler& scheduler,
                              service::ProbeBakeService& service,
                              service::ActivityClock& activity, service::Logger& logger) {
  const auto idle_limit = std::chrono::duration_cast<service::Clock::duration>(
      std::chrono::duration<double>(config.idle_exit_seconds));
  for (;;) {
    if (const int sig = WaitForShutdownSignal(std::chrono::milliseconds(100))) {
      return sig == SIGTERM ? "SIGTERM" : "SIGINT";
    }
    scheduler.Tick();
    if (const std::string error = service.ReloadTokens(); !error.empty()) {
      logger.Error("token file not reloaded: the previous tokens stay", {{"error", error}});
    }
    if (const int ended = service.ExpireIdleUploads(); ended > 0) {
      logger.Info("idle uploads ended", {{"streams", ended},
                                         {"idle_seconds", config.upload_idle_seconds}});
    }
    if (config.idle_exit_seconds > 0 && scheduler.queued() == 0 && scheduler.running() == 0 &&
        service::Clock::now() - activity.last() > idle_limit) {
      return "idle";
    }
  }
}

// Graceful shutdown (a drain): NOT_SERVING, refuse new jobs and hand the queued ones back
// (UNAVAILABLE: a client retries them elsewhere), let running ones finish within the grace period,
// then cancel them (handed back too); serve the downloads of the jobs just finished until no
// GetBlob has been active for kFetchQuiet (within the grace period); let the streams deliver their
// last events; stop.
void ShutDown(const ServeConfig& config, grpc::Server& server, service::Scheduler& scheduler,
              service::ProbeBakeService& service, Logger& logger, const std::string& reason) {
  constexpr auto kFetchQuiet = std::chrono::milliseconds(1000);
  logger.Info("shutting down", {{"reason", reason},
                                {"running", scheduler.running()},
                                {"grace_seconds", config.shutdown_grace_seconds}});
  server.GetHealthCheckService()->SetServingStatus(false);
  scheduler.StopAccepting();
  const auto grace = std::chrono::duration_cast<service::Clock::duration>(
      std::chrono::duration<double>(config.shutdown_grace_seconds));
  const auto end_of_grace = service::Clock::now() + grace;
  if (!scheduler.WaitIdle(end_of_grace)) {
    logger.Warn("grace period over: cancelling running jobs", {{"running", scheduler.running()}});
    scheduler.CancelRunning(service::CancelReason::kShutdown);
    scheduler.WaitIdle(service::Clock::now() + std::chrono::seconds(60));
  }
  // A client that got its Done event fetches the outputs next, in calls of their own.
  const auto finished = service::Clock::now();
  while (reason != "idle" && service::Clock::now() < end_of_grace &&
         service::Clock::now() - std::max(service.last_fetch(), finished) < kFetchQuiet) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  server.Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  server.Wait();
  scheduler.Stop();
}

}  // namespace

int Serve(ServeConfig config, const std::string& version) {
  Logger logger = MakeLogger(config);
  try {
    if (config.listen.empty()) config.listen.push_back("unix:" + contract::LocalSocketPath());
    // Keep two daemons off one unix socket (the second would unlink the first's socket).
    std::vector<std::unique_ptr<SocketLock>> locks;
    for (const std::string& a : config.listen)
      if (a.rfind("unix:", 0) == 0) locks.push_back(std::make_unique<SocketLock>(a.substr(5)));

    if (!config.work_dir.empty()) {
      logger.Warn("work_dir is no longer used: bakes stay in memory until they are stored",
                  {{"work_dir", config.work_dir}});
    }
    Stores stores = OpenStores(config, logger);
    auto registry = std::make_shared<prometheus::Registry>();
    service::ServiceMetrics metrics(registry);
    std::unique_ptr<prometheus::Exposer> exposer;
    int metrics_port = 0;
    if (!config.metrics_listen.empty()) {
      exposer = std::make_unique<prometheus::Exposer>(config.metrics_listen, 1);
      exposer->RegisterCollectable(registry);
      const auto ports = exposer->GetListeningPorts();
      if (!ports.empty()) metrics_port = ports.front();
    }
    std::shared_ptr<service::CacheMetrics> cache_metrics;
    if (stores.results && exposer) {
      cache_metrics = std::make_shared<service::CacheMetrics>(stores.results->counters());
      exposer->RegisterCollectable(cache_metrics);
    }

    const std::unique_ptr<engine::opencl::Runtime> opencl = OpenDevice(config, logger);
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    const unsigned threads = config.threads_per_bake > 0 ? config.threads_per_bake : cores;
    std::vector<std::unique_ptr<BakeSlot>> slots;
    std::vector<engine::EngineContext*> contexts;
    for (std::uint32_t i = 0; i < config.max_concurrent_bakes; ++i) {
      slots.push_back(std::make_unique<BakeSlot>(threads, opencl.get()));
      contexts.push_back(&slots.back()->context);
    }

    engine::LoadLimits limits;
    limits.max_file_bytes = config.max_blob_bytes;
    limits.max_pixels = config.max_pixels;
    service::ActivityClock activity;
    const engine::CostLimits cost_limits{config.max_job_bytes, config.max_job_work_seconds};
    service::BakeJobRunner runner(*stores.blobs, limits, metrics, logger, stores.results.get());
    service::Scheduler scheduler(
        service::SchedulerOptions{config.max_queued_jobs, config.max_job_seconds,
                                  config.job_retention_seconds, config.max_jobs_per_client},
        contexts, runner, metrics, logger, activity);
    service::ProbeBakeService service(InfoFor(config, version, slots.front()->context.identity,
                                              opencl != nullptr, threads, limits, cost_limits),
                                      *stores.blobs, scheduler, metrics, logger, activity);

    std::vector<std::string> bound;
    const std::unique_ptr<grpc::Server> server = StartServer(config, service, logger, bound);
    if (!server) return service::kExitUnavailable;
    // Stopped and joined before the device goes (declared after it).
    std::jthread warm = WarmDevice(opencl.get(), logger);
    for (const std::string& a : bound) {
      const bool loopback = a.rfind("127.", 0) == 0 || a.rfind("localhost:", 0) == 0 ||
                            a.rfind("[::1]", 0) == 0 || a.rfind("unix:", 0) == 0;
      if (!config.auth_tokens_file.empty() && config.tls_cert_file.empty() && !loopback) {
        logger.Warn("bearer tokens travel in plaintext on this listener: set tls_cert_file",
                    {{"address", a}});
      }
    }
    logger.Info("serving", {{"listen", bound},
                            {"metrics_port", metrics_port},
                            {"bakes", config.max_concurrent_bakes},
                            {"threads_per_bake", threads},
                            {"max_queued_jobs", config.max_queued_jobs},
                            {"store", config.cache_dir.empty() ? "memory" : config.cache_dir},
                            {"redis", config.redis}});
    if (!config.ready_file.empty()) {
      WriteJsonFileAtomic(config.ready_file,
                          {{"pid", ::getpid()}, {"listen", bound}, {"metrics_port", metrics_port}});
    }

    const std::string reason = ServeUntilStopped(config, scheduler, service, activity, logger);
    ShutDown(config, *server, scheduler, service, logger, reason);
    std::error_code ec;
    for (const std::string& a : config.listen)
      if (a.rfind("unix:", 0) == 0) fs::remove(a.substr(5), ec);
    if (!config.ready_file.empty()) fs::remove(config.ready_file, ec);
    logger.Info("stopped", {{"reason", reason}});
    return service::kExitOk;
  } catch (const std::exception& e) {
    logger.Error("cannot serve", {{"error", e.what()}});
    return service::kExitUnavailable;
  }
}

commands::Subcommand AddServeCommand(CLI::App& app, const std::string& version) {
  CLI::App* cmd = app.add_subcommand(
      "serve", "Serve probebake.v1.ProbeBake over gRPC (config file keys = flag names with _)");
  auto config_file = std::make_shared<std::string>();
  cmd->add_option("--config", *config_file, "JSON config file (flags override it)");
  const auto apply_flags = AddServeFlags(*cmd);
  return {cmd, [config_file, apply_flags, version] {
            // Every thread inherits the mask, and the daemon takes SIGTERM / SIGINT synchronously
            // (process.h).
            BlockShutdownSignals();
            ServeConfig config;
            try {
              if (!config_file->empty()) ApplyConfigFile(*config_file, config);
              ApplyConfigEnvironment(config, environ);
              apply_flags(config);
              CheckConfig(config);
            } catch (const ConfigError& e) {
              std::fprintf(stderr, "probebaked serve: %s\n", e.what());
              return int{service::kExitUsage};
            }
            return Serve(std::move(config), version);
          }};
}

}  // namespace probebake::daemon
