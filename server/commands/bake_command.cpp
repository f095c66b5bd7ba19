#include "commands/bake_command.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cache/cached_bake.h"
#include "commands/probe_files.h"
#include "contract/output_folder.h"
#include "engine/base/errors.h"
#include "engine/base/output_files.h"
#include "probebake/v1/spec.pb.h"
#include "service/exit_codes.h"
#include "service/spec_convert.h"

namespace probebake::commands {

namespace fs = std::filesystem;
using engine::EngineError;

namespace {

class StderrProgress final : public engine::JobControl {
 public:
  explicit StderrProgress(bool quiet) : quiet_(quiet) {}
  void Progress(std::string_view name, int stage, int stages, double fraction) override {
    if (quiet_ || fraction != 0.0) return;
    std::fprintf(stderr, "probebaked: stage %d/%d %.*s\n", stage, stages,
                 static_cast<int>(name.size()), name.data());
  }
  void Check() override {}

 private:
  bool quiet_;
};

}  // namespace

LocalEngineOptions EngineOptionsOf(const BakeCommandOptions& o) {
  LocalEngineOptions e;
  e.threads = o.threads;
  e.opencl = o.opencl;
  e.no_opencl = o.no_opencl;
  e.record_identity = o.device_cache && !o.no_cache;
  e.cache_dir = o.no_cache            ? std::string()
                : o.cache_dir.empty() ? cache::DefaultCacheDir()
                                      : o.cache_dir;
  e.quiet = o.quiet;
  return e;
}

std::unique_ptr<cache::ResultCache> OpenResultCache(const BakeCommandOptions& o) {
  if (o.no_cache) return nullptr;
  const std::string dir = o.cache_dir.empty() ? cache::DefaultCacheDir() : o.cache_dir;
  try {
    return std::make_unique<cache::ResultCache>(dir, o.cache_max_bytes);
  } catch (const EngineError& e) {
    // The cache is an optimisation: without it the bake still runs.
    std::fprintf(stderr, "probebaked: warning: baking without the result cache: %s\n", e.what());
    return nullptr;
  }
}

void PublishOutputs(const std::string& dir, const std::vector<cache::CachedFile>& files) {
  try {
    contract::PublishOutputFolder(dir, [&](const std::string& tmp) {
      for (const cache::CachedFile& f : files) engine::WriteFileBytes(tmp + "/" + f.path, *f.bytes);
    });
  } catch (const contract::OutputFolderError& e) {
    throw EngineError(engine::ErrorCode::kIo, e.what());
  }
}

int RunBakeCommand(const BakeCommandOptions& options, const v1::BakeSpec* spec) {
  const auto t0 = std::chrono::steady_clock::now();
  try {
    cache::CachedBakeRequest request;
    request.job = service::ToEngineJob(
        spec ? *spec : service::ParseSpecJson(ReadInputText(options.spec, "the spec")));
    request.probe = ReadProbeFiles(options.probe, request.job.input, options.limits);
    request.probe_name = options.probe;
    request.limits = options.limits;
    request.cost_limits = options.cost_limits;
    const std::unique_ptr<cache::ResultCache> results = OpenResultCache(options);
    LocalEngine engine(EngineOptionsOf(options));
    cache::CachedBake bake(results.get(), nullptr);
    StderrProgress control(options.quiet);
    const cache::CachedBakeResult r = bake.Run(std::move(request), engine, control);
    PublishOutputs(options.out, r.outputs);
    for (const std::string& w : r.warnings)
      std::fprintf(stderr, "probebaked: warning: %s\n", w.c_str());
    if (!options.quiet) {
      // From reading the spec to the published folder (process start-up not included).
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (r.cache_hit) {
        std::fprintf(stderr, "probebaked: cache hit %s (%.1f ms)\n", r.key.c_str(), ms);
      } else {
        std::fprintf(stderr, "probebaked: baked in %.1f ms\n", ms);
      }
    }
    std::cout << fs::absolute(options.out).lexically_normal().string() << "/manifest.json\n";
    return service::kExitOk;
  } catch (const EngineError& e) {
    std::fprintf(stderr, "probebaked: error [%s]: %s\n",
                 std::string(engine::ErrorCodeName(e.code())).c_str(), e.what());
    return service::ExitCodeFor(e.code());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "probebaked: internal error: %s\n", e.what());
    return service::kExitInternal;
  }
}

}  // namespace probebake::commands
