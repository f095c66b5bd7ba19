// When the daemon last did anything (an RPC arrived, a job ended): the idle-exit timer of an
// auto-started daemon reads it.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>

namespace probebake::service {

class ActivityClock {
 public:
  using Clock = std::chrono::steady_clock;
  ActivityClock() { Touch(); }
  void Touch() { last_.store(Clock::now().time_since_epoch().count(), std::memory_order_relaxed); }
  Clock::time_point last() const {
    return Clock::time_point(Clock::duration(last_.load(std::memory_order_relaxed)));
  }

 private:
  std::atomic<Clock::rep> last_;
};

}  // namespace probebake::service
