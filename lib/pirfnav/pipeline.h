// Pipeline: a grayscale frame in, a FrameResult out.
//
// Glues the OpenCV edge (SiftExtractor) to the allocation-free core
// (PirfNav) with a preallocated descriptor buffer. This is what the apps
// use; embedders who have their own features call PirfNav directly.
#pragma once

#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/pirfnav.h"

namespace pirfnav {

// The core on one frame's features, the second stage of a frame (the
// first: SIFT, here or on a thread of its own, port/stage). A
// feature-step failure (`features` not ok) still yields a result: the core
// sees the frame without features (decision kBadImage, reason
// kFeatureError), which (with skip_featureless_frames) stays out of the
// window like any blank view; the Status returned says what went wrong.
// `verify`: geometric verification's keypoints when they were detected
// apart (VerificationSift::Describe; no view: the frame's own).
Status ProcessFeatures(PirfNav* core, int frame_index, const Descriptor* descriptors,
                       const ImagePoint* points, int n, float width, const KeypointView& verify,
                       const Status& features, double features_ms, FrameResult* result);

class Pipeline {
 public:
  Pipeline() = default;
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;
  ~Pipeline();

  Status Init(const Config& config);

  // Extracts features and runs the core. A feature-step failure still
  // yields a result (decision kBadImage, reason kFeatureError): the core
  // sees a frame without features, which (with skip_featureless_frames)
  // stays out of the window like any blank view. The Status says what went
  // wrong.
  Status Process(int frame_index, const GrayImageView& image,
                 FrameResult* result);

  const PirfNav& core() const { return core_; }
  PirfNav& core() { return core_; }
  // Bytes of the core plus the descriptor and position buffers (OpenCV's own working
  // memory is not included: it is allocated inside OpenCV per call).
  std::size_t fixed_bytes() const;

 private:
  SiftExtractor sift_;
  VerificationSift verify_sift_;
  PirfNav core_;
  Descriptor* descriptors_ = nullptr;  // max_keypoints
  ImagePoint* points_ = nullptr;       // max_keypoints
  int capacity_ = 0;
  Descriptor* verify_descriptors_ = nullptr;  // verify_sift_.capacity()
  ImagePoint* verify_points_ = nullptr;
};

}  // namespace pirfnav
