// One bake job of the daemon: its inputs, its event log (what Bake and WatchJob stream), its
// cancellation request and its deadline. Thread-safe: the scheduler's worker posts events, gRPC
// reactors read them and are woken through subscriptions.
#pragma once

#include <grpcpp/support/status.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cache/blob_store.h"
#include "engine/image/probe.h"
#include "engine/job/job.h"
#include "probebake/v1/service.pb.h"

namespace probebake::service {

using Clock = std::chrono::steady_clock;

enum class CancelReason { kNone, kClient, kShutdown };

// What a job bakes: the validated spec and the probe's bytes (one file or six faces), held from
// submission to the end of the job so that evicting a blob cannot fail a queued job.
struct JobInput {
  engine::Job job;
  std::vector<engine::ProbeFile> files;  // one file or six faces, with their verified digests
  std::string probe_name;
  // The result key (cache/cached_bake.h BakeKey), set by the scheduler: identical keys share
  // one job, unless skip_cache.
  std::string key;
  bool skip_cache = false;  // neither look up nor store the result; join no other job
  std::string client;       // who submitted it (service/auth.h): fair queueing and job limits
};

class Job {
 public:
  Job(std::string id, JobInput input, Clock::time_point accepted,
      std::optional<Clock::time_point> deadline);
  Job(const Job&) = delete;
  Job& operator=(const Job&) = delete;

  const std::string& id() const { return id_; }
  const JobInput& input() const { return input_; }
  // Drops the probe's bytes once the job has ended (finished jobs are kept for a while; their
  // probes stay in the blob store as long as it keeps them). Only the job's runner reads them.
  void ReleaseInputs() { input_.files.clear(); }
  std::optional<Clock::time_point> deadline() const {
    const Clock::rep d = deadline_.load();
    if (d == kNoDeadline) return std::nullopt;
    return Clock::time_point(Clock::duration(d));
  }
  // A caller attached to this job (single flight) may wait longer: the job's deadline becomes
  // the later of the two (nullopt: none). A caller with an earlier deadline is ended by its own
  // call deadline, not by the job's.
  void ExtendDeadline(std::optional<Clock::time_point> deadline);
  Clock::time_point accepted() const { return accepted_; }

  // Events. Each gets the job id, the next seq and the elapsed time. A Queued event supersedes a
  // previous Queued, a Progress one a previous Progress of the same stage (so the log stays short
  // and a re-attaching client gets the latest state). Nothing is posted after Done or Failed.
  void PostQueued(std::uint32_t position);
  void PostStarted(std::uint32_t stage_count);
  void PostProgress(std::string_view stage, int stage_index, int stage_count, double fraction);
  void Succeed(v1::Done done);
  // `status` must not be OK. `engine_error` is the engine's error name, or "".
  void Fail(const grpc::Status& status, std::string_view engine_error);

  v1::JobState state() const;
  bool terminal() const;
  // OK until the job ends; then OK after Done, else the failure's status.
  grpc::Status final_status() const;
  // Events with seq > after_seq, in order.
  std::vector<v1::BakeEvent> EventsAfter(std::uint32_t after_seq) const;
  v1::BakeEvent LastEvent() const;
  Clock::time_point finished_at() const;

  // `on_event` is called (from the posting thread) after every event. After Unsubscribe returns,
  // the callback is not running and will not be called again.
  // `client` is whose stream it is (service/auth.h).
  std::uint64_t Subscribe(std::function<void()> on_event, std::string client = {});
  void Unsubscribe(std::uint64_t subscription);
  // Callers of this job other than the caller: its subscribed event streams and the submissions
  // whose stream is not subscribed yet, less the caller's own stream - `attachment` if it is
  // still subscribed and is `client`'s, or with attachment 0 any one stream of `client`. A client
  // cannot pass for another's stream.
  std::size_t CallersOtherThan(std::uint64_t attachment, const std::string& client);
  // A Bake submission joined this job (Scheduler::Submit); CallerSubscribed() once its event
  // stream has subscribed.
  void AddPendingCaller() { pending_callers_.fetch_add(1); }
  void CallerSubscribed() { pending_callers_.fetch_sub(1); }

  // The clients that submitted this job (service/auth.h): identical requests share one job, and
  // each submitter may watch, cancel and fetch it.
  void AddOwner(const std::string& client) {
    std::lock_guard lock(mutex_);
    owners_.insert(client);
  }
  bool OwnedBy(const std::string& client) const {
    std::lock_guard lock(mutex_);
    return owners_.contains(client);
  }

  // The first reason given wins. The bake notices at its next JobControl::Check().
  void RequestCancel(CancelReason reason);
  CancelReason cancel_reason() const { return cancel_reason_.load(); }

 private:
  void Post(v1::BakeEvent event, bool terminal, const grpc::Status& status);
  void Notify();

  const std::string id_;
  JobInput input_;
  const Clock::time_point accepted_;
  static constexpr Clock::rep kNoDeadline = std::numeric_limits<Clock::rep>::max();
  std::atomic<Clock::rep> deadline_;  // time_since_epoch().count(), or kNoDeadline
  std::atomic<CancelReason> cancel_reason_{CancelReason::kNone};

  mutable std::mutex mutex_;  // guards the fields below
  std::vector<v1::BakeEvent> events_;
  std::uint32_t next_seq_ = 1;
  v1::JobState state_ = v1::JOB_STATE_QUEUED;
  grpc::Status final_status_;
  Clock::time_point finished_at_{};
  std::set<std::string> owners_;

  std::mutex subscribers_mutex_;  // held while callbacks run
  struct Subscriber {
    std::function<void()> on_event;
    std::string client;
  };
  std::map<std::uint64_t, Subscriber> subscribers_;
  std::atomic<int> pending_callers_{0};
  std::uint64_t next_subscription_ = 1;
};

bool IsTerminal(const v1::BakeEvent& event);

}  // namespace probebake::service
