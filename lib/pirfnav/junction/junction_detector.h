// Junction detection on panoramic frames (thesis 3.4, after its ref. [80]).
//
// What the thesis gives, and what this class does with it, step by step:
//  1. an omnidirectional frame is unwrapped to a panorama (omni_unwrap.h;
//     DetectOmnidirectional), or a panoramic frame is taken as it is
//     (Detect);
//  2. road and background are sampled from the frame itself: the lowest
//     band of the panorama is road (the ground beside the robot), the upper
//     band background (buildings, trees, sky). Each becomes a
//     histogram_bins x histogram_bins histogram over red and green, 30 x 30
//     in the thesis;
//  3. every pixel of the crop band (4.) is classified road / non-road by the
//     likelihood ratio of the two normalised histograms;
//  4. the road mask is cropped to the band believed to hold the roads'
//     vanishing points ("0.2-0.5 h"), filtered with a Gaussian of sigma 1,
//     averaged per column, and the column profile smoothed again with a
//     pseudo-Gaussian;
//  5. the number of paths is the number of peaks above the profile's mean;
//     a junction is at least junction_min_paths (3) paths.
//
// Heights. Every band is given as fractions of the panorama height measured
// UPWARDS FROM THE BOTTOM ROW (0 = bottom edge, 1 = top edge). The thesis
// only says "0.2-0.5 h"; bottom-up is the reading under which that band
// holds the vanishing points: the road is sampled at the bottom (the
// ground next to the robot) and recedes upwards to the horizon, which lies
// near the middle of an unwrapped panorama, so 0.2-0.5 h from the bottom
// is the far part of the ground just below the horizon, where the roads
// leaving the robot are separate openings. Measured from the top the same
// band would be sky and buildings. A band covers the rows whose index from
// the bottom b satisfies round(lo * h) <= b < round(hi * h).
//
// Colour space. Pixels are binned by normalised chromaticity
// r = R / (R + G + B), g = G / (R + G + B) rather than raw R and G: the
// thesis (after [80]) uses red and green because that pair separated road
// from off-road best, and normalising by the sum removes the intensity, so
// a road in sun and in shadow (or under another exposure) falls into the
// same bins, while the grey road (r, g near 1/3) still differs from green
// grass, red brick or blue sky. b = 1 - r - g carries no more information.
// Pixels with R + G + B below min_intensity have no reliable chromaticity
// (noise dominates) and are neither sampled nor called road.
//
// Decisions the thesis leaves open (each is a field of JunctionOptions):
//  - likelihood ratio: road when (p_road + a) > likelihood_ratio (p_bg + a),
//    p the normalised histograms, a = histogram_floor (a pixel in bins that
//    neither model saw is not road);
//  - "pseudo-Gaussian": three passes of a box filter (variance adds up, so
//    the result is close to a Gaussian of sigma profile_sigma_deg);
//  - the panorama wraps around: the horizontal Gaussian, the profile
//    smoothing and the runs above the mean are all circular, so a path
//    split by the left/right edge counts once;
//  - a path is one circular run of columns above the mean, located at its
//    highest column; runs whose peak is less than min_peak_over_mean above
//    the mean are noise, and a profile whose max - min is below
//    min_contrast (an open square, a frame of one colour) has no paths.
//
// Memory: every buffer is sized at Init from max_width x max_height (and
// histogram_bins) and taken from one block (owned, or the caller's buffer:
// Init(options, buffer, bytes)); Detect allocates nothing.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/rgb_image.h"
#include "pirfnav/core/status.h"
#include "pirfnav/junction/omni_unwrap.h"

