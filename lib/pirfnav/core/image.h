// A non-owning 8-bit grayscale image: what every frame source hands out and
// what the feature step reads. Row stride may exceed width (camera buffers).
#pragma once

#include <cstddef>
#include <cstdint>

namespace pirfnav {

struct GrayImageView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;  // bytes between row starts

  bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
  const std::uint8_t* row(int y) const { return data + y * stride; }
};

// Writable counterpart, used by decoders that fill a preallocated buffer.
struct GrayImageSpan {
  std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::ptrdiff_t stride = 0;

  GrayImageView view() const { return {data, width, height, stride}; }
  std::uint8_t* row(int y) const { return data + y * stride; }
};

}  // namespace pirfnav
