#include "pirfnav/pipeline.h"

#include <chrono>
#include <new>

namespace pirfnav {

namespace {

// 64-byte aligned descriptors (the search kernels' loads) and positions for
// `n` keypoints; false (both freed) when either cannot be had.
bool AllocateKeypoints(int n, Descriptor** descriptors, ImagePoint** points) {
  *points = new (std::nothrow) ImagePoint[static_cast<std::size_t>(n)];
  *descriptors = static_cast<Descriptor*>(::operator new[](
      sizeof(Descriptor) * static_cast<std::size_t>(n), std::align_val_t{64}, std::nothrow));
  if (*descriptors != nullptr && *points != nullptr) return true;
  ::operator delete[](*descriptors, std::align_val_t{64});
  delete[] *points;
  *descriptors = nullptr;
  *points = nullptr;
  return false;
}

void FreeKeypoints(Descriptor** descriptors, ImagePoint** points) {
  ::operator delete[](*descriptors, std::align_val_t{64});
  delete[] *points;
  *descriptors = nullptr;
  *points = nullptr;
}

}  // namespace

Pipeline::~Pipeline() {
  FreeKeypoints(&descriptors_, &points_);
  FreeKeypoints(&verify_descriptors_, &verify_points_);
}

Status Pipeline::Init(const Config& config) {
  PIRFNAV_TRY(core_.Init(config));
  PIRFNAV_TRY(sift_.Init(config));
  FreeKeypoints(&descriptors_, &points_);
  FreeKeypoints(&verify_descriptors_, &verify_points_);
  PIRFNAV_TRY(verify_sift_.Init(config));
  capacity_ = config.max_keypoints;
  const int verify_capacity = verify_sift_.capacity();
  if (!AllocateKeypoints(capacity_, &descriptors_, &points_) ||
      (verify_capacity > 0 &&
       !AllocateKeypoints(verify_capacity, &verify_descriptors_, &verify_points_))) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "cannot allocate the descriptor buffers");
  }
  return Status::Ok();
}

std::size_t Pipeline::fixed_bytes() const {
  return core_.budget().total + (sizeof(Descriptor) + sizeof(ImagePoint)) *
                                    static_cast<std::size_t>(capacity_ + verify_sift_.capacity());
}

Status ProcessFeatures(PirfNav* core, int frame_index, const Descriptor* descriptors,
                       const ImagePoint* points, int n, float width, const KeypointView& verify,
                       const Status& features, double features_ms, FrameResult* result) {
  // On failure the core still sees the frame, with no features: chains
  // break and the frame is reported, not silently dropped.
  Status core_status =
      core->ProcessFrame(frame_index, descriptors, points, features.ok() ? n : 0, width,
                         features.ok() ? verify : KeypointView{}, result);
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
  KeypointView verify;
  Status features = n.status();
  if (n.ok()) {
    Result<KeypointView> v = verify_sift_.Describe(image, verify_descriptors_, verify_points_);
    if (v.ok()) {
      verify = v.value();
    } else {
      features = v.status();
    }
  }
  const double features_ms = std::chrono::duration<double, std::milli>(
                                 std::chrono::steady_clock::now() - start)
                                 .count();
  return ProcessFeatures(&core_, frame_index, descriptors_, points_, n.ok() ? n.value() : 0,
                         static_cast<float>(image.width), verify, features, features_ms,
                         result);
}

}  // namespace pirfnav
