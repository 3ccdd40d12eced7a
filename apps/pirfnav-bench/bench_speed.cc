// Tables (a) per-stage medians and (a') the core per search variant behind
// distractor maps (see bench_speed.h).
#include "bench_speed.h"

#include <cstdio>
#include <string>
#include <vector>

#include "bench_distractors.h"
#include "pirfnav/port/file_source.h"
#include "pirfnav/port/generated_source.h"

namespace pirfnav::bench {

int StageTable(const Options& o, const Config& defaults, BenchRuns* runs,
               Headline* headline) {
  Headline& h = *headline;
  SequenceRun& sample = runs->sample;
  GroundTruth& sample_gt = runs->sample_gt;
  bool& have_sample = runs->have_sample;
  SequenceRun& gen = runs->gen;
  GroundTruth& gen_gt = runs->gen_gt;
  Places& pool = runs->pool;
  Places& real = runs->real;
  Places& queries = runs->queries;

  // ---- (a) per-stage times on the sample and the generated sequence ----
  std::printf("\n(a) per-stage medians, default config\n");
  const std::string sample_dir = o.data_dir + "/rtabmap-samples";
  if (IsDirectory(sample_dir + "/frames") &&
      sample_gt.Load((sample_dir + "/ground_truth.csv").c_str()).ok()) {
    FileSource files;
    Status s = files.Open((sample_dir + "/frames").c_str(), {});
    if (s.ok()) s = RunSequence(&files, defaults, true, 0, -1, &sample);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-bench: sample: %s\n", s.message());
      return 1;
    }
    have_sample = true;
    const StageMedians m = Medians(sample.results);
    PrintMedians("rtabmap-samples 512x384", m);
    h.geometry_ms = m.geometry_verified;
  } else {
    std::printf("  rtabmap-samples: not found under %s (set PIRFNAV_DATA_DIR "
                "or --data); skipped\n",
                o.data_dir.c_str());
  }

  GeneratedSource generated;
  {
    GeneratedSequenceOptions go;  // 640x480
    Status s = generated.Open(go);
    // Without the sample the generated sequence stands in for it everywhere:
    // all of it, all descriptors kept.
    if (s.ok()) {
      s = RunSequence(&generated, defaults, !have_sample, 150,
                      have_sample ? o.generated_frames : -1, &gen);
    }
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-bench: generated: %s\n", s.message());
      return 1;
    }
    const StageMedians m = Medians(gen.results);
    PrintMedians("generated 640x480", m);
    if (h.geometry_ms < 0) h.geometry_ms = m.geometry_verified;
    std::vector<double> e2e;
    for (const FrameResult& r : gen.results) e2e.push_back(r.time.total());
    h.e2e_ms_640x480 = Median(e2e);
  }

  // Maps: real locations (lap 1) + distractors; queries: real M_t of
  // revisit frames. Distractors come from a world the queries never saw:
  // the generated sequence when the queries are the sample's, a second
  // generated world (another seed) when they are the generated lap 2.
  if (have_sample) {
    for (const auto& m : gen.models) if (m.size() >= 10) pool.push_back(m);
    for (const auto& d : gen.sift) if (d.size() >= 10) pool.push_back(d);
    for (std::size_t f = 0; f < sample.models.size(); ++f) {
      const int frame = sample.results[f].frame;
      if (sample.models[f].size() < 10) continue;
      if (frame < 40 && sample.results[f].store == StoreOutcome::kAdded) {
        real.push_back(sample.models[f]);
      } else if (sample_gt.has_references(frame) &&
                 static_cast<int>(queries.size()) < o.query_frames) {
        queries.push_back(sample.models[f]);
      }
    }
  } else {
    GeneratedSequenceOptions go;
    go.seed = 2;
    go.laps = 1;
    go.new_territory_frames = 0;
    SequenceRun other;
    GeneratedSource world2;
    Status s = world2.Open(go);
    if (s.ok()) s = RunSequence(&world2, defaults, false, 150, o.generated_frames, &other);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-bench: generated (seed 2): %s\n", s.message());
      return 1;
    }
    for (const auto& m : other.models) if (m.size() >= 10) pool.push_back(m);
    for (const auto& d : other.sift) if (d.size() >= 10) pool.push_back(d);
    // Lap 1 of the first world is the map, lap 2 the queries.
    for (std::size_t f = 0; f < gen.models.size(); ++f) {
      if (gen.models[f].size() < 10) continue;
      if (f < 120 && gen.results[f].store == StoreOutcome::kAdded) {
        real.push_back(gen.models[f]);
      } else if (f >= 130 && static_cast<int>(queries.size()) < o.query_frames) {
        queries.push_back(gen.models[f]);
      }
    }
  }

  // Ground truth of the generated sequence, for (a') without the sample.
  if (!have_sample) {
    int refs[64];
    for (int q = 0; q < generated.size(); ++q) {
      Result<int> n = generated.References(q, generated.half_view_tolerance_px(), refs, 64);
      for (int k = 0; n.ok() && k < n.value() && k < 64; ++k) gen_gt.Add(q, refs[k]);
    }
  }
  return 0;
}

