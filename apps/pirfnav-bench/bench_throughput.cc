#include "bench_throughput.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>

#include "bench_common.h"
#include "pirfnav/core/config.h"
#include "pirfnav/pipeline.h"
#include "pirfnav/port/feature_stage.h"
#include "pirfnav/port/file_source.h"
#include "pirfnav/port/generated_source.h"

namespace pirfnav::bench {
namespace {

using Clock = std::chrono::steady_clock;

struct Run {
  std::vector<FrameResult> results;
  std::vector<double> latency_ms;
  double wall_ms = 0.0;
};

// What a decision is made of (every field but the times): the CSV-level
// comparison of every column is tests/e2e's; this is the bench's guard
// that its rows measured the same work.
bool SameDecision(const FrameResult& a, const FrameResult& b) {
  bool same = a.frame == b.frame && a.decision == b.decision && a.reason == b.reason &&
              a.store == b.store && a.matched_location == b.matched_location &&
              a.matched_frame == b.matched_frame && a.candidate_location == b.candidate_location &&
              a.score == b.score && a.tau2_margin == b.tau2_margin && a.verified == b.verified &&
              a.geom_inliers == b.geom_inliers &&
              a.geom_correspondences == b.geom_correspondences &&
              a.geom_model == b.geom_model && a.n_keypoints == b.n_keypoints &&
              a.n_pirf == b.n_pirf && a.n_locations == b.n_locations &&
              a.n_stored_pirfs == b.n_stored_pirfs && a.set_keypoints == b.set_keypoints;
  for (int e = 0; e < 9; ++e) same = same && a.geom_matrix[e] == b.geom_matrix[e];
  return same;
}

// The run pirfnav-run makes: the stage, then the core on each frame.
Status RunStaged(FrameSource* source, const Config& config, int threads, Run* run) {
  SetFeatureThreads(1);  // cores are shared by whole frames (port/stage)
  auto core = std::make_unique<PirfNav>();
  PIRFNAV_TRY(core->Init(config));
  FeatureStage stage;
  PIRFNAV_TRY(stage.Init(config, threads));
  const Clock::time_point t0 = Clock::now();
  PIRFNAV_TRY(stage.Start(source));
  for (;;) {
    const FeatureSlot* slot = nullptr;
    Status s = stage.Next(&slot);
    if (s.code() == StatusCode::kOutOfRange) break;
    if (!slot->read.ok()) continue;
    FrameResult r;
    ProcessFeatures(core.get(), slot->index, slot->descriptors, slot->points, slot->count,
                    slot->width, slot->verify(), slot->features, slot->features_ms, &r)
        .IgnoreError();  // a feature error is in r, as in pirfnav-run
    run->latency_ms.push_back(
        slot->decode_ms +
        std::chrono::duration<double, std::milli>(Clock::now() - slot->arrived).count());
    run->results.push_back(r);
  }
  run->wall_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return Status::Ok();
}

template <typename OpenSource>
int Rows(const char* label, const Config& config, OpenSource open) {
  const int all = OnlineCores();
  int counts[3] = {1, 2, all};
  const int n_counts = all > 2 ? 3 : (all == 2 ? 2 : 1);
  Run base;
  int code = 0;
  for (int c = 0; c < n_counts; ++c) {
    const int threads = counts[c];
    std::unique_ptr<FrameSource> source;
    Status s = open(&source);
    Run run;
    if (s.ok()) s = RunStaged(source.get(), config, threads, &run);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-bench: %s, %d threads: %s\n", label, threads, s.message());
      return 1;
    }
    const int n = static_cast<int>(run.results.size());
    bool same = true;
    if (c == 0) {
      base = run;
    } else {
      same = n == static_cast<int>(base.results.size());
      for (int i = 0; same && i < n; ++i) same = SameDecision(run.results[i], base.results[i]);
      if (!same) code = 1;
    }
    const double per_frame = n > 0 ? run.wall_ms / n : 0.0;
    char name[32];
    std::snprintf(name, sizeof name, threads == all && c > 0 ? "%d (all)" : "%d", threads);
    std::printf("  %-28s %-8s %9.2f %9.1f %9.2f %9.2f  %s  [%d frames]\n", label, name, per_frame,
                per_frame > 0 ? 1000.0 / per_frame : 0.0, Percentile(run.latency_ms, 0.5),
                Percentile(run.latency_ms, 0.99), c == 0 ? "(base)" : (same ? "yes" : "NO"), n);
    std::printf("throughput: input=\"%s\" threads=%d ms_per_frame=%.2f fps=%.1f "
                "latency_p50_ms=%.2f latency_p99_ms=%.2f same_decisions=%d\n",
                label, threads, per_frame, per_frame > 0 ? 1000.0 / per_frame : 0.0,
                Percentile(run.latency_ms, 0.5), Percentile(run.latency_ms, 0.99),
                same ? 1 : 0);
  }
  return code;
}

}  // namespace

int ThroughputTable(const ThroughputOptions& o) {
  Config config;
  if (!ApplyProfile(&config, o.profile.c_str()).ok()) {
    std::fprintf(stderr, "pirfnav-bench: profile %s is unknown\n", o.profile.c_str());
    return 1;
  }
  std::printf("\n(j) throughput and latency, profile %s, %d online cores: wall ms per frame over "
              "the run,\n    latency from reading a frame to its decision; same = every "
              "decision field equals the 1-thread run's\n",
              o.profile.c_str(), OnlineCores());
  std::printf("  %-28s %-8s %9s %9s %9s %9s  %s\n", "input", "threads", "ms/frame", "frames/s",
              "lat p50", "lat p99", "same");
  int code = 0;
  for (const int size : {640, 240}) {
    GeneratedSequenceOptions go;
    if (size == 240) {
      // The same route at a smaller camera: the step scales with the
      // width so that a place stays in view as many frames.
      go.width = 240;
      go.height = 192;
      go.step_px = 24;
    }
    char label[64];
    std::snprintf(label, sizeof label, "generated %dx%d", go.width, go.height);
    code |= Rows(label, config, [&](std::unique_ptr<FrameSource>* out) {
      auto g = std::make_unique<GeneratedSource>();
      Status s = g->Open(go);
      *out = std::move(g);
      return s;
    });
  }
  std::vector<std::string> dirs;
  if (IsDirectory(o.sample_dir)) dirs.push_back(o.sample_dir);
  else std::printf("  (rtabmap-samples not found at %s: skipped)\n", o.sample_dir.c_str());
  for (const std::string& d : o.dirs) dirs.push_back(d + "/frames");
  for (const std::string& d : dirs) {
    code |= Rows(d.c_str(), config, [&](std::unique_ptr<FrameSource>* out) {
      auto f = std::make_unique<FileSource>();
      Status s = f->Open(d.c_str(), {});
      *out = std::move(f);
      return s;
    });
  }
  return code;
}

}  // namespace pirfnav::bench
