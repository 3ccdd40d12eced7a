// 8-bit luma from RGB, for backends whose input is colour: PPM files and
// cameras that only deliver packed RGB (libcamera's vimc pipeline, some
// simple-pipeline sensors).
#pragma once

#include <cstddef>
#include <cstdint>

namespace pirfnav {

// Integer BT.601 luma: 0.299 R + 0.587 G + 0.114 B with weights summing to
// 256, so white stays 255 (full range: no 16..235 scaling).
inline std::uint8_t Luma(std::uint32_t r, std::uint32_t g, std::uint32_t b) {
  return static_cast<std::uint8_t>((77u * r + 150u * g + 29u * b + 128u) >> 8);
}

// Packed 24-bit RGB rows (3 bytes a pixel, red at byte `red_byte`, 0 or 2,
// blue at the other end, green in the middle) to luma rows.
inline void PackedRgbToLuma(const std::uint8_t* src, std::ptrdiff_t src_stride,
                            int red_byte, int width, int height,
                            std::uint8_t* dst, std::ptrdiff_t dst_stride) {
  const int blue_byte = 2 - red_byte;
  for (int y = 0; y < height; ++y) {
    const std::uint8_t* s = src + y * src_stride;
    std::uint8_t* d = dst + y * dst_stride;
    for (int x = 0; x < width; ++x, s += 3) d[x] = Luma(s[red_byte], s[1], s[blue_byte]);
  }
}

}  // namespace pirfnav
