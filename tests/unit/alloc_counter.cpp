#include "alloc_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<std::size_t> g_allocations{0};
}

namespace itasc::test {
std::size_t allocationCount() { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace itasc::test

// malloc itself, interposed in the test executable (glibc): Eigen allocates through malloc,
// and EIGEN_RUNTIME_NO_MALLOC's check is an assertion that Release builds compile out, so
// counting here is what catches Eigen's allocations in every build type.
#if defined(__has_feature)  // clang: __has_feature(address_sanitizer); GCC: __SANITIZE_ADDRESS__
#if __has_feature(address_sanitizer)
#define ITASC_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(ITASC_ASAN)
#define ITASC_COUNT_IN_OPERATOR_NEW 1  // ASan owns malloc; count operator new only
#else
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
}
#endif

// Replaceable global allocation functions: every operator new in the test binary counts
// (through malloc, counted above).
void* operator new(std::size_t n) {
#ifdef ITASC_COUNT_IN_OPERATOR_NEW
  g_allocations.fetch_add(1, std::memory_order_relaxed);
#endif
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
#ifdef ITASC_COUNT_IN_OPERATOR_NEW
  g_allocations.fetch_add(1, std::memory_order_relaxed);
#endif
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
