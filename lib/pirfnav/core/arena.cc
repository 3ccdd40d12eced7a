#include "pirfnav/core/arena.h"

#include <cstring>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace pirfnav {

Status Arena::Allocate(std::size_t bytes) {
  Release();
  base_ = static_cast<std::uint8_t*>(
      ::operator new(bytes, std::align_val_t{BlockAlign(bytes)}, std::nothrow));
  if (base_ == nullptr) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "cannot allocate %zu bytes for the pirfnav stores",
                         bytes);
  }
  capacity_ = bytes;
  owned_ = true;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (BlockAlign(bytes) == kHugePage) ::madvise(base_, bytes, MADV_HUGEPAGE);
#endif
  return Status::Ok();
}

Status Arena::Adopt(void* buffer, std::size_t bytes) {
  Release();
  if (buffer == nullptr) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "external buffer is null");
  }
  base_ = static_cast<std::uint8_t*>(buffer);
  capacity_ = bytes;
  owned_ = false;
  return Status::Ok();
}

void* Arena::TakeBytes(std::size_t bytes, std::size_t align) {
  // Align relative to address 0 when we have a base, relative to 0 otherwise;
  // sizing assumes a worst-case misaligned start by padding with `align`.
  if (sizing_) {
    used_ += bytes + align;
    return nullptr;
  }
  std::uintptr_t start = reinterpret_cast<std::uintptr_t>(base_) + used_;
  std::uintptr_t aligned = (start + align - 1) & ~(std::uintptr_t{align} - 1);
  std::size_t offset = aligned - reinterpret_cast<std::uintptr_t>(base_);
  if (base_ == nullptr || offset + bytes > capacity_) return nullptr;
  used_ = offset + bytes;
  return base_ + offset;
}

void Arena::Release() {
  if (owned_ && base_ != nullptr) {
    ::operator delete(base_, std::align_val_t{BlockAlign(capacity_)});
  }
  base_ = nullptr;
  capacity_ = 0;
  used_ = 0;
  owned_ = false;
  sizing_ = false;
}

}  // namespace pirfnav
