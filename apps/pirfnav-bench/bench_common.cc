// Helpers shared by the pirfnav-bench tables (see bench_common.h): clocks,
// search variants, sequence and core-only runs, medians, accuracy, and the
// headline line (e).
#include "bench_common.h"

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sys/stat.h>
#include <time.h>

#include "pirfnav/core/rng.h"
#include "pirfnav/features/sift_extractor.h"

namespace pirfnav::bench {

double MsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double ThreadCpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

bool IsDirectory(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// ------------------------------------------------------- search variants

std::vector<std::pair<std::string, std::string>> g_index_overrides;

namespace {

void ApplyExact(Config*) {}
void ApplyCompact(Config* c) { c->compact_store = true; }
void ApplyIndex(Config* c) {
  c->pirf_index = true;
  for (const auto& [name, value] : g_index_overrides) {
    if (!SetField(c, name.c_str(), value.c_str()).ok()) std::abort();
  }
}

}  // namespace

void ApplyIndexSequential(Config* c) {
  ApplyIndex(c);
  c->compact_sequential = true;
}

const Variant kVariants[kNumVariants] = {
    {"exact", ApplyExact},
    {"compact", ApplyCompact},
    {"index", ApplyIndex},
};
const Variant kCoreVariants[kNumCoreVariants] = {
    {"exact", ApplyExact},
    {"compact", ApplyCompact},
    {"index", ApplyIndex},
    {"index+cseq", ApplyIndexSequential},
};

// --------------------------------------------------------- sequence runs

Status RunSequence(FrameSource* source, const Config& config, bool keep_sift,
                   int sift_sample, int max_frames, SequenceRun* run) {
  SiftExtractor sift;
  PIRFNAV_TRY(sift.Init(config));
  // Verification's own detection, as the feature stage runs it.
  VerificationSift verify_sift;
  PIRFNAV_TRY(verify_sift.Init(config));
  std::vector<Descriptor> verify_d(static_cast<std::size_t>(verify_sift.capacity()));
  std::vector<ImagePoint> verify_p(verify_d.size());
  auto core = std::make_unique<PirfNav>();
  PIRFNAV_TRY(core->Init(config));
  std::vector<Descriptor> descriptors(static_cast<std::size_t>(config.max_keypoints));
  std::vector<ImagePoint> points(descriptors.size());
  Rng rng(12345);
  for (int count = 0; max_frames < 0 || count < max_frames; ++count) {
    Frame frame;
    const double cpu0 = ThreadCpuMs();
    Status s = source->Next(&frame);
    if (s.code() == StatusCode::kOutOfRange) break;
    if (!s.ok()) {
      ++run->skipped;
      continue;
    }
    const Clock::time_point t0 = Clock::now();
    Result<int> n = sift.Extract(frame.image, descriptors.data(), points.data());
    // As the feature stage: verification's own detection for a frame wider
    // than its width; its failure is the frame's feature failure.
    KeypointView verify;
    bool described = n.ok();
    if (described) {
      Result<KeypointView> v = verify_sift.Describe(frame.image, verify_d.data(), verify_p.data());
      described = v.ok();
      if (v.ok()) verify = v.value();
    }
    const double features_ms = MsBetween(t0, Clock::now());
    const int n_desc = described ? n.value() : 0;
    FrameResult r;
    const float width = static_cast<float>(frame.image.width);
    PIRFNAV_TRY(core->ProcessFrame(frame.index, descriptors.data(), points.data(), n_desc,
                                   width, verify, &r));
    run->e2e_cpu_ms.push_back(ThreadCpuMs() - cpu0);
    r.time.decode_ms = frame.decode_ms;
    r.time.features_ms = features_ms;
    run->results.push_back(r);
    if (keep_sift) {
      run->sift.emplace_back(descriptors.begin(), descriptors.begin() + n_desc);
      run->points.emplace_back(points.begin(), points.begin() + n_desc);
      run->widths.push_back(width);
      run->verify_sift.emplace_back(verify_d.begin(), verify_d.begin() + verify.count);
      run->verify_points.emplace_back(verify_p.begin(), verify_p.begin() + verify.count);
      run->verify_given.push_back(verify.descriptors != nullptr ? 1 : 0);
    } else {
      std::vector<Descriptor> sub;
      for (int k = 0; k < sift_sample && n_desc > 0; ++k) {
        sub.push_back(descriptors[rng.Below(static_cast<std::uint32_t>(n_desc))]);
      }
      run->sift.push_back(std::move(sub));
    }
    std::vector<Descriptor> model;
    if (r.decision != Decision::kBadImage) {
      model.assign(core->last_model(), core->last_model() + r.n_pirf);
    }
    run->models.push_back(std::move(model));
  }
  return Status::Ok();
}

double CoreMs(const FrameResult& r) {
  return r.time.sequential_ms + r.time.pirf_ms + r.time.step1_ms +
         r.time.steps24_ms + r.time.geometry_ms;
}

StageMedians Medians(const std::vector<FrameResult>& results) {
  std::vector<double> t[8];
  std::vector<double> core_step1, geometry_verified, geometry_all;
  for (const FrameResult& r : results) {
    geometry_all.push_back(r.time.geometry_ms);
    if (r.verified) geometry_verified.push_back(r.time.geometry_ms);
    const double v[8] = {r.time.decode_ms,     r.time.features_ms,
                         r.time.sequential_ms, r.time.pirf_ms,
                         r.time.step1_ms,      r.time.steps24_ms,
                         CoreMs(r),            r.time.total()};
    for (int i = 0; i < 8; ++i) t[i].push_back(v[i]);
    if (r.n_candidates > 0) core_step1.push_back(CoreMs(r));
  }
  StageMedians m;
  m.decode = Median(t[0]);
  m.features = Median(t[1]);
  m.sequential = Median(t[2]);
  m.pirf = Median(t[3]);
  m.step1 = Median(t[4]);
  m.steps24 = Median(t[5]);
  m.core = Median(t[6]);
  m.total = Median(t[7]);
  m.core_step1 = Median(core_step1);
  m.geometry_verified = Median(geometry_verified);
  m.geometry_all = Median(geometry_all);
  m.verified_frames = static_cast<int>(geometry_verified.size());
  m.frames = static_cast<int>(results.size());
  m.step1_frames = static_cast<int>(core_step1.size());
  return m;
}

void PrintMedians(const char* label, const StageMedians& m) {
  std::printf("  %-28s decode %.2f features %.2f sequential %.2f pirf %.2f "
              "step1 %.2f steps2-4 %.3f geometry %.3f | core %.2f (step-1 frames %.2f) "
              "total %.2f  [%d frames]\n",
              label, m.decode, m.features, m.sequential, m.pirf, m.step1,
              m.steps24, m.geometry_all, m.core, m.core_step1, m.total, m.frames);
  std::printf("  %-28s geometric verification: median %.3f ms over the %d "
              "verified frames (%.3f over all)\n",
              "", m.geometry_verified, m.verified_frames, m.geometry_all);
}

Accuracy Score(const std::vector<FrameResult>& results, const GroundTruth& gt,
               int offset) {
  std::vector<Outcome> outcomes;
  for (const FrameResult& r : results) {
    Outcome o = ToOutcome(r);
    o.frame -= offset;
    if (o.reported >= 0) o.reported = o.reported >= offset ? o.reported - offset : 1 << 29;
    if (o.candidate >= 0) o.candidate = o.candidate >= offset ? o.candidate - offset : 1 << 29;
    outcomes.push_back(o);
  }
  Accuracy a;
  a.metrics = Evaluate(outcomes, gt, 0);
  a.best_recall_p1 = BestRecallAtFullPrecision(SweepScore(outcomes, gt, 0), nullptr);
  return a;
}

Status RunCore(const Config& config,
               const std::vector<std::vector<Descriptor>>& distractors,
               const SequenceRun& run, int offset,
               std::vector<FrameResult>* results, std::vector<double>* cpu_ms) {
  const auto& frames = run.sift;
  auto core = std::make_unique<PirfNav>();
  PIRFNAV_TRY(core->Init(config));
  for (std::size_t i = 0; i < distractors.size(); ++i) {
    PIRFNAV_TRY(core->AddLocation(static_cast<int>(i), distractors[i].data(),
                                  static_cast<int>(distractors[i].size())));
  }
  results->clear();
  cpu_ms->clear();
  for (std::size_t f = 0; f < frames.size(); ++f) {
    FrameResult r;
    const double c0 = ThreadCpuMs();
    PIRFNAV_TRY(core->ProcessFrame(offset + static_cast<int>(f), frames[f].data(),
                                   run.points[f].data(), static_cast<int>(frames[f].size()),
                                   run.widths[f], run.verify(f), &r));
    const double c1 = ThreadCpuMs();
    results->push_back(r);
    if (r.n_candidates > 0) cpu_ms->push_back(c1 - c0);  // as core_step1
  }
  return Status::Ok();
}

// ------------------------------------------------------------- headline

namespace {

void PrintJsonNumber(const char* key, double v, bool last) {
  if (v < 0) {
    std::printf("\"%s\": null%s", key, last ? "" : ", ");
  } else {
    std::printf("\"%s\": %.4g%s", key, v, last ? "" : ", ");
  }
}

}  // namespace

void PrintHeadline(const Headline& h) {
  std::printf("{");
  PrintJsonNumber("core_ms_10k", h.core_ms_10k, false);
  PrintJsonNumber("core_ms_100k", h.core_ms_100k, false);
  PrintJsonNumber("exact_ms_100k", h.exact_ms_100k, false);
  PrintJsonNumber("bytes_per_pirf", h.bytes_per_pirf, false);
  PrintJsonNumber("e2e_ms_640x480", h.e2e_ms_640x480, false);
  PrintJsonNumber("recall_index", h.recall_index, false);
  PrintJsonNumber("recall_exact", h.recall_exact, false);
  PrintJsonNumber("core_ms_10k_cseq", h.cseq_ms_10k, false);
  PrintJsonNumber("core_ms_100k_cseq", h.cseq_ms_100k, false);
  PrintJsonNumber("recall_cseq", h.recall_cseq, false);
  PrintJsonNumber("e2e_ms_640x480_realtime", h.e2e_ms_realtime, false);
  PrintJsonNumber("e2e_cpu_ms_640x480_realtime", h.e2e_cpu_realtime, false);
  PrintJsonNumber("core_cpu_ms_10k", h.core_cpu_10k, false);
  PrintJsonNumber("core_cpu_ms_100k", h.core_cpu_100k, false);
  PrintJsonNumber("exact_cpu_ms_100k", h.exact_cpu_100k, false);
  PrintJsonNumber("geometry_ms", h.geometry_ms, false);
  PrintJsonNumber("geometry_150_ms", h.geometry_150_ms, true);
  std::printf("}\n");
}

}  // namespace pirfnav::bench
