#include "pirfnav/places/dictionary_builder.h"

#include <climits>

namespace pirfnav {

bool DictionaryBuilder::Init(Arena* arena, const Config& config) {
  config_ = config;
  // The extractor's adaptive window (chapter 4) is switched off: n_pirf_min
  // and n_pirf_shrink 0 never shrink the window nor flag a bad image,
  // n_pirf_max INT_MAX never grows it, and the cap is the keypoint capacity
  // (no cap).
  extractor_config_ = config;
  extractor_config_.n_pirf_min = 0;
  extractor_config_.n_pirf_shrink = 0;
  extractor_config_.n_pirf_max = INT_MAX;
  extractor_config_.window_max = config.place_window;
  extractor_config_.max_pirfs_per_image = config.max_keypoints;
  capacity_ = config.place_max_pirfs_per_place;
  lone_second_angle_ =
      static_cast<float>(config.lone_second_angle_deg * 3.14159265358979 / 180.0);
  bool ok = window_.Init(arena, config.place_window, config.max_keypoints);
  ok = scratch_.Init(arena) && ok;
  ok = extractor_.Init(arena, extractor_config_) && ok;
  staging_ = arena->Take<Descriptor>(
      static_cast<std::size_t>(capacity_) +
      static_cast<std::size_t>(config.max_keypoints));
  Begin();
  return ok && staging_ != nullptr;
}

void DictionaryBuilder::Begin() {
  window_.Clear();
  size_ = 0;
  images_ = 0;
  subplaces_ = 0;
  overflow_ = false;
}

Status DictionaryBuilder::Overflow() const {
  return Status::Error(StatusCode::kResourceExhausted,
                       "config.place_max_pirfs_per_place = %d is full: the "
                       "place's dictionary needs more PIRFs",
                       capacity_);
}

Status DictionaryBuilder::Extract(int w) {
  const PirfExtraction e = extractor_.Extract(window_, w, staging_ + size_);
  ++subplaces_;
  if (size_ + e.n_pirf > capacity_) {
    overflow_ = true;
    return Overflow();
  }
  size_ += e.n_pirf;
  return Status::Ok();
}

Status DictionaryBuilder::AddImage(const Descriptor* descriptors, int n) {
  if (overflow_) return Finish();
  if (n < 0 || (n > 0 && descriptors == nullptr)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "DictionaryBuilder::AddImage: bad descriptors (n = %d)", n);
  }
  if (n > config_.max_keypoints) n = config_.max_keypoints;
  const WindowFrame* previous = window_.size() > 0 ? &window_.Back(0) : nullptr;
  WindowFrame& current = window_.Push(images_);
  for (int i = 0; i < n; ++i) current.descriptors[i] = descriptors[i];
  current.count = n;
  MatchSequential(previous, &current, config_.place_window,
                  static_cast<float>(config_.place_theta), lone_second_angle_,
                  &scratch_);
  ++images_;
  if (images_ >= config_.place_window) return Extract(config_.place_window);
  return Status::Ok();
}

Status DictionaryBuilder::Finish() {
  if (overflow_) return Overflow();
  if (images_ >= 2 && images_ < config_.place_window) return Extract(images_);
  return Status::Ok();
}

}  // namespace pirfnav
