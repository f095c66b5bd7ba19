// Runs one bake job of the daemon through the cached bake (cache/cached_bake.h) on the slot's
// EngineContext, with a JobControl that reports progress as events and stops the bake at the next
// kernel dispatch when the job is cancelled or past its deadline, and posts Done with the outputs'
// digests (the client fetches them from the blob store). A failed or cancelled job stores nothing.
#pragma once

#include "cache/blob_store.h"
#include "cache/cached_bake.h"
#include "cache/result_cache.h"
#include "engine/base/executor.h"
#include "engine/image/image.h"
#include "service/job.h"
#include "service/logger.h"
#include "service/metrics.h"
#include "service/scheduler.h"

namespace probebake::service {

// The engine's JobControl for a daemon job.
class ServiceJobControl final : public engine::JobControl {
 public:
  explicit ServiceJobControl(Job& job) : job_(job) {}
  void Progress(std::string_view name, int stage, int stages, double fraction) override;
  // Throws EngineError(kCancelled) after CancelJob or at shutdown, EngineError(kDeadlineExceeded)
  // once the job's deadline has passed.
  void Check() override;

 private:
  Job& job_;
};

class BakeJobRunner final : public JobRunner {
 public:
  // `results` (may be null: no result cache) is consulted before every bake: a job whose key
  // is there is answered from it without baking, and a successful bake is stored in it. Every
  // baked output is put in `store` (the store clients fetch from; with a result cache, its blobs).
  BakeJobRunner(cache::BlobStore& store, engine::LoadLimits limits, ServiceMetrics& metrics,
                Logger& logger, cache::ResultCache* results = nullptr);
  void Run(Job& job, engine::EngineContext& context) override;

 private:
  const engine::LoadLimits limits_;
  ServiceMetrics& metrics_;
  Logger& logger_;
  cache::CachedBake bake_;
};

}  // namespace probebake::service
