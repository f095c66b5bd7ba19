#include "service/scheduler.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "cache/cached_bake.h"
#include "service/status.h"

namespace probebake::service {

std::string OutcomeLabel(const grpc::Status& status) {
  if (status.ok()) return "ok";
  std::string s(StatusCodeName(status.error_code()));
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

Scheduler::Scheduler(SchedulerOptions options, std::vector<engine::EngineContext*> slots,
                     JobRunner& runner, ServiceMetrics& metrics, Logger& logger,
                     ActivityClock& activity)
    : options_(options),
      slots_(std::move(slots)),
      runner_(runner),
      metrics_(metrics),
      logger_(logger),
      activity_(activity),
      id_rng_(std::random_device{}()) {
  for (engine::EngineContext* slot : slots_) {
    workers_.emplace_back([this, slot] { WorkerLoop(*slot); });
  }
}

Scheduler::~Scheduler() { Stop(); }

std::string Scheduler::NewIdLocked() {
  for (;;) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "job-%016llx", static_cast<unsigned long long>(id_rng_()));
    if (!jobs_.contains(buf)) return buf;
  }
}

std::size_t Scheduler::ClientJobsLocked(const std::string& client) const {
  std::size_t n = 0;
  for (const auto& j : queue_) n += j->input().client == client ? 1 : 0;
  for (const auto& j : running_) n += j->input().client == client ? 1 : 0;
  return n;
}

std::deque<std::shared_ptr<Job>>::iterator Scheduler::NextLocked() {
  std::unordered_map<std::string, std::size_t> running;
  for (const auto& j : running_) ++running[j->input().client];
  const auto rank = [&](const Job& j) {
    const auto last = last_start_.find(j.input().client);
    return std::pair{running[j.input().client], last == last_start_.end() ? 0 : last->second};
  };
  auto best = queue_.begin();
  auto best_rank = rank(**best);
  for (auto it = std::next(queue_.begin()); it != queue_.end(); ++it) {
    const auto r = rank(**it);
    if (r < best_rank) {  // ties keep the older job
      best = it;
      best_rank = r;
    }
  }
  last_start_[(*best)->input().client] = ++starts_;
  return best;
}

std::vector<std::shared_ptr<Job>> Scheduler::QueueSnapshotLocked() const {
  return {queue_.begin(), queue_.end()};
}

void Scheduler::UpdateGaugesLocked() {
  metrics_.SetQueueDepth(queue_.size());
  metrics_.SetRunning(running_.size());
}

void Scheduler::PostPositions(const std::vector<std::shared_ptr<Job>>& queue) {
  for (std::size_t i = 0; i < queue.size(); ++i)
    queue[i]->PostQueued(static_cast<std::uint32_t>(i));
}

void Scheduler::RecordOutcome(const Job& job) {
  const grpc::Status status = job.final_status();
  metrics_.JobFinished(OutcomeLabel(status));
  logger_.Info("job finished",
               {{"job", job.id()},
                {"outcome", OutcomeLabel(status)},
                {"message", status.error_message()},
                {"seconds", std::chrono::duration<double>(Clock::now() - job.accepted()).count()}});
}

