#include "service/grpc_service.h"

#include "cache/cached_bake.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <mutex>
#include <optional>

#include "contract/protocol.h"
#include "engine/base/digest.h"
#include "engine/base/errors.h"
#include "service/spec_convert.h"
#include "service/status.h"
#include "service/upload_assembler.h"

namespace probebake::service {

namespace {

using grpc::Status;
using grpc::StatusCode;

// A streaming call refused before it started: finishes at once with `status`.
template <typename T>
class RefusedWriter final : public grpc::ServerWriteReactor<T> {
 public:
  explicit RefusedWriter(const Status& status) { this->Finish(status); }
  void OnDone() override { delete this; }
};

template <typename T>
class RefusedReader final : public grpc::ServerReadReactor<T> {
 public:
  explicit RefusedReader(const Status& status) { this->Finish(status); }
  void OnDone() override { delete this; }
};

// Receives one blob through an UploadAssembler (upload_assembler.h) and stores it once it is
// complete and verified. The buffer grows within the daemon's budget for unfinished uploads
// (uploads.h); a stream idle for longer than the limit is ended.
class UploadReactor final : public grpc::ServerReadReactor<v1::UploadBlobRequest> {
 public:
  UploadReactor(grpc::CallbackServerContext* context, v1::UploadBlobResponse* response,
                cache::BlobStore& store, ServiceMetrics& metrics, ActivityClock& activity,
                std::int64_t max_blob_bytes, UploadLimits& limits, std::uint64_t id,
                const Caller& caller, BlobGrants& grants)
      : context_(context),
        client_(caller.client),
        grants_(grants),
        response_(response),
        store_(store),
        metrics_(metrics),
        activity_(activity),
        limits_(limits),
        id_(id),
        assembler_(
            max_blob_bytes, [this](std::int64_t bytes) { return limits_.Reserve(id_, bytes); },
            // Only a caller who may read the blob skips sending it: naming a digest proves
            // nothing, so anyone else uploads the bytes and is granted the blob once they
            // verify. Presence is a stat of the store, not a read of the blob.
            [this, caller](const cache::BlobDigest& d) {
              const cache::BlobDigest one[] = {d};
              return grants_.Allowed(caller, d.hash) && store_.FindMissing(one).empty();
            }) {
    if (!limits_.Open(id_, client_, [this] { Expire(); })) {
      Finish(Status(StatusCode::RESOURCE_EXHAUSTED,
                    "UploadBlob: this client has " +
                        std::to_string(limits_.options().max_per_client) +
                        " uploads open already (max_uploads_per_client); finish one first"));
      return;
    }
    open_ = true;
    StartRead(&request_);
  }

  void OnReadDone(bool ok) override {
    activity_.Touch();
    if (!ok) {
      if (expired_.load()) {
        Finish(Status(StatusCode::DEADLINE_EXCEEDED,
                      "UploadBlob: no chunk arrived for " +
                          std::to_string(static_cast<int>(limits_.options().idle_seconds)) +
                          " s (upload_idle_seconds); nothing was stored"));
      } else {
        Finish(Commit());
      }
      return;
    }
    limits_.Touch(id_);
    const Status s = assembler_.Accept(request_);
    if (!s.ok()) {
      Finish(s);
      return;
    }
    metrics_.BytesReceived(static_cast<std::int64_t>(request_.data().size()));
    if (assembler_.already_present()) {
      grants_.Grant(client_, request_.digest().hash());
      *response_->mutable_digest() = request_.digest();
      response_->set_already_present(true);
      Finish(Status::OK);
      return;
    }
    StartRead(&request_);
  }

  void OnDone() override {
    if (open_) limits_.Close(id_);
    delete this;
  }

 private:
  // Called by UploadLimits::ExpireIdle while this stream is registered (so alive).
  void Expire() {
    expired_ = true;
    context_->TryCancel();
  }

