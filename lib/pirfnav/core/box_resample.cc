// Exact integer arithmetic: measure source and destination on a common grid
// (one source pixel = dst.width units across, one destination pixel =
// src.width units), so every overlap is an integer, the weights of one
// output pixel sum to src.width * src.height, and the only rounding is the
// final division. A 2x2 block at scale 0.5 thus gives exactly
// (a + b + c + d + 2) / 4.
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>

#include "pirfnav/core/box_resample.h"

namespace pirfnav {

int ScaledLength(int length, double scale) {
  const double v = std::round(static_cast<double>(length) * scale);
  if (!(v >= 1.0)) return 1;  // also catches NaN
  if (v >= static_cast<double>(INT_MAX)) return INT_MAX;
  return static_cast<int>(v);
}

void BoxResample(const GrayImageView& src, const GrayImageSpan& dst,
                 std::uint64_t* acc) {
  const std::int64_t sw = src.width, sh = src.height;
  const std::int64_t dw = dst.width, dh = dst.height;
  if (sw == dw && sh == dh) {
    for (int y = 0; y < dst.height; ++y) {
      std::memcpy(dst.row(y), src.row(y), static_cast<std::size_t>(sw));
    }
    return;
  }
  const auto total = static_cast<std::uint64_t>(sw * sh);
  for (int oy = 0; oy < dst.height; ++oy) {
    std::fill(acc, acc + dw, std::uint64_t{0});
    // Output row oy spans [y0, y1) in units where a source row is dh high.
    const std::int64_t y0 = oy * sh, y1 = y0 + sh;
    for (std::int64_t sy = y0 / dh; sy * dh < y1; ++sy) {
      const std::int64_t wy = std::min((sy + 1) * dh, y1) - std::max(sy * dh, y0);
      const std::uint8_t* row = src.row(static_cast<int>(sy));
      for (std::int64_t ox = 0; ox < dw; ++ox) {
        const std::int64_t x0 = ox * sw, x1 = x0 + sw;
        std::uint64_t sum = 0;
        for (std::int64_t sx = x0 / dw; sx * dw < x1; ++sx) {
          const std::int64_t wx =
              std::min((sx + 1) * dw, x1) - std::max(sx * dw, x0);
          sum += static_cast<std::uint64_t>(wx) * row[sx];
        }
        acc[ox] += static_cast<std::uint64_t>(wy) * sum;
      }
    }
    std::uint8_t* out = dst.row(oy);
    for (std::int64_t ox = 0; ox < dw; ++ox) {
      out[ox] = static_cast<std::uint8_t>((acc[ox] + total / 2) / total);
    }
  }
}

}  // namespace pirfnav
