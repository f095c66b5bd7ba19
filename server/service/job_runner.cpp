#include "service/job_runner.h"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <sstream>
#include <system_error>

#include "cache/cache_key.h"
#include "engine/bake.h"
#include "engine/errors.h"
#include "service/probe_input.h"
#include "service/status.h"

namespace probebake::service {

namespace fs = std::filesystem;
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

BakeJobRunner::BakeJobRunner(cache::BlobStore& store, fs::path work_dir, engine::LoadLimits limits,
                             ServiceMetrics& metrics, Logger& logger, cache::ResultCache* results)
    : store_(store),
      work_dir_(std::move(work_dir)),
      limits_(limits),
      metrics_(metrics),
      logger_(logger),
      results_(results) {}

namespace {

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw EngineError(ErrorCode::kIo, path.string() + ": cannot read back");
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

double Seconds(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

v1::Done BakeJobRunner::StoreOutputs(const fs::path& dir, Job& job, const std::string& key) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  // Read and hash everything first, and store only after a last check, so a job cancelled at
  // this point stores nothing.
  std::vector<std::pair<std::string, std::shared_ptr<const std::string>>> blobs;
  for (const fs::path& f : files) {
    blobs.emplace_back(f.filename().string(), std::make_shared<const std::string>(ReadFile(f)));
  }
  ServiceJobControl(job).Check();
  v1::Done done;
  std::vector<cache::CachedFile> cached;
  for (const auto& [name, bytes] : blobs) {
    const cache::BlobDigest d = cache::DigestOf(*bytes);
    store_.Put(d, bytes);
    cached.push_back({name, d, bytes});
    v1::OutputFile* out = done.add_outputs();
    out->set_path(name);
    out->mutable_digest()->set_hash(d.hash);
    out->mutable_digest()->set_size_bytes(d.size_bytes);
    if (name == "manifest.json") done.set_manifest_json(*bytes);
  }
  if (results_) {
    // The blobs are stored above (the client fetches them); a result the cache cannot take
    // is still a successful bake.
    try {
      if (results_->Store(key, cached) == cache::PutOutcome::kNondeterministic) {
        logger_.Warn("a second bake of a cached key gave other output bytes (non-deterministic); "
                     "the cached result is kept",
                     {{"job", job.id()}, {"key", key}});
      }
    } catch (const EngineError& e) {
      logger_.Warn("result not cached", {{"job", job.id()}, {"key", key}, {"what", e.what()}});
    }
  }
  return done;
}

void BakeJobRunner::Run(Job& job, engine::EngineContext& context) {
  ServiceJobControl control(job);
  const fs::path tmp = work_dir_ / job.id();
  std::error_code ec;
  try {
    control.Check();
    engine::Job engine_job = job.input().job;
    job.PostStarted(static_cast<std::uint32_t>(engine::StageCount(engine_job)));

    auto t0 = Clock::now();
    std::vector<std::span<const std::byte>> files;
    for (const auto& f : job.input().files)
      files.push_back(std::as_bytes(std::span(f->data(), f->size())));
    std::string key;
    if (results_) {
      key = !job.input().key.empty() ? job.input().key
                                     : cache::ResultKey(engine_job, files, context.identity);
      if (auto hit = results_->Lookup(key)) {
        v1::Done done;
        done.set_key(key);
        done.set_cache_hit(true);
        for (const cache::CachedFile& f : *hit) {
          v1::OutputFile* out = done.add_outputs();
          out->set_path(f.path);
          out->mutable_digest()->set_hash(f.digest.hash);
          out->mutable_digest()->set_size_bytes(f.digest.size_bytes);
          if (f.path == "manifest.json") done.set_manifest_json(*f.bytes);
        }
        metrics_.StageDuration("cache_hit", Seconds(t0));
        job.Succeed(std::move(done));
        return;
      }
    }
    const engine::Probe probe = LoadJobProbe(engine_job, files, limits_, job.input().probe_name);
    metrics_.StageDuration("load", Seconds(t0));

    const engine::BakeResult result = engine::Bake(probe, std::move(engine_job), context, control);
    for (const auto& [stage, ms] : result.timings_ms) metrics_.StageDuration(stage, ms / 1000.0);

    t0 = Clock::now();
    fs::remove_all(tmp, ec);
    fs::create_directories(tmp, ec);
    if (ec) throw EngineError(ErrorCode::kIo, tmp.string() + ": cannot create: " + ec.message());
    engine::WriteBakeOutputs(result, tmp.string());
    v1::Done done = StoreOutputs(tmp, job, key.empty() ? result.key : key);
    done.set_key(result.key);
    fs::remove_all(tmp, ec);
    metrics_.StageDuration("store", Seconds(t0));
    job.Succeed(std::move(done));
  } catch (const EngineError& e) {
    fs::remove_all(tmp, ec);
    grpc::Status status = ToGrpcStatus(e);
    if (e.code() == ErrorCode::kCancelled && job.cancel_reason() == CancelReason::kShutdown) {
      status = grpc::Status(grpc::StatusCode::UNAVAILABLE, e.what());
    }
    job.Fail(status, engine::ErrorCodeName(e.code()));
  } catch (const std::exception& e) {
    fs::remove_all(tmp, ec);
    logger_.Error("job failed with an unexpected exception",
                  {{"job", job.id()}, {"what", e.what()}});
    job.Fail(grpc::Status(grpc::StatusCode::INTERNAL, e.what()), "internal");
  }
}

}  // namespace probebake::service
