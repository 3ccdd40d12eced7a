// pirfnav-bench: where the time goes, and how step 1 scales with the map.
//
// One run prints
//  (a) per-stage medians (decode, features, sequential, pirf, step1,
//      steps2-4) on rtabmap-samples and on a generated 640x480 sequence;
//  (a') the core alone per search variant, behind 0/10k/100k distractor
//      PIRFs, with precision and recall;
//  (b) step-1 query time against stored maps of 1k..200k PIRFs built from
//      real descriptors (perturbed, renormalised), for each search variant,
//      with the agreement of each variant with the exact float search;
//  (c) bytes per stored PIRF (index included) and the fixed memory;
//  (d) with --callgrind N: only N frames through the core against a 100k
//      map, between CALLGRIND_START/STOP_INSTRUMENTATION, for instruction
//      counts (valgrind --tool=callgrind --instr-atstart=no);
//  (e) last line: one JSON object with the headline figures.
//  (f) without --quick: SIFT settings for a real-time default;
//  (g) geometric verification alone: 150 correspondences at 0-100 %
//      outliers, median ms per Verify (the decision runs it per verified
//      location; table (a) has its median per verified frame).
//  (h) with --chance DIR only: inliers of unrelated frame pairs of DIR
//      under keypoint verification (the acceptance's chance floor);
//  (j) with --throughput only: throughput and latency of the two stages at
//      1, 2 and all cores (bench_throughput.h);
//  (i) with --sequence DIR only: per-stage medians on DIR with a profile,
//      with and without verification sets (their cost end to end).
//
// One file per table: bench_speed (a, a'), bench_index (b), bench_memory
// (c), bench_callgrind (d), bench_settings (f), bench_geometry (g); shared
// runs, variants and the headline (e) in bench_common, distractor maps in
// bench_distractors, the command line in bench_options; (h) and (i) in
// bench_chance. This file reads the options and runs the tables in order.
//
// Single thread: OpenCV via SetFeatureThreads(1); Eigen is built without
// OpenMP, so it is single-threaded already. Times are medians.
#include <cstdio>
#include <vector>

#include "bench_callgrind.h"
#include "bench_chance.h"
#include "bench_common.h"
#include "bench_geometry.h"
#include "bench_index.h"
#include "bench_memory.h"
#include "bench_options.h"
#include "bench_settings.h"
#include "bench_speed.h"
#include "bench_throughput.h"
#include "pirfnav/features/sift_extractor.h"

int main(int argc, char** argv) {
  using namespace pirfnav;
  using namespace pirfnav::bench;
  Options o;
  const int code = ParseBenchArgs(argc, argv, &o);
  if (code >= 0) return code;
  SetFeatureThreads(1);
  RetainFeatureWorkingMemory();  // see its header: no per-frame page faults
  const Config defaults;
  if (o.geometry_only) {
    double ms = 0.0;
    GeometryTable(defaults, &ms);
    return 0;
  }
  if (!o.sequence_dir.empty()) return SequenceTable(o.sequence_dir, o.chance_profile);
  if (o.throughput) {
    ThroughputOptions t;
    t.profile = o.chance_profile;
    t.sample_dir = o.data_dir + "/rtabmap-samples/frames";
    t.dirs = o.throughput_dirs;
    return ThroughputTable(t);
  }
  if (!o.chance_dir.empty()) {
    ChanceOptions c;
    c.dir = o.chance_dir;
    c.profile = o.chance_profile;
    c.pairs = o.chance_pairs;
    c.min_gap = o.chance_gap;
    return ChanceTable(c);
  }
  if (o.callgrind_frames > 0) {
    Config c;
    for (const Variant& v : kCoreVariants) {
      if (o.variant == v.name) v.apply(&c);
    }
    std::printf("callgrind: variant %s\n", o.variant.c_str());
    return RunCallgrind(o, c);
  }

  Headline h;
  std::printf("pirfnav-bench: single thread, medians; times in ms\n");
  // (a) per-stage times on the sample and the generated sequence; keeps the
  // runs and data sets the later tables use.
  BenchRuns runs;
  if (StageTable(o, defaults, &runs, &h) != 0) return 1;

  // (a') accuracy and core time behind preloaded maps.
  double mean_angle = 0.0;
  if (CoreVariantTable(o, runs, &mean_angle, &h) != 0) return 1;

  // (b) step-1 query time against stored maps.
  std::vector<Step1Row> rows;
  if (Step1SearchTable(o, runs, &mean_angle, &rows) != 0) return 1;

  // (c) memory.
  MemoryTable(rows, &h);

  // (f) SIFT settings for a real-time default.
  if (!o.quick) {
    if (RealtimeSettingsTable(o, runs, &h) != 0) return 1;
  }

  // (g) geometric verification alone.
  GeometryTable(defaults, &h.geometry_150_ms);

  // (e) the headline figures, machine-readable.
  PrintHeadline(h);
  return 0;
}