  Status Commit() {
    cache::BlobDigest digest;
    std::string bytes;
    if (Status s = assembler_.Finish(&digest, &bytes); !s.ok()) return s;
    try {
      store_.Put(digest, std::make_shared<const std::string>(std::move(bytes)));
    } catch (const engine::EngineError& e) {
      return ToGrpcStatus(e);
    }
    grants_.Grant(client_, digest.hash);
    response_->mutable_digest()->set_hash(digest.hash);
    response_->mutable_digest()->set_size_bytes(digest.size_bytes);
    return Status::OK;
  }

  grpc::CallbackServerContext* const context_;
  const std::string client_;
  BlobGrants& grants_;
  v1::UploadBlobResponse* response_;
  cache::BlobStore& store_;
  ServiceMetrics& metrics_;
  ActivityClock& activity_;
  UploadLimits& limits_;
  const std::uint64_t id_;
  bool open_ = false;
  std::atomic<bool> expired_{false};
  UploadAssembler assembler_;
  v1::UploadBlobRequest request_;
};

// Sends one blob in chunks of at most kMaxChunkBytes, one write in flight.
class BlobReactor final : public grpc::ServerWriteReactor<v1::BlobChunk> {
 public:
  BlobReactor(cache::BlobBytes bytes, ServiceMetrics& metrics, ActivityClock& fetches)
      : bytes_(std::move(bytes)), metrics_(metrics), fetches_(fetches) {
    WriteNext();
  }

  void OnWriteDone(bool ok) override {
    if (!ok) {
      Finish(Status(StatusCode::CANCELLED, "GetBlob: the stream was closed"));
      return;
    }
    if (offset_ >= bytes_->size()) {
      Finish(Status::OK);
      return;
    }
    WriteNext();
  }

  void OnDone() override { delete this; }

 private:
  void WriteNext() {
    const std::size_t n = std::min<std::size_t>(kMaxChunkBytes, bytes_->size() - offset_);
    chunk_.set_offset(static_cast<std::int64_t>(offset_));
    chunk_.set_data(bytes_->data() + offset_, n);
    offset_ += n;
    metrics_.BytesSent(static_cast<std::int64_t>(n));
    fetches_.Touch();
    StartWrite(&chunk_);
  }

  cache::BlobBytes bytes_;
  ServiceMetrics& metrics_;
  ActivityClock& fetches_;
  std::size_t offset_ = 0;
  v1::BlobChunk chunk_;
};

// Lets `client` read every output of a finished job.
void GrantOutputs(BlobGrants& grants, const std::string& client, const v1::Done& done) {
  for (const v1::OutputFile& f : done.outputs()) grants.Grant(client, f.digest().hash());
}

// Streams a job's events after `after_seq` until its Done or Failed event, then finishes with the
// job's status. The job wakes the reactor after each event; the reactor pulls the events it has
// not sent (superseded progress is skipped for a slow reader).
class EventReactor final : public grpc::ServerWriteReactor<v1::BakeEvent> {
 public:
  // The stream's subscription is its attachment: the caller names it in CancelJob (its initial
  // metadata "probebake-attachment" carries the id, added before anything can be written).
  // `submitted`: the stream of a Bake call, whose caller Scheduler::Submit counted as pending
  // until this stream is subscribed.
  // The caller (`client`) is granted the job's outputs (auth.h) as its Done event is sent.
  EventReactor(grpc::CallbackServerContext* context, std::shared_ptr<Job> job,
               std::uint32_t after_seq, bool submitted, BlobGrants& grants, std::string client)
      : job_(std::move(job)), grants_(grants), client_(std::move(client)), last_seq_(after_seq) {
    subscription_ = job_->Subscribe([this] { Wake(); }, client_);
    if (submitted) job_->CallerSubscribed();
    context->AddInitialMetadata(std::string(contract::kAttachmentMetadata),
                                std::to_string(subscription_));
    {
      std::lock_guard lock(mutex_);
      started_ = true;
    }
    Wake();
  }

