// Counts every heap allocation in the process, for the tests that prove
// "no allocation per frame": include in exactly one translation unit of a
// test executable (it defines the allocation functions; see
// pirfnav_counting_allocator in tests/CMakeLists.txt for the sanitizer
// build). malloc & co. forward to glibc's __libc_* entry points (ASan's
// under PIRFNAV_SANITIZE, tests/libc_alloc.h), so allocations by
// libstdc++, glibc, OpenCV, libjpeg and libcamera count too; operator new
// is counted on its own and then goes through the counted malloc.
//
//   const long before = pirfnav_test::Allocations();
//   ... code under test ...
//   CHECK(pirfnav_test::Allocations() == before);
//
// Allocations(): every malloc-family call (operator new included).
// News(): operator new / new[] calls only.  Frees(): free() calls.
// ThreadAllocations(): the calling thread's share of Allocations().
#pragma once

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstddef>
#include <new>

namespace pirfnav_test {
inline std::atomic<long> g_allocations{0};
inline std::atomic<long> g_news{0};
inline std::atomic<long> g_frees{0};
// The calling thread's share, to tell a consumer's allocations from those
// of a library's own threads (static TLS of the executable: reading it
// allocates nothing).
inline thread_local long t_allocations = 0;
inline long Allocations() { return g_allocations.load(std::memory_order_relaxed); }
inline long News() { return g_news.load(std::memory_order_relaxed); }
inline long Frees() { return g_frees.load(std::memory_order_relaxed); }
inline long ThreadAllocations() { return t_allocations; }
inline void Count() {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  ++t_allocations;
}
inline void CountNew() { g_news.fetch_add(1, std::memory_order_relaxed); }
}  // namespace pirfnav_test

#include "libc_alloc.h"  // glibc's allocator, or ASan's under PIRFNAV_SANITIZE

extern "C" {
void* __libc_malloc(std::size_t);
void __libc_free(void*);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);

void* malloc(std::size_t n) noexcept {
  pirfnav_test::Count();
  return __libc_malloc(n);
}
void free(void* p) noexcept {
  if (p != nullptr) pirfnav_test::g_frees.fetch_add(1, std::memory_order_relaxed);
  __libc_free(p);
}
void* calloc(std::size_t a, std::size_t b) noexcept {
  pirfnav_test::Count();
  return __libc_calloc(a, b);
}
void* realloc(void* p, std::size_t n) noexcept {
  pirfnav_test::Count();
  return __libc_realloc(p, n);
}
void* memalign(std::size_t align, std::size_t n) noexcept {
  pirfnav_test::Count();
  return __libc_memalign(align, n);
}
void* aligned_alloc(std::size_t align, std::size_t n) noexcept {
  pirfnav_test::Count();
  return __libc_memalign(align, n);
}
int posix_memalign(void** out, std::size_t align, std::size_t n) noexcept {
  pirfnav_test::Count();
  if (align < sizeof(void*) || (align & (align - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(align, n);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* valloc(std::size_t n) noexcept {
  pirfnav_test::Count();
  return __libc_memalign(4096, n);
}
void* pvalloc(std::size_t n) noexcept {
  pirfnav_test::Count();
  return __libc_memalign(4096, (n + 4095) & ~std::size_t{4095});
}
}  // extern "C"

namespace pirfnav_test {
inline void* CountedNew(std::size_t n) noexcept {
  CountNew();
  return malloc(n == 0 ? 1 : n);
}
inline void* CountedNewAligned(std::size_t n, std::align_val_t a) noexcept {
  CountNew();
  return memalign(std::max(static_cast<std::size_t>(a), sizeof(void*)), n == 0 ? 1 : n);
}
}  // namespace pirfnav_test

// The tests themselves are built with exceptions; a failed test allocation
// throws as the standard requires.
void* operator new(std::size_t n) {
  if (void* p = pirfnav_test::CountedNew(n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return pirfnav_test::CountedNew(n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return pirfnav_test::CountedNew(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  if (void* p = pirfnav_test::CountedNewAligned(n, a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return pirfnav_test::CountedNewAligned(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return pirfnav_test::CountedNewAligned(n, a);
}
void operator delete(void* p) noexcept { free(p); }
void operator delete[](void* p) noexcept { free(p); }
void operator delete(void* p, std::size_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t) noexcept { free(p); }
void operator delete(void* p, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { free(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { free(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { free(p); }
