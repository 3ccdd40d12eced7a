// Scoring a junction detector against per-frame ground truth, as events.
//
// A junction passage is a maximal run of frames whose truth says
// "junction"; a detection is a maximal run of frames the detector called a
// junction. The thesis reports junctions "detected a few images before or
// after the correct one", so both are matched with a tolerance of K frames:
//  - a passage [s, e] is found when some detected frame lies in
//    [s - K, e + K];
//  - a detection [s, e] is false when no truth-junction frame lies in
//    [s - K, e + K].
#pragma once

#include <utility>
#include <vector>

namespace pirfnav {

struct JunctionScore {
  int frames = 0;
  int passages = 0;      // truth junction events
  int found = 0;         // of them, found within +-K
  int detections = 0;    // detected events
  int false_detections = 0;
  double found_rate() const { return passages ? static_cast<double>(found) / passages : 1.0; }
  double false_per_100() const { return frames ? 100.0 * false_detections / frames : 0.0; }
};

// truth[i], detected[i]: frame i is a junction. Sizes must match (the
// shorter length is used).
JunctionScore ScoreJunctions(const std::vector<bool>& truth, const std::vector<bool>& detected,
                             int k);

// Runs [begin, end) of true values, in order.
std::vector<std::pair<int, int>> TrueRuns(const std::vector<bool>& flags);

}  // namespace pirfnav
