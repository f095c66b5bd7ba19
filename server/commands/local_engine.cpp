#include "commands/local_engine.h"

#include <cstdio>

#include "cache/device_identity_cache.h"
#include "engine/base/errors.h"
#include "service/engine_context.h"

namespace probebake::commands {

LocalEngine::LocalEngine(LocalEngineOptions options)
    : options_(std::move(options)), config_(engine::opencl::WithEnvironment(options_.opencl)) {
  if (!options_.no_opencl && options_.record_identity && !options_.cache_dir.empty())
    fingerprint_ = cache::DeviceFingerprint(config_);
}

LocalEngine::~LocalEngine() = default;

std::optional<engine::EngineIdentity> LocalEngine::KnownIdentity() {
  if (context_) return context_->identity;
  if (fingerprint_.empty()) return std::nullopt;
  return cache::RecordedIdentity(options_.cache_dir, fingerprint_);
}

engine::EngineContext& LocalEngine::Open() {
  if (context_) return *context_;
  if (!options_.no_opencl) {
    try {
      runtime_ = std::make_unique<engine::opencl::Runtime>(config_);
    } catch (const engine::EngineError& e) {
      if (!config_.platform.empty() || !config_.device.empty()) throw;
      if (!options_.quiet) {
        std::fprintf(stderr, "probebaked: no OpenCL device, baking with the CPU reference: %s\n",
                     e.what());
      }
    }
  }
  executor_ = std::make_unique<engine::Executor>(options_.threads);
  context_ = std::make_unique<engine::EngineContext>(
      service::MakeEngineContext(*executor_, runtime_.get()));
  if (runtime_ && !fingerprint_.empty())
    cache::RecordIdentity(options_.cache_dir, fingerprint_, context_->identity);
  return *context_;
}

}  // namespace probebake::commands
