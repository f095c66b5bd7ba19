#include "service/job_runner.h"

#include "engine/base/errors.h"
#include "engine/image/probe.h"
#include "engine/pipeline/bake.h"
#include "engine/pipeline/plan_bake.h"
#include "service/status.h"

namespace probebake::service {

using engine::EngineError;
using engine::ErrorCode;

void ServiceJobControl::Progress(std::string_view name, int stage, int stages, double fraction) {
  job_.PostProgress(name, stage, stages, fraction);
}

void ServiceJobControl::Check() {
  switch (job_.cancel_reason()) {
    case CancelReason::kClient:
      throw EngineError(ErrorCode::kCancelled, "job cancelled by CancelJob");
    case CancelReason::kShutdown:
      throw EngineError(ErrorCode::kCancelled,
                        "the server is shutting down and cancelled the job after its grace period");
    case CancelReason::kNone:
      break;
  }
  if (job_.deadline() && Clock::now() >= *job_.deadline()) {
    throw EngineError(ErrorCode::kDeadlineExceeded,
                      "the job's deadline passed after " +
                          std::to_string(static_cast<int>(std::chrono::duration<double, std::milli>(
                                                              *job_.deadline() - job_.accepted())
                                                              .count())) +
                          " ms");
  }
}

BakeJobRunner::BakeJobRunner(cache::BlobStore& store, engine::LoadLimits limits,
                             ServiceMetrics& metrics, Logger& logger, cache::ResultCache* results)
    : limits_(limits),
      metrics_(metrics),
      logger_(logger),
      // The outputs go to the store clients fetch from even when the result cache refuses them.
      bake_(results, &store) {}

namespace {

// A bake slot: its context is open and its identity known before any job.
class SlotEngine final : public cache::BakeEngine {
 public:
  explicit SlotEngine(engine::EngineContext& context) : context_(context) {}
  std::optional<engine::EngineIdentity> KnownIdentity() override { return context_.identity; }
  engine::EngineContext& Open() override { return context_; }

 private:
  engine::EngineContext& context_;
};

}  // namespace

void BakeJobRunner::Run(Job& job, engine::EngineContext& context) {
  ServiceJobControl control(job);
  try {
    control.Check();
    cache::CachedBakeRequest request;
    request.job = job.input().job;
    request.probe = job.input().files;
    request.probe_name = job.input().probe_name;
    request.limits = limits_;
    request.cost_limits = std::nullopt;  // admitted on submission (ProbeBakeService::PrepareJob)
    request.key = job.input().key;
    request.use_cache = !job.input().skip_cache;
    // The count needs the face size the probe bakes at (a scene's plan depends on it): read
    // from its header, as the admission's estimate does.
    const int face_size =
        engine::ReadProbeShape(request.probe, request.job.input, request.limits, request.probe_name)
            .face_size;
    job.PostStarted(static_cast<std::uint32_t>(
        engine::BakeStageCount(request.job, face_size, context.opencl != nullptr)));
    SlotEngine slot(context);
    const cache::CachedBakeResult r = bake_.Run(std::move(request), slot, control);
    for (const auto& [stage, seconds] : r.seconds) metrics_.StageDuration(stage, seconds);
    if (!r.cache_hit) metrics_.Baked();
    for (const std::string& w : r.warnings) logger_.Warn(w, {{"job", job.id()}, {"key", r.key}});
    v1::Done done;
    done.set_key(r.key);
    done.set_cache_hit(r.cache_hit);
    for (const cache::CachedFile& f : r.outputs) {
      v1::OutputFile* out = done.add_outputs();
      out->set_path(f.path);
      out->mutable_digest()->set_hash(f.digest.hash);
      out->mutable_digest()->set_size_bytes(f.digest.size_bytes);
    }
    done.set_manifest_json(r.manifest_json);
    job.Succeed(std::move(done));
  } catch (const EngineError& e) {
    grpc::Status status = ToGrpcStatus(e);
    if (e.code() == ErrorCode::kCancelled && job.cancel_reason() == CancelReason::kShutdown) {
      status = grpc::Status(grpc::StatusCode::UNAVAILABLE, e.what());
    }
    job.Fail(status, engine::ErrorCodeName(e.code()));
  } catch (const std::exception& e) {
    logger_.Error("job failed with an unexpected exception",
                  {{"job", job.id()}, {"what", e.what()}});
    job.Fail(grpc::Status(grpc::StatusCode::INTERNAL, e.what()), "internal");
  }
}

}  // namespace probebake::service
