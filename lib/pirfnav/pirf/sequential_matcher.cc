#include "pirfnav/pirf/sequential_matcher.h"

namespace pirfnav {

bool SearchScratch::Init(Arena* arena) {
  dots = arena->Take<float>(kSearchScratchFloats);
  state = arena->Take<NearestTwo>(kSearchQueryBlock);
  return dots != nullptr && state != nullptr;
}

int MatchSequential(const WindowFrame* previous, WindowFrame* current,
                    int max_chain, float theta, float lone_second_angle,
                    SearchScratch* scratch) {
  for (int i = 0; i < current->count; ++i) {
    current->match_prev[i] = -1;
    current->match_cos[i] = 0.f;
    current->chain_len[i] = 1;
  }
  if (previous == nullptr || previous->count == 0 || current->count == 0) {
    return 0;
  }
  const std::uint32_t groups[2] = {0u,
                                   static_cast<std::uint32_t>(previous->count)};
  int matched = 0;
  SearchNearestTwo(
      current->descriptors, current->count, previous->descriptors, groups, 1,
      nullptr, scratch->dots, scratch->state,
      [&](int, int q, const NearestTwo& n) {
        if (!PassesAngleRatio(n, theta, lone_second_angle)) return;
        current->match_prev[q] = n.best_index;
        current->match_cos[q] = n.best;
        const int len = previous->chain_len[n.best_index] + 1;
        current->chain_len[q] =
            static_cast<std::uint8_t>(len < max_chain ? len : max_chain);
        ++matched;
      });
  return matched;
}

}  // namespace pirfnav
