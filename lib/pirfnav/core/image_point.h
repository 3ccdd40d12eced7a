// Where a keypoint lies in its image, for geometric verification.
//
// ImagePoint is what the feature edge reports, in pixels of the input frame
// (frames reduced before SIFT are scaled back, so positions do not depend
// on feature_max_width). StoredPoint is how the map keeps one per PIRF:
// 2 x 16-bit fixed point at 1/8 pixel (frames up to 8191 px wide; SIFT's
// localisation is ~0.1-0.5 px, so 1/16 px of rounding error costs nothing),
// 4 bytes instead of 8. A point the map does not know (a PIRF added without
// positions, or merged from another frame by model_update) is kUnknown and
// never becomes a correspondence.
#pragma once

#include <cmath>
#include <cstdint>

namespace pirfnav {

struct ImagePoint {
  float x = 0.f;
  float y = 0.f;
};

struct StoredPoint {
  std::uint16_t x = kUnknown;
  std::uint16_t y = kUnknown;

  static constexpr std::uint16_t kUnknown = 0xffff;
  static constexpr float kScale = 8.f;  // fixed-point steps per pixel

  bool known() const { return x != kUnknown && y != kUnknown; }
  // Rounds to 1/8 px; positions outside [0, 8191.75] or not finite are
  // stored as unknown rather than clamped to a wrong place.
  static StoredPoint From(const ImagePoint& p) {
    StoredPoint s;
    const float max = (kUnknown - 1) / kScale;
    if (!(p.x >= 0.f && p.x <= max && p.y >= 0.f && p.y <= max)) return s;
    s.x = static_cast<std::uint16_t>(std::lround(p.x * kScale));
    s.y = static_cast<std::uint16_t>(std::lround(p.y * kScale));
    return s;
  }
  ImagePoint ToImage() const { return ImagePoint{x / kScale, y / kScale}; }
};

static_assert(sizeof(StoredPoint) == 4, "one stored position is 4 bytes");

}  // namespace pirfnav
