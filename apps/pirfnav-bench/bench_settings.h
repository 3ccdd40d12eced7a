// Table (f): SIFT settings for a real-time default. Decode + SIFT + core
// (index + compact sequential) per SIFT setting (full size, keypoint caps,
// fewer octave layers, max width 320 = the realtime profile): median ms per
// frame on the generated 640x480 sequence with its accuracy against the
// half-view ground truth, and the accuracy on rtabmap-samples at the same
// settings: what the realtime profile buys in time and costs in recall.
#pragma once

#include "bench_common.h"
#include "bench_options.h"
#include "bench_speed.h"

namespace pirfnav::bench {

// Prints table (f); fills the headline's realtime e2e figures.
// Returns 0, or 1 after printing why it failed.
int RealtimeSettingsTable(const Options& o, const BenchRuns& runs, Headline* headline);

}  // namespace pirfnav::bench