  void OnWriteDone(bool ok) override {
    std::lock_guard lock(mutex_);
    writing_ = false;
    if (!ok || cancelled_) {
      FinishLocked(Status(StatusCode::CANCELLED, "the event stream was closed"));
      return;
    }
    if (IsTerminal(current_)) {
      FinishLocked(job_->final_status());
      return;
    }
    PumpLocked();
  }

  void OnCancel() override {
    std::lock_guard lock(mutex_);
    cancelled_ = true;
    if (!writing_) FinishLocked(Status(StatusCode::CANCELLED, "the event stream was closed"));
  }

  void OnDone() override {
    job_->Unsubscribe(subscription_);
    // Whoever called Finish() may still hold the mutex; take it once so nobody touches `this`.
    { std::lock_guard lock(mutex_); }
    delete this;
  }

 private:
  void Wake() {
    std::lock_guard lock(mutex_);
    if (started_ && !writing_) PumpLocked();
  }

  void PumpLocked() {
    if (finished_ || cancelled_) return;
    std::vector<v1::BakeEvent> events = job_->EventsAfter(last_seq_);
    if (events.empty()) return;
    current_ = std::move(events.front());
    last_seq_ = current_.seq();
    if (current_.has_done()) GrantOutputs(grants_, client_, current_.done());
    writing_ = true;
    StartWrite(&current_);
  }

  void FinishLocked(const Status& status) {
    if (finished_) return;
    finished_ = true;
    Finish(status);
  }

