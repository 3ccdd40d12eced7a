// The pictures of a PIRF-Nav run (`pirfnav-run --plot DIR`), as SVG:
//
//   precision_recall.svg  precision against recall over the score sweep
//                         (evaluation.h SweepScore), this run's operating
//                         point and the best recall at precision 1 marked
//                         (thesis Fig. 4.10). Needs ground truth.
//   score_trace.svg       per-frame beta_j - T (tau2_margin) of every scored
//                         frame, one series (data-key: the CSV's reason) and
//                         mark per way it ended - M_0 won, below tau1, a bad
//                         image's raw query, rejected by tau2, rejected by
//                         geometry, accepted (right / wrong when ground truth
//                         is known) - the tau2 line and the ground-truth
//                         revisits shaded.
//   stored_pirfs.svg      accumulated number of stored PIRFs per frame, the
//                         accepted loop closures shaded: the curve flattens
//                         there because the closing model is discarded
//                         (thesis Fig. 4.12, whose dotted lines mark them).
// Offline tooling: allocates.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "evaluation.h"
#include "pirfnav/core/status.h"
#include "pirfnav/decision/frame_result.h"

namespace pirfnav {

struct RunPlotInput {
  const std::vector<FrameResult>* results = nullptr;  // in frame order
  const std::vector<int>* skipped_frames = nullptr;   // unreadable (may be null)
  const GroundTruth* ground_truth = nullptr;          // may be null
  int tolerance = 0;
  double tau2 = 0.0;                 // the run's threshold (Config::tau2)
  std::uint32_t pirf_capacity = 0;   // Config::max_stored_pirfs, for the caption
};

// Each picture as SVG text. PrecisionRecallSvg needs ground_truth.
std::string PrecisionRecallSvg(const RunPlotInput& in);
std::string ScoreTraceSvg(const RunPlotInput& in);
std::string StoredPirfsSvg(const RunPlotInput& in);

// Makes `dir` and writes the pictures there (precision_recall.svg only with
// ground truth); the file names written go to *written.
Status WritePlotFiles(const std::string& dir, const RunPlotInput& in,
                      std::vector<std::string>* written);

// Runs of consecutive frames [first, last] for which keep(result) holds,
// as x intervals [first - 0.5, last + 0.5] (shaded bands in the plots).
template <typename Keep>
std::vector<std::pair<double, double>> FrameRuns(const std::vector<FrameResult>& results,
                                                 Keep keep) {
  std::vector<std::pair<double, double>> runs;
  int last = -2;
  for (const FrameResult& r : results) {
    if (!keep(r)) continue;
    if (!runs.empty() && r.frame == last + 1) {
      runs.back().second = r.frame + 0.5;
    } else {
      runs.push_back({r.frame - 0.5, r.frame + 0.5});
    }
    last = r.frame;
  }
  return runs;
}

}  // namespace pirfnav