std::shared_ptr<Job> Scheduler::Submit(JobInput input, std::optional<Clock::time_point> deadline,
                                       grpc::Status* status) {
  const Clock::time_point now = Clock::now();
  if (options_.max_job_seconds > 0) {
    const auto limit = now + std::chrono::duration_cast<Clock::duration>(
                                 std::chrono::duration<double>(options_.max_job_seconds));
    deadline = deadline ? std::min(*deadline, limit) : limit;
  }
  if (!slots_.empty() && input.key.empty()) {
    input.key = cache::BakeKey(input.job, input.files, slots_.front()->identity);
  }
  std::shared_ptr<Job> job;
  std::size_t position = 0;
  bool attached = false;
  {
    std::lock_guard lock(mutex_);
    const auto flight = input.skip_cache ? in_flight_.end() : in_flight_.find(input.key);
    if (accepting_ && flight != in_flight_.end() && !flight->second->terminal() &&
        flight->second->cancel_reason() == CancelReason::kNone) {
      job = flight->second;
      job->ExtendDeadline(deadline);
      job->AddPendingCaller();
      attached = true;
    } else if (!accepting_) {
      *status = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                             "the server is shutting down and accepts no new jobs");
    } else {
      const std::size_t free_slots = slots_.size() - std::min(slots_.size(), running_.size());
      if (queue_.size() >= options_.max_queued + free_slots) {
        *status = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                               "the job queue is full (" + std::to_string(running_.size()) +
                                   " running, " + std::to_string(queue_.size()) +
                                   " queued, max_queued_jobs " +
                                   std::to_string(options_.max_queued) + "); retry later");
      } else if (options_.max_jobs_per_client > 0 &&
                 ClientJobsLocked(input.client) >= options_.max_jobs_per_client) {
        *status = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                               "this client has " + std::to_string(options_.max_jobs_per_client) +
                                   " jobs queued or running (max_jobs_per_client); retry when "
                                   "one has finished");
      } else {
        job = std::make_shared<Job>(NewIdLocked(), std::move(input), now, deadline);
        job->AddPendingCaller();
        position = queue_.size();
        // The Queued event is posted before any worker can see the job, so it is always first.
        job->PostQueued(static_cast<std::uint32_t>(position));
        queue_.push_back(job);
        jobs_.emplace(job->id(), job);
        if (!job->input().key.empty() && !job->input().skip_cache) in_flight_[job->input().key] = job;
        UpdateGaugesLocked();
      }
    }
  }
  activity_.Touch();
  if (!job) {
    metrics_.JobFinished("rejected");
    logger_.Warn("job refused", {{"reason", status->error_message()}});
    return nullptr;
  }
  *status = grpc::Status::OK;
  if (attached) {
    metrics_.JobAttached();
    logger_.Info("request attached to an identical job", {{"job", job->id()}});
    return job;
  }
  logger_.Info("job queued",
               {{"job", job->id()}, {"probe", job->input().probe_name}, {"position", position}});
  work_cv_.notify_one();
  return job;
}

std::shared_ptr<Job> Scheduler::Find(const std::string& id) const {
  std::lock_guard lock(mutex_);
  const auto it = jobs_.find(id);
  return it == jobs_.end() ? nullptr : it->second;
}

void Scheduler::FailQueued(const std::shared_ptr<Job>& job, const grpc::Status& status) {
  job->Fail(status, status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED ? "deadline_exceeded"
                                                                               : "cancelled");
  job->ReleaseInputs();
  RecordOutcome(*job);
  idle_cv_.notify_all();
}

std::shared_ptr<Job> Scheduler::Cancel(const std::string& id, std::uint64_t attachment,
                                       std::size_t* other_callers, const std::string& client) {
  std::shared_ptr<Job> job;
  bool was_queued = false;
  std::vector<std::shared_ptr<Job>> queue;
  if (other_callers) *other_callers = 0;
  {
    std::lock_guard lock(mutex_);
    const auto it = jobs_.find(id);
    if (it == jobs_.end()) return nullptr;
    job = it->second;
    // The caller's own stream (its attachment, or without one any stream of its client: a plugin
    // running `probebake cancel JOB` beside its own `probebake bake`) does not count.
    const std::size_t others = job->CallersOtherThan(attachment, client);
    if (others > 0 && !job->terminal()) {
      if (other_callers) *other_callers = others;
      return job;  // others still wait for this job
    }
    job->RequestCancel(CancelReason::kClient);
    const auto q = std::find(queue_.begin(), queue_.end(), job);
    if (q != queue_.end()) {
      queue_.erase(q);
      was_queued = true;
      queue = QueueSnapshotLocked();
      UpdateGaugesLocked();
    }
  }
  activity_.Touch();
  if (was_queued) {
    FailQueued(
        job, grpc::Status(grpc::StatusCode::CANCELLED, "job cancelled by CancelJob while queued"));
    PostPositions(queue);
  }
  return job;
}

