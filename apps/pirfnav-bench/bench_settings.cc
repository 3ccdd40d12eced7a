// Table (f): SIFT settings for a real-time default (see bench_settings.h).
#include "bench_settings.h"

#include <cstdio>
#include <vector>

#include "pirfnav/port/file_source.h"
#include "pirfnav/port/generated_source.h"

namespace pirfnav::bench {

namespace {

struct Setting {
  const char* name;
  void (*apply)(Config*);
};

void SetNone(Config*) {}
void SetCap500(Config* c) { c->max_keypoints = 500; }
void SetLayers2Cap600(Config* c) {
  c->sift_octave_layers = 2;
  c->max_keypoints = 600;
}

// The realtime profile is the index + compact sequential core every row
// uses plus feature_max_width 320 (config.h, ApplyProfile).
void SetWidth320(Config* c) { c->feature_max_width = 320; }

const Setting kSettings[] = {
    {"full size", SetNone},
    {"max_keypoints 500", SetCap500},
    {"octave_layers 2, max_kp 600", SetLayers2Cap600},
    {"max_width 320 = realtime", SetWidth320},
};
constexpr int kRealtimeSetting = 3;

// Decode + SIFT + core (index + compact sequential) on the generated
// 640x480 sequence and on the sample, per SIFT setting.
Status SettingsTable(const Options& o, bool have_sample, const GroundTruth& sample_gt,
                     double* e2e_realtime, double* e2e_realtime_cpu) {
  std::printf("  %-28s %9s %9s %9s %7s %7s %7s | %9s %7s %7s %7s\n", "setting",
              "gen e2e", "e2e cpu", "features", "core", "prec", "recall", "sample kp",
              "prec", "recall", "R@P1");
  for (const Setting& st : kSettings) {
    Config c;
    ApplyIndexSequential(&c);
    st.apply(&c);
    GeneratedSequenceOptions go;
    GeneratedSource generated;
    PIRFNAV_TRY(generated.Open(go));
    GroundTruth gt;
    int refs[64];
    for (int q = 0; q < generated.size(); ++q) {
      Result<int> n = generated.References(q, generated.half_view_tolerance_px(), refs, 64);
      for (int k = 0; n.ok() && k < n.value() && k < 64; ++k) gt.Add(q, refs[k]);
    }
    SequenceRun run;
    PIRFNAV_TRY(RunSequence(&generated, c, false, 0, o.generated_frames, &run));
    const StageMedians m = Medians(run.results);
    const double e2e_cpu = Median(run.e2e_cpu_ms);
    const Accuracy a = Score(run.results, gt, 0);
    std::printf("  %-28s %9.2f %9.2f %9.2f %7.2f %7.3f %7.3f |", st.name, m.total,
                e2e_cpu, m.features, m.core, a.metrics.precision(), a.metrics.recall());
    if (&st - kSettings == kRealtimeSetting) {
      *e2e_realtime = m.total;
      *e2e_realtime_cpu = e2e_cpu;
    }
    if (have_sample) {
      FileSource files;
      FileSourceOptions fo;
      PIRFNAV_TRY(files.Open((o.data_dir + "/rtabmap-samples/frames").c_str(), fo));
      SequenceRun srun;
      PIRFNAV_TRY(RunSequence(&files, c, false, 0, -1, &srun));
      std::vector<double> kp;
      for (const FrameResult& r : srun.results) kp.push_back(r.n_keypoints);
      const Accuracy sa = Score(srun.results, sample_gt, 0);
      std::printf(" %9.0f %7.3f %7.3f %7.3f", Median(kp), sa.metrics.precision(),
                  sa.metrics.recall(), sa.best_recall_p1);
    }
    std::printf("\n");
  }
  return Status::Ok();
}

}  // namespace

int RealtimeSettingsTable(const Options& o, const BenchRuns& runs, Headline* headline) {
  Headline& h = *headline;
  const bool have_sample = runs.have_sample;
  const GroundTruth& sample_gt = runs.sample_gt;
  std::printf("\n(f) SIFT settings (core: index + compact sequential): generated "
              "640x480 median ms per frame and accuracy (half-view ground "
              "truth), rtabmap-samples accuracy at the same settings\n");
  Status s = SettingsTable(o, have_sample, sample_gt, &h.e2e_ms_realtime,
                           &h.e2e_cpu_realtime);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-bench: %s\n", s.message());
    return 1;
  }
  return 0;
}

}  // namespace pirfnav::bench
