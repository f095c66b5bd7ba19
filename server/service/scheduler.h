// The daemon's job queue: a bounded queue in front of a fixed set of bake slots (one worker thread
// and one EngineContext each, created by the composition root). Submitting to a full queue, or
// past the client's max_jobs_per_client, fails at once with RESOURCE_EXHAUSTED; jobs are kept
// after they end for `retention_seconds` so that WatchJob, GetJob and fetches work after a
// disconnect.
//
// Fair queueing: a free slot takes the oldest queued job of the client with the fewest running
// jobs and, among those, the one served longest ago (a client with nothing running or recently
// started first), so one client's long batch does not make the others wait behind all of it:
// clients get slots in turn, and within a client jobs run in submission order.
#pragma once

#include <grpcpp/support/status.h>

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "engine/pipeline/bake.h"
#include "service/activity.h"
#include "service/job.h"
#include "service/logger.h"
#include "service/metrics.h"

namespace probebake::service {

// Runs one job to its end: it must call job.Succeed or job.Fail before returning.
class JobRunner {
 public:
  virtual ~JobRunner() = default;
  virtual void Run(Job& job, engine::EngineContext& context) = 0;
};

struct SchedulerOptions {
  // Jobs that may wait besides the running ones (0 = only as many as there are free slots).
  std::uint32_t max_queued = 16;
  // Longest a job may take from submission, in seconds; 0 = no limit beyond the call's deadline.
  double max_job_seconds = 0;
  // How long finished jobs are remembered, in seconds.
  double retention_seconds = 600;
  // Jobs one client (JobInput::client) may have queued or running; one more is
  // RESOURCE_EXHAUSTED (0 = no limit). A request attached to an identical job does not count.
  std::uint32_t max_jobs_per_client = 8;
};

class Scheduler {
 public:
  // One worker thread per slot; the slots must outlive the scheduler.
  Scheduler(SchedulerOptions options, std::vector<engine::EngineContext*> slots, JobRunner& runner,
            ServiceMetrics& metrics, Logger& logger, ActivityClock& activity);
  ~Scheduler();
  Scheduler(const Scheduler&) = delete;
  Scheduler& operator=(const Scheduler&) = delete;

  // Queues a job and posts its Queued event. On refusal returns nullptr and sets *status to
  // UNAVAILABLE (shutting down) or RESOURCE_EXHAUSTED (queue full).
  // The returned job counts the caller as pending until its event stream subscribes
  // (Job::CallerSubscribed), so a cancel in between cannot take the job from under it.
  // Single flight: a job whose result key equals that of a queued or running job is not queued
  // again; the caller is attached to that job (and streams its events) and the job's deadline is
  // extended to the caller's if that is later, so one bake serves every identical request.
  std::shared_ptr<Job> Submit(JobInput input, std::optional<Clock::time_point> deadline,
                              grpc::Status* status);
  std::shared_ptr<Job> Find(const std::string& id) const;
  // Cancels a job (CancelReason::kClient); a queued job fails at once. nullptr if unknown.
  // A job that event streams other than the caller's own still watch is not cancelled: identical
  // requests share one job, so the caller is only detached and the work goes on for the others;
  // *other_callers (may be null) receives their number. The caller's stream is `attachment`, or
  // with 0 any one of the job's streams.
  std::shared_ptr<Job> Cancel(const std::string& id, std::uint64_t attachment = 0,
                              std::size_t* other_callers = nullptr,
                              const std::string& client = {});

  // Housekeeping, called periodically: fails queued jobs whose deadline passed, forgets finished
  // jobs past the retention time.
  void Tick();

  // Shutdown, step 1: refuse new jobs; queued jobs fail with UNAVAILABLE.
  void StopAccepting();
  // Waits until no job runs or `until` passes; true if none runs.
  bool WaitIdle(Clock::time_point until);
  // Asks every running job to stop at its next kernel dispatch.
  void CancelRunning(CancelReason reason);
  // Cancels everything and joins the workers. Idempotent; the destructor calls it.
  void Stop();

  std::size_t queued() const;
  std::size_t running() const;
  bool accepting() const;
  std::uint32_t max_concurrent() const { return static_cast<std::uint32_t>(slots_.size()); }
  std::uint32_t max_queued() const { return options_.max_queued; }
  double max_job_seconds() const { return options_.max_job_seconds; }

 private:
  void WorkerLoop(engine::EngineContext& context);
  // Posts each queued job's position; call without mutex_ held.
  void PostPositions(const std::vector<std::shared_ptr<Job>>& queue);
  void FailQueued(const std::shared_ptr<Job>& job, const grpc::Status& status);
  void RecordOutcome(const Job& job);
  std::vector<std::shared_ptr<Job>> QueueSnapshotLocked() const;
  // The queued job a free slot takes next (fair queueing, file comment); queue_ is not empty.
  std::deque<std::shared_ptr<Job>>::iterator NextLocked();
  std::size_t ClientJobsLocked(const std::string& client) const;
  void UpdateGaugesLocked();
  std::string NewIdLocked();

  const SchedulerOptions options_;
  const std::vector<engine::EngineContext*> slots_;
  JobRunner& runner_;
  ServiceMetrics& metrics_;
  Logger& logger_;
  ActivityClock& activity_;

  mutable std::mutex mutex_;
  std::condition_variable work_cv_;
  std::condition_variable idle_cv_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::unordered_set<std::shared_ptr<Job>> running_;
  std::unordered_map<std::string, std::shared_ptr<Job>> jobs_;
  std::unordered_map<std::string, std::shared_ptr<Job>> in_flight_;  // by result key
  bool accepting_ = true;
  bool stopping_ = false;
  std::mt19937_64 id_rng_;
  std::vector<std::thread> workers_;
  // Fair queueing: the start number of each client's latest job (clients with jobs only).
  std::unordered_map<std::string, std::uint64_t> last_start_;
  std::uint64_t starts_ = 0;
};

// The metrics label of a finished job: "ok" or the status name in lower case.
std::string OutcomeLabel(const grpc::Status& status);

}  // namespace probebake::service