void Scheduler::Tick() {
  const Clock::time_point now = Clock::now();
  std::vector<std::shared_ptr<Job>> expired;
  std::vector<std::shared_ptr<Job>> queue;
  {
    std::lock_guard lock(mutex_);
    for (auto it = queue_.begin(); it != queue_.end();) {
      if ((*it)->deadline() && *(*it)->deadline() <= now) {
        expired.push_back(*it);
        it = queue_.erase(it);
      } else {
        ++it;
      }
    }
    if (!expired.empty()) {
      queue = QueueSnapshotLocked();
      UpdateGaugesLocked();
    }
    const auto retention = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(options_.retention_seconds));
    std::erase_if(jobs_, [&](const auto& kv) {
      return kv.second->terminal() && kv.second->finished_at() + retention < now;
    });
    std::erase_if(in_flight_, [](const auto& kv) { return kv.second->terminal(); });
  }
  for (const auto& job : expired) {
    FailQueued(job, grpc::Status(grpc::StatusCode::DEADLINE_EXCEEDED,
                                 "the job's deadline passed while it was queued"));
  }
  if (!expired.empty()) PostPositions(queue);
}

void Scheduler::StopAccepting() {
  std::deque<std::shared_ptr<Job>> queued;
  {
    std::lock_guard lock(mutex_);
    accepting_ = false;
    queued.swap(queue_);
    UpdateGaugesLocked();
  }
  for (const auto& job : queued) {
    job->RequestCancel(CancelReason::kShutdown);
    FailQueued(job, grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                 "the server is shutting down; the job had not started"));
  }
}

bool Scheduler::WaitIdle(Clock::time_point until) {
  std::unique_lock lock(mutex_);
  return idle_cv_.wait_until(lock, until, [&] { return running_.empty() && queue_.empty(); });
}

void Scheduler::CancelRunning(CancelReason reason) {
  std::lock_guard lock(mutex_);
  for (const auto& job : running_) job->RequestCancel(reason);
}

void Scheduler::Stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && workers_.empty()) return;
  }
  StopAccepting();
  CancelRunning(CancelReason::kShutdown);
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  work_cv_.notify_all();
  for (auto& w : workers_) w.join();
  workers_.clear();
}

std::size_t Scheduler::queued() const {
  std::lock_guard lock(mutex_);
  return queue_.size();
}

std::size_t Scheduler::running() const {
  std::lock_guard lock(mutex_);
  return running_.size();
}

bool Scheduler::accepting() const {
  std::lock_guard lock(mutex_);
  return accepting_;
}

void Scheduler::WorkerLoop(engine::EngineContext& context) {
  for (;;) {
    std::shared_ptr<Job> job;
    std::vector<std::shared_ptr<Job>> queue;
    {
      std::unique_lock lock(mutex_);
      work_cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      const auto next = NextLocked();
      job = *next;
      queue_.erase(next);
      running_.insert(job);
      queue = QueueSnapshotLocked();
      UpdateGaugesLocked();
    }
    PostPositions(queue);
    logger_.Info("job started", {{"job", job->id()}});
    try {
      runner_.Run(*job, context);
    } catch (const std::exception& e) {
      job->Fail(grpc::Status(grpc::StatusCode::INTERNAL, e.what()), "internal");
    }
    if (!job->terminal()) {
      job->Fail(grpc::Status(grpc::StatusCode::INTERNAL, "the job ended without a result"),
                "internal");
    }
    job->ReleaseInputs();
    RecordOutcome(*job);
    {
      std::lock_guard lock(mutex_);
      running_.erase(job);
      if (ClientJobsLocked(job->input().client) == 0) last_start_.erase(job->input().client);
      UpdateGaugesLocked();
    }
    activity_.Touch();
    idle_cv_.notify_all();
  }
}

}  // namespace probebake::service
