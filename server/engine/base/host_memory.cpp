#include "engine/base/host_memory.h"

#include <sys/mman.h>

#include <cstdint>
#include <deque>
#include <mutex>
#include <utility>

namespace probebake::engine::opencl {

namespace {
std::size_t Rounded(std::size_t bytes) { return (bytes + kHugePage - 1) / kHugePage * kHugePage; }

// Freed large blocks kept for the next allocation of the same rounded size, oldest first; beyond
// kHostPoolBytes in all the oldest are unmapped. The bakes of a daemon then touch memory that is
// already mapped.
std::mutex pool_mutex;
std::deque<std::pair<std::size_t, void*>> pool;
std::size_t pool_bytes = 0;
}  // namespace

void* AllocateHost(std::size_t bytes) {
  if (bytes < kHugeThreshold) return ::operator new (bytes, std::align_val_t{kSmallAlignment});
  const std::size_t size = Rounded(bytes);
  {
    const std::lock_guard lock(pool_mutex);
    for (auto it = pool.rbegin(); it != pool.rend(); ++it) {  // the newest first
      if (it->first != size) continue;
      void* p = it->second;
      pool.erase(std::next(it).base());
      pool_bytes -= size;
      return p;
    }
  }
  // Over-map by one huge page and trim to a 2 MiB-aligned block of the rounded size.
  void* raw =
      ::mmap(nullptr, size + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) throw std::bad_alloc();
  char* base = static_cast<char*>(raw);
  char* aligned = reinterpret_cast<char*>((reinterpret_cast<std::uintptr_t>(base) + kHugePage - 1) /
                                          kHugePage * kHugePage);
  if (aligned > base) ::munmap(base, static_cast<std::size_t>(aligned - base));
  char* end = aligned + size;
  char* raw_end = base + size + kHugePage;
  if (raw_end > end) ::munmap(end, static_cast<std::size_t>(raw_end - end));
  ::madvise(aligned, size, MADV_HUGEPAGE);
  return aligned;
}

std::size_t PooledHostBytes() {
  const std::lock_guard lock(pool_mutex);
  return pool_bytes;
}

void FreeHost(void* p, std::size_t bytes) noexcept {
  if (!p) return;
  if (bytes < kHugeThreshold) {
    ::operator delete (p, std::align_val_t{kSmallAlignment});
    return;
  }
  const std::size_t size = Rounded(bytes);
  std::deque<std::pair<std::size_t, void*>> evicted;
  bool kept = false;
  if (size <= kHostPoolBytes) {
    const std::lock_guard lock(pool_mutex);
    try {
      pool.emplace_back(size, p);
      pool_bytes += size;
      kept = true;
      while (pool_bytes > kHostPoolBytes) {
        evicted.push_back(pool.front());
        pool_bytes -= pool.front().first;
        pool.pop_front();
      }
    } catch (...) {  // no memory for the bookkeeping: unmap instead
    }
  }
  if (!kept) ::munmap(p, size);
  for (const auto& [n, block] : evicted) ::munmap(block, n);
}

}  // namespace probebake::engine::opencl
