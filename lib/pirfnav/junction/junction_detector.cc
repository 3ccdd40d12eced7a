// Junction detection (see junction_detector.h for the method and the
// choices made where the thesis is silent).
#include "pirfnav/junction/junction_detector.h"

#include <cmath>
#include <cstring>

namespace pirfnav {
namespace {

constexpr int kMaxSide = 16384;
constexpr double kMaxMaskSigma = 5.0;
constexpr int kMaxKernelRadius = 15;  // ceil(3 * kMaxMaskSigma)

Status Range(const char* name, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {  // also rejects NaN
    return Status::Error(StatusCode::kInvalidArgument,
                         "junction.%s = %g is out of range [%g, %g]", name, value, lo, hi);
  }
  return Status::Ok();
}

Status Band(const char* name, double bottom, double top) {
  if (!(bottom >= 0.0 && top <= 1.0 && bottom < top)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "junction.%s_bottom/%s_top = %g/%g: need 0 <= bottom < top <= 1 "
                         "(fractions of the height above the bottom row)",
                         name, name, bottom, top);
  }
  return Status::Ok();
}

// Rows [*y0, *y1) (top-down indices) of a band given bottom-up (header).
bool BandRows(int height, double bottom, double top, int* y0, int* y1) {
  const int b0 = static_cast<int>(std::lround(bottom * height));
  const int b1 = static_cast<int>(std::lround(top * height));
  *y0 = height - b1;
  *y1 = height - b0;
  return b1 > b0;
}

// Chromaticity bin of channel value c in a pixel of sum s > 0: floor(c / s
// * bins), in integers so every platform bins alike; c = s lands in the
// last bin.
inline int ChromaBin(unsigned c, unsigned s, int bins) {
  const unsigned b = c * static_cast<unsigned>(bins) / s;
  return b < static_cast<unsigned>(bins) ? static_cast<int>(b) : bins - 1;
}

// Histogram bin of a pixel, or -1 without a usable chromaticity.
inline int PixelBin(const std::uint8_t* p, unsigned min_sum, int bins) {
  const unsigned s = unsigned{p[0]} + p[1] + p[2];
  if (s < min_sum) return -1;
  return ChromaBin(p[0], s, bins) * bins + ChromaBin(p[1], s, bins);
}

int Accumulate(const RgbImageView& img, int y0, int y1, unsigned min_sum, int bins,
               std::uint32_t* hist) {
  int n = 0;
  for (int y = y0; y < y1; ++y) {
    const std::uint8_t* row = img.row(y);
    for (int x = 0; x < img.width; ++x) {
      const int b = PixelBin(row + 3 * x, min_sum, bins);
      if (b < 0) continue;
      ++hist[b];
      ++n;
    }
  }
  return n;
}

// One circular box pass of odd width w over p[0..n) into out.
void CircularBox(const float* p, int n, int w, float* out) {
  const int r = w / 2;
  double sum = 0.0;
  for (int k = -r; k <= r; ++k) sum += p[((k % n) + n) % n];
  for (int i = 0; i < n; ++i) {
    out[i] = static_cast<float>(sum / w);
    sum += p[(i + r + 1) % n];
    sum -= p[((i - r) % n + n) % n];
  }
}

}  // namespace

const char* JunctionReasonName(JunctionReason reason) {
  switch (reason) {
    case JunctionReason::kNotRun:
      return "not-run";
    case JunctionReason::kJunction:
      return "junction";
    case JunctionReason::kTooFewPaths:
      return "too-few-paths";
    case JunctionReason::kNoPaths:
      return "no-paths";
    case JunctionReason::kFlatProfile:
      return "flat-profile";
    case JunctionReason::kNoRoadSamples:
      return "no-road-samples";
  }
  return "not-run";
}

Status Validate(const JunctionOptions& o) {
  PIRFNAV_TRY(Range("max_width", o.max_width, 1, kMaxSide));
  PIRFNAV_TRY(Range("max_height", o.max_height, 1, kMaxSide));
  PIRFNAV_TRY(Range("histogram_bins", o.histogram_bins, 2, 256));
  PIRFNAV_TRY(Band("road_band", o.road_band_bottom, o.road_band_top));
  PIRFNAV_TRY(Band("background_band", o.background_band_bottom, o.background_band_top));
  PIRFNAV_TRY(Band("crop", o.crop_bottom, o.crop_top));
  PIRFNAV_TRY(Range("mask_sigma", o.mask_sigma, 0.0, kMaxMaskSigma));
  PIRFNAV_TRY(Range("profile_sigma_deg", o.profile_sigma_deg, 0.0, 90.0));
  if (!(o.likelihood_ratio > 0.0 && o.likelihood_ratio <= 1e6)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "junction.likelihood_ratio = %g must be in (0, 1e6]",
                         o.likelihood_ratio);
  }
  PIRFNAV_TRY(Range("histogram_floor", o.histogram_floor, 0.0, 1.0));
  PIRFNAV_TRY(Range("min_intensity", o.min_intensity, 0, 765));
  PIRFNAV_TRY(Range("min_peak_over_mean", o.min_peak_over_mean, 0.0, 1.0));
  PIRFNAV_TRY(Range("min_contrast", o.min_contrast, 0.0, 1.0));
  PIRFNAV_TRY(Range("junction_min_paths", o.junction_min_paths, 1, 64));
  return Status::Ok();
}

