// PIRF extraction with the adaptive sliding window (thesis 4.2).
//
// A feature of the newest frame I_t becomes a PIRF at window w when its
// chain of sequential matches reaches back through the w-1 previous frames.
// The PIRF is the mean of the w descriptors on the chain, renormalised to
// unit length (the thesis only says "averaged"; renormalising keeps the dot
// product a cosine for step 1, and the mean of unit vectors is shorter than
// 1 by an amount that depends on the chain's spread, not on the place).
//
// Adaptive window, as decided here:
//  - each frame starts at config.window_initial (3), or at the previous
//    frame's window when config.window_persist is set;
//  - n_pirf < n_pirf_shrink: w-1 until in range or w = 2; fewer than
//    n_pirf_min at w = 2 means a bad image (no model; reported as a new
//    place). The thesis shrinks at n_pirf_min (10); n_pirf_shrink (26, held
//    within [n_pirf_min, n_pirf_max]) shrinks sooner, because a location
//    needs about twice geom_min_inliers PIRFs before a revisit of it can
//    pass geometric verification (docs/results.md, "Window shrink");
//  - n_pirf > n_pirf_max: w+1 while above and w < window_max; if that step
//    overshoots below n_pirf_shrink, go back one (too many beats too few);
//  - the hard cap (max_pirfs_per_image, at most 150) keeps the most stable
//    chains: highest mean cosine over the chain's w-1 links, ties to the
//    lower feature index.
#pragma once

#include "pirfnav/core/config.h"
#include "pirfnav/pirf/frame_window.h"

namespace pirfnav {

struct PirfExtraction {
  int n_pirf = 0;          // PIRFs written (after the cap)
  int window = 0;          // w used
  int n_candidates = 0;    // chains of length >= w before the cap
  bool bad_image = false;  // fewer than n_pirf_min even at w = 2
};

class PirfExtractor {
 public:
  bool Init(Arena* arena, const Config& config);

  // Extracts M_t from the newest frame of `window` into out (capacity
  // config.max_pirfs_per_image). With `features`, also the newest frame's
  // feature index of each PIRF (where its keypoint lies in I_t).
  PirfExtraction Extract(const FrameWindow& window, int start_window,
                         Descriptor* out, int* features = nullptr);

  // Number of features of the newest frame tracked through >= w frames.
  static int CountTracked(const WindowFrame& newest, int w);

 private:
  struct Candidate {
    float stability;
    int feature;
  };
  Config config_;
  Candidate* candidates_ = nullptr;  // max_keypoints
};

}  // namespace pirfnav
