// Table (j): what the board's cores buy. The same sequence through the two
// stages (port/stage: reading, decoding and SIFT of the next frame on a
// thread of their own, OpenCV's SIFT loops on `threads` threads, the core
// on the caller's thread) at 1, 2 and every online core: throughput (wall
// ms per frame over the whole run, and frames per second) and latency
// (from the frame read - its decode included - to its decision, p50 and
// p99), and whether every decision column equals the one-thread run's.
// Run by --throughput, on the generated sequence at 640x480 and 240x192
// (labelled generated), the sample where found, and --throughput-dir DIR.
#pragma once

#include <string>
#include <vector>

namespace pirfnav::bench {

struct ThroughputOptions {
  std::string profile = "realtime";
  std::string sample_dir;          // rtabmap-samples/frames, skipped when absent
  std::vector<std::string> dirs;   // further DIR/frames folders
};

// Returns the exit code (0; 1 when a run fails or decisions differ).
int ThroughputTable(const ThroughputOptions& o);

}  // namespace pirfnav::bench