bool JunctionDetector::Carve(Arena* arena) {
  const auto w = static_cast<std::size_t>(options_.max_width);
  const auto h = static_cast<std::size_t>(options_.max_height);
  const auto bins2 = static_cast<std::size_t>(options_.histogram_bins) *
                     static_cast<std::size_t>(options_.histogram_bins);
  panorama_ = arena->Take<std::uint8_t>(3 * w * h);
  road_hist_ = arena->Take<std::uint32_t>(bins2);
  background_hist_ = arena->Take<std::uint32_t>(bins2);
  road_table_ = arena->Take<std::uint8_t>(bins2);
  mask_ = arena->Take<float>(w * h);
  scratch_ = arena->Take<float>(w * h);
  profile_ = arena->Take<float>(w);
  profile_scratch_ = arena->Take<float>(w);
  return panorama_ && road_hist_ && background_hist_ && road_table_ && mask_ &&
         scratch_ && profile_ && profile_scratch_;
}

Result<std::size_t> JunctionDetector::Budget(const JunctionOptions& options) {
  Status s = Validate(options);
  if (!s.ok()) return s;
  JunctionDetector sizing;
  sizing.options_ = options;
  Arena arena;
  arena.BeginSizing();
  sizing.Carve(&arena);
  return arena.used();
}

Status JunctionDetector::Init(const JunctionOptions& options) {
  ready_ = false;
  Result<std::size_t> budget = Budget(options);
  PIRFNAV_TRY(budget.status());
  options_ = options;
  PIRFNAV_TRY(arena_.Allocate(budget.value()));
  if (!Carve(&arena_)) {
    return Status::Error(StatusCode::kInternal, "JunctionDetector: arena too small (sizing bug)");
  }
  bytes_ = budget.value();
  ready_ = true;
  return Status::Ok();
}

Status JunctionDetector::Init(const JunctionOptions& options, void* buffer,
                              std::size_t bytes) {
  ready_ = false;
  Result<std::size_t> budget = Budget(options);
  PIRFNAV_TRY(budget.status());
  if (bytes < budget.value()) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "JunctionDetector: buffer of %zu bytes, needs %zu", bytes,
                         budget.value());
  }
  options_ = options;
  PIRFNAV_TRY(arena_.Adopt(buffer, bytes));
  if (!Carve(&arena_)) {
    return Status::Error(StatusCode::kInternal, "JunctionDetector: arena too small (sizing bug)");
  }
  bytes_ = budget.value();
  ready_ = true;
  return Status::Ok();
}

Status JunctionDetector::Fail(JunctionResult* result, JunctionReason reason, Status status) {
  if (result != nullptr) {
    *result = JunctionResult{};
    result->reason = reason;
  }
  return status;
}

Status JunctionDetector::DetectOmnidirectional(const RgbImageView& omni,
                                               const UnwrapParams& unwrap, int width,
                                               int height, JunctionResult* result) {
  if (!ready_) {
    return Fail(result, JunctionReason::kNotRun,
                Status::Error(StatusCode::kFailedPrecondition,
                              "JunctionDetector::DetectOmnidirectional before Init"));
  }
  if (width <= 0 || height <= 0 || width > options_.max_width ||
      height > options_.max_height) {
    return Fail(result, JunctionReason::kNotRun,
                Status::Error(StatusCode::kResourceExhausted,
                              "JunctionDetector: panorama %dx%d outside 1..%d x 1..%d "
                              "(max_width x max_height)",
                              width, height, options_.max_width, options_.max_height));
  }
  const RgbImageSpan out{panorama_, width, height, 3 * static_cast<std::ptrdiff_t>(width)};
  panorama_view_ = RgbImageView{};
  Status s = UnwrapOmnidirectional(omni, unwrap, out);
  if (!s.ok()) return Fail(result, JunctionReason::kNotRun, s);
  panorama_view_ = out.view();
  return Detect(panorama_view_, result);
}

