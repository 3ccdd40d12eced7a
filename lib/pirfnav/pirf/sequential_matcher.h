// Sequential matching, once per frame (thesis 4.2): I_t against I_{t-1}
// only. Older links are already in the window, so chains are extended, never
// re-matched.
#pragma once

#include "pirfnav/core/descriptor_search.h"
#include "pirfnav/pirf/frame_window.h"

namespace pirfnav {

struct SearchScratch {
  float* dots = nullptr;         // kSearchScratchFloats
  NearestTwo* state = nullptr;   // kSearchQueryBlock
  bool Init(Arena* arena);
};

// Fills current.match_prev / match_cos / chain_len from previous (which may
// be null: first frame, every chain has length 1). Returns the number of
// features of `current` that matched. Several features may match the same
// previous feature (the ratio test is not one-to-one), so chains can merge
// going back in time; each feature of I_t still has exactly one chain.
int MatchSequential(const WindowFrame* previous, WindowFrame* current,
                    int max_chain, float theta, float lone_second_angle,
                    SearchScratch* scratch);

}  // namespace pirfnav
