// Host memory for the large arrays of a bake (pyramids, plans, device-visible buffers).
//
// Touching fresh memory costs a page fault per 4 KiB page; on the virtual machines we bake on that
// is ~16 us a page, i.e. ~4 ms per MiB, more than the filters themselves (measured: a 64 MiB
// std::vector costs 270 ms to zero-fill, the same with transparent huge pages 5-10 ms). Blocks of
// at least kHugeThreshold bytes are therefore mapped 2 MiB-aligned and marked MADV_HUGEPAGE (used
// when the kernel's transparent huge pages are in `madvise` or `always` mode, harmless otherwise);
// smaller blocks come from operator new aligned to kSmallAlignment. The alignment lets OpenCL use
// a block in place (CL_MEM_USE_HOST_PTR) instead of copying it, and makes the kernels' vector
// loads (float8, float16: up to 64-byte alignment) legal on it. Freed large blocks are kept, up to
// kHostPoolBytes in all (the oldest unmapped first), for the next allocation of the same rounded
// size (a bake's pyramid and plans reuse the last bake's pages instead of faulting in fresh ones:
// ~10 ms a bake at face 256).
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace probebake::engine::opencl {

inline constexpr std::size_t kHugeThreshold = std::size_t{1} << 20;
inline constexpr std::size_t kHugePage = std::size_t{2} << 20;
inline constexpr std::size_t kSmallAlignment = 128;  // CL_DEVICE_MEM_BASE_ADDR_ALIGN of PoCL
inline constexpr std::size_t kHostPoolBytes = std::size_t{128} << 20;

void* AllocateHost(std::size_t bytes);  // throws std::bad_alloc
void FreeHost(void* p, std::size_t bytes) noexcept;
// Bytes of freed large blocks kept for reuse now (at most kHostPoolBytes).
std::size_t PooledHostBytes();

template <typename T>
struct HostAllocator {
  using value_type = T;
  HostAllocator() = default;
  template <typename U>
  HostAllocator(const HostAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(AllocateHost(n * sizeof(T))); }
  void deallocate(T* p, std::size_t n) noexcept { FreeHost(p, n * sizeof(T)); }
  template <typename U>
  bool operator==(const HostAllocator<U>&) const {
    return true;
  }
};

template <typename T>
using HostVector = std::vector<T, HostAllocator<T>>;

}  // namespace probebake::engine::opencl
