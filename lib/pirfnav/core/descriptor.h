// The 128-D SIFT/PIRF descriptor as a fixed-size value type.
//
// Unit length is an invariant the matcher relies on: the dot product of two
// descriptors is the cosine of the angle between them (thesis eq. in 4.2).
// A contiguous array of Descriptors is a row-major N x 128 float matrix, which
// is how Eigen::Map views the stores without copying.
#pragma once

#include <cstddef>
#include <type_traits>

namespace pirfnav {

inline constexpr int kDescriptorLength = 128;

struct alignas(64) Descriptor {
  float v[kDescriptorLength];

  float Dot(const Descriptor& other) const {
    float s = 0.f;
    for (int i = 0; i < kDescriptorLength; ++i) s += v[i] * other.v[i];
    return s;
  }
  // Scales to unit length; returns false (and leaves zeros) for a zero vector.
  bool Normalize();
};

static_assert(sizeof(Descriptor) == kDescriptorLength * sizeof(float),
              "Descriptor must be exactly 128 packed floats");
static_assert(std::is_trivially_copyable_v<Descriptor>,
              "Descriptor is copied with memcpy into fixed stores");

}  // namespace pirfnav
