#pragma once
// Counts heap allocations for the no-allocation tests of code that allocates through malloc (Eigen does, and
// libstdc++'s operator new calls malloc too). glibc lets a program replace malloc, free and friends; these
// replacements forward to glibc's __libc_* entry points and count the calls made while the calling thread
// has a MallocCounter alive. Include this header in exactly one source file of a test executable: the
// replacement then applies to that whole executable (and only to it). The system headers that declare the
// allocation functions come first, so the definitions below match their declarations on every target.
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <cstdlib>
#if defined(__x86_64__) || defined(__i386__)
#include <mm_malloc.h>
#endif
#include <malloc.h>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* p);
}

namespace hjarl::testing::detail {
// constinit thread_local: initial-exec TLS in the executable, readable from inside malloc without allocating.
constinit inline thread_local bool t_counting = false;
inline std::atomic<long> g_allocations{0};
inline void count_allocation() {
  if (t_counting) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace hjarl::testing::detail

extern "C" {
void* malloc(std::size_t size) noexcept {
  hjarl::testing::detail::count_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) noexcept {
  hjarl::testing::detail::count_allocation();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  hjarl::testing::detail::count_allocation();
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  hjarl::testing::detail::count_allocation();
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  hjarl::testing::detail::count_allocation();
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  hjarl::testing::detail::count_allocation();
  void* p = __libc_memalign(alignment, size);
  if (!p) return ENOMEM;
  *out = p;
  return 0;
}
void free(void* p) noexcept { __libc_free(p); }
}

namespace hjarl::testing {

// Counts the allocations of the calling thread during its lifetime.
class MallocCounter {
 public:
  MallocCounter() : start_(detail::g_allocations.load()) { detail::t_counting = true; }
  ~MallocCounter() { detail::t_counting = false; }
  MallocCounter(const MallocCounter&) = delete;
  MallocCounter& operator=(const MallocCounter&) = delete;
  long count() const { return detail::g_allocations.load() - start_; }

 private:
  long start_;
};

}  // namespace hjarl::testing
