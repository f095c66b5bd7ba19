// A fixed pool of worker threads passed into every parallel algorithm (no hidden globals), and the
// per-job control: progress reports and cancellation checked between chunks of work.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string_view>
#include <thread>
#include <vector>

namespace probebake::engine {

class Executor {
 public:
  // threads = 0 uses std::thread::hardware_concurrency().
  explicit Executor(unsigned threads = 0);
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  unsigned threads() const { return static_cast<unsigned>(workers_.size()) + 1; }

  // Runs body(begin, end) over [0, n) split into chunks of at most `grain` items, on the pool and
  // the calling thread; returns when every chunk is done. The first exception thrown by a chunk
  // is rethrown here after the others finished or were skipped.
  void ParallelFor(std::size_t n, std::size_t grain,
                   const std::function<void(std::size_t, std::size_t)>& body);

  // While set, `check` runs before every chunk of every ParallelFor, on the thread that runs the
  // chunk (it must be thread-safe); an exception it throws ends the ParallelFor like a chunk's
  // would, so a cancelled job stops within one chunk of any parallel loop. Set for the time of
  // a job with InterruptScope.
  void SetInterrupt(std::function<void()> check);

 private:
  struct Batch;
  void WorkerLoop();
  static void RunChunks(Batch& batch);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  Batch* batch_ = nullptr;
  std::size_t generation_ = 0;
  bool stop_ = false;
  std::mutex run_mutex_;  // one ParallelFor at a time per executor
  std::function<void()> interrupt_;  // written only while no ParallelFor runs
};

// Progress and cancellation for one job. Check() throws EngineError(kCancelled or
// kDeadlineExceeded); algorithms call it between chunks, never inside a chunk's inner loop.
class JobControl {
 public:
  virtual ~JobControl() = default;
  // Stage `stage` (1-based) of `stages`, `fraction` in [0, 1] of that stage.
  virtual void Progress(std::string_view name, int stage, int stages, double fraction) = 0;
  virtual void Check() = 0;
  // How far the current stage has come, in [0, 1], from a loop that does not know which stage it
  // runs in (the OpenCL dispatch loop); the pipeline's stage control turns it into Progress()
  // (pipeline/bake_stages.cpp). Ignored by default.
  virtual void Fraction(double) {}
};

// Makes every chunk of `executor`'s parallel loops check `control` for the scope's lifetime.
class InterruptScope {
 public:
  InterruptScope(Executor& executor, JobControl& control) : executor_(executor) {
    executor_.SetInterrupt([&control] { control.Check(); });
  }
  ~InterruptScope() { executor_.SetInterrupt(nullptr); }
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  Executor& executor_;
};

// A JobControl that never cancels and ignores progress.
class NullJobControl final : public JobControl {
 public:
  void Progress(std::string_view, int, int, double) override {}
  void Check() override {}
};

}  // namespace probebake::engine
