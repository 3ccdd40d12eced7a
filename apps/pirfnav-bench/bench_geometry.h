// Table (g): geometric verification alone. TwoViewVerifier on
// kMaxPirfsPerImageCap (150) correspondences of a planar 640x480 view pair
// with 0-100 % outliers: median ms per Verify, with the inliers, samples
// and model of the last set. The decision runs Verify once per verified
// location, so this is its cost per candidate (table (a) has its median per
// verified frame); 100 % outliers is the worst case. Also run alone by
// --geometry.
#pragma once

#include "pirfnav/core/config.h"

namespace pirfnav::bench {

// Prints table (g) with config's geometry parameters; ms_at_half: the
// median at 50 % outliers (the headline's geometry_150_ms).
void GeometryTable(const Config& config, double* ms_at_half);

}  // namespace pirfnav::bench