int CoreVariantTable(const Options& o, const BenchRuns& runs, double* mean_angle_out,
                     Headline* headline) {
  Headline& h = *headline;
  double& mean_angle = *mean_angle_out;
  const bool have_sample = runs.have_sample;
  const Places& pool = runs.pool;
  // Accuracy and core time behind preloaded maps (sample, else the
  // generated sequence with its own ground truth).
  const SequenceRun& acc_run = have_sample ? runs.sample : runs.gen;
  const GroundTruth& acc_gt = have_sample ? runs.sample_gt : runs.gen_gt;
  {
    std::printf("\n(a') %s, core only (cached SIFT), per variant; "
                "'+Nk' = behind N k distractor PIRFs\n",
                have_sample ? "rtabmap-samples" : "GENERATED 640x480 (no sample)");
    std::printf("  %-10s %-6s %9s %9s %9s %7s %7s %7s %9s %9s\n", "variant", "map",
                "core ms", "core cpu", "step1 ms", "prec", "recall", "R@P1", "TP/FP",
                "seq ms");
    const int loads[3] = {0, 10000, 100000};
    for (int v = 0; v < kNumCoreVariants; ++v) {
      Config c;
      kCoreVariants[v].apply(&c);
      for (int load : loads) {
        const Places distractors = MakeDistractors(pool, load, o.pirfs_per_location,
                                                   o.noise, o.seed + 1, &mean_angle);
        const int offset = load > 0 ? static_cast<int>(distractors.size()) + 100 : 0;
        std::vector<FrameResult> results;
        std::vector<double> cpu;
        Status s = RunCore(c, distractors, acc_run, offset,
                           &results, &cpu);
        if (!s.ok()) {
          std::fprintf(stderr, "pirfnav-bench: %s\n", s.message());
          return 1;
        }
        const StageMedians m = Medians(results);
        const Accuracy a = Score(results, acc_gt, offset);
        char map_label[16];
        std::snprintf(map_label, sizeof map_label, "+%dk", load / 1000);
        const double core_cpu = Median(cpu);
        std::printf("  %-10s %-6s %9.3f %9.3f %9.3f %7.3f %7.3f %7.3f %5d/%-3d %9.3f\n",
                    kCoreVariants[v].name, map_label, m.core_step1, core_cpu, m.step1,
                    a.metrics.precision(), a.metrics.recall(), a.best_recall_p1,
                    a.metrics.true_positives, a.metrics.false_positives,
                    m.sequential);
        if (v == 0 && load == 0) h.recall_exact = a.best_recall_p1;
        if (v == 0 && load == 100000) h.exact_ms_100k = m.core_step1;
        if (v == kIndexVariant && load == 10000) h.core_cpu_10k = core_cpu;
        if (v == kIndexVariant && load == 100000) h.core_cpu_100k = core_cpu;
        if (v == 0 && load == 100000) h.exact_cpu_100k = core_cpu;
        if (v == kIndexVariant && load == 10000) h.core_ms_10k = m.core_step1;
        if (v == kIndexVariant && load == 100000) h.core_ms_100k = m.core_step1;
        if (v == kIndexVariant && load == 0) h.recall_index = a.best_recall_p1;
        if (v == kNumCoreVariants - 1 && load == 10000) h.cseq_ms_10k = m.core_step1;
        if (v == kNumCoreVariants - 1 && load == 100000) h.cseq_ms_100k = m.core_step1;
        if (v == kNumCoreVariants - 1 && load == 0) h.recall_cseq = a.best_recall_p1;
      }
    }
    std::printf("  core ms = sequential + pirf + step1 + steps2-4 (wall), core cpu = "
                "thread CPU time of ProcessFrame; medians over "
                "frames that reached step 1; R@P1 = best recall at precision 1 "
                "(score sweep)\n");
  }
  return 0;
}

}  // namespace pirfnav::bench