  std::shared_ptr<Job> job_;
  std::uint64_t subscription_ = 0;
  BlobGrants& grants_;
  const std::string client_;
  std::mutex mutex_;
  std::uint32_t last_seq_;
  v1::BakeEvent current_;
  bool started_ = false;  // the initial metadata is set: events may be written
  bool writing_ = false;
  bool cancelled_ = false;
  bool finished_ = false;
};

std::optional<Clock::time_point> SteadyDeadline(const grpc::CallbackServerContext& context) {
  const auto deadline = context.deadline();
  const auto now = std::chrono::system_clock::now();
  // gRPC reports "no deadline" as a time far in the future.
  if (deadline == std::chrono::system_clock::time_point::max() ||
      deadline - now > std::chrono::hours(24 * 365)) {
    return std::nullopt;
  }
  return Clock::now() + std::chrono::duration_cast<Clock::duration>(deadline - now);
}

}  // namespace

ProbeBakeService::ProbeBakeService(ServiceInfo info, cache::BlobStore& store, Scheduler& scheduler,
                                   ServiceMetrics& metrics, Logger& logger, ActivityClock& activity)
    : info_(std::move(info)),
      store_(store),
      scheduler_(scheduler),
      metrics_(metrics),
      logger_(logger),
      activity_(activity),
      uploads_(info_.uploads),
      tokens_(info_.tokens_file) {}

grpc::ServerUnaryReactor* ProbeBakeService::FindMissingBlobs(
    grpc::CallbackServerContext* context, const v1::FindMissingBlobsRequest* request,
    v1::FindMissingBlobsResponse* response) {
  activity_.Touch();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  const std::optional<Caller> caller = UnaryCaller(*context, reactor);
  if (!caller) return reactor;
  // A draining daemon takes no new work: the client's upload would be wasted (its Bake would be
  // refused), so it learns now and bakes elsewhere (behind a balancer, in a new session).
  if (!scheduler_.accepting()) {
    reactor->Finish(Status(StatusCode::UNAVAILABLE,
                           "the server is shutting down and takes no new jobs; try another"));
    return reactor;
  }
  if (request->digests_size() > kMaxFindMissing) {
    reactor->Finish(Status(StatusCode::INVALID_ARGUMENT,
                           "digests: " + std::to_string(request->digests_size()) +
                               " digests, at most " + std::to_string(kMaxFindMissing)));
    return reactor;
  }
  std::vector<cache::BlobDigest> digests;
  for (int i = 0; i < request->digests_size(); ++i) {
    const Status s = CheckDigest(request->digests(i), "digests[" + std::to_string(i) + "]",
                                 std::numeric_limits<std::int64_t>::max());
    if (!s.ok()) {
      reactor->Finish(s);
      return reactor;
    }
    digests.push_back(FromProto(request->digests(i)));
  }
  // A blob the caller may not read is missing to it: it uploads it (and is granted it then).
  std::vector<cache::BlobDigest> held;
  for (const cache::BlobDigest& d : digests)
    if (grants_.Allowed(*caller, d.hash)) held.push_back(d);
  std::vector<cache::BlobDigest> missing = store_.FindMissing(held);
  for (const cache::BlobDigest& d : digests)
    if (!grants_.Allowed(*caller, d.hash)) missing.push_back(d);
  for (const cache::BlobDigest& d : missing) {
    v1::Digest* m = response->add_missing_digests();
    m->set_hash(d.hash);
    m->set_size_bytes(d.size_bytes);
  }
  reactor->Finish(Status::OK);
  return reactor;
}

grpc::ServerReadReactor<v1::UploadBlobRequest>* ProbeBakeService::UploadBlob(
    grpc::CallbackServerContext* context, v1::UploadBlobResponse* response) {
  activity_.Touch();
  Status denied;
  const std::optional<Caller> caller = Authenticate(*context, tokens_, &denied);
  if (!caller) return new RefusedReader<v1::UploadBlobRequest>(denied);
  return new UploadReactor(context, response, store_, metrics_, activity_, info_.max_blob_bytes,
                           uploads_, next_upload_.fetch_add(1), *caller, grants_);
}

int ProbeBakeService::ExpireIdleUploads() { return uploads_.ExpireIdle(); }

std::optional<Caller> ProbeBakeService::UnaryCaller(const grpc::CallbackServerContext& context,
                                                    grpc::ServerUnaryReactor* reactor) {
  Status denied;
  std::optional<Caller> caller = Authenticate(context, tokens_, &denied);
  if (!caller) reactor->Finish(denied);
  return caller;
}

std::shared_ptr<Job> ProbeBakeService::FindVisible(const std::string& id, const Caller& caller) {
  std::shared_ptr<Job> job = scheduler_.Find(id);
  if (job && !caller.admin && !job->OwnedBy(caller.client)) return nullptr;
  return job;
}

grpc::ServerWriteReactor<v1::BlobChunk>* ProbeBakeService::GetBlob(
    grpc::CallbackServerContext* context, const v1::GetBlobRequest* request) {
  activity_.Touch();
  Status denied;
  const std::optional<Caller> caller = Authenticate(*context, tokens_, &denied);
  if (!caller) return new RefusedWriter<v1::BlobChunk>(denied);
  if (Status s = CheckDigest(request->digest(), "digest", std::numeric_limits<std::int64_t>::max());
      !s.ok()) {
    return new RefusedWriter<v1::BlobChunk>(s);
  }
  const cache::BlobDigest digest = FromProto(request->digest());
  // Another client's blob is not on the server, as far as this caller can tell.
  cache::BlobBytes bytes = grants_.Allowed(*caller, digest.hash) ? store_.Get(digest) : nullptr;
  if (!bytes) {
    return new RefusedWriter<v1::BlobChunk>(
        Status(StatusCode::NOT_FOUND, "GetBlob: " + digest.ToString() + " is not on the server"));
  }
  return new BlobReactor(std::move(bytes), metrics_, fetches_);
}

grpc::Status ProbeBakeService::PrepareJob(const v1::BakeRequest& request, const Caller& caller,
                                          JobInput* input) {
  const bool one = request.has_probe();
  const int faces = request.faces_size();
  if (one == (faces > 0)) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  "probe, faces: give exactly one of them (one probe file, or six face files)");
  }
  if (!one && faces != 6) {
    return Status(StatusCode::INVALID_ARGUMENT,
                  "faces: " + std::to_string(faces) + " digests; a cube of face files needs 6");
  }
  if (request.probe_name().size() > 256) {
    return Status(StatusCode::INVALID_ARGUMENT, "probe_name: longer than 256 bytes");
  }
  std::vector<std::pair<std::string, const v1::Digest*>> digests;
  if (one) digests.emplace_back("probe", &request.probe());
  for (int f = 0; f < faces; ++f) {
    digests.emplace_back("faces[" + std::to_string(f) + "]", &request.faces(f));
  }
  for (const auto& [field, d] : digests) {
    if (Status s = CheckDigest(*d, field, info_.max_blob_bytes); !s.ok()) return s;
  }
  try {
    input->job = ToEngineJob(request.spec());
  } catch (const engine::EngineError& e) {
    return ToGrpcStatus(e);
  }
  try {
    engine::ResolveProbeLayout(input->job.input, one ? 1 : 6, "the request's probe");
  } catch (const engine::EngineError& e) {
    return ToGrpcStatus(e);
  }
  for (const auto& [field, d] : digests) {
    cache::BlobBytes bytes =
        grants_.Allowed(caller, d->hash()) ? store_.Get(FromProto(*d)) : nullptr;
    if (!bytes) {
      return Status(StatusCode::FAILED_PRECONDITION,
                    field + ": " + FromProto(*d).ToString() +
                        " is not on the server; upload it first (FindMissingBlobs, UploadBlob)");
    }
    // The digest was verified when the blob was stored: the bake keys and loads with it.
    input->files.push_back(engine::ProbeFile{std::move(bytes), d->hash()});
  }
  input->skip_cache = request.skip_cache();
  input->probe_name = request.probe_name().empty() ? FromProto(*digests[0].second).ToString()
                                                   : request.probe_name();
  // Admission by cost, before the job is queued: from the spec and the probe's headers.
  try {
    cache::AdmitBake(input->job, input->files, info_.limits, info_.cost_limits, info_.opencl,
                     input->probe_name);
  } catch (const engine::EngineError& e) {
    return ToGrpcStatus(e);
  }
  return Status::OK;
}

