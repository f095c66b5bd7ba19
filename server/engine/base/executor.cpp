#include "engine/base/executor.h"

#include <algorithm>
#include <exception>

namespace probebake::engine {

struct Executor::Batch {
  std::size_t n = 0;
  std::size_t grain = 1;
  const std::function<void(std::size_t, std::size_t)>* body = nullptr;
  const std::function<void()>* interrupt = nullptr;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  std::size_t active = 0;  // guarded by Executor::mutex_
  std::condition_variable done;
};

Executor::Executor(unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  for (unsigned t = 1; t < threads; ++t) workers_.emplace_back([this] { WorkerLoop(); });
}

Executor::~Executor() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

void Executor::RunChunks(Batch& batch) {
  for (;;) {
    const std::size_t begin = batch.next.fetch_add(batch.grain);
    if (begin >= batch.n || batch.failed.load()) return;
    try {
      if (batch.interrupt) (*batch.interrupt)();
      (*batch.body)(begin, std::min(batch.n, begin + batch.grain));
    } catch (...) {
      std::lock_guard lock(batch.error_mutex);
      if (!batch.error) batch.error = std::current_exception();
      batch.failed = true;
    }
  }
}

void Executor::WorkerLoop() {
  std::size_t seen = 0;
  for (;;) {
    Batch* batch = nullptr;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || (batch_ != nullptr && generation_ != seen); });
      if (stop_) return;
      seen = generation_;
      batch = batch_;
      ++batch->active;
    }
    RunChunks(*batch);
    {
      std::lock_guard lock(mutex_);
      if (--batch->active == 0) batch->done.notify_all();
    }
  }
}

void Executor::ParallelFor(std::size_t n, std::size_t grain,
                           const std::function<void(std::size_t, std::size_t)>& body) {
  if (n == 0) return;
  std::lock_guard run_lock(run_mutex_);
  Batch batch;
  batch.n = n;
  batch.grain = std::max<std::size_t>(1, grain);
  batch.body = &body;
  if (interrupt_) batch.interrupt = &interrupt_;
  if (!workers_.empty() && n > batch.grain) {
    {
      std::lock_guard lock(mutex_);
      batch_ = &batch;
      ++generation_;
    }
    wake_.notify_all();
    RunChunks(batch);
    std::unique_lock lock(mutex_);
    batch_ = nullptr;
    batch.done.wait(lock, [&] { return batch.active == 0; });
  } else {
    RunChunks(batch);
  }
  if (batch.error) std::rethrow_exception(batch.error);
}

void Executor::SetInterrupt(std::function<void()> check) {
  std::lock_guard run_lock(run_mutex_);
  interrupt_ = std::move(check);
}

}  // namespace probebake::engine
