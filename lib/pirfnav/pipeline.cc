#include "pirfnav/pipeline.h"

#include <chrono>
#include <new>

namespace pirfnav {

Pipeline::~Pipeline() {
  ::operator delete[](descriptors_, std::align_val_t{64});
  delete[] points_;
}

Status Pipeline::Init(const Config& config) {
  PIRFNAV_TRY(core_.Init(config));
  PIRFNAV_TRY(sift_.Init(config));
  ::operator delete[](descriptors_, std::align_val_t{64});
  delete[] points_;
  capacity_ = config.max_keypoints;
  points_ = new (std::nothrow) ImagePoint[static_cast<std::size_t>(capacity_)];
  descriptors_ = static_cast<Descriptor*>(::operator new[](
      sizeof(Descriptor) * static_cast<std::size_t>(capacity_),
      std::align_val_t{64}, std::nothrow));
  if (descriptors_ == nullptr || points_ == nullptr) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "cannot allocate the descriptor buffers");
  }
  return Status::Ok();
}

std::size_t Pipeline::fixed_bytes() const {
  return core_.budget().total +
         (sizeof(Descriptor) + sizeof(ImagePoint)) * static_cast<std::size_t>(capacity_);
}

Status ProcessFeatures(PirfNav* core, int frame_index, const Descriptor* descriptors,
                       const ImagePoint* points, int n, float width, const Status& features,
                       double features_ms, FrameResult* result) {
  // On failure the core still sees the frame, with no features: chains
  // break and the frame is reported, not silently dropped.
  Status core_status = core->ProcessFrame(frame_index, descriptors, points,
                                          features.ok() ? n : 0, width, result);
  result->time.features_ms = features_ms;
  if (!features.ok()) {
    result->reason = Reason::kFeatureError;
    return features;
  }
  return core_status;
}

Status Pipeline::Process(int frame_index, const GrayImageView& image,
                         FrameResult* result) {
  const auto start = std::chrono::steady_clock::now();
  Result<int> n = sift_.Extract(image, descriptors_, points_);
  const double features_ms = std::chrono::duration<double, std::milli>(
                                 std::chrono::steady_clock::now() - start)
                                 .count();
  return ProcessFeatures(&core_, frame_index, descriptors_, points_, n.ok() ? n.value() : 0,
                         static_cast<float>(image.width), n.status(), features_ms, result);
}

}  // namespace pirfnav
