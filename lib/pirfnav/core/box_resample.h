// Area-average (box) resampling of 8-bit gray images, hand-written because
// the core must not pull in OpenCV imgproc. Used by the file port (its
// --scale) and by the SIFT edge (Config::feature_max_width).
#pragma once

#include <cstdint>

#include "pirfnav/core/image.h"

namespace pirfnav {

// round(length * scale), at least 1.
int ScaledLength(int length, double scale);

// Area-average (box) resampling of src onto the size dst already has: each
// output pixel is the exact, rounded mean of the source area it covers,
// partial pixels weighted by their overlap. `acc` is scratch for dst.width
// values. Equal sizes copy rows.
void BoxResample(const GrayImageView& src, const GrayImageSpan& dst,
                 std::uint64_t* acc);

}  // namespace pirfnav
