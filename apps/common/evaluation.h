// Scoring loop-closure decisions against ground truth, as the field does:
// a reported loop (query q -> frame m) is a true positive when m is within
// `tolerance` frames of one of q's ground-truth references, a false positive
// otherwise; recall = true positives / queries that have a reference.
//
// Optionally a second, looser ground truth (`near_miss`, e.g. the synthetic
// city's ground_truth_loose.csv: same place within a wider radius / angle):
// a reported frame that is not a true positive but is within `tolerance` of
// one of q's near-miss references is a near miss, counted as neither true
// nor false positive (so false_positives stays "wrong places"). Recall's
// denominator is always the strict ground truth's queries; a frame with only
// loose references is not a query.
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
  // What loop-closure datasets ship, '#' comments and blank lines aside:
  //  - pairs "query,reference", 0-based frame indices, one pair a line,
  //    comma or tab between (or blanks when the line has neither), with
  //    or without a first line "query,reference";
  //  - an N x N matrix of 0/1 (row = query, column = reference, same
  //    separators), told by a first row of three or more 0/1 values; only
  //    entries left of the diagonal count (a frame closes loops to earlier
  //    frames), so symmetric matrices read as they are.
  // Anything else is kDataLoss with "FILE:LINE:", what was expected and
  // what was found.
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
  bool in_sweep = false;  // score alone decides it (FrameResult::in_sweep)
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
  int false_positives = 0;  // wrong places (near misses not included)
  int near_misses = 0;      // neither true nor false (only with a near-miss truth)
  double precision() const {  // TP / (TP + FP): near misses excluded
    const int p = true_positives + false_positives;
    return p == 0 ? 1.0 : static_cast<double>(true_positives) / p;
  }
  double recall() const {
    return queries == 0 ? 0.0 : static_cast<double>(true_positives) / queries;
  }
};

// near_miss: nullptr = no near misses (every non-TP report is an FP).
Metrics Evaluate(const std::vector<Outcome>& outcomes, const GroundTruth& gt,
                 int tolerance, const GroundTruth* near_miss = nullptr);

// Precision-recall over thresholds on `score` (the tau2 sweep, read off one
// run: frames that passed step 1 count as positive when score >= threshold,
// judged by their candidate frame). One point per distinct in-sweep score,
// thresholds ascending (so recall is non-increasing along the vector).
// near_miss as in Evaluate.
struct SweepPoint {
  double threshold = 0.0;
  Metrics metrics;
};
std::vector<SweepPoint> SweepScore(const std::vector<Outcome>& outcomes,
                                   const GroundTruth& gt, int tolerance,
                                   const GroundTruth* near_miss = nullptr);
// Highest recall among points with precision 1 (threshold in *threshold).
double BestRecallAtFullPrecision(const std::vector<SweepPoint>& sweep,
                                 double* threshold);

// Area under the sweep's precision-recall curve, step-wise (average
// precision, as scikit-learn's average_precision_score): with the points
// taken from the highest threshold down, k = 1..n, recall R_k and
// precision P_k (TP / (TP + FP), near misses excluded),
//   PR-AUC = sum_k (R_k - R_{k-1}) * P_k,   R_0 = 0.
// No interpolation: each recall gain is credited at the precision of the
// point that reaches it. Recall is over all queries, and only frames past
// step 1 enter the sweep, so the curve ends at the sweep's highest recall
// and PR-AUC <= that recall <= 1 (a perfect ranking of a run that found
// every query gives 1). An empty sweep (or no queries) gives 0.
double PrecisionRecallAuc(const std::vector<SweepPoint>& sweep);

double Median(std::vector<double> values);
double Percentile(std::vector<double> values, double p);

}  // namespace pirfnav