grpc::ServerWriteReactor<v1::BakeEvent>* ProbeBakeService::Bake(
    grpc::CallbackServerContext* context, const v1::BakeRequest* request) {
  activity_.Touch();
  Status denied;
  const std::optional<Caller> caller = Authenticate(*context, tokens_, &denied);
  if (!caller) return new RefusedWriter<v1::BakeEvent>(denied);
  JobInput input;
  input.client = caller->client;
  Status status = PrepareJob(*request, *caller, &input);
  if (!status.ok()) {
    metrics_.JobFinished(OutcomeLabel(status));
    logger_.Info("bake request refused",
                 {{"status", std::string(StatusCodeName(status.error_code()))},
                  {"message", status.error_message()}});
    return new RefusedWriter<v1::BakeEvent>(status);
  }
  std::shared_ptr<Job> job = scheduler_.Submit(std::move(input), SteadyDeadline(*context), &status);
  if (!job) return new RefusedWriter<v1::BakeEvent>(status);
  job->AddOwner(caller->client);
  return new EventReactor(context, std::move(job), 0, /*submitted=*/true, grants_, caller->client);
}

grpc::ServerWriteReactor<v1::BakeEvent>* ProbeBakeService::WatchJob(
    grpc::CallbackServerContext* context, const v1::WatchJobRequest* request) {
  activity_.Touch();
  Status denied;
  const std::optional<Caller> caller = Authenticate(*context, tokens_, &denied);
  if (!caller) return new RefusedWriter<v1::BakeEvent>(denied);
  std::shared_ptr<Job> job = FindVisible(request->job_id(), *caller);
  if (!job) {
    return new RefusedWriter<v1::BakeEvent>(Status(
        StatusCode::NOT_FOUND, "job_id: no job \"" + request->job_id().substr(0, 64) + "\""));
  }
  return new EventReactor(context, std::move(job), request->after_seq(), /*submitted=*/false,
                          grants_, caller->client);
}

