// SIGINT / SIGTERM for a running command: the signals are blocked in every thread (construct the
// watcher first thing in main, before gRPC starts threads) and taken by one watcher thread, which
// calls the armed callback (for example to cancel the call and the job).
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <mutex>
#include <thread>

namespace probebake::cli {

class InterruptWatcher {
 public:
  InterruptWatcher();
  ~InterruptWatcher();
  InterruptWatcher(const InterruptWatcher&) = delete;
  InterruptWatcher& operator=(const InterruptWatcher&) = delete;

  // Called once, from the watcher thread, at the first signal (at once if one already came).
  // One callback per calling thread (the concurrent bakes of a batch each arm their own call);
  // Disarm removes the calling thread's.
  void Arm(std::function<void()> on_interrupt);
  void Disarm();
  bool interrupted() const { return interrupted_.load(); }

 private:
  std::atomic<bool> stop_{false};
  std::atomic<bool> interrupted_{false};
  std::mutex mutex_;
  std::map<std::thread::id, std::function<void()>> callbacks_;
  std::thread thread_;
};

}  // namespace probebake::cli
