// What every pirfnav-bench table shares: the clocks, the step-1 search
// variants the tables compare, decode + SIFT + core runs over a frame source
// (and core-only runs over their cached SIFT), per-stage medians, accuracy
// against ground truth, and the headline figures of table (e).
//
// Single thread: OpenCV via SetFeatureThreads(1); Eigen is built without
// OpenMP, so it is single-threaded already. Times are medians.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "evaluation.h"
#include "pirfnav/core/config.h"
#include "pirfnav/pirfnav.h"
#include "pirfnav/port/frame_source.h"

namespace pirfnav::bench {

using Clock = std::chrono::steady_clock;

double MsBetween(Clock::time_point a, Clock::time_point b);

// CPU time of this thread: what a stage costs even when the machine is
// shared (wall time then also counts the waits for a core).
double ThreadCpuMs();

bool IsDirectory(const std::string& path);

// Places of real descriptors (one frame's PIRFs or SIFTs each).
using Places = std::vector<std::vector<Descriptor>>;

// ------------------------------------------------------- search variants

// --set NAME=VALUE overrides for the index variant (parameter studies).
extern std::vector<std::pair<std::string, std::string>> g_index_overrides;

// The step-1 variants the benchmark compares; each is a Config change.
struct Variant {
  const char* name;
  void (*apply)(Config*);
};

void ApplyIndexSequential(Config* c);

// Step-1 search variants (table b); the headline figures are the index's.
constexpr int kNumVariants = 3;
constexpr int kIndexVariant = 2;
extern const Variant kVariants[kNumVariants];
// Whole-core variants (table a'): the above, and the index with the
// compact sequential matching as well.
constexpr int kNumCoreVariants = 4;
extern const Variant kCoreVariants[kNumCoreVariants];

// --------------------------------------------------------- sequence runs

// What a run over a frame source keeps.
struct SequenceRun {
  std::vector<FrameResult> results;
  std::vector<std::vector<Descriptor>> sift;    // per frame (keep_sift)
  std::vector<std::vector<ImagePoint>> points;  // their positions (keep_sift)
  std::vector<float> widths;                    // image width per frame (keep_sift)
  // Verification's own keypoints per frame (keep_sift), where that
  // detection ran (verify_given; VerificationSift::Describe), else the frame's
  // own serve.
  std::vector<std::vector<Descriptor>> verify_sift;
  std::vector<std::vector<ImagePoint>> verify_points;
  std::vector<char> verify_given;
  KeypointView verify(std::size_t f) const {
    if (f >= verify_given.size() || verify_given[f] == 0) return KeypointView{};
    // A detection that found nothing is given too, with no keypoint.
    static const Descriptor kNone{};
    static const ImagePoint kNoPoint{};
    const int n = static_cast<int>(verify_sift[f].size());
    return KeypointView{n > 0 ? verify_sift[f].data() : &kNone,
                        n > 0 ? verify_points[f].data() : &kNoPoint, n};
  }
  std::vector<std::vector<Descriptor>> models;  // per frame M_t (may be empty)
  std::vector<double> e2e_cpu_ms;  // thread CPU of decode + SIFT + core per frame
  int skipped = 0;
};

// Decode + SIFT + core over a whole source, as pirfnav-run does.
// keep_sift: all descriptors per frame; otherwise sift_sample per frame.
Status RunSequence(FrameSource* source, const Config& config, bool keep_sift,
                   int sift_sample, int max_frames, SequenceRun* run);

double CoreMs(const FrameResult& r);

struct StageMedians {
  double decode = 0, features = 0, sequential = 0, pirf = 0, step1 = 0,
         steps24 = 0, core = 0, core_step1 = 0, total = 0;
  // Geometric verification: over the frames it ran on (steps 1-4 accepted),
  // and over all frames (0 where it did not run).
  double geometry_verified = 0, geometry_all = 0;
  int frames = 0, step1_frames = 0, verified_frames = 0;
};

StageMedians Medians(const std::vector<FrameResult>& results);
void PrintMedians(const char* label, const StageMedians& m);

// Accuracy of a run against ground truth. Frames are shifted by `offset`
// (runs behind a preloaded map); a match into the preloaded part (< offset)
// is reported as a frame no ground truth lists: a false positive.
struct Accuracy {
  Metrics metrics;
  double best_recall_p1 = 0.0;
};

Accuracy Score(const std::vector<FrameResult>& results, const GroundTruth& gt,
               int offset);

// Core only (cached SIFT), optionally behind a preloaded map of distractor
// locations. Returns the per-frame results.
// run: a RunSequence with keep_sift (each frame's descriptors, keypoint
// positions, image width and verification keypoints).
Status RunCore(const Config& config,
               const std::vector<std::vector<Descriptor>>& distractors,
               const SequenceRun& run, int offset,
               std::vector<FrameResult>* results, std::vector<double>* cpu_ms);

// ------------------------------------------------------------- headline

// Table (e): the headline figures, -1 where a table did not run (null).
struct Headline {
  double core_ms_10k = -1, core_ms_100k = -1, exact_ms_100k = -1;
  double bytes_per_pirf = -1, e2e_ms_640x480 = -1;
  double recall_index = -1, recall_exact = -1;
  double cseq_ms_10k = -1, cseq_ms_100k = -1, recall_cseq = -1;
  double e2e_ms_realtime = -1;  // realtime profile, 640x480 (wall)
  double e2e_cpu_realtime = -1;  // the same, thread CPU
  double core_cpu_10k = -1, core_cpu_100k = -1, exact_cpu_100k = -1;
  double geometry_ms = -1;  // verification, median over verified frames
  double geometry_150_ms = -1;  // table (g): 150 pairs, 50 % outliers
};

// Prints (e), the last line: one JSON object.
void PrintHeadline(const Headline& h);

}  // namespace pirfnav::bench
