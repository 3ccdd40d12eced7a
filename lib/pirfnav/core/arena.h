// The one place where pirfnav takes memory.
//
// Init() computes the total size of every store from the config's
// capacities, then either takes a single block from the heap or uses a
// buffer the caller hands in, and carves it with this bump arena. Nothing is
// ever freed individually, so after Init() the pipeline cannot allocate.
#pragma once

#include <cstddef>
#include <cstdint>
#include <new>
#include <type_traits>

#include "pirfnav/core/status.h"

namespace pirfnav {

// Counts bytes in a first pass so the same carving code both sizes and
// fills the block (see MemoryBudget and PirfNav::Carve in pirfnav/pirfnav.h).
class Arena {
 public:
  Arena() = default;
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;
  ~Arena() { Release(); }

  // Sizing mode: Take() only accumulates the bytes it would use.
  void BeginSizing() {
    Release();
    sizing_ = true;
    used_ = 0;
  }
  std::size_t used() const { return used_; }
  std::size_t capacity() const { return capacity_; }

  // Owning mode: one heap block of `bytes` (nothrow).
  Status Allocate(std::size_t bytes);
  // External mode: the caller's buffer; pirfnav never frees it.
  Status Adopt(void* buffer, std::size_t bytes);

  // Returns zero-initialised, aligned storage for n objects of T, or
  // nullptr in sizing mode / when the block is exhausted (a sizing bug).
  template <typename T>
  T* Take(std::size_t n) {
    static_assert(std::is_trivially_destructible_v<T>,
                  "arena objects are never destroyed");
    void* p = TakeBytes(n * sizeof(T), alignof(T) < 64 ? 64 : alignof(T));
    if (p == nullptr) return nullptr;
    T* objects = static_cast<T*>(p);
    for (std::size_t i = 0; i < n; ++i) new (objects + i) T();
    return objects;
  }

 private:
  void* TakeBytes(std::size_t bytes, std::size_t align);
  void Release();

  // An owned block of 2 MiB or more starts on a 2 MiB boundary and asks
  // Linux for transparent huge pages (madvise): the stores are scanned
  // whole every frame, and 4 KiB pages cost one fault each at Init and TLB
  // misses after.
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;
  static constexpr std::size_t BlockAlign(std::size_t bytes) {
    return bytes >= kHugePage ? kHugePage : 64;
  }

  std::uint8_t* base_ = nullptr;
  std::size_t capacity_ = 0;
  std::size_t used_ = 0;
  bool owned_ = false;
  bool sizing_ = false;
};

}  // namespace pirfnav
