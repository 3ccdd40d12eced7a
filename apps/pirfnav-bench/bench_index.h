// Table (b): step 1 (M_t against every stored location and M_0) against
// stored maps of 1k..200k PIRFs, for each search variant (exact float,
// compact store, PIRF index): median thread-CPU ms per query frame, and how
// far each approximate variant agrees with the exact search (same best
// location, PIRF-location pairs found, M_0 matches, score error). This is
// the table that says whether the index keeps step 1 flat as the map grows
// without changing what step 1 decides.
#pragma once

#include <cstddef>
#include <vector>

#include "bench_common.h"
#include "bench_options.h"
#include "bench_speed.h"

namespace pirfnav::bench {

struct Step1Row {
  int n_pirfs = 0;
  double ms[kNumVariants] = {};
  // Agreement with the exact float search, over all queries:
  double best_agree[kNumVariants] = {};   // same best location
  double score_error[kNumVariants] = {};  // mean |s_i - s_i exact| / max exact
  double virtual_agree[kNumVariants] = {};  // same M_0 match, per query PIRF
  double pair_recall[kNumVariants] = {};    // exact (PIRF, location) matches found
  double pair_precision[kNumVariants] = {}; // found matches that exact makes
  std::size_t bytes[kNumVariants] = {};
};

// Prints table (b); rows: one per --sizes entry (table (c) reads the last).
// mean_angle: of the last distractor map built.
// Returns 0, or 1 after printing why it failed.
int Step1SearchTable(const Options& o, const BenchRuns& runs, double* mean_angle,
                     std::vector<Step1Row>* rows);

}  // namespace pirfnav::bench
