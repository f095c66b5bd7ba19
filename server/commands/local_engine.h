// The engine of a command that bakes in its own process (`probebaked bake`, `--batch`): a worker
// pool, the OpenCL device if there is one, and the device identity remembered in the cache folder
// (cache/device_identity_cache.h), so that a cache hit never starts OpenCL. The device is opened
// on the first miss and kept for every later bake of the process.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "cache/cached_bake.h"
#include "engine/base/executor.h"
#include "engine/opencl/runtime.h"
#include "engine/result/bake_result.h"

namespace probebake::commands {

struct LocalEngineOptions {
  unsigned threads = 0;                  // 0: one per core
  engine::opencl::RuntimeConfig opencl;  // PROBEBAKE_CL_* variables override it
  bool no_opencl = false;                // the CPU reference only
  // Where the device identity is recorded ("" or !record_identity: never recorded).
  std::string cache_dir;
  bool record_identity = true;
  bool quiet = false;  // no note on stderr when no OpenCL device is found
};

class LocalEngine final : public cache::BakeEngine {
 public:
  explicit LocalEngine(LocalEngineOptions options);
  ~LocalEngine() override;

  // The identity recorded for this environment, if any (nothing is opened).
  std::optional<engine::EngineIdentity> KnownIdentity() override;
  // Opens the device on first use: one asked for by name (config or PROBEBAKE_CL_*) must exist
  // (EngineError(kDevice)); with none asked for, a machine without OpenCL bakes on the CPU.
  engine::EngineContext& Open() override;

 private:
  LocalEngineOptions options_;
  engine::opencl::RuntimeConfig config_;  // with the environment's overrides
  std::string fingerprint_;               // of the device environment ("" when not recorded)
  std::unique_ptr<engine::Executor> executor_;
  std::unique_ptr<engine::opencl::Runtime> runtime_;
  std::unique_ptr<engine::EngineContext> context_;
};

}  // namespace probebake::commands
