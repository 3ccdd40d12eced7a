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
#include "pirfnav/core/image_point.h"
#include "pirfnav/core/keypoint_view.h"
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
  // is a cosine (thesis 4.2). With `points`, also each keypoint's position
  // in pixels of `image` (scaled back when the frame was reduced for SIFT),
  // index for index with the descriptors, for geometric verification.
  Result<int> Extract(const GrayImageView& image, Descriptor* out,
                      ImagePoint* points = nullptr);

 private:
  struct Impl;
  Impl* impl_ = nullptr;
  int max_keypoints_ = 0;
  bool root_sift_ = false;
};

// The detection geometric verification's keypoints come from
// (Config::geom_feature_max_width): the PIRFs' own unless the frame is
// still wider than geom_feature_max_width after feature_max_width, then a
// SIFT of their own at that width, keeping as many as verification reads
// (geom_query_keypoints or geom_keypoints, the larger). Its acceptance bars
// (the chance floor above all) were measured on keypoints at that width: a
// finer detection gives a frame more keypoints and chance more inliers
// (pirfnav-bench --chance on a 640x480 city: 20 with a set of the
// strongest 150 at full size, 30 with 300). True, with *out the config of
// that detection, when it runs for frames wider than out->feature_max_width.
bool VerificationSiftConfig(const Config& config, Config* out);

// That detection, for every caller of the SIFT edge (the feature stage,
// Pipeline, the bench, embedders): Init reads the config (nothing to run
// when VerificationSiftConfig says so); Describe runs it on a frame wider
// than its width.
class VerificationSift {
 public:
  Status Init(const Config& config);
  // Keypoints Describe writes at most (0: it never runs).
  int capacity() const { return capacity_; }
  // A frame wider than the detection's width: its keypoints, written to
  // out / points (capacity() of each), as the view ProcessFrame takes,
  // given even when it finds none (a blank frame: nothing to verify on).
  // Otherwise no view (KeypointView{}): the frame's own keypoints serve. A
  // SIFT error is the frame's feature error.
  Result<KeypointView> Describe(const GrayImageView& image, Descriptor* out,
                                ImagePoint* points);

 private:
  SiftExtractor sift_;
  int width_ = 0;
  int capacity_ = 0;
};

// OpenCV's worker threads for the whole process. Set once at start-up:
// changing it back and forth gave erratic timings.
void SetFeatureThreads(int threads);

// Keeps the memory OpenCV's SIFT allocates and frees in every call (image
// pyramid, tens of MB at 640x480) mapped between frames. glibc would
// otherwise hand big blocks back to the kernel (munmap, heap trimming) and
// fault them in again, zero-filled, on the next frame: measured 72 ms
// instead of 29 ms per 512x384 frame in pirfnav-bench. Raises glibc's mmap
// threshold to its maximum (32 MiB) and its trim threshold to 1 GiB; the
// resident size is then the peak of one frame, flat over a run. Process
// wide, so the apps call it once at start-up (a library should not change
// malloc for its host unasked). No-op without glibc; returns whether both
// settings took.
bool RetainFeatureWorkingMemory();

}  // namespace pirfnav
