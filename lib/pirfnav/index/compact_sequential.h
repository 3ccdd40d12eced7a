// Sequential matching (I_t against I_{t-1}, thesis 4.2) with the integer
// kernels of compact.h: MatchSequential of pirf/sequential_matcher.h on
// quantised descriptors (Config::compact_sequential). Same contract and
// results except where quantisation moves a ratio test across theta; the
// window keeps the float descriptors, which PIRFs are averaged from.
//
// Each frame's descriptors are quantised once, when the frame is current,
// and kept as the next frame's references.
#pragma once

#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/index/compact_search.h"
#include "pirfnav/pirf/frame_window.h"

namespace pirfnav {

class CompactSequentialMatcher {
 public:
  bool Init(Arena* arena, int max_keypoints);
  // Forget the previous frame's quantised copy (window cleared).
  void Reset() { previous_frame_ = -1; }

  // As MatchSequential(previous, current, max_chain, theta,
  // lone_second_angle, ...).
  int Match(const WindowFrame* previous, WindowFrame* current, int max_chain,
            float theta, float lone_second_angle);

 private:
  CompactDescriptor* previous_ = nullptr;  // max_keypoints
  CompactDescriptor* current_ = nullptr;   // max_keypoints
  QueryDescriptor* block_ = nullptr;       // kCompactMaxQueries
  std::int32_t* dots_ = nullptr;           // kCompactScratchInts
  NearestTwoInt* state_ = nullptr;         // kCompactMaxQueries
  int previous_frame_ = -1;                // frame index previous_ holds
};

}  // namespace pirfnav
