// Hand-made panoramas for the junction tests: grey road at the bottom,
// openings of road towards chosen azimuths that narrow up to the horizon,
// grass between them, buildings and sky above, seeded noise.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "pirfnav/core/rgb_image.h"
#include "pirfnav/core/rng.h"

namespace pirfnav_test {

struct Opening {
  double column;      // centre, in columns (may be outside [0, width): wraps)
  double half_width;  // half width at the bottom row, columns
};

class TestPanorama {
 public:
  TestPanorama(int width, int height) : w_(width), h_(height), px_(3 * width * height) {}

  // horizon: fraction of the height above the bottom row where the road
  // openings close; everything above is background.
  void Draw(const std::vector<Opening>& openings, std::uint64_t seed = 1,
            double horizon = 0.55, int noise = 8) {
    pirfnav::Rng rng(seed);
    for (int y = 0; y < h_; ++y) {
      const double b = (h_ - y - 0.5) / h_;
      for (int x = 0; x < w_; ++x) {
        double r, g, bl;
        if (b < 0.15) {
          r = 112, g = 112, bl = 116;  // road all around the robot
        } else if (b < horizon) {
          bool road = false;
          for (const Opening& o : openings) {
            double d = std::fabs(x + 0.5 - o.column);
            d = std::fmod(d, static_cast<double>(w_));
            if (d > w_ / 2.0) d = w_ - d;
            const double hw = o.half_width * (1.0 - (b - 0.15) / (horizon - 0.15)) + 1.0;
            road = road || d <= hw;
          }
          if (road) {
            r = 112, g = 112, bl = 116;
          } else {
            r = 70, g = 120, bl = 50;  // grass
          }
        } else if (b < 0.8) {
          r = 150, g = 70, bl = 50;  // brick
        } else {
          r = 110, g = 150, bl = 215;  // sky
        }
        std::uint8_t* p = &px_[static_cast<std::size_t>(3 * (y * w_ + x))];
        const double c[3] = {r, g, bl};
        for (int k = 0; k < 3; ++k) {
          const double v = c[k] + (noise > 0 ? static_cast<double>(rng.Below(2 * noise + 1)) - noise : 0.0);
          p[k] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
        }
      }
    }
  }
  void Fill(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    for (std::size_t i = 0; i < px_.size(); i += 3) {
      px_[i] = r;
      px_[i + 1] = g;
      px_[i + 2] = b;
    }
  }
  pirfnav::RgbImageView view() const { return {px_.data(), w_, h_, 3 * w_}; }
  std::uint8_t* data() { return px_.data(); }
  int width() const { return w_; }
  int height() const { return h_; }

 private:
  int w_, h_;
  std::vector<std::uint8_t> px_;
};

}  // namespace pirfnav_test
