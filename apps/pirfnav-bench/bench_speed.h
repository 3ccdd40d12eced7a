// Tables (a) and (a'): where the time goes per frame.
//  (a)  per-stage medians (decode, features, sequential, pirf, step1,
//       steps2-4, geometry) of decode + SIFT + core with the default config,
//       on rtabmap-samples and on a generated 640x480 sequence: the cost of
//       each stage as pirfnav-run pays it;
//  (a') the core alone on cached SIFT, per search variant, on its own and
//       behind 10k and 100k distractor PIRFs, with precision/recall: what
//       each variant costs and loses as the map grows.
// StageTable also keeps the runs and the data sets (distractor pool, real
// locations, query models) that (a'), (b) and (f) reuse.
#pragma once

#include "bench_common.h"
#include "bench_options.h"

namespace pirfnav::bench {

struct BenchRuns {
  bool have_sample = false;
  SequenceRun sample;  // rtabmap-samples (have_sample)
  GroundTruth sample_gt;
  SequenceRun gen;     // the generated 640x480 sequence
  GroundTruth gen_gt;  // its half-view ground truth (only without the sample)
  // Maps: real locations (lap 1) + distractors drawn from `pool`; queries:
  // real M_t of revisit frames.
  Places pool, real, queries;
};

// Prints table (a); fills runs and the headline's e2e and geometry figures.
// Returns 0, or 1 after printing why it failed.
int StageTable(const Options& o, const Config& defaults, BenchRuns* runs,
               Headline* headline);

// Prints table (a'). mean_angle: of the last distractor map built.
// Returns 0, or 1 after printing why it failed.
int CoreVariantTable(const Options& o, const BenchRuns& runs, double* mean_angle,
                     Headline* headline);

}  // namespace pirfnav::bench
