// probebaked: the composition root. Subcommands: `bake` (one bake in-process), `serve` (the gRPC
// daemon) and `validate` (the checks of a bake, without baking). Everything the daemon runs on is
// created here and passed in.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <prometheus/exposer.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "cache/disk_blob_store.h"
#include "cache/memory_blob_store.h"
#include "cache/redis_tier.h"
#include "cache/result_cache.h"
#include "engine/bake.h"
#include "engine/errors.h"
#include "engine/executor.h"
#include "engine/job.h"
#include "engine/kernel_sources.h"
#include "engine/opencl/runtime.h"
#include "service/bake_command.h"
#include "service/daemon.h"
#include "service/engine_context.h"
#include "service/exit_codes.h"
#include "service/grpc_service.h"
#include "service/job_runner.h"
#include "service/logger.h"
#include "service/metrics.h"
#include "service/scheduler.h"
#include "service/serve_config.h"
#include "service/cache_command.h"
#include "service/validate_command.h"
#include "service/batch_command.h"
#include "service/plan_command.h"
#include "service/preview_command.h"

#ifndef PROBEBAKE_VERSION
#define PROBEBAKE_VERSION "0.0.0"
#endif

namespace {

using namespace probebake;
namespace fs = std::filesystem;

constexpr const char* kServiceName = "probebake.v1.ProbeBake";

// One bake slot: a worker pool and the engine context that runs on it (the OpenCL runtime, if
// any, is the process's and shared: it is thread-safe, and each bake makes its own queues).
struct BakeSlot {
  BakeSlot(unsigned threads, engine::opencl::Runtime* opencl)
      : executor(threads), context(service::MakeEngineContext(executor, opencl)) {}
  engine::Executor executor;
  engine::EngineContext context;
};

// "HOST:0" with the port the server picked.
std::string WithPort(const std::string& address, int port) {
  const auto colon = address.rfind(':');
  return address.substr(0, colon + 1) + std::to_string(port);
}

// A private work folder under `base`; folders of daemons that no longer run are removed.
fs::path MakeWorkDir(const fs::path& base) {
  std::error_code ec;
  fs::create_directories(base, ec);
  for (const auto& entry : fs::directory_iterator(base, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("probebaked-", 0) != 0) continue;
    const long pid = std::strtol(name.c_str() + 11, nullptr, 10);
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      fs::remove_all(entry.path(), ec);
    }
  }
  std::random_device rd;
  const fs::path dir =
      base / ("probebaked-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
  fs::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error(dir.string() + ": cannot create the work folder: " + ec.message());
  return dir;
}

int Serve(service::ServeConfig config) {
  service::Logger::Level level = service::Logger::Level::kInfo;
  service::Logger::ParseLevel(config.log_level, &level);
  service::Logger logger(
      config.log_format == "json" ? service::Logger::Format::kJson : service::Logger::Format::kText,
      level);
  try {
    if (config.listen.empty()) config.listen.push_back("unix:" + service::LocalSocketPath());

    // Keep two daemons off one unix socket (the second would unlink the first's socket).
    std::vector<std::unique_ptr<service::SocketLock>> locks;
    for (const std::string& a : config.listen)
      if (a.rfind("unix:", 0) == 0)
        locks.push_back(std::make_unique<service::SocketLock>(a.substr(5)));

    std::unique_ptr<cache::MemoryBlobStore> memory_store;
    std::unique_ptr<cache::ResultCache> results;
    cache::BlobStore* store = nullptr;
    if (config.cache_dir.empty()) {
      memory_store = std::make_unique<cache::MemoryBlobStore>(config.memory_store_bytes);
      store = memory_store.get();
    } else {
      results = std::make_unique<cache::ResultCache>(config.cache_dir, config.cache_max_bytes);
      store = &results->blobs();
    }
    // The shared tier (destroyed before `results`, whose counters it uses).
    std::unique_ptr<cache::RedisTier> shared_tier;
    if (results && !config.redis.empty()) {
      // hiredis writes with write(2): a Redis that went away must be an error, not SIGPIPE.
      ::signal(SIGPIPE, SIG_IGN);
      cache::RedisTierOptions redis;
      redis.address = config.redis;
      redis.max_blob_bytes = config.redis_max_blob_bytes;
      redis.queue = config.redis_queue;
      redis.timeout = std::chrono::milliseconds(config.redis_timeout_ms);
      redis.ttl_seconds = config.redis_ttl_seconds;
      shared_tier = std::make_unique<cache::RedisTier>(
          redis, results->counters(),
          [&logger](bool warning, const std::string& message, const std::string& detail) {
            if (warning) {
              logger.Warn(message, {{"detail", detail}});
            } else {
              logger.Info(message, {{"detail", detail}});
            }
          });
      results->SetSharedTier(shared_tier.get());
    }
    const fs::path work_dir =
        MakeWorkDir(!config.work_dir.empty()    ? fs::path(config.work_dir)
                    : !config.cache_dir.empty() ? fs::path(config.cache_dir) / "work"
                                                : fs::temp_directory_path());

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

    // The OpenCL device, with every kernel built now so the first job does not pay for it.
    std::unique_ptr<engine::opencl::Runtime> opencl;
    if (!config.no_opencl) {
      engine::opencl::RuntimeConfig cl;
      cl.platform = config.cl_platform;
      cl.device = config.cl_device;
      cl.cache_dir = !config.cl_cache_dir.empty() ? config.cl_cache_dir
                     : !config.cache_dir.empty()  ? config.cache_dir + "/pocl"
                                                  : "";
      cl = engine::opencl::WithEnvironment(cl);
      try {
        opencl = std::make_unique<engine::opencl::Runtime>(cl);
        double build_ms = 0;
        for (const auto& b : opencl->BuildAll()) build_ms += b.build_ms;
        logger.Info("opencl ready", {{"device", opencl->device_name()},
                                     {"driver", opencl->driver_version()},
                                     {"init_ms", opencl->init_ms()},
                                     {"build_ms", build_ms}});
      } catch (const engine::EngineError& e) {
        // A device asked for by name must exist; with none asked for, bake on the CPU.
        if (!cl.platform.empty() || !cl.device.empty()) throw;
        opencl.reset();
        logger.Warn("no OpenCL device: baking with the CPU reference", {{"error", e.what()}});
      }
    }

    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    const unsigned threads = config.threads_per_bake > 0
                                 ? config.threads_per_bake
                                 : std::max(1u, cores / config.max_concurrent_bakes);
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
    std::shared_ptr<service::CacheMetrics> cache_metrics;
    if (results && exposer) {
      cache_metrics = std::make_shared<service::CacheMetrics>(results->counters());
      exposer->RegisterCollectable(cache_metrics);
    }
    service::BakeJobRunner runner(*store, work_dir, limits, metrics, logger, results.get());
    service::Scheduler scheduler(
        service::SchedulerOptions{config.max_queued_jobs, config.max_job_seconds,
                                  config.job_retention_seconds},
        contexts, runner, metrics, logger, activity);

    service::ServiceInfo info;
    info.version = PROBEBAKE_VERSION;
    info.engine_version = slots.front()->context.identity.engine_version;
    info.kernel_digest = std::string(engine::EmbeddedKernelSetDigest());
    info.device = slots.front()->context.identity.device.empty()
                      ? "cpu (float64 reference, " + std::to_string(threads) + " threads per bake)"
                      : slots.front()->context.identity.device;
    info.driver = slots.front()->context.identity.driver;
    info.profiles = {std::string(engine::ProfileName(engine::Profile::kReference))};
    if (opencl) {
      info.profiles.emplace_back(engine::ProfileName(engine::Profile::kHierarchical));
      info.profiles.emplace_back(engine::ProfileName(engine::Profile::kBruteForce));
    }
    info.max_blob_bytes = config.max_blob_bytes;
    info.limits = limits;
    service::ProbeBakeService service(info, *store, scheduler, metrics, logger, activity);

    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    grpc::ServerBuilder builder;
    std::vector<int> ports(config.listen.size(), 0);
    for (std::size_t i = 0; i < config.listen.size(); ++i) {
      builder.AddListeningPort(config.listen[i], grpc::InsecureServerCredentials(), &ports[i]);
    }
    builder.RegisterService(&service);
    std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
    if (!server) {
      logger.Error("cannot listen", {{"listen", config.listen}});
      return service::kExitUnavailable;
    }
    std::vector<std::string> bound;
    for (std::size_t i = 0; i < config.listen.size(); ++i) {
      const std::string& a = config.listen[i];
      if (a.rfind("unix:", 0) == 0) {
        bound.push_back(a);
      } else if (ports[i] == 0) {
        logger.Error("cannot listen", {{"address", a}});
        server->Shutdown();
        return service::kExitUnavailable;
      } else {
        bound.push_back(WithPort(a, ports[i]));
      }
    }
    server->GetHealthCheckService()->SetServingStatus(kServiceName, true);
    server->GetHealthCheckService()->SetServingStatus("", true);
    logger.Info("serving", {{"listen", bound},
                            {"metrics_port", metrics_port},
                            {"bakes", config.max_concurrent_bakes},
                            {"threads_per_bake", threads},
                            {"max_queued_jobs", config.max_queued_jobs},
                            {"store", config.cache_dir.empty() ? "memory" : config.cache_dir},
                            {"redis", config.redis}});
    if (!config.ready_file.empty()) {
      service::WriteJsonFileAtomic(
          config.ready_file,
          {{"pid", ::getpid()}, {"listen", bound}, {"metrics_port", metrics_port}});
    }

    // Serve until SIGTERM / SIGINT, or until idle for idle_exit_seconds.
    const auto idle_limit = std::chrono::duration_cast<service::Clock::duration>(
        std::chrono::duration<double>(config.idle_exit_seconds));
    std::string reason;
    for (;;) {
      if (const int sig = service::WaitForShutdownSignal(std::chrono::milliseconds(100))) {
        reason = sig == SIGTERM ? "SIGTERM" : "SIGINT";
        break;
      }
      scheduler.Tick();
      if (config.idle_exit_seconds > 0 && scheduler.queued() == 0 && scheduler.running() == 0 &&
          service::Clock::now() - activity.last() > idle_limit) {
        reason = "idle";
        break;
      }
    }

    // Graceful shutdown: NOT_SERVING, refuse new jobs, let running ones finish within the grace
    // period, then cancel them, let the streams deliver their last events, stop.
    logger.Info("shutting down", {{"reason", reason},
                                  {"running", scheduler.running()},
                                  {"grace_seconds", config.shutdown_grace_seconds}});
    server->GetHealthCheckService()->SetServingStatus(false);
    scheduler.StopAccepting();
    const auto grace = std::chrono::duration_cast<service::Clock::duration>(
        std::chrono::duration<double>(config.shutdown_grace_seconds));
    if (!scheduler.WaitIdle(service::Clock::now() + grace)) {
      logger.Warn("grace period over: cancelling running jobs", {{"running", scheduler.running()}});
      scheduler.CancelRunning(service::CancelReason::kShutdown);
      scheduler.WaitIdle(service::Clock::now() + std::chrono::seconds(60));
    }
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
    server->Wait();
    scheduler.Stop();
    std::error_code ec;
    fs::remove_all(work_dir, ec);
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

}  // namespace

int main(int argc, char** argv) {
  using namespace probebake;
  CLI::App app{"probebaked: image-based lighting baker"};
  app.require_subcommand(1);

  service::BakeCommandOptions bake;
  CLI::App* bake_cmd = app.add_subcommand("bake", "Bake one probe in-process (no network)");
  // PROBE and --spec are required unless --batch names them all (checked after parsing).
  bake_cmd->add_option("probe", bake.probe, "Probe file (EXR/HDR), or a folder of six faces");
  bake_cmd->add_option("--spec", bake.spec, "Job spec (JSON)");
  service::BatchCommandOptions batch;  // service/batch_command.h
  bake_cmd->add_option("--batch", batch.batch, "Batch file (JSON): one spec, many probes");
  bake_cmd->add_flag("--json", batch.json, "With --batch: JSON-lines events on stdout");
  bake_cmd->add_option("--out", bake.out, "Output folder")->required();
  bake_cmd->add_option("--threads", bake.threads, "Worker threads (0 = all cores)");
  bake_cmd->add_option("--max-file-bytes", bake.limits.max_file_bytes, "Largest probe file");
  bake_cmd->add_option("--max-pixels", bake.limits.max_pixels, "Largest probe in pixels");
  bake_cmd->add_flag("--quiet", bake.quiet, "No progress on stderr");
  bake_cmd->add_option("--cl-platform", bake.opencl.platform,
                       "OpenCL platform (name part or index)");
  bake_cmd->add_option("--cl-device", bake.opencl.device, "OpenCL device (name part or index)");
  bake_cmd->add_option("--cl-cache-dir", bake.opencl.cache_dir, "PoCL kernel cache directory");
  bake_cmd->add_flag("--no-opencl", bake.no_opencl, "CPU reference only");
  bake_cmd->add_option("--cache", bake.cache_dir,
                       "Local result cache folder (default $XDG_CACHE_HOME/probebake, else "
                       "~/.cache/probebake)");
  bake_cmd->add_option("--cache-max-bytes", bake.cache_max_bytes, "Byte cap of the local cache");
  bake_cmd->add_flag("--no-cache", bake.no_cache, "Neither read nor write the result cache");
  bake_cmd->add_flag("--no-device-cache{false}", bake.device_cache,
                     "Open the OpenCL device before the cache lookup instead of using the "
                     "device identity recorded in the cache folder");

  // `preview`: a bake with a preview section (service/preview_command.h); bake's options.
  service::BakeCommandOptions preview;
  CLI::App* preview_cmd = app.add_subcommand(
      "preview", "Bake with preview renders: baked vs brute-force spheres and the error");
  preview_cmd->add_option("probe", preview.probe, "Probe file (EXR/HDR), or a folder of six faces")
      ->required();
  preview_cmd->add_option("--spec", preview.spec,
                          "Job spec (JSON); \"preview\": {} is added if absent. Default: the "
                          "preview spec of docs/runtime.md");
  preview_cmd->add_option("--out", preview.out, "Output folder")->required();
  preview_cmd->add_option("--threads", preview.threads, "Worker threads (0 = all cores)");
  preview_cmd->add_flag("--quiet", preview.quiet, "No progress on stderr");
  preview_cmd->add_option("--cl-device", preview.opencl.device, "OpenCL device (name part or index)");
  preview_cmd->add_option("--cache", preview.cache_dir, "Cache folder");
  preview_cmd->add_flag("--no-cache", preview.no_cache, "Neither read nor write the result cache");

  service::CacheCommandOptions cache_opts;
  CLI::App* cache_cmd = app.add_subcommand(
      "cache", "The local result cache: stats, ls, verify (re-hash everything), gc");
  cache_cmd->add_option("action", cache_opts.action, "stats, ls, verify or gc")->required();
  cache_cmd->add_option("--cache", cache_opts.cache_dir,
                        "Cache folder (default $XDG_CACHE_HOME/probebake, else ~/.cache/probebake)");
  cache_cmd->add_flag("--json", cache_opts.json, "JSON output");
  cache_cmd->add_option("--max-bytes", cache_opts.max_bytes, "gc: evict down to this many bytes");

  service::ValidateCommandOptions validate;
  CLI::App* validate_cmd =
      app.add_subcommand("validate", "Check a spec, and a probe against it, without baking");
  validate_cmd->add_option("probe", validate.probe, "Probe file or folder of six faces (optional)");
  validate_cmd->add_option("--spec", validate.spec, "Job spec (JSON)")->required();
  validate_cmd->add_flag("--json", validate.json, "A JSON report on stdout");
  validate_cmd->add_option("--max-file-bytes", validate.limits.max_file_bytes,
                           "Largest probe file");
  validate_cmd->add_option("--max-pixels", validate.limits.max_pixels, "Largest probe in pixels");

  service::PlanCommandOptions plan;  // service/plan_command.h
  CLI::App* plan_cmd =
      app.add_subcommand("plan", "What a scene spec would bake (levels, sizes, bytes, time)");
  plan_cmd->add_option("spec", plan.spec, "Job spec with a scene section (JSON)")->required();
  plan_cmd->add_option("--probe", plan.probe, "Probe file or folder (for its face size)");
  plan_cmd->add_flag("--json", plan.json, "The plan as JSON on stdout");
  plan_cmd->add_flag("--no-opencl", plan.no_opencl, "Estimate times for the CPU reference");

  CLI::App* serve_cmd = app.add_subcommand(
      "serve", "Serve probebake.v1.ProbeBake over gRPC (config file keys = flag names with _)");
  std::string config_file;
  serve_cmd->add_option("--config", config_file, "JSON config file (flags override it)");
  const auto apply_flags = service::AddServeFlags(*serve_cmd);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : service::kExitUsage;
  }
  if (*bake_cmd && !batch.batch.empty()) {
    if (!bake.probe.empty() || !bake.spec.empty()) {
      std::fprintf(stderr, "probebaked bake: --batch names the probes and the spec; give neither "
                           "PROBE nor --spec with it\n");
      return service::kExitUsage;
    }
    batch.bake = bake;
    return service::RunBatchCommand(batch);
  }
  if (*bake_cmd && (bake.probe.empty() || bake.spec.empty())) {
    std::fprintf(stderr, "probebaked bake: PROBE and --spec are required (or --batch)\n");
    return service::kExitUsage;
  }
  if (*plan_cmd) return service::RunPlanCommand(plan);
  if (*bake_cmd) return service::RunBakeCommand(bake);
  if (*preview_cmd) {
    try {
      return service::RunPreviewCommand(preview);
    } catch (const engine::EngineError& e) {
      std::fprintf(stderr, "probebaked preview: %s\n", e.what());
      return service::ExitCodeFor(e.code());
    }
  }
  if (*validate_cmd) return service::RunValidateCommand(validate);
  if (*cache_cmd) return service::RunCacheCommand(cache_opts);
  if (*serve_cmd) {
    // Before any thread exists, so every thread inherits the mask and the daemon takes SIGTERM /
    // SIGINT synchronously (service/daemon.h).
    service::BlockShutdownSignals();
    service::ServeConfig config;
    try {
      if (!config_file.empty()) service::ApplyConfigFile(config_file, config);
      apply_flags(config);
      service::CheckConfig(config);
    } catch (const service::ConfigError& e) {
      std::fprintf(stderr, "probebaked serve: %s\n", e.what());
      return service::kExitUsage;
    }
    return Serve(std::move(config));
  }
  return service::kExitUsage;
}
