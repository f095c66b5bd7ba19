#include "service/uploads.h"

#include <vector>

namespace probebake::service {

bool UploadLimits::Open(std::uint64_t id, const std::string& client, std::function<void()> expire) {
  std::lock_guard lock(mutex_);
  std::uint32_t& open = per_client_[client];
  if (open >= options_.max_per_client) {
    if (open == 0) per_client_.erase(client);
    return false;
  }
  ++open;
  streams_[id] = Stream{client, 0, Clock::now(), std::move(expire), false};
  return true;
}

void UploadLimits::Close(std::uint64_t id) {
  std::lock_guard lock(mutex_);
  const auto it = streams_.find(id);
  if (it == streams_.end()) return;
  held_ -= it->second.bytes;
  const auto c = per_client_.find(it->second.client);
  if (c != per_client_.end() && --c->second == 0) per_client_.erase(c);
  streams_.erase(it);
}

void UploadLimits::Touch(std::uint64_t id) {
  std::lock_guard lock(mutex_);
  const auto it = streams_.find(id);
  if (it != streams_.end()) it->second.last = Clock::now();
}

bool UploadLimits::Reserve(std::uint64_t id, std::int64_t bytes) {
  std::lock_guard lock(mutex_);
  const auto it = streams_.find(id);
  if (it == streams_.end() || held_ + bytes > options_.max_buffer_bytes) return false;
  it->second.bytes += bytes;
  held_ += bytes;
  return true;
}

int UploadLimits::ExpireIdle(Clock::time_point now) {
  if (options_.idle_seconds <= 0) return 0;
  const auto limit = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(options_.idle_seconds));
  std::lock_guard lock(mutex_);
  int expired = 0;
  for (auto& [id, s] : streams_) {
    if (!s.expired && now - s.last > limit) {
      s.expired = true;
      if (s.expire) s.expire();
      ++expired;
    }
  }
  return expired;
}

std::int64_t UploadLimits::held_bytes() const {
  std::lock_guard lock(mutex_);
  return held_;
}

std::size_t UploadLimits::open_streams() const {
  std::lock_guard lock(mutex_);
  return streams_.size();
}

}  // namespace probebake::service
