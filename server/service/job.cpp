#include "service/job.h"

#include <algorithm>

#include "service/status.h"

namespace probebake::service {

bool IsTerminal(const v1::BakeEvent& event) { return event.has_done() || event.has_failed(); }

Job::Job(std::string id, JobInput input, Clock::time_point accepted,
         std::optional<Clock::time_point> deadline)
    : id_(std::move(id)),
      input_(std::move(input)),
      accepted_(accepted),
      deadline_(deadline ? deadline->time_since_epoch().count() : kNoDeadline) {}

void Job::ExtendDeadline(std::optional<Clock::time_point> deadline) {
  const Clock::rep want = deadline ? deadline->time_since_epoch().count() : kNoDeadline;
  Clock::rep now = deadline_.load();
  while (want > now && !deadline_.compare_exchange_weak(now, want)) {
  }
}

void Job::Post(v1::BakeEvent event, bool terminal, const grpc::Status& status) {
  {
    std::lock_guard lock(mutex_);
    if (state_ == v1::JOB_STATE_SUCCEEDED || state_ == v1::JOB_STATE_FAILED) return;
    event.set_job_id(id_);
    event.set_seq(next_seq_++);
    event.set_elapsed_seconds(std::chrono::duration<double>(Clock::now() - accepted_).count());
    if (!events_.empty()) {
      const v1::BakeEvent& last = events_.back();
      const bool supersedes = (event.has_queued() && last.has_queued()) ||
                              (event.has_progress() && last.has_progress() &&
                               event.progress().stage_index() == last.progress().stage_index());
      if (supersedes) events_.pop_back();
    }
    if (event.has_started()) state_ = v1::JOB_STATE_RUNNING;
    if (terminal) {
      state_ = status.ok() ? v1::JOB_STATE_SUCCEEDED : v1::JOB_STATE_FAILED;
      final_status_ = status;
      finished_at_ = Clock::now();
    }
    events_.push_back(std::move(event));
  }
  Notify();
}

void Job::Notify() {
  std::lock_guard lock(subscribers_mutex_);
  for (auto& [id, subscriber] : subscribers_) subscriber.on_event();
}

void Job::PostQueued(std::uint32_t position) {
  v1::BakeEvent e;
  e.mutable_queued()->set_position(position);
  Post(std::move(e), false, grpc::Status::OK);
}

void Job::PostStarted(std::uint32_t stage_count) {
  v1::BakeEvent e;
  e.mutable_started()->set_stage_count(stage_count);
  Post(std::move(e), false, grpc::Status::OK);
}

void Job::PostProgress(std::string_view stage, int stage_index, int stage_count, double fraction) {
  v1::BakeEvent e;
  v1::Progress* p = e.mutable_progress();
  p->set_stage(std::string(stage));
  p->set_stage_index(static_cast<std::uint32_t>(stage_index));
  p->set_stage_count(static_cast<std::uint32_t>(stage_count));
  p->set_fraction(fraction);
  Post(std::move(e), false, grpc::Status::OK);
}

void Job::Succeed(v1::Done done) {
  v1::BakeEvent e;
  *e.mutable_done() = std::move(done);
  Post(std::move(e), true, grpc::Status::OK);
}

void Job::Fail(const grpc::Status& status, std::string_view engine_error) {
  const grpc::Status s =
      status.ok() ? grpc::Status(grpc::StatusCode::INTERNAL, "failed with OK") : status;
  v1::BakeEvent e;
  v1::Failed* f = e.mutable_failed();
  f->set_code(static_cast<std::int32_t>(s.error_code()));
  f->set_code_name(std::string(StatusCodeName(s.error_code())));
  f->set_message(s.error_message());
  f->set_engine_error(std::string(engine_error));
  Post(std::move(e), true, s);
}

v1::JobState Job::state() const {
  std::lock_guard lock(mutex_);
  return state_;
}

bool Job::terminal() const {
  const v1::JobState s = state();
  return s == v1::JOB_STATE_SUCCEEDED || s == v1::JOB_STATE_FAILED;
}

grpc::Status Job::final_status() const {
  std::lock_guard lock(mutex_);
  return final_status_;
}

std::vector<v1::BakeEvent> Job::EventsAfter(std::uint32_t after_seq) const {
  std::lock_guard lock(mutex_);
  std::vector<v1::BakeEvent> out;
  for (const v1::BakeEvent& e : events_)
    if (e.seq() > after_seq) out.push_back(e);
  return out;
}

v1::BakeEvent Job::LastEvent() const {
  std::lock_guard lock(mutex_);
  return events_.empty() ? v1::BakeEvent() : events_.back();
}

Clock::time_point Job::finished_at() const {
  std::lock_guard lock(mutex_);
  return finished_at_;
}

std::uint64_t Job::Subscribe(std::function<void()> on_event, std::string client) {
  std::lock_guard lock(subscribers_mutex_);
  const std::uint64_t id = next_subscription_++;
  subscribers_.emplace(id, Subscriber{std::move(on_event), std::move(client)});
  return id;
}

std::size_t Job::CallersOtherThan(std::uint64_t attachment, const std::string& client) {
  std::lock_guard lock(subscribers_mutex_);
  const std::size_t all =
      subscribers_.size() + static_cast<std::size_t>(std::max(0, pending_callers_.load()));
  bool mine = false;
  if (attachment != 0) {
    // The caller's stream, if it is still there and is the caller's (a gone stream leaves
    // nothing to discount; another client's is not the caller's).
    const auto own = subscribers_.find(attachment);
    mine = own != subscribers_.end() && own->second.client == client;
  } else {
    for (auto it = subscribers_.begin(); !mine && it != subscribers_.end(); ++it)
      mine = it->second.client == client;
  }
  return all - (mine ? 1 : 0);
}

void Job::Unsubscribe(std::uint64_t subscription) {
  std::lock_guard lock(subscribers_mutex_);
  subscribers_.erase(subscription);
}

void Job::RequestCancel(CancelReason reason) {
  CancelReason expected = CancelReason::kNone;
  cancel_reason_.compare_exchange_strong(expected, reason);
}

}  // namespace probebake::service
