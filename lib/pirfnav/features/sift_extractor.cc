#include "pirfnav/features/sift_extractor.h"

#include "pirfnav/core/box_resample.h"

#include <algorithm>
#include <cmath>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <cstdint>
#include <cstring>
#include <new>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/features2d.hpp>

namespace pirfnav {

struct SiftExtractor::Impl {
  cv::Ptr<cv::SIFT> sift;
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  // Keypoint order by response, strongest first (OpenCV returns them in
  // no such order once it has trimmed to nfeatures).
  std::vector<int> order;
  // Frames wider than feature_max_width: the resized frame and BoxResample's row scratch,
  // reallocated only when the frame size changes (OpenCV allocates per
  // frame anyway; see the header).
  cv::Mat scaled;
  std::vector<std::uint64_t> acc;
  int max_width = 0;  // Config::feature_max_width
};

SiftExtractor::~SiftExtractor() { delete impl_; }

Status SiftExtractor::Init(const Config& config) {
  PIRFNAV_TRY(Validate(config));
  delete impl_;
  impl_ = new (std::nothrow) Impl;
  if (impl_ == nullptr) {
    return Status::Error(StatusCode::kResourceExhausted, "SIFT: out of memory");
  }
  max_keypoints_ = config.max_keypoints;
  root_sift_ = config.root_sift;
  impl_->max_width = config.feature_max_width;
  try {
    impl_->sift = cv::SIFT::create(config.max_keypoints,
                                   config.sift_octave_layers,
                                   config.sift_contrast_threshold,
                                   config.sift_edge_threshold,
                                   config.sift_sigma);
    // Room for OpenCV's over-detection before it trims to nfeatures.
    impl_->keypoints.reserve(static_cast<std::size_t>(config.max_keypoints) * 4);
    impl_->order.reserve(static_cast<std::size_t>(config.max_keypoints) * 4);
    impl_->descriptors.create(config.max_keypoints, kDescriptorLength, CV_32F);
  } catch (const cv::Exception& e) {
    return Status::Error(StatusCode::kInternal, "SIFT init: %s", e.what());
  } catch (const std::bad_alloc&) {
    return Status::Error(StatusCode::kResourceExhausted, "SIFT init: out of memory");
  }
  return Status::Ok();
}

Result<int> SiftExtractor::Extract(const GrayImageView& image,
                                   Descriptor* out, ImagePoint* points) {
  if (impl_ == nullptr) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "SiftExtractor::Extract before Init");
  }
  if (image.empty() || image.stride < image.width) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "SIFT: empty image (%dx%d, stride %td)", image.width,
                         image.height, image.stride);
  }
  // Input pixels per SIFT pixel (pixel centres: x_in + 0.5 = s (x + 0.5)).
  float to_input = 1.f;
  try {
    const cv::Mat gray(image.height, image.width, CV_8UC1,
                       const_cast<std::uint8_t*>(image.data),
                       static_cast<std::size_t>(image.stride));
    // An area average (a 2x2 box at half size) is the anti-aliased
    // reduction SIFT's scale space assumes.
    const cv::Mat* input = &gray;
    if (impl_->max_width > 0 && image.width > impl_->max_width) {
      const double scale = static_cast<double>(impl_->max_width) / image.width;
      const int w = impl_->max_width;
      const int h = ScaledLength(image.height, scale);
      impl_->scaled.create(h, w, CV_8UC1);
      impl_->acc.resize(static_cast<std::size_t>(w));
      BoxResample(image,
                  GrayImageSpan{impl_->scaled.data, w, h,
                                static_cast<std::ptrdiff_t>(impl_->scaled.step[0])},
                  impl_->acc.data());
      input = &impl_->scaled;
      to_input = static_cast<float>(image.width) / static_cast<float>(w);
    }
    impl_->keypoints.clear();
    impl_->sift->detectAndCompute(*input, cv::noArray(), impl_->keypoints,
                                  impl_->descriptors);
  } catch (const cv::Exception& e) {
    return Status::Error(StatusCode::kInternal, "SIFT: %s", e.what());
  } catch (const std::bad_alloc&) {
    return Status::Error(StatusCode::kResourceExhausted, "SIFT: out of memory");
  }
  const cv::Mat& d = impl_->descriptors;
  int n = d.rows < max_keypoints_ ? d.rows : max_keypoints_;
  if (n > 0 && (d.type() != CV_32F || d.cols != kDescriptorLength)) {
    return Status::Error(StatusCode::kInternal,
                         "SIFT: unexpected descriptor layout (%d cols)", d.cols);
  }
  if (points != nullptr && impl_->keypoints.size() < static_cast<std::size_t>(n)) {
    return Status::Error(StatusCode::kInternal,
                         "SIFT: %zu keypoints for %d descriptors",
                         impl_->keypoints.size(), n);
  }
  // Strongest first, so that whoever keeps a prefix keeps the strongest:
  // the verification set of a location (geom_keypoints), the query's
  // keypoints matched against it. Ties keep OpenCV's order (std::sort on
  // (response, index): no buffer, same output on every run).
  std::vector<int>& order = impl_->order;
  try {
    order.resize(static_cast<std::size_t>(d.rows));
  } catch (const std::bad_alloc&) {
    return Status::Error(StatusCode::kResourceExhausted, "SIFT: out of memory");
  }
  for (int i = 0; i < d.rows; ++i) order[static_cast<std::size_t>(i)] = i;
  if (impl_->keypoints.size() >= static_cast<std::size_t>(d.rows)) {
    const std::vector<cv::KeyPoint>& kp = impl_->keypoints;
    std::sort(order.begin(), order.end(), [&kp](int a, int b) {
      const float ra = kp[static_cast<std::size_t>(a)].response;
      const float rb = kp[static_cast<std::size_t>(b)].response;
      return ra != rb ? ra > rb : a < b;
    });
  }
  int written = 0;
  for (int r = 0; r < n; ++r) {
    const int i = order[static_cast<std::size_t>(r)];
    std::memcpy(out[written].v, d.ptr<float>(i), sizeof(Descriptor));
    if (root_sift_) {
      // Hellinger kernel (Arandjelovic & Zisserman 2012): sqrt of the
      // L1-normalised histogram; its L2 norm is then 1 already.
      float l1 = 0.f;
      for (float x : out[written].v) l1 += x;
      if (l1 > 0.f) {
        for (float& x : out[written].v) x = std::sqrt(x / l1);
      }
    }
    // A zero descriptor (flat patch) has no direction: drop it.
    if (!out[written].Normalize()) continue;
    if (points != nullptr) {
      // detectAndCompute keeps descriptor rows in keypoint order.
      const cv::Point2f& pt = impl_->keypoints[static_cast<std::size_t>(i)].pt;
      points[written] = ImagePoint{(pt.x + 0.5f) * to_input - 0.5f,
                                   (pt.y + 0.5f) * to_input - 0.5f};
    }
    ++written;
  }
  return written;
}

