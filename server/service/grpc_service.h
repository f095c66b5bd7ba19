// The gRPC adapter of probebake.v1.ProbeBake (callback API): requests are checked and converted at
// this edge, jobs go to the Scheduler, blobs to the BlobStore. Streaming RPCs are reactors that
// keep one write in flight and are woken by the job they watch.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "cache/blob_store.h"
#include "contract/protocol.h"
#include "engine/image/image.h"
#include "engine/pipeline/cost.h"
#include "probebake/v1/service.grpc.pb.h"
#include "service/activity.h"
#include "service/logger.h"
#include "service/auth.h"
#include "service/metrics.h"
#include "service/upload_assembler.h"
#include "service/uploads.h"
#include "service/scheduler.h"

namespace probebake::service {

// Largest chunk of UploadBlob and GetBlob (contract/protocol.h).
inline constexpr auto kMaxChunkBytes = static_cast<std::int64_t>(contract::kChunkBytes);
// Most digests one FindMissingBlobs may ask about.
inline constexpr int kMaxFindMissing = 1000;

struct ServiceInfo {
  std::string version;
  std::string engine_version;
  std::string kernel_digest;
  std::string device;
  std::string driver;
  std::vector<std::string> profiles;
  std::int64_t max_blob_bytes = std::int64_t{1} << 30;
  engine::LoadLimits limits;  // applied to every probe
  UploadLimitOptions uploads;  // unfinished uploads (uploads.h)
  std::string tokens_file;     // bearer tokens of TCP callers (auth.h); "" = none
  engine::CostLimits cost_limits;  // admission of every job (engine/pipeline/cost.h)
  bool opencl = false;             // the bake slots have an OpenCL device
};

class ProbeBakeService final : public v1::ProbeBake::CallbackService {
 public:
  ProbeBakeService(ServiceInfo info, cache::BlobStore& store, Scheduler& scheduler,
                   ServiceMetrics& metrics, Logger& logger, ActivityClock& activity);

  grpc::ServerUnaryReactor* FindMissingBlobs(grpc::CallbackServerContext* context,
                                             const v1::FindMissingBlobsRequest* request,
                                             v1::FindMissingBlobsResponse* response) override;
  grpc::ServerReadReactor<v1::UploadBlobRequest>* UploadBlob(
      grpc::CallbackServerContext* context, v1::UploadBlobResponse* response) override;
  grpc::ServerWriteReactor<v1::BlobChunk>* GetBlob(grpc::CallbackServerContext* context,
                                                   const v1::GetBlobRequest* request) override;
  grpc::ServerWriteReactor<v1::BakeEvent>* Bake(grpc::CallbackServerContext* context,
                                                const v1::BakeRequest* request) override;
  grpc::ServerWriteReactor<v1::BakeEvent>* WatchJob(grpc::CallbackServerContext* context,
                                                    const v1::WatchJobRequest* request) override;
  grpc::ServerUnaryReactor* CancelJob(grpc::CallbackServerContext* context,
                                      const v1::CancelJobRequest* request,
                                      v1::CancelJobResponse* response) override;
  grpc::ServerUnaryReactor* GetJob(grpc::CallbackServerContext* context,
                                   const v1::GetJobRequest* request,
                                   v1::JobStatus* response) override;
  grpc::ServerUnaryReactor* ServerInfo(grpc::CallbackServerContext* context,
                                       const v1::ServerInfoRequest* request,
                                       v1::ServerInfoResponse* response) override;

  // Ends the upload streams idle for longer than the limit; called periodically. Returns how many.
  int ExpireIdleUploads();
  // Re-reads the token file if it changed; "" or the error (the old tokens stay).
  std::string ReloadTokens() { return tokens_.ReloadIfChanged(); }
  const UploadLimits& uploads() const { return uploads_; }
  // When a GetBlob last started or sent a chunk: a draining daemon serves the downloads of the
  // jobs it just finished until they have gone quiet (daemon/serve.cpp).
  ActivityClock::Clock::time_point last_fetch() const { return fetches_.last(); }

 private:
  grpc::Status PrepareJob(const v1::BakeRequest& request, const Caller& caller, JobInput* input);
  // The caller of a unary call (auth.h); when it is refused, `reactor` is finished with the
  // refusal and nullopt returned.
  std::optional<Caller> UnaryCaller(const grpc::CallbackServerContext& context,
                                    grpc::ServerUnaryReactor* reactor);
  // The job if `caller` may see it (auth.h), else nullptr (as for an unknown id).
  std::shared_ptr<Job> FindVisible(const std::string& id, const Caller& caller);

  const ServiceInfo info_;
  cache::BlobStore& store_;
  Scheduler& scheduler_;
  ServiceMetrics& metrics_;
  Logger& logger_;
  ActivityClock& activity_;
  ActivityClock fetches_;
  UploadLimits uploads_;
  TokenTable tokens_;
  BlobGrants grants_;
  std::atomic<std::uint64_t> next_upload_{1};
};


}  // namespace probebake::service
