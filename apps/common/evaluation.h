// Scoring loop-closure decisions against ground truth, as the field does:
// a reported loop (query q -> frame m) is a true positive when m is within
// `tolerance` frames of one of q's ground-truth references, a false positive
// otherwise; recall = true positives / queries that have a reference.
// Offline tooling (apps and tests), so it may allocate.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "pirfnav/core/status.h"
#include "pirfnav/decision/frame_result.h"

namespace pirfnav {

class GroundTruth {
 public:
  // CSV "query,reference" lines, 0-based frame indices, '#' comments.
  Status Load(const char* path);
  void Add(int query, int reference);
  const std::vector<int>& references(int query) const;
  bool has_references(int query) const { return !references(query).empty(); }
  bool Matches(int query, int reported, int tolerance) const;
  int max_frame() const { return static_cast<int>(refs_.size()) - 1; }

 private:
  std::vector<std::vector<int>> refs_;
};

// What the evaluator needs of a frame (a FrameResult or a skipped frame).
struct Outcome {
  int frame = -1;
  int reported = -1;   // matched frame of an accepted loop closure, or -1
  int candidate = -1;  // best candidate's frame (for the sweep), or -1
  bool in_sweep = false;  // passed step 1, so tau2 alone decides it
  double score = 0.0;
};
Outcome ToOutcome(const FrameResult& r);
// The outcomes of a run: one per result, plus one per unreadable frame (a
// missed revisit, not a smaller test set).
std::vector<Outcome> OutcomesOf(const std::vector<FrameResult>& results,
                                const std::vector<int>& skipped_frames);

struct Metrics {
  int queries = 0;  // processed frames with a ground-truth reference
  int true_positives = 0;
  int false_positives = 0;
  double precision() const {
    const int p = true_positives + false_positives;
    return p == 0 ? 1.0 : static_cast<double>(true_positives) / p;
  }
  double recall() const {
    return queries == 0 ? 0.0 : static_cast<double>(true_positives) / queries;
  }
};

Metrics Evaluate(const std::vector<Outcome>& outcomes, const GroundTruth& gt,
                 int tolerance);

// Precision-recall over thresholds on `score` (the tau2 sweep, read off one
// run: frames that passed step 1 count as positive when score > threshold).
struct SweepPoint {
  double threshold = 0.0;
  Metrics metrics;
};
std::vector<SweepPoint> SweepScore(const std::vector<Outcome>& outcomes,
                                   const GroundTruth& gt, int tolerance);
// Highest recall among points with precision 1 (threshold in *threshold).
double BestRecallAtFullPrecision(const std::vector<SweepPoint>& sweep,
                                 double* threshold);

double Median(std::vector<double> values);
double Percentile(std::vector<double> values, double p);

}  // namespace pirfnav