grpc::ServerUnaryReactor* ProbeBakeService::CancelJob(grpc::CallbackServerContext* context,
                                                      const v1::CancelJobRequest* request,
                                                      v1::CancelJobResponse* response) {
  activity_.Touch();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  const std::optional<Caller> caller = UnaryCaller(*context, reactor);
  if (!caller) return reactor;
  std::size_t others = 0;
  std::shared_ptr<Job> job;
  if (FindVisible(request->job_id(), *caller))
    job = scheduler_.Cancel(request->job_id(), request->attachment(), &others, caller->client);
  if (!job) {
    reactor->Finish(Status(StatusCode::NOT_FOUND,
                           "job_id: no job \"" + request->job_id().substr(0, 64) + "\""));
    return reactor;
  }
  if (others > 0) {
    logger_.Info("caller detached; the job goes on for the others",
                 {{"job", job->id()}, {"other_callers", others}});
  } else {
    logger_.Info("job cancel requested", {{"job", job->id()}});
  }
  response->set_state(job->state());
  response->set_detached(others > 0);
  response->set_other_callers(static_cast<std::uint32_t>(others));
  reactor->Finish(Status::OK);
  return reactor;
}

grpc::ServerUnaryReactor* ProbeBakeService::GetJob(grpc::CallbackServerContext* context,
                                                   const v1::GetJobRequest* request,
                                                   v1::JobStatus* response) {
  activity_.Touch();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  const std::optional<Caller> caller = UnaryCaller(*context, reactor);
  if (!caller) return reactor;
  std::shared_ptr<Job> job = FindVisible(request->job_id(), *caller);
  if (!job) {
    reactor->Finish(Status(StatusCode::NOT_FOUND,
                           "job_id: no job \"" + request->job_id().substr(0, 64) + "\""));
    return reactor;
  }
  response->set_job_id(job->id());
  *response->mutable_last_event() = job->LastEvent();
  if (response->last_event().has_done())
    GrantOutputs(grants_, caller->client, response->last_event().done());
  response->set_state(job->state());
  reactor->Finish(Status::OK);
  return reactor;
}

grpc::ServerUnaryReactor* ProbeBakeService::ServerInfo(grpc::CallbackServerContext* context,
                                                       const v1::ServerInfoRequest*,
                                                       v1::ServerInfoResponse* response) {
  activity_.Touch();
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  if (!UnaryCaller(*context, reactor)) return reactor;
  response->set_version(info_.version);
  response->set_engine_version(info_.engine_version);
  response->set_kernel_digest(info_.kernel_digest);
  response->set_device(info_.device);
  response->set_driver(info_.driver);
  v1::Limits* limits = response->mutable_limits();
  limits->set_max_blob_bytes(info_.max_blob_bytes);
  limits->set_max_chunk_bytes(kMaxChunkBytes);
  limits->set_max_pixels(info_.limits.max_pixels);
  limits->set_max_concurrent_bakes(scheduler_.max_concurrent());
  limits->set_max_queued_jobs(scheduler_.max_queued());
  limits->set_max_job_seconds(scheduler_.max_job_seconds());
  limits->set_max_job_bytes(info_.cost_limits.max_job_bytes);
  limits->set_max_job_work_seconds(info_.cost_limits.max_job_work_seconds);
  for (const std::string& p : info_.profiles) response->add_profiles(p);
  response->set_queued_jobs(static_cast<std::uint32_t>(scheduler_.queued()));
  response->set_running_jobs(static_cast<std::uint32_t>(scheduler_.running()));
  response->set_accepting_jobs(scheduler_.accepting());
  reactor->Finish(Status::OK);
  return reactor;
}

}  // namespace probebake::service
