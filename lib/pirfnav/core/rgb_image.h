// Non-owning packed 8-bit RGB images (3 bytes a pixel, R G B in that
// order), beside GrayImageView (image.h). The loop-closure core reads luma
// only; colour is for the steps that need it, such as junction detection
// (pirfnav/junction), which classifies road pixels by their chromaticity.
#pragma once

#include <cstddef>
#include <cstdint>

namespace pirfnav {

struct RgbImageView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;  // bytes between row starts (>= 3 * width)

  bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
  const std::uint8_t* row(int y) const { return data + y * stride; }
};

// Writable counterpart, for code that fills a preallocated buffer.
struct RgbImageSpan {
  std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;

  RgbImageView view() const { return {data, width, height, stride}; }
  std::uint8_t* row(int y) const { return data + y * stride; }
};

}  // namespace pirfnav
