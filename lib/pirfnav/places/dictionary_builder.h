// Algorithm 1 (thesis 3.3.2): the PIRF dictionary of one place from its
// image sequence, reusing the chapter-4 machinery.
//
// Images arrive one at a time. Each is matched against the one before it
// only (MatchSequential, 3.3.1), which extends the chains held by the
// FrameWindow. Once W = place_window images are held, the sub-place of the
// last W images is complete: every feature of the newest image whose chain
// reaches back through all W images gives one PIRF, the mean of the W
// descriptors (PirfExtractor with a fixed window). The window then slides
// by one with the next image, so a place of n images has n - W + 1
// sub-places, as in Figure 3.3 (n = 7, w = 3 matching vectors, 4
// sub-places) and Algorithm 1's loop j = 1 .. n - w; the text's
// "n_i - w + 1 dictionaries" counts w in images, which is what W is here.
// D^i is the concatenation of the sub-place dictionaries (line 9).
//
// Decided here (the thesis is silent):
//  - a place shorter than W images (but with >= 2) gets one sub-place of
//    all its images, so a short place or robot step still has a dictionary;
//  - every qualifying chain becomes a PIRF (no per-image cap in chapter 3;
//    chains merge where the ratio test is not one-to-one, as in chapter 4);
//  - a dictionary over place_max_pirfs_per_place is an error, not a silent
//    truncation: which PIRFs to drop is the reduction's job.
#pragma once

#include "pirfnav/core/config.h"
#include "pirfnav/core/status.h"
#include "pirfnav/pirf/frame_window.h"
#include "pirfnav/pirf/pirf_extractor.h"
#include "pirfnav/pirf/sequential_matcher.h"

namespace pirfnav {

class DictionaryBuilder {
 public:
  bool Init(Arena* arena, const Config& config);

  void Begin();
  // descriptors: unit length; n > max_keypoints are ignored beyond it.
  // ResourceExhausted (naming place_max_pirfs_per_place) once the
  // dictionary overflows; later images are then ignored until Begin().
  Status AddImage(const Descriptor* descriptors, int n);
  // Closes the place (the short-place rule above). Returns the overflow
  // error again if there was one.
  Status Finish();

  const Descriptor* pirfs() const { return staging_; }
  int size() const { return size_; }
  int images() const { return images_; }
  int subplaces() const { return subplaces_; }

 private:
  Status Extract(int w);
  Status Overflow() const;

  Config config_;
  Config extractor_config_;  // fixed window: no adaptive shrink or growth
  FrameWindow window_;
  SearchScratch scratch_;
  PirfExtractor extractor_;
  Descriptor* staging_ = nullptr;  // capacity + max_keypoints of slack
  int capacity_ = 0;
  int size_ = 0;
  int images_ = 0;
  int subplaces_ = 0;
  bool overflow_ = false;
  float lone_second_angle_ = 0.f;
};

}  // namespace pirfnav
