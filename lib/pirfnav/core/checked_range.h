// Hot loops that the sanitizer build leaves uninstrumented, and the checks
// they make instead.
//
// GCC instruments every element of a loop for ASan (a shadow-byte test per
// load) and UBSan (overflow, null, alignment, bounds per element) before it
// vectorises, so an instrumented 128-element dot product stays scalar and
// the compact/indexed search ran 10-40x slower in the sanitizer build than
// anything else in it. A kernel marked PIRFNAV_UNSANITIZED is compiled
// without that instrumentation and checks, once on entry, each whole range
// it reads or writes (PIRFNAV_CHECK_RANGE): every byte addressable, as ASan
// would have checked per element, and the pointer aligned for its type, as
// UBSan would have. A failed check prints what and where, lets ASan describe
// the address, prints the stack and exits with 1, as a sanitizer finding
// does.
//
// The float GEMM of the exact search (Eigen's gebp kernel, instantiated in
// core/descriptor_search.cc only) is left out the same way, by compiling
// that one file without the sanitizers (lib/CMakeLists.txt); its entry
// checks its ranges with these macros too, which is why they key on the
// build's PIRFNAV_SANITIZE and not on the compiler's __SANITIZE_ADDRESS__.
//
// Outside a sanitizer build (no PIRFNAV_SANITIZE) both macros are empty:
// the Release and embedded builds are not changed by this header.
#pragma once

#include <cstddef>

#if defined(PIRFNAV_SANITIZE)
#include <sanitizer/asan_interface.h>
#include <sanitizer/common_interface_defs.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>

#define PIRFNAV_UNSANITIZED __attribute__((no_sanitize("address", "undefined")))

namespace pirfnav::sanitizer {

[[noreturn]] inline void RangeFailure(const char* what, const void* at) {
  std::fprintf(stderr, "pirfnav: %s at %p (uninstrumented kernel's range check)\n", what, at);
  __asan_describe_address(const_cast<void*>(at));
  __sanitizer_print_stack_trace();
  std::_Exit(1);
}

template <typename T>
inline void CheckRange(const T* p, std::size_t count) {
  if (reinterpret_cast<std::uintptr_t>(p) % alignof(T) != 0) RangeFailure("misaligned pointer", p);
  void* bad = __asan_region_is_poisoned(const_cast<T*>(p), count * sizeof(T));
  if (bad != nullptr) RangeFailure("unaddressable memory", bad);
}

}  // namespace pirfnav::sanitizer

#define PIRFNAV_CHECK_RANGE(p, count) ::pirfnav::sanitizer::CheckRange((p), (count))
#else
#define PIRFNAV_UNSANITIZED
// Unevaluated: nothing runs, but the arguments count as used.
#define PIRFNAV_CHECK_RANGE(p, count) ((void)sizeof(p), (void)sizeof(count))
#endif
