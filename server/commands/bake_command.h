// `probebaked bake PROBE --spec SPEC.json --out DIR`: one bake in-process, no network.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "cache/result_cache.h"
#include "commands/local_engine.h"
#include "engine/image/image.h"
#include "engine/opencl/runtime.h"
#include "engine/pipeline/cost.h"

namespace probebake::v1 {
class BakeSpec;
}

namespace probebake::commands {

struct BakeCommandOptions {
  std::string probe;  // a file, or a folder of six face files for layout "faces"
  std::string spec;   // path of the JSON spec
  std::string out;    // output folder (published atomically)
  unsigned threads = 0;
  engine::LoadLimits limits;
  // Admission by cost, as the daemon's (engine/pipeline/cost.h): the same defaults; 0 = none.
  engine::CostLimits cost_limits;
  bool quiet = false;
  // OpenCL device (README, "OpenCL"); PROBEBAKE_CL_* variables override it. Without a usable
  // device (or with no_opencl) the bake runs the CPU reference only.
  engine::opencl::RuntimeConfig opencl;
  bool no_opencl = false;
  // The local result cache (README, "Cache"): a bake whose key is there is written from it
  // without baking; a successful bake is stored. Empty: cache::DefaultCacheDir()
  // ($XDG_CACHE_HOME/probebake, else ~/.cache/probebake).
  std::string cache_dir;
  std::int64_t cache_max_bytes = std::int64_t{4} << 30;  // byte cap of the cached blobs
  bool no_cache = false;
  // Remember the OpenCL device identity in the cache folder, so a hit skips opening the device
  // (cache/device_identity_cache.h). false: always open the device first.
  bool device_cache = true;
};

// Returns the process exit code; messages go to stderr, the output folder to stdout. `spec`
// (may be null: read options.spec) is the spec to bake.
int RunBakeCommand(const BakeCommandOptions& options, const v1::BakeSpec* spec = nullptr);

// The parts of a bake command shared with `--batch`: its engine, the result cache it names
// (null with no_cache, or with a warning on stderr when the folder cannot be opened) and the
// output folder publishing.
LocalEngineOptions EngineOptionsOf(const BakeCommandOptions& options);
std::unique_ptr<cache::ResultCache> OpenResultCache(const BakeCommandOptions& options);
// Writes `files` into `dir`, published atomically (contract/output_folder.h). Throws
// EngineError(kIo).
void PublishOutputs(const std::string& dir, const std::vector<cache::CachedFile>& files);

}  // namespace probebake::commands
