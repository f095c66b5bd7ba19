// Runs one bake job of the daemon: loads the probe from the job's blobs, bakes it on the slot's
// EngineContext with a JobControl that reports progress as events and stops the bake at the next
// kernel dispatch when the job is cancelled or past its deadline, writes the outputs into a private
// temporary folder, stores every file as a blob and posts Done. On any failure the temporary folder
// is removed and no output is stored.
#pragma once

#include <filesystem>

#include "cache/blob_store.h"
#include "cache/result_cache.h"
#include "engine/executor.h"
#include "engine/image.h"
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
  // `work_dir` must exist and belong to this process.
  // `results` (may be null: no result cache) is consulted before every bake: a job whose key
  // is there is answered from it without baking, and a successful bake is stored in it. Its
  // blob store must be `store`.
  BakeJobRunner(cache::BlobStore& store, std::filesystem::path work_dir, engine::LoadLimits limits,
                ServiceMetrics& metrics, Logger& logger, cache::ResultCache* results = nullptr);
  void Run(Job& job, engine::EngineContext& context) override;

 private:
  v1::Done StoreOutputs(const std::filesystem::path& dir, Job& job, const std::string& key);

  cache::BlobStore& store_;
  const std::filesystem::path work_dir_;
  const engine::LoadLimits limits_;
  ServiceMetrics& metrics_;
  Logger& logger_;
  cache::ResultCache* const results_;
};

}  // namespace probebake::service
