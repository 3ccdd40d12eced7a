// Table (h): what chance gives the keypoint verifier. On one frames folder
// (a rendered city, the sample), SIFT on every frame with a profile's
// feature settings, then random pairs of frames that the ground truth
// does not relate (no reference of either within a few frames of the
// other, and at least a minimum gap apart): each pair is matched and
// fitted exactly as the decision verifies a location with a verification
// set (KeypointMatcher against the strongest geom_keypoints of the older
// frame, TwoViewVerifier with the geometry parameters). The distribution
// of their inliers (median, p99, p99.9, max) is where the acceptance's
// floor (geom_keypoint_min_inliers) must sit above. Run by --chance DIR.
#pragma once

#include <cstdint>
#include <string>

namespace pirfnav::bench {

struct ChanceOptions {
  std::string dir;            // DIR/frames, DIR/ground_truth_loose.csv or ground_truth.csv
  std::string profile = "realtime";
  int pairs = 2000;
  int min_gap = 50;           // frames apart at least
  int related_within = 10;    // a reference this close to the other frame relates them
  std::uint64_t seed = 11;
};

// Returns the exit code (0, or 1 when the folder cannot be read).
int ChanceTable(const ChanceOptions& o);

// Table (i), run by --sequence DIR: the per-stage medians of table (a) on
// DIR/frames with a profile (--chance-profile; e.g. the realtime profile on
// a rendered 640x480 city), one thread, and the verification's share: the
// median ms of geometric verification over the frames it ran on, and the
// end-to-end median with and without verification sets (geom_keypoints 0).
int SequenceTable(const std::string& dir, const std::string& profile);

}  // namespace pirfnav::bench
