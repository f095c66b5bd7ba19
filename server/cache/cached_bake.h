// The cached bake: the one flow every bake of the service runs, whether the daemon's job runner,
// `probebaked bake` or `probebaked bake --batch` asks for it.
//
//   key     SHA-256 of the canonical key text over the job as requested, the probe digest (from
//           the files' digests, computed once where the bytes arrived) and the engine identity;
//   lookup  the result cache (local tier, then the shared tier through it); a hit is served from
//           the cached outputs without loading the probe or opening the device;
//   bake    on a miss the engine context is opened (the device, only now), the key recomputed if
//           the live identity differs from the one the lookup used, the probe loaded and baked,
//           and the outputs encoded in memory with their digests;
//   store   after a last cancellation check, every output is put in the blob store the caller
//           fetches from and the result is stored under its key; a partial or failed bake stores
//           nothing. A second bake of a stored key with other bytes is counted (nondeterministic)
//           and reported as a warning; a result the cache cannot take is a warning too.
//
//   flight  with a shared tier, a miss takes the key's lease before baking (tiered_cache.h): the
//           daemons that share the tier bake each key once; the others wait, polling, for the
//           holder's result, which it writes to the shared tier at once, or for the lease to go.
//
// Identical concurrent requests on one daemon are joined before this flow (the daemon's scheduler
// keys every job on submission and attaches identical ones to the running job); the commands bake
// one probe at a time.
#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cache/blob_store.h"
#include "cache/result_cache.h"
#include "engine/image/image.h"
#include "engine/image/probe.h"
#include "engine/pipeline/bake.h"
#include "engine/pipeline/cost.h"

namespace probebake::cache {

// Where a bake runs: the engine context, opened on first use, and what the identity is before it
// is opened, if that is known (the daemon's open slots; a command's device identity record).
class BakeEngine {
 public:
  virtual ~BakeEngine() = default;
  // The identity a bake would key with, known without opening anything; nullopt if not.
  virtual std::optional<engine::EngineIdentity> KnownIdentity() = 0;
  // The context to bake on (opens the device the first time). Throws EngineError.
  virtual engine::EngineContext& Open() = 0;
};

struct CachedBakeRequest {
  engine::Job job;                       // as requested (before Resolve)
  std::vector<engine::ProbeFile> probe;  // one file or six faces in face order
  std::string probe_name;                // for messages
  engine::LoadLimits limits;
  // Checked before the probe is decoded (AdmitBake); nullopt: the caller admitted the job
  // already (the daemon, on submission).
  std::optional<engine::CostLimits> cost_limits = engine::CostLimits{};
  std::string key;        // the key computed on submission for KnownIdentity(), or empty
  bool use_cache = true;  // false: no lookup and no store in the result cache (blobs are kept)
};

struct CachedBakeResult {
  std::string key;
  bool cache_hit = false;
  std::vector<CachedFile> outputs;        // name order; manifest.json among them
  std::string manifest_json;              // the bytes of manifest.json
  std::vector<std::string> warnings;      // the manifest's warnings, then the cache's
  std::map<std::string, double> seconds;  // "cache_hit" or "load", the bake's stages, "store"
};

class CachedBake {
 public:
  // `results` (null: no result cache) is looked up before and stored into after every bake;
  // `blobs` (null: none) receives every output of a bake that is not served from `results`,
  // for fetching. Neither is owned.
  CachedBake(ResultCache* results, BlobStore* blobs) : results_(results), blobs_(blobs) {}

  // Runs the flow for `request`. Progress and cancellation go through `control` (a cancelled or
  // failed bake throws EngineError and stores nothing). Throws EngineError.
  CachedBakeResult Run(CachedBakeRequest request, BakeEngine& engine, engine::JobControl& control);

 private:
  std::optional<CachedBakeResult> Hit(const std::string& key, bool use_cache);

  ResultCache* const results_;
  BlobStore* const blobs_;
};

// The key of a bake of `job` over `probe` on an engine of `identity` (equals the manifest's
// "key"). Six files with layout "auto" bake as "faces" and are keyed so.
std::string BakeKey(engine::Job job, std::span<const engine::ProbeFile> probe,
                    const engine::EngineIdentity& identity);

// Admission by cost (engine/pipeline/cost.h): estimates a bake of `job` over `probe` from the
// probe's headers on an engine with or without OpenCL and refuses it over `cost_limits`
// (EngineError kLimitExceeded naming the field and the limit). Returns the estimate.
engine::JobCost AdmitBake(const engine::Job& job, std::span<const engine::ProbeFile> probe,
                          const engine::LoadLimits& limits, const engine::CostLimits& cost_limits,
                          bool opencl, const std::string& name);

// The manifest's warnings (lines about outputs measured over their bound), empty if none (or if
// `manifest` is not an object).
std::vector<std::string> ManifestWarnings(const nlohmann::json& manifest);

}  // namespace probebake::cache
