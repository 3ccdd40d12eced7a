// The ring buffer of the last w_max frames that PIRF extraction reads.
//
// Each slot keeps what the thesis says must be retained (4.3.1): the frame's
// descriptors and the match-index vector to the frame before it, plus two
// values derived once when the frame arrives so that extraction never walks
// a chain twice: the chain length (how many consecutive frames, this one
// included, the feature is tracked through, capped at w_max) and the cosine
// of its link to the previous frame (the stability used by the 150 cap).
//
// Policy: Push() overwrites the oldest slot once w_max frames are held.
#pragma once

#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/descriptor.h"

namespace pirfnav {

struct WindowFrame {
  Descriptor* descriptors = nullptr;  // capacity: max_keypoints
  std::int32_t* match_prev = nullptr; // index into the previous frame, or -1
  float* match_cos = nullptr;         // cosine of that link (0 when none)
  std::uint8_t* chain_len = nullptr;  // 1..w_max
  int count = 0;
  int frame_index = -1;
};

class FrameWindow {
 public:
  // Takes max_frames slots of max_features each from the arena (sizing pass
  // included: see Arena).
  bool Init(Arena* arena, int max_frames, int max_features);

  // Makes the oldest slot the newest (count reset); returns it.
  WindowFrame& Push(int frame_index);
  // k = 0 is the newest frame, k = 1 the one before, ... (k < size()).
  WindowFrame& Back(int k);
  const WindowFrame& Back(int k) const;
  int size() const { return size_; }
  int max_frames() const { return max_frames_; }
  int max_features() const { return max_features_; }
  void Clear() { size_ = 0; }

  static std::size_t BytesPerSlot(int max_features);

 private:
  WindowFrame* slots_ = nullptr;
  int max_frames_ = 0;
  int max_features_ = 0;
  int newest_ = -1;
  int size_ = 0;
};

}  // namespace pirfnav
