#include "pirfnav/index/compact_sequential.h"

#include <utility>

namespace pirfnav {

bool CompactSequentialMatcher::Init(Arena* arena, int max_keypoints) {
  const auto n = static_cast<std::size_t>(max_keypoints);
  previous_ = arena->Take<CompactDescriptor>(n);
  current_ = arena->Take<CompactDescriptor>(n);
  block_ = arena->Take<QueryDescriptor>(kCompactMaxQueries);
  dots_ = arena->Take<std::int32_t>(kCompactScratchInts);
  state_ = arena->Take<NearestTwoInt>(kCompactMaxQueries);
  previous_frame_ = -1;
  return previous_ && current_ && block_ && dots_ && state_;
}

int CompactSequentialMatcher::Match(const WindowFrame* previous,
                                    WindowFrame* current, int max_chain,
                                    float theta, float lone_second_angle) {
  for (int i = 0; i < current->count; ++i) {
    current->match_prev[i] = -1;
    current->match_cos[i] = 0.f;
    current->chain_len[i] = 1;
    Quantise(current->descriptors[i], current_ + i);
  }
  int matched = 0;
  if (previous != nullptr && previous->count > 0 && current->count > 0) {
    if (previous_frame_ != previous->frame_index) {
      for (int i = 0; i < previous->count; ++i) {
        Quantise(previous->descriptors[i], previous_ + i);
      }
    }
    const std::uint32_t groups[2] = {0u,
                                     static_cast<std::uint32_t>(previous->count)};
    for (int q0 = 0; q0 < current->count; q0 += kCompactMaxQueries) {
      const int qn = current->count - q0 < kCompactMaxQueries
                         ? current->count - q0
                         : kCompactMaxQueries;
      for (int q = 0; q < qn; ++q) WidenQuery(current->descriptors[q0 + q], block_ + q);
      SearchNearestTwoCompact(
          block_, qn, previous_, groups, 1, nullptr, dots_, state_,
          [&](int, int qb, const NearestTwo& n) {
            if (!PassesAngleRatio(n, theta, lone_second_angle)) return;
            const int q = q0 + qb;
            current->match_prev[q] = n.best_index;
            current->match_cos[q] = n.best;
            const int len = previous->chain_len[n.best_index] + 1;
            current->chain_len[q] =
                static_cast<std::uint8_t>(len < max_chain ? len : max_chain);
            ++matched;
          });
    }
  }
  // This frame's copy is the next frame's reference.
  std::swap(previous_, current_);
  previous_frame_ = current->frame_index;
  return matched;
}

}  // namespace pirfnav
