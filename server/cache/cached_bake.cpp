#include "cache/cached_bake.h"

#include <chrono>
#include <memory>
#include <thread>

#include "engine/base/digest.h"
#include "engine/base/errors.h"
#include "cache/tiered_cache.h"

namespace probebake::cache {

namespace {

using Clock = std::chrono::steady_clock;

// How often a bake waiting on another daemon's lease looks for its result.
constexpr auto kFlightPoll = std::chrono::milliseconds(100);

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string ManifestOf(const std::vector<CachedFile>& files) {
  for (const CachedFile& f : files)
    if (f.path == "manifest.json") return *f.bytes;
  return {};
}

}  // namespace

std::string BakeKey(engine::Job job, std::span<const engine::ProbeFile> probe,
                    const engine::EngineIdentity& identity) {
  if (probe.size() == 6 && job.input.layout == engine::Layout::kAuto)
    job.input.layout = engine::Layout::kFaces;
  return engine::Sha256Hex(engine::CanonicalKeyText(job, engine::ProbeDigest(probe), identity));
}

std::vector<std::string> ManifestWarnings(const nlohmann::json& manifest) {
  std::vector<std::string> out;
  if (!manifest.is_object() || !manifest.contains("warnings") || !manifest["warnings"].is_array())
    return out;
  for (const nlohmann::json& w : manifest["warnings"])
    if (w.is_string()) out.push_back(w.get<std::string>());
  return out;
}

std::optional<CachedBakeResult> CachedBake::Hit(const std::string& key, bool use_cache) {
  if (!results_ || !use_cache) return std::nullopt;
  const auto t0 = Clock::now();
  std::optional<std::vector<CachedFile>> files = results_->Lookup(key);
  if (!files) return std::nullopt;
  CachedBakeResult r;
  r.key = key;
  r.cache_hit = true;
  r.outputs = std::move(*files);
  r.manifest_json = ManifestOf(r.outputs);
  r.warnings = ManifestWarnings(nlohmann::json::parse(r.manifest_json, nullptr, false));
  // A hit from the shared tier whose local copy failed is in memory only: the outputs must be in
  // the store the caller fetches from (a no-op for blobs already there).
  if (blobs_) {
    try {
      for (const CachedFile& f : r.outputs) blobs_->Put(f.digest, f.bytes);
    } catch (const engine::EngineError& e) {
      r.warnings.push_back(std::string("cached outputs not kept for fetching: ") + e.what());
    }
  }
  r.seconds["cache_hit"] = SecondsSince(t0);
  return r;
}

CachedBakeResult CachedBake::Run(CachedBakeRequest request, BakeEngine& engine,
                                 engine::JobControl& control) {
  control.Check();
  // A lookup with the identity known beforehand never opens the device.
  std::string key = request.key;
  if (results_ && request.use_cache) {
    if (key.empty()) {
      if (const auto identity = engine.KnownIdentity())
        key = BakeKey(request.job, request.probe, *identity);
    }
    if (!key.empty()) {
      if (auto hit = Hit(key, request.use_cache)) return std::move(*hit);
    }
  }
  engine::EngineContext& context = engine.Open();
  const std::string live_key = BakeKey(request.job, request.probe, context.identity);
  if (live_key != key) {
    key = live_key;
    if (auto hit = Hit(key, request.use_cache)) return std::move(*hit);
  }

  // Single flight across the daemons of a shared tier: one bakes the key under its lease, the
  // others wait for its result (or for the lease to go: a holder that died lets it expire).
  std::unique_ptr<FlightLease> lease;
  SharedTier* shared = results_ && request.use_cache ? results_->shared_tier() : nullptr;
  if (shared) {
    bool waited = false;
    for (;;) {
      Flight flight = shared->TryLease(key);
      if (flight.state != Flight::State::kBusy) {
        // The holder before us may have stored the result and let go between our lookup and
        // our lease: look once more, now that no other daemon can start the bake.
        if (flight.state == Flight::State::kHeld && shared->Has(key)) {
          if (auto hit = Hit(key, request.use_cache)) return std::move(*hit);
        }
        lease = std::move(flight.lease);
        break;
      }
      if (!waited) results_->counters().flight_waits.fetch_add(1);
      waited = true;
      const auto until = Clock::now() + kFlightPoll;
      while (Clock::now() < until) {
        control.Check();  // a cancelled or expired job stops waiting
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      if (shared->Has(key)) {
        if (auto hit = Hit(key, request.use_cache)) return std::move(*hit);
      }
    }
  }

  CachedBakeResult r;
  r.key = key;
  auto t0 = Clock::now();
  if (request.cost_limits) {
    AdmitBake(request.job, request.probe, request.limits, *request.cost_limits,
              context.opencl != nullptr, request.probe_name);
  }
  // From here every parallel loop of the bake checks for cancellation between its chunks.
  const engine::InterruptScope interrupt(context.executor, control);
  engine::Job job = std::move(request.job);
  const engine::Probe probe = engine::LoadProbeFiles(request.probe, job.input, request.limits,
                                                     request.probe_name, &context.executor);
  r.seconds["load"] = SecondsSince(t0);
  const engine::BakeResult result = engine::Bake(probe, std::move(job), context, control);
  for (const auto& [stage, ms] : result.timings_ms) r.seconds[stage] = ms / 1000.0;
  if (result.key != key) {
    throw engine::EngineError(
        engine::ErrorCode::kInternal,
        "the bake's key " + result.key + " differs from its cache key " + key);
  }

  t0 = Clock::now();
  engine::BakeOutputs encoded = engine::EncodeBakeOutputs(result, &control);
  for (const engine::OutputFile& f : encoded.files.files()) {
    r.outputs.push_back(
        {f.name, BlobDigest{f.sha256, static_cast<std::int64_t>(f.bytes->size())}, f.bytes});
  }
  r.manifest_json = *encoded.files.Find("manifest.json")->bytes;
  r.warnings = ManifestWarnings(encoded.manifest);
  // Nothing is stored for a job cancelled up to here.
  control.Check();
  if (blobs_) {
    for (const CachedFile& f : r.outputs) blobs_->Put(f.digest, f.bytes);
  }
  if (results_ && request.use_cache) {
    // The cache is an optimisation: a result it cannot take is still a successful bake.
    try {
      if (results_->Store(key, r.outputs, /*shared_now=*/lease != nullptr) ==
          PutOutcome::kNondeterministic) {
        r.warnings.push_back("key " + key +
                             " was cached with other output bytes (non-deterministic bake); "
                             "the cached entry is kept");
      }
    } catch (const engine::EngineError& e) {
      r.warnings.push_back(std::string("result not cached: ") + e.what());
    }
  }
  r.seconds["store"] = SecondsSince(t0);
  return r;
}

engine::JobCost AdmitBake(const engine::Job& job, std::span<const engine::ProbeFile> probe,
                          const engine::LoadLimits& limits, const engine::CostLimits& cost_limits,
                          bool opencl, const std::string& name) {
  const engine::ProbeShape shape = engine::ReadProbeShape(probe, job.input, limits, name);
  engine::JobCost cost = engine::EstimateJobCost(job, shape, opencl);
  engine::CheckJobCost(cost, cost_limits);
  return cost;
}

}  // namespace probebake::cache
