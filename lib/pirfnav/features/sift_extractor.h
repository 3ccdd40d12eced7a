// SIFT keypoints and descriptors through OpenCV: the library's one edge
// with OpenCV (core + features2d only).
//
// OpenCV reports errors by throwing cv::Exception; this is the only
// translation unit compiled with exceptions, and every cv:: call is wrapped
// so that callers see a Status. OpenCV allocates internally (image pyramid,
// keypoint lists); that is measured and named by tests/core/test_alloc.cc,
// while everything after this step is allocation-free.
#pragma once

#include "pirfnav/core/config.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/image.h"
#include "pirfnav/core/status.h"

namespace pirfnav {

class SiftExtractor {
 public:
  SiftExtractor() = default;
  SiftExtractor(const SiftExtractor&) = delete;
  SiftExtractor& operator=(const SiftExtractor&) = delete;
  ~SiftExtractor();

  Status Init(const Config& config);

  // Writes at most config.max_keypoints unit-length descriptors to out and
  // returns how many. Descriptors are L2-normalised so that a dot product
  // is a cosine (thesis 4.2).
  Result<int> Extract(const GrayImageView& image, Descriptor* out);

 private:
  struct Impl;
  Impl* impl_ = nullptr;
  int max_keypoints_ = 0;
  bool root_sift_ = false;
};

// OpenCV's worker threads for the whole process. Set once at start-up:
// changing it back and forth gave erratic timings.
void SetFeatureThreads(int threads);

}  // namespace pirfnav
