// Counts every heap allocation in the process: include in exactly one
// translation unit of a test executable (it defines the allocation
// functions). malloc & co. forward to glibc's __libc_* entry points, so
// allocations by libstdc++, glibc and libraries count too; operator new
// goes through the counted malloc.
//
//   const long before = pirfnav_test::Allocations();
//   ... code under test ...
//   CHECK(pirfnav_test::Allocations() == before);
//
// ThreadAllocations() counts the calling thread's only.
#pragma once

#include <atomic>
#include <cerrno>
#include <cstddef>
#include <new>

namespace pirfnav_test {
inline std::atomic<long> g_allocations{0};
// The calling thread's share, to tell a consumer's allocations from those
// of a library's own threads (static TLS of the executable: reading it
// allocates nothing).
inline thread_local long t_allocations = 0;
inline long Allocations() { return g_allocations.load(std::memory_order_relaxed); }
inline long ThreadAllocations() { return t_allocations; }
inline void Count() {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  ++t_allocations;
}
}  // namespace pirfnav_test

#include "../libc_alloc.h"  // glibc's allocator, or ASan's under PIRFNAV_SANITIZE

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
void free(void* p) noexcept { __libc_free(p); }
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
}  // extern "C"

void* operator new(std::size_t n) {
  void* p = malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { return malloc(n == 0 ? 1 : n); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { return malloc(n == 0 ? 1 : n); }
void* operator new(std::size_t n, std::align_val_t a) {
  void* p = memalign(static_cast<std::size_t>(a), n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return memalign(static_cast<std::size_t>(a), n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return memalign(static_cast<std::size_t>(a), n == 0 ? 1 : n);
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