namespace pirfnav {

struct JunctionOptions {
  // Largest panorama Detect takes (and the unwrap's output size bound).
  int max_width = 1440;
  int max_height = 480;
  // Thesis: 30 x 30 histograms of red and green.
  int histogram_bins = 30;
  // Sampling bands, fractions of the height above the bottom row. Thesis:
  // "the lowest area of the image is the road; the upper part is the
  // background" (no figures): the lowest tenth and the upper 30 %.
  double road_band_bottom = 0.0;
  double road_band_top = 0.1;
  double background_band_bottom = 0.7;
  double background_band_top = 1.0;
  // Thesis: "we manually set the cropping size to 0.2-0.5 h".
  double crop_bottom = 0.2;
  double crop_top = 0.5;
  // Thesis: "filtered using a Gaussian filter with sigma = 1" (pixels).
  // 0 disables it.
  double mask_sigma = 1.0;
  // The pseudo-Gaussian on the column profile (the thesis gives no width):
  // 5 degrees of azimuth, well below the ~30 degrees or more a road
  // opening spans in the crop band and far below the 90 degrees between
  // two streets of a crossing, so it removes pixel noise without merging
  // paths. 0 disables it.
  double profile_sigma_deg = 5.0;
  // Bayes decision with equal priors: road iff p_road / p_bg > 1.
  double likelihood_ratio = 1.0;
  double histogram_floor = 1e-4;
  // R + G + B below this: no chromaticity (0 = use every pixel but black).
  int min_intensity = 30;
  // Noise guards (ours, see the header comment). Profile values are road
  // fractions in [0, 1]; an opening lifts its columns by tens of percent.
  double min_peak_over_mean = 0.05;
  double min_contrast = 0.1;
  // Thesis: a junction has three or more paths.
  int junction_min_paths = 3;
};

// InvalidArgument naming the field, e.g. "junction.crop_top ...".
Status Validate(const JunctionOptions& options);

enum class JunctionReason : std::uint8_t {
  kNotRun,          // no Detect yet, or it failed
  kJunction,        // paths >= junction_min_paths
  kTooFewPaths,     // 1 (dead end) or 2 (road, corner) paths
  kNoPaths,         // no column above the mean (a flat profile)
  kFlatProfile,     // max - min of the profile below min_contrast
  kNoRoadSamples,   // the road band had no pixel with a chromaticity
};
const char* JunctionReasonName(JunctionReason reason);

struct JunctionResult {
  static constexpr int kMaxPaths = 16;
  int paths = 0;            // runs above the mean that passed the guards
  bool junction = false;    // paths >= junction_min_paths
  JunctionReason reason = JunctionReason::kNotRun;
  // Column of each path's peak (first kMaxPaths, from column 0 onwards;
  // `paths` still counts all of them), and its profile value.
  int peak_columns[kMaxPaths] = {};
  float peak_values[kMaxPaths] = {};
  float profile_mean = 0.f;
  float profile_min = 0.f;
  float profile_max = 0.f;
  int road_samples = 0;        // pixels in the road histogram
  int background_samples = 0;  // pixels in the background histogram
  float road_fraction = 0.f;   // of the crop band's pixels, before smoothing
  // The smoothed column profile (one value a column), valid until the next
  // Detect; nullptr before the first.
  const float* profile = nullptr;
  int profile_width = 0;
};

class JunctionDetector {
 public:
  JunctionDetector() = default;
  JunctionDetector(const JunctionDetector&) = delete;
  JunctionDetector& operator=(const JunctionDetector&) = delete;

  // Bytes Init takes for these options (validates them first).
  static Result<std::size_t> Budget(const JunctionOptions& options);
  // Validates, then takes Budget() bytes from the heap (once).
  Status Init(const JunctionOptions& options);
  // The same on the caller's buffer (at least Budget() bytes, any
  // alignment; pirfnav never frees it). ResourceExhausted when too small.
  Status Init(const JunctionOptions& options, void* buffer, std::size_t bytes);

  // A panoramic frame, road at the bottom, 360 degrees across.
  // FailedPrecondition before Init; InvalidArgument for an empty view, a
  // stride below 3 * width, or a band with no row at this height;
  // ResourceExhausted beyond max_width x max_height; DataLoss when the road
  // band has no pixel of usable intensity (a black frame), with
  // result->reason = kNoRoadSamples. On error result->paths is 0 and
  // result->junction false.
  Status Detect(const RgbImageView& panorama, JunctionResult* result);

  // An omnidirectional frame: unwrapped into a width x height panorama
  // (bounded by max_width x max_height) in the detector's buffer, then
  // Detect. The panorama stays readable through panorama() until the next
  // call.
  Status DetectOmnidirectional(const RgbImageView& omni, const UnwrapParams& unwrap,
                               int width, int height, JunctionResult* result);
  RgbImageView panorama() const { return panorama_view_; }

  const JunctionOptions& options() const { return options_; }
  std::size_t memory_bytes() const { return bytes_; }

 private:
  bool Carve(Arena* arena);
  Status Fail(JunctionResult* result, JunctionReason reason, Status status);

  JunctionOptions options_;
  Arena arena_;
  std::size_t bytes_ = 0;
  bool ready_ = false;
  // All from arena_, sized at Init.
  std::uint8_t* panorama_ = nullptr;  // 3 * max_width * max_height
  RgbImageView panorama_view_;
  std::uint32_t* road_hist_ = nullptr;        // bins * bins
  std::uint32_t* background_hist_ = nullptr;  // bins * bins
  std::uint8_t* road_table_ = nullptr;        // bins * bins: 1 = road
  float* mask_ = nullptr;                     // max_height * max_width
  float* scratch_ = nullptr;                  // max_height * max_width
  float* profile_ = nullptr;                  // max_width
  float* profile_scratch_ = nullptr;          // max_width
};

}  // namespace pirfnav
