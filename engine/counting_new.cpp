// Global operator new/delete that count allocations (EASTL's test-allocator approach), and, outside
// the sanitizers, malloc / calloc / realloc too (a C-library call such as fopen or strdup allocates
// through malloc, which operator new alone would not see). Linked only into tests and benchmarks;
// single-threaded engine, but the counters are atomic so that tools with worker threads stay
// correct.
#include <atomic>
#include <cstdlib>
#include <new>

#include "engine/allocation_counter.hpp"

// Under AddressSanitizer the sanitizer owns malloc: replacing it there would bypass its checks.
#if defined(__SANITIZE_ADDRESS__)
#define SAE_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SAE_COUNT_MALLOC 0
#endif
#endif
#if !defined(SAE_COUNT_MALLOC) && defined(__GLIBC__)
#define SAE_COUNT_MALLOC 1
#endif
#if !defined(SAE_COUNT_MALLOC)
#define SAE_COUNT_MALLOC 0
#endif

#if SAE_COUNT_MALLOC
// glibc's own allocator entry points, which its malloc, calloc and realloc wrap.
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* __libc_calloc(std::size_t count, std::size_t size);
extern "C" void* __libc_realloc(void* pointer, std::size_t size);
extern "C" void* __libc_memalign(std::size_t alignment, std::size_t size);
#endif

namespace {
std::atomic<std::uint64_t> g_allocations{0};
std::atomic<std::uint64_t> g_bytes{0};

void count(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  g_bytes.fetch_add(size, std::memory_order_relaxed);
}

// The allocator underneath, not counted again.
void* raw_allocate(std::size_t size) {
#if SAE_COUNT_MALLOC
  return __libc_malloc(size);
#else
  return std::malloc(size);
#endif
}
void* raw_allocate_aligned(std::size_t alignment, std::size_t size) {
#if SAE_COUNT_MALLOC
  return __libc_memalign(alignment, size);
#else
  return std::aligned_alloc(alignment, size);
#endif
}

void* counted_allocate(std::size_t size) {
  count(size);
  if (size == 0) size = 1;
  if (void* p = raw_allocate(size)) return p;
  throw std::bad_alloc();
}
void* counted_allocate_aligned(std::size_t size, std::size_t alignment) {
  count(size);
  if (size == 0) size = 1;
  const std::size_t rounded = (size + alignment - 1) / alignment * alignment;
  if (void* p = raw_allocate_aligned(alignment, rounded)) return p;
  throw std::bad_alloc();
}
}  // namespace

#if SAE_COUNT_MALLOC
// The definitions in the executable take the place of the C library's for every caller, the C
// library's own included; free stays glibc's (the memory is glibc's).
extern "C" void* malloc(std::size_t size) {
  count(size);
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t count_of, std::size_t size) {
  count(count_of * size);
  return __libc_calloc(count_of, size);
}
extern "C" void* realloc(void* pointer, std::size_t size) {
  count(size);
  return __libc_realloc(pointer, size);
}
#endif

namespace sae::engine {
bool allocation_counting_enabled() { return true; }
bool malloc_counting_enabled() { return SAE_COUNT_MALLOC != 0; }
AllocationCounts allocation_counts() {
  return {g_allocations.load(std::memory_order_relaxed), g_bytes.load(std::memory_order_relaxed)};
}
}  // namespace sae::engine

void* operator new(std::size_t size) { return counted_allocate(size); }
void* operator new[](std::size_t size) { return counted_allocate(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_allocate(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_allocate(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t al) {
  return counted_allocate_aligned(size, static_cast<std::size_t>(al));
}
void* operator new[](std::size_t size, std::align_val_t al) {
  return counted_allocate_aligned(size, static_cast<std::size_t>(al));
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