bool VerificationSiftConfig(const Config& config, Config* out) {
  const int width = config.geom_feature_max_width;
  if (!UsesVerificationSets(config) || width <= 0 ||
      (config.feature_max_width > 0 && config.feature_max_width <= width)) {
    return false;
  }
  *out = config;
  out->feature_max_width = width;
  // At least the smallest max_keypoints Validate allows.
  out->max_keypoints = std::max({config.geom_query_keypoints, config.geom_keypoints, 16});
  return true;
}

Status VerificationSift::Init(const Config& config) {
  width_ = 0;
  capacity_ = 0;
  Config verify;
  if (!VerificationSiftConfig(config, &verify)) return Status::Ok();
  PIRFNAV_TRY(sift_.Init(verify));
  width_ = verify.feature_max_width;
  capacity_ = verify.max_keypoints;
  return Status::Ok();
}

Result<KeypointView> VerificationSift::Describe(const GrayImageView& image, Descriptor* out,
                                                ImagePoint* points) {
  if (capacity_ == 0 || image.width <= width_) return KeypointView{};
  Result<int> n = sift_.Extract(image, out, points);
  if (!n.ok()) return n.status();
  return KeypointView{out, points, n.value()};
}

void SetFeatureThreads(int threads) { cv::setNumThreads(threads); }

bool RetainFeatureWorkingMemory() {
#if defined(__GLIBC__)
  // 32 MiB is glibc's upper bound for M_MMAP_THRESHOLD on 64-bit targets
  // (larger values are refused); on 32-bit it is 16 MiB, so fall back.
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1 ||
                       mallopt(M_MMAP_THRESHOLD, 16 << 20) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
  return mmap_ok && trim_ok;
#else
  return false;
#endif
}

}  // namespace pirfnav