Status JunctionDetector::Detect(const RgbImageView& pano, JunctionResult* result) {
  if (result == nullptr) {
    return Status::Error(StatusCode::kInvalidArgument, "JunctionDetector::Detect: null result");
  }
  *result = JunctionResult{};
  if (!ready_) {
    return Status::Error(StatusCode::kFailedPrecondition, "JunctionDetector::Detect before Init");
  }
  if (pano.empty() || pano.stride < 3 * static_cast<std::ptrdiff_t>(pano.width)) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "JunctionDetector::Detect: empty panorama (%dx%d) or stride "
                         "below 3 * width",
                         pano.width, pano.height);
  }
  if (pano.width > options_.max_width || pano.height > options_.max_height) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "JunctionDetector::Detect: panorama %dx%d exceeds max %dx%d",
                         pano.width, pano.height, options_.max_width, options_.max_height);
  }
  const JunctionOptions& o = options_;
  const int w = pano.width;
  const int h = pano.height;
  int road_y0 = 0, road_y1 = 0, bg_y0 = 0, bg_y1 = 0, crop_y0 = 0, crop_y1 = 0;
  const char* empty_band = nullptr;
  if (!BandRows(h, o.road_band_bottom, o.road_band_top, &road_y0, &road_y1)) {
    empty_band = "road_band";
  } else if (!BandRows(h, o.background_band_bottom, o.background_band_top, &bg_y0, &bg_y1)) {
    empty_band = "background_band";
  } else if (!BandRows(h, o.crop_bottom, o.crop_top, &crop_y0, &crop_y1)) {
    empty_band = "crop";
  }
  if (empty_band != nullptr) {
    return Status::Error(StatusCode::kInvalidArgument,
                         "JunctionDetector::Detect: junction.%s has no row at height %d",
                         empty_band, h);
  }

  // 2. The two colour models, from this frame.
  const int bins = o.histogram_bins;
  const std::size_t bins2 = static_cast<std::size_t>(bins) * static_cast<std::size_t>(bins);
  std::memset(road_hist_, 0, bins2 * sizeof(std::uint32_t));
  std::memset(background_hist_, 0, bins2 * sizeof(std::uint32_t));
  const unsigned min_sum = o.min_intensity > 0 ? static_cast<unsigned>(o.min_intensity) : 1u;
  const int n_road = Accumulate(pano, road_y0, road_y1, min_sum, bins, road_hist_);
  const int n_bg = Accumulate(pano, bg_y0, bg_y1, min_sum, bins, background_hist_);
  result->road_samples = n_road;
  result->background_samples = n_bg;
  if (n_road == 0) {
    result->reason = JunctionReason::kNoRoadSamples;
    return Status::Error(StatusCode::kDataLoss,
                         "JunctionDetector::Detect: no road-band pixel reaches "
                         "min_intensity %d (a dark frame)",
                         o.min_intensity);
  }
  // 3. Likelihood ratio per bin. A frame whose background band is all dark
  // has p_bg = 0: every colour the road model saw is road.
  const double a = o.histogram_floor;
  for (std::size_t b = 0; b < bins2; ++b) {
    const double pr = static_cast<double>(road_hist_[b]) / n_road;
    const double pb = n_bg > 0 ? static_cast<double>(background_hist_[b]) / n_bg : 0.0;
    road_table_[b] = (pr + a) > o.likelihood_ratio * (pb + a) ? 1 : 0;
  }

  // 4. Road mask of the crop band.
  const int rows = crop_y1 - crop_y0;
  long road_pixels = 0;
  for (int y = 0; y < rows; ++y) {
    const std::uint8_t* src = pano.row(crop_y0 + y);
    float* m = mask_ + static_cast<std::ptrdiff_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      const int b = PixelBin(src + 3 * x, min_sum, bins);
      const bool road = b >= 0 && road_table_[b] != 0;
      m[x] = road ? 1.f : 0.f;
      road_pixels += road ? 1 : 0;
    }
  }
  result->road_fraction =
      static_cast<float>(static_cast<double>(road_pixels) / (static_cast<double>(rows) * w));

  // Gaussian, separable: circular across (the panorama wraps around),
  // edge-replicated down the band.
  if (o.mask_sigma > 0.0) {
    float kernel[2 * kMaxKernelRadius + 1];
    const int radius = static_cast<int>(std::ceil(3.0 * o.mask_sigma));
    double total = 0.0;
    for (int k = -radius; k <= radius; ++k) {
      const double v = std::exp(-0.5 * k * k / (o.mask_sigma * o.mask_sigma));
      kernel[k + radius] = static_cast<float>(v);
      total += v;
    }
    for (int k = 0; k <= 2 * radius; ++k) {
      kernel[k] = static_cast<float>(kernel[k] / total);
    }
    for (int y = 0; y < rows; ++y) {
      const float* m = mask_ + static_cast<std::ptrdiff_t>(y) * w;
      float* s = scratch_ + static_cast<std::ptrdiff_t>(y) * w;
      for (int x = 0; x < w; ++x) {
        float acc = 0.f;
        for (int k = -radius; k <= radius; ++k) {
          acc += kernel[k + radius] * m[((x + k) % w + w) % w];
        }
        s[x] = acc;
      }
    }
    for (int y = 0; y < rows; ++y) {
      float* m = mask_ + static_cast<std::ptrdiff_t>(y) * w;
      for (int x = 0; x < w; ++x) {
        float acc = 0.f;
        for (int k = -radius; k <= radius; ++k) {
          int yy = y + k;
          yy = yy < 0 ? 0 : (yy >= rows ? rows - 1 : yy);
          acc += kernel[k + radius] * scratch_[static_cast<std::ptrdiff_t>(yy) * w + x];
        }
        m[x] = acc;
      }
    }
  }
  for (int x = 0; x < w; ++x) profile_[x] = 0.f;
  for (int y = 0; y < rows; ++y) {
    const float* m = mask_ + static_cast<std::ptrdiff_t>(y) * w;
    for (int x = 0; x < w; ++x) profile_[x] += m[x];
  }
  for (int x = 0; x < w; ++x) profile_[x] /= static_cast<float>(rows);

  // Pseudo-Gaussian: three circular box passes of odd width bw; three
  // passes of width bw have variance 3 (bw^2 - 1) / 12, so
  // bw = sqrt(4 sigma^2 + 1) gives sigma.
  const double sigma_cols = o.profile_sigma_deg * w / 360.0;
  if (sigma_cols > 0.0) {
    int bw = static_cast<int>(std::lround(std::sqrt(4.0 * sigma_cols * sigma_cols + 1.0)));
    if (bw % 2 == 0) ++bw;
    if (bw > w) bw = w % 2 == 1 ? w : w - 1;
    if (bw > 1) {
      CircularBox(profile_, w, bw, profile_scratch_);
      CircularBox(profile_scratch_, w, bw, profile_);
      CircularBox(profile_, w, bw, profile_scratch_);
      std::memcpy(profile_, profile_scratch_, sizeof(float) * static_cast<std::size_t>(w));
    }
  }
  double sum = 0.0;
  float lo = profile_[0], hi = profile_[0];
  for (int x = 0; x < w; ++x) {
    sum += profile_[x];
    lo = profile_[x] < lo ? profile_[x] : lo;
    hi = profile_[x] > hi ? profile_[x] : hi;
  }
  const float mean = static_cast<float>(sum / w);
  result->profile = profile_;
  result->profile_width = w;
  result->profile_mean = mean;
  result->profile_min = lo;
  result->profile_max = hi;
  if (hi - lo < o.min_contrast) {
    result->reason = JunctionReason::kFlatProfile;
    return Status::Ok();
  }

  // 5. Circular runs above the mean, from a column at or below it, so that
  // a run through column 0 is one run.
  int start = -1;
  for (int x = 0; x < w; ++x) {
    if (profile_[x] <= mean) {
      start = x;
      break;
    }
  }
  if (start < 0) {  // cannot happen (a mean has values on both sides)
    result->reason = JunctionReason::kNoPaths;
    return Status::Ok();
  }
  int paths = 0;
  bool in_run = false;
  int peak = 0;
  for (int k = 1; k <= w; ++k) {
    const int x = (start + k) % w;
    if (profile_[x] > mean) {
      if (!in_run || profile_[x] > profile_[peak]) peak = x;
      in_run = true;
      continue;
    }
    if (!in_run) continue;
    in_run = false;
    if (profile_[peak] - mean < o.min_peak_over_mean) continue;
    if (paths < JunctionResult::kMaxPaths) {
      result->peak_columns[paths] = peak;
      result->peak_values[paths] = profile_[peak];
    }
    ++paths;
  }
  // Peaks in column order (the scan began at `start`).
  const int kept = paths < JunctionResult::kMaxPaths ? paths : JunctionResult::kMaxPaths;
  for (int i = 1; i < kept; ++i) {
    for (int j = i; j > 0 && result->peak_columns[j] < result->peak_columns[j - 1]; --j) {
      const int c = result->peak_columns[j];
      result->peak_columns[j] = result->peak_columns[j - 1];
      result->peak_columns[j - 1] = c;
      const float v = result->peak_values[j];
      result->peak_values[j] = result->peak_values[j - 1];
      result->peak_values[j - 1] = v;
    }
  }
  result->paths = paths;
  result->junction = paths >= o.junction_min_paths;
  result->reason = paths == 0            ? JunctionReason::kNoPaths
                   : result->junction    ? JunctionReason::kJunction
                                         : JunctionReason::kTooFewPaths;
  return Status::Ok();
}

}  // namespace pirfnav
