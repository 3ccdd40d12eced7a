#include "pirfnav/pirf/frame_window.h"

#include <cassert>

namespace pirfnav {

bool FrameWindow::Init(Arena* arena, int max_frames, int max_features) {
  max_frames_ = max_frames;
  max_features_ = max_features;
  newest_ = -1;
  size_ = 0;
  slots_ = arena->Take<WindowFrame>(static_cast<std::size_t>(max_frames));
  bool ok = slots_ != nullptr;
  const auto n = static_cast<std::size_t>(max_features);
  for (int i = 0; i < max_frames; ++i) {
    Descriptor* d = arena->Take<Descriptor>(n);
    std::int32_t* m = arena->Take<std::int32_t>(n);
    float* c = arena->Take<float>(n);
    std::uint8_t* l = arena->Take<std::uint8_t>(n);
    if (slots_ != nullptr) slots_[i] = WindowFrame{d, m, c, l, 0, -1};
    ok = ok && d && m && c && l;
  }
  return ok;
}

WindowFrame& FrameWindow::Push(int frame_index) {
  newest_ = (newest_ + 1) % max_frames_;
  if (size_ < max_frames_) ++size_;
  WindowFrame& f = slots_[newest_];
  f.count = 0;
  f.frame_index = frame_index;
  return f;
}

WindowFrame& FrameWindow::Back(int k) {
  assert(k >= 0 && k < size_);
  return slots_[(newest_ - k + max_frames_) % max_frames_];
}

const WindowFrame& FrameWindow::Back(int k) const {
  assert(k >= 0 && k < size_);
  return slots_[(newest_ - k + max_frames_) % max_frames_];
}

std::size_t FrameWindow::BytesPerSlot(int max_features) {
  const auto n = static_cast<std::size_t>(max_features);
  return n * (sizeof(Descriptor) + sizeof(std::int32_t) + sizeof(float) +
              sizeof(std::uint8_t));
}

}  // namespace pirfnav
