#include "cli/interrupt.h"

#include <signal.h>

namespace probebake::cli {

namespace {
sigset_t Signals() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  return set;
}
}  // namespace

InterruptWatcher::InterruptWatcher() {
  const sigset_t set = Signals();
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  thread_ = std::thread([this] {
    const sigset_t signals = Signals();
    const timespec timeout{0, 100 * 1000 * 1000};
    while (!stop_.load()) {
      if (::sigtimedwait(&signals, nullptr, &timeout) <= 0) continue;
      interrupted_ = true;
      // Run under the lock, so Disarm() returns only once the callback is not running.
      std::lock_guard lock(mutex_);
      for (auto& [thread, callback] : callbacks_) callback();
      callbacks_.clear();
    }
  });
}

InterruptWatcher::~InterruptWatcher() {
  stop_ = true;
  thread_.join();
}

void InterruptWatcher::Arm(std::function<void()> on_interrupt) {
  std::lock_guard lock(mutex_);
  if (interrupted_.load()) {
    on_interrupt();
    return;
  }
  callbacks_[std::this_thread::get_id()] = std::move(on_interrupt);
}

void InterruptWatcher::Disarm() {
  std::lock_guard lock(mutex_);
  callbacks_.erase(std::this_thread::get_id());
}

}  // namespace probebake::cli
