// pirfnav-bench: where the time goes, and how step 1 scales with the map.
//
// One run prints
//  (a) per-stage medians (decode, features, sequential, pirf, step1,
//      steps2-4) on rtabmap-samples and on a generated 640x480 sequence;
//  (b) step-1 query time against stored maps of 1k..200k PIRFs built from
//      real descriptors (perturbed, renormalised), for each search variant,
//      with the agreement of each variant with the exact float search;
//  (c) bytes per stored PIRF (index included) and the fixed memory;
//  (d) with --callgrind N: only N frames through the core against a 100k
//      map, between CALLGRIND_START/STOP_INSTRUMENTATION, for instruction
//      counts (valgrind --tool=callgrind --instr-atstart=no);
//  (e) last line: one JSON object with the headline figures.
//  (g) geometric verification alone: 150 correspondences at 0-100 %
//      outliers, median ms per Verify (the decision runs it per verified
//      location; table (a) has its median per verified frame).
//
// Single thread: OpenCV via SetFeatureThreads(1); Eigen is built without
// OpenMP, so it is single-threaded already. Times are medians.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <sys/stat.h>
#include <time.h>
#include <vector>

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define PIRFNAV_HAVE_CALLGRIND 1
#else
#define CALLGRIND_START_INSTRUMENTATION
#define CALLGRIND_STOP_INSTRUMENTATION
#define CALLGRIND_ZERO_STATS
#endif

#include "evaluation.h"
#include "pirfnav/core/arena.h"
#include "pirfnav/core/config.h"
#include "pirfnav/core/rng.h"
#include "pirfnav/decision/loop_detector.h"
#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/map/location_map.h"
#include "pirfnav/map/virtual_location.h"
#include "pirfnav/pirfnav.h"
#include "pirfnav/port/file_source.h"
#include "pirfnav/port/generated_source.h"

namespace {

using namespace pirfnav;
using Clock = std::chrono::steady_clock;

double MsBetween(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// CPU time of this thread: what a stage costs even when the machine is
// shared (wall time then also counts the waits for a core).
double ThreadCpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

// ---------------------------------------------------------------- options

// --set NAME=VALUE overrides for the index variant (parameter studies).
std::vector<std::pair<std::string, std::string>> g_index_overrides;

struct Options {
  std::string data_dir;
  bool have_data_dir_arg = false;
  int callgrind_frames = 0;
  bool quick = false;
  bool geometry_only = false;  // --geometry: table (g) alone
  std::vector<int> sizes = {1000, 10000, 50000, 100000, 200000};
  int generated_frames = -1;  // -1: the whole default sequence
  double noise = 0.05;        // sigma per component of the perturbation
  int pirfs_per_location = 100;
  int query_frames = 44;
  int repeats = 3;            // step-1 timing: repeats per query, median
  std::uint64_t seed = 7;
  std::string variant = "index";  // for --callgrind
};

void PrintHelp() {
  std::printf(
      "usage: pirfnav-bench [options]\n"
      "  --data DIR         folder holding rtabmap-samples/ (default\n"
      "                     $PIRFNAV_DATA_DIR, else ../shared/data)\n"
      "  --sizes A,B,...    stored-map sizes for the step-1 table\n"
      "                     (default 1000,10000,50000,100000,200000)\n"
      "  --generated-frames N  frames of the generated 640x480 sequence\n"
      "                     (default: all 250)\n"
      "  --noise S          perturbation sigma per component (default 0.05)\n"
      "  --queries N        query frames for the step-1 table (default 44)\n"
      "  --repeats N        timing repeats per query (default 3)\n"
      "  --quick            sizes 1000,10000,100000, 60 generated frames\n"
      "  --geometry         only table (g), geometric verification alone\n"
      "  --set NAME=VALUE   override a parameter of the index variant\n"
      "                     (e.g. --set index_probes=16)\n"
      "  --callgrind N      only run N frames through the core against a\n"
      "                     100k map, instrumented; use with\n"
      "                     valgrind --tool=callgrind --instr-atstart=no\n"
      "  --variant V        exact, compact, index (default) or index+cseq for\n"
      "                     --callgrind\n");
}

bool ParseSizes(const char* s, std::vector<int>* out) {
  out->clear();
  while (*s) {
    char* end = nullptr;
    const long v = std::strtol(s, &end, 10);
    if (end == s || v < 100 || v > 20000000) return false;
    out->push_back(static_cast<int>(v));
    s = *end == ',' ? end + 1 : end;
    if (*end != ',' && *end != '\0') return false;
  }
  return !out->empty();
}

int ParseArgs(int argc, char** argv, Options* o) {
  const char* env = std::getenv("PIRFNAV_DATA_DIR");
  o->data_dir = env != nullptr && *env ? env : "../shared/data";
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    auto value = [&]() -> const char* {
      return i + 1 < argc ? argv[++i] : nullptr;
    };
    if (!std::strcmp(a, "--help") || !std::strcmp(a, "-h")) {
      PrintHelp();
      return 0;
    }
    if (!std::strcmp(a, "--geometry")) {
      o->geometry_only = true;
      continue;
    }
    if (!std::strcmp(a, "--quick")) {
      o->quick = true;
      o->sizes = {1000, 10000, 100000};
      o->generated_frames = 60;
      continue;
    }
    const char* v = value();
    if (v == nullptr) {
      std::fprintf(stderr, "pirfnav-bench: %s needs a value\n", a);
      return 2;
    }
    bool ok = true;
    if (!std::strcmp(a, "--data")) {
      o->data_dir = v;
    } else if (!std::strcmp(a, "--sizes")) {
      ok = ParseSizes(v, &o->sizes);
    } else if (!std::strcmp(a, "--generated-frames")) {
      o->generated_frames = std::atoi(v);
      ok = o->generated_frames >= 10;
    } else if (!std::strcmp(a, "--noise")) {
      o->noise = std::strtod(v, nullptr);
      ok = o->noise >= 0.0 && o->noise < 1.0;
    } else if (!std::strcmp(a, "--queries")) {
      o->query_frames = std::atoi(v);
      ok = o->query_frames >= 1;
    } else if (!std::strcmp(a, "--repeats")) {
      o->repeats = std::atoi(v);
      ok = o->repeats >= 1;
    } else if (!std::strcmp(a, "--set")) {
      const char* eq = std::strchr(v, '=');
      Config probe;
      ok = eq != nullptr &&
           SetField(&probe, std::string(v, eq).c_str(), eq + 1).ok() &&
           Validate(probe).ok();
      if (ok) g_index_overrides.emplace_back(std::string(v, eq), std::string(eq + 1));
    } else if (!std::strcmp(a, "--variant")) {
      o->variant = v;
      ok = o->variant == "exact" || o->variant == "compact" ||
           o->variant == "index" || o->variant == "index+cseq";
    } else if (!std::strcmp(a, "--callgrind")) {
      o->callgrind_frames = std::atoi(v);
      ok = o->callgrind_frames >= 1;
    } else {
      std::fprintf(stderr, "pirfnav-bench: unknown option %s (see --help)\n", a);
      return 2;
    }
    if (!ok) {
      std::fprintf(stderr, "pirfnav-bench: bad value '%s' for %s\n", v, a);
      return 2;
    }
  }
  return -1;
}

bool IsDirectory(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// ------------------------------------------------------- search variants

// The step-1 variants the benchmark compares; each is a Config change.
struct Variant {
  const char* name;
  void (*apply)(Config*);
};

void ApplyExact(Config*) {}
void ApplyCompact(Config* c) { c->compact_store = true; }
void ApplyIndex(Config* c) {
  c->pirf_index = true;
  for (const auto& [name, value] : g_index_overrides) {
    if (!SetField(c, name.c_str(), value.c_str()).ok()) std::abort();
  }
}

void ApplyIndexSequential(Config* c) {
  ApplyIndex(c);
  c->compact_sequential = true;
}

// Step-1 search variants (table b); the headline figures are the index's.
const Variant kVariants[] = {
    {"exact", ApplyExact},
    {"compact", ApplyCompact},
    {"index", ApplyIndex},
};
constexpr int kNumVariants = sizeof kVariants / sizeof kVariants[0];
constexpr int kIndexVariant = 2;
// Whole-core variants (table a'): the above, and the index with the
// compact sequential matching as well.
const Variant kCoreVariants[] = {
    {"exact", ApplyExact},
    {"compact", ApplyCompact},
    {"index", ApplyIndex},
    {"index+cseq", ApplyIndexSequential},
};
constexpr int kNumCoreVariants = sizeof kCoreVariants / sizeof kCoreVariants[0];

// --------------------------------------------------------- sequence runs

// What a run over a frame source keeps.
struct SequenceRun {
  std::vector<FrameResult> results;
  std::vector<std::vector<Descriptor>> sift;    // per frame (keep_sift)
  std::vector<std::vector<ImagePoint>> points;  // their positions (keep_sift)
  std::vector<std::vector<Descriptor>> models;  // per frame M_t (may be empty)
  std::vector<double> e2e_cpu_ms;  // thread CPU of decode + SIFT + core per frame
  int skipped = 0;
};

// Decode + SIFT + core over a whole source, as pirfnav-run does.
// keep_sift: all descriptors per frame; otherwise sift_sample per frame.
Status RunSequence(FrameSource* source, const Config& config, bool keep_sift,
                   int sift_sample, int max_frames, SequenceRun* run) {
  SiftExtractor sift;
  PIRFNAV_TRY(sift.Init(config));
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
    const double features_ms = MsBetween(t0, Clock::now());
    const int n_desc = n.ok() ? n.value() : 0;
    FrameResult r;
    PIRFNAV_TRY(core->ProcessFrame(frame.index, descriptors.data(), points.data(),
                                   n_desc, &r));
    run->e2e_cpu_ms.push_back(ThreadCpuMs() - cpu0);
    r.time.decode_ms = frame.decode_ms;
    r.time.features_ms = features_ms;
    run->results.push_back(r);
    if (keep_sift) {
      run->sift.emplace_back(descriptors.begin(), descriptors.begin() + n_desc);
      run->points.emplace_back(points.begin(), points.begin() + n_desc);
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

struct StageMedians {
  double decode = 0, features = 0, sequential = 0, pirf = 0, step1 = 0,
         steps24 = 0, core = 0, core_step1 = 0, total = 0;
  // Geometric verification: over the frames it ran on (steps 1-4 accepted),
  // and over all frames (0 where it did not run).
  double geometry_verified = 0, geometry_all = 0;
  int frames = 0, step1_frames = 0, verified_frames = 0;
};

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

// Accuracy of a run against ground truth. Frames are shifted by `offset`
// (runs behind a preloaded map); a match into the preloaded part (< offset)
// is reported as a frame no ground truth lists: a false positive.
struct Accuracy {
  Metrics metrics;
  double best_recall_p1 = 0.0;
};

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

// Core only (cached SIFT), optionally behind a preloaded map of distractor
// locations. Returns the per-frame results.
// points: each frame's keypoint positions (for geometric verification).
Status RunCore(const Config& config,
               const std::vector<std::vector<Descriptor>>& distractors,
               const std::vector<std::vector<Descriptor>>& frames,
               const std::vector<std::vector<ImagePoint>>& points, int offset,
               std::vector<FrameResult>* results, std::vector<double>* cpu_ms) {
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
                                   points[f].data(),
                                   static_cast<int>(frames[f].size()), &r));
    const double c1 = ThreadCpuMs();
    results->push_back(r);
    if (r.n_candidates > 0) cpu_ms->push_back(c1 - c0);  // as core_step1
  }
  return Status::Ok();
}

// ------------------------------------------------------ distractor maps

double Normal(Rng* rng) {
  // Box-Muller on splitmix64 uniforms: the same numbers on every platform.
  const double u1 = (static_cast<double>(rng->Next() >> 11) + 0.5) * 0x1p-53;
  const double u2 = static_cast<double>(rng->Next() >> 11) * 0x1p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

// A real descriptor moved by Gaussian noise, clamped to >= 0 (SIFT and
// RootSIFT are non-negative) and renormalised.
Descriptor Perturb(const Descriptor& d, double sigma, Rng* rng) {
  Descriptor o;
  for (int i = 0; i < kDescriptorLength; ++i) {
    const double x = d.v[i] + sigma * Normal(rng);
    o.v[i] = x > 0.0 ? static_cast<float>(x) : 0.f;
  }
  if (!o.Normalize()) o = d;
  return o;
}

float Angle(const Descriptor& a, const Descriptor& b) {
  const float c = a.Dot(b);
  return std::acos(c > 1.f ? 1.f : (c < -1.f ? -1.f : c));
}

// Places of real descriptors (one frame's PIRFs or SIFTs each).
using Places = std::vector<std::vector<Descriptor>>;

// Locations of ~per_location PIRFs summing to n_pirfs. Each location takes
// distinct descriptors of one place (topped up from the next places when the
// place is small), each perturbed: a stand-in for a place never visited.
Places MakeDistractors(const Places& pool, int n_pirfs, int per_location,
                       double sigma, std::uint64_t seed, double* mean_angle) {
  Places out;
  Rng rng(seed);
  double angle_sum = 0.0;
  long angle_n = 0;
  std::vector<int> order;
  int remaining = n_pirfs;
  while (remaining > 0 && !pool.empty()) {
    const int want = std::min(remaining, per_location);
    std::vector<Descriptor> loc;
    std::size_t p = rng.Below(static_cast<std::uint32_t>(pool.size()));
    for (int guard = 0; static_cast<int>(loc.size()) < want && guard < 64; ++guard) {
      const std::vector<Descriptor>& place = pool[p];
      order.resize(place.size());
      for (std::size_t i = 0; i < place.size(); ++i) order[i] = static_cast<int>(i);
      for (std::size_t i = 0; i < place.size() && static_cast<int>(loc.size()) < want; ++i) {
        const std::size_t j = i + rng.Below(static_cast<std::uint32_t>(place.size() - i));
        std::swap(order[i], order[j]);
        const Descriptor& src = place[static_cast<std::size_t>(order[i])];
        loc.push_back(Perturb(src, sigma, &rng));
        angle_sum += Angle(src, loc.back());
        ++angle_n;
      }
      p = (p + 1) % pool.size();
    }
    remaining -= static_cast<int>(loc.size());
    out.push_back(std::move(loc));
  }
  if (mean_angle) *mean_angle = angle_n ? angle_sum / static_cast<double>(angle_n) * 57.29577951 : 0.0;
  return out;
}

// ------------------------------------------------------- step-1 table

// The map and detector of one variant, on their own arena.
struct Step1Bench {
  Config config;
  Arena arena;
  LocationMap map;
  VirtualLocation virtual_location;
  LoopDetector detector;
  std::size_t bytes = 0;

  bool Carve(Arena* a) {
    MapStoreOptions store;
    store.compact = config.compact_store || config.pirf_index;
    store.index = config.pirf_index;
    bool ok = map.Init(a, config.max_locations, config.max_stored_pirfs, store);
    ok = virtual_location.Init(a, config.virtual_capacity,
                               config.virtual_samples_per_model,
                               static_cast<std::uint64_t>(config.seed)) && ok;
    ok = detector.Init(a, config) && ok;
    return ok;
  }
  Status Init(const Config& c) {
    config = c;
    arena.BeginSizing();
    Carve(&arena);
    bytes = arena.used();
    PIRFNAV_TRY(arena.Allocate(bytes));
    if (!Carve(&arena)) {
      return Status::Error(StatusCode::kInternal, "bench arena too small");
    }
    map.Clear();
    return Status::Ok();
  }
  Status Add(const Places& locations) {
    for (std::size_t i = 0; i < locations.size(); ++i) {
      PIRFNAV_TRY(map.Add(static_cast<int>(i), locations[i].data(),
                          static_cast<int>(locations[i].size())));
      virtual_location.AddModelSamples(static_cast<int>(i), locations[i].data(),
                                       static_cast<int>(locations[i].size()));
    }
    return Status::Ok();
  }
};

// What one step-1 call decided, for agreement with the exact search.
struct Step1Snapshot {
  Step1Result result;
  std::vector<double> scores;
  std::vector<std::uint8_t> matched;  // n_candidates x n_pirf
  std::vector<std::uint8_t> virtual_matched;
};

Step1Snapshot Snapshot(const LoopDetector& d, const Step1Result& r, int n_pirf) {
  Step1Snapshot s;
  s.result = r;
  s.scores.assign(d.step1_scores(), d.step1_scores() + r.n_candidates);
  for (int g = 0; g < r.n_candidates; ++g) {
    for (int q = 0; q < n_pirf; ++q) s.matched.push_back(d.matched(g, q) ? 1 : 0);
  }
  for (int q = 0; q < n_pirf; ++q) s.virtual_matched.push_back(d.virtual_matched(q) ? 1 : 0);
  return s;
}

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

Status Step1Table(const Options& o, const Places& pool, const Places& real,
                  const Places& queries, std::vector<Step1Row>* rows,
                  double* mean_angle) {
  int real_pirfs = 0;
  for (const auto& l : real) real_pirfs += static_cast<int>(l.size());
  for (int n : o.sizes) {
    const Places distractors =
        MakeDistractors(pool, std::max(0, n - real_pirfs), o.pirfs_per_location,
                        o.noise, o.seed, mean_angle);
    Places all = distractors;
    all.insert(all.end(), real.begin(), real.end());
    Step1Row row;
    for (const auto& l : all) row.n_pirfs += static_cast<int>(l.size());
    std::vector<Step1Snapshot> exact;
    for (int v = 0; v < kNumVariants; ++v) {
      Config c;
      kVariants[v].apply(&c);
      c.max_locations = static_cast<int>(all.size()) + 1;
      c.max_stored_pirfs = row.n_pirfs + 1;
      auto bench = std::make_unique<Step1Bench>();
      PIRFNAV_TRY(bench->Init(c));
      PIRFNAV_TRY(bench->Add(all));
      row.bytes[v] = bench->bytes;
      const int frame = static_cast<int>(all.size()) + c.exclusion_window + 1;
      std::vector<double> times;
      int agree = 0;
      long vagree = 0, vtotal = 0, both = 0, exact_pairs = 0, found_pairs = 0;
      double err = 0.0;
      for (std::size_t q = 0; q < queries.size(); ++q) {
        Step1Result r;
        for (int rep = 0; rep < o.repeats; ++rep) {
          const double c0 = ThreadCpuMs();
          r = bench->detector.Step1(frame, queries[q].data(),
                                    static_cast<int>(queries[q].size()),
                                    bench->map, &bench->virtual_location);
          times.push_back(ThreadCpuMs() - c0);
        }
        Step1Snapshot snap =
            Snapshot(bench->detector, r, static_cast<int>(queries[q].size()));
        if (v == 0) {
          exact.push_back(std::move(snap));
          continue;
        }
        const Step1Snapshot& e = exact[q];
        agree += e.result.best == r.best;
        for (std::size_t k = 0; k < e.matched.size(); ++k) {
          exact_pairs += e.matched[k];
          found_pairs += snap.matched[k];
          both += e.matched[k] & snap.matched[k];
        }
        for (std::size_t k = 0; k < e.virtual_matched.size(); ++k) {
          vagree += e.virtual_matched[k] == snap.virtual_matched[k];
          ++vtotal;
        }
        double max_s = 1e-9, sum = 0.0;
        for (std::size_t i = 0; i < e.scores.size(); ++i) {
          max_s = std::max(max_s, e.scores[i]);
          sum += std::fabs(e.scores[i] - snap.scores[i]);
        }
        err += sum / static_cast<double>(e.scores.size()) / max_s;
      }
      row.ms[v] = Median(times);
      const double nq = static_cast<double>(queries.size());
      row.best_agree[v] = v == 0 ? 1.0 : agree / nq;
      row.virtual_agree[v] = v == 0 || vtotal == 0 ? 1.0 : static_cast<double>(vagree) / static_cast<double>(vtotal);
      row.pair_recall[v] = v == 0 || exact_pairs == 0 ? 1.0 : static_cast<double>(both) / static_cast<double>(exact_pairs);
      row.pair_precision[v] = v == 0 || found_pairs == 0 ? 1.0 : static_cast<double>(both) / static_cast<double>(found_pairs);
      row.score_error[v] = v == 0 ? 0.0 : err / nq;
    }
    rows->push_back(row);
    std::fprintf(stderr, "  step-1 table: %d PIRFs done\n", row.n_pirfs);
  }
  return Status::Ok();
}

// ------------------------------------------------ real-time settings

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

// ---------------------------------------------------------------- main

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

void PrintJsonNumber(const char* key, double v, bool last) {
  if (v < 0) {
    std::printf("\"%s\": null%s", key, last ? "" : ", ");
  } else {
    std::printf("\"%s\": %.4g%s", key, v, last ? "" : ", ");
  }
}

// Table (g): TwoViewVerifier on kMaxPirfsPerImageCap correspondences, a
// planar view pair (x2 = H x1, 0.3 px noise) with a share of outliers
// (uniform pairs); 100 % outliers is the worst case (both models run to
// geom_max_iterations). Median thread-CPU ms over 101 sets per row.
void GeometryTable(const Config& config, double* ms_at_half) {
  std::printf("\n(g) geometric verification, %d correspondences, 640x480, "
              "max %d iterations per model: median ms per Verify\n",
              kMaxPirfsPerImageCap, config.geom_max_iterations);
  std::printf("  %9s %9s %9s %9s %11s\n", "outliers", "ms", "inliers", "samples", "model");
  Arena arena;
  TwoViewVerifier verifier;
  arena.BeginSizing();
  verifier.Init(&arena, kMaxPirfsPerImageCap);
  if (!arena.Allocate(arena.used()).ok() || !verifier.Init(&arena, kMaxPirfsPerImageCap)) return;
  GeometryParams params;
  params.max_error_px = config.geom_max_error_px;
  params.max_iterations = config.geom_max_iterations;
  params.confidence = config.geom_confidence;
  params.homography_ratio = config.geom_homography_ratio;
  // A wall seen from two places: a mild projective map.
  const double h[9] = {0.92, 0.05, 30.0, -0.04, 0.97, 12.0, 1.5e-4, -0.8e-4, 1.0};
  Rng rng(2024);
  std::vector<PointPair> pairs(kMaxPirfsPerImageCap);
  const int shares[] = {0, 30, 50, 70, 100};
  for (int share : shares) {
    std::vector<double> ms;
    GeometryResult last;
    for (int trial = 0; trial < 101; ++trial) {
      for (int i = 0; i < kMaxPirfsPerImageCap; ++i) {
        const float x = static_cast<float>(rng.Below(640)), y = static_cast<float>(rng.Below(480));
        PointPair& p = pairs[static_cast<std::size_t>(i)];
        p.x1 = x;
        p.y1 = y;
        if (static_cast<int>(rng.Below(100)) < share) {
          p.x2 = static_cast<float>(rng.Below(640));
          p.y2 = static_cast<float>(rng.Below(480));
          continue;
        }
        const double w = h[6] * x + h[7] * y + h[8];
        p.x2 = static_cast<float>((h[0] * x + h[1] * y + h[2]) / w + 0.3 * Normal(&rng));
        p.y2 = static_cast<float>((h[3] * x + h[4] * y + h[5]) / w + 0.3 * Normal(&rng));
      }
      params.seed = static_cast<std::uint64_t>(trial) + 1;
      const double c0 = ThreadCpuMs();  // CPU time: fair on a shared machine
      last = verifier.Verify(pairs.data(), kMaxPirfsPerImageCap, params);
      ms.push_back(ThreadCpuMs() - c0);
    }
    const double median = Median(ms);
    std::printf("  %8d%% %9.3f %9d %9d %11s\n", share, median, last.inliers,
                last.iterations, GeometryModelName(last.model));
    if (share == 50) *ms_at_half = median;
  }
}

int RunCallgrind(const Options& o, const Config& config) {
  // Frames: the sample if present, else the generated sequence.
  const std::string frames_dir = o.data_dir + "/rtabmap-samples/frames";
  FileSource files;
  GeneratedSource generated;
  FrameSource* source = nullptr;
  if (IsDirectory(frames_dir) && files.Open(frames_dir.c_str(), {}).ok()) {
    source = &files;
  } else {
    GeneratedSequenceOptions go;
    if (!generated.Open(go).ok()) return 1;
    source = &generated;
  }
  SequenceRun run;
  Status s = RunSequence(source, config, true, 0, o.callgrind_frames, &run);
  if (!s.ok()) {
    std::fprintf(stderr, "pirfnav-bench: %s\n", s.message());
    return 1;
  }
  Places pool = run.sift;
  double angle = 0;
  const Places distractors = MakeDistractors(pool, 100000, o.pirfs_per_location,
                                             o.noise, o.seed, &angle);
  auto core = std::make_unique<PirfNav>();
  if (!core->Init(config).ok()) return 1;
  for (std::size_t i = 0; i < distractors.size(); ++i) {
    if (!core->AddLocation(static_cast<int>(i), distractors[i].data(),
                           static_cast<int>(distractors[i].size())).ok()) {
      return 1;
    }
  }
  const int offset = static_cast<int>(distractors.size()) + 100;
  int processed = 0;
  CALLGRIND_ZERO_STATS;
  CALLGRIND_START_INSTRUMENTATION;
  for (std::size_t f = 0; f < run.sift.size(); ++f) {
    FrameResult r;
    if (core->ProcessFrame(offset + static_cast<int>(f), run.sift[f].data(),
                           run.points[f].data(),
                           static_cast<int>(run.sift[f].size()), &r).ok()) {
      ++processed;
    }
  }
  CALLGRIND_STOP_INSTRUMENTATION;
  std::printf("callgrind: %d frames through the core against %u stored PIRFs "
              "(%d locations); divide the instrumented Ir by %d\n",
              processed, core->map().stored_pirfs(), core->map().size(),
              processed);
#ifndef PIRFNAV_HAVE_CALLGRIND
  std::printf("callgrind: built without valgrind/callgrind.h: run with "
              "--toggle-collect='pirfnav::PirfNav::ProcessFrame*' instead\n");
#endif
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const int code = ParseArgs(argc, argv, &o);
  if (code >= 0) return code;
  SetFeatureThreads(1);
  RetainFeatureWorkingMemory();  // see its header: no per-frame page faults
  const Config defaults;
  if (o.geometry_only) {
    double ms = 0.0;
    GeometryTable(defaults, &ms);
    return 0;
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

  // ---- (a) per-stage times on the sample and the generated sequence ----
  std::printf("\n(a) per-stage medians, default config\n");
  const std::string sample_dir = o.data_dir + "/rtabmap-samples";
  SequenceRun sample;
  GroundTruth sample_gt;
  bool have_sample = false;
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

  SequenceRun gen;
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
  Places pool, real, queries;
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

  // ---- accuracy and core time behind preloaded maps (sample, else the
  // generated sequence with its own ground truth) ----
  double mean_angle = 0.0;
  GroundTruth gen_gt;
  if (!have_sample) {
    int refs[64];
    for (int q = 0; q < generated.size(); ++q) {
      Result<int> n = generated.References(q, generated.half_view_tolerance_px(), refs, 64);
      for (int k = 0; n.ok() && k < n.value() && k < 64; ++k) gen_gt.Add(q, refs[k]);
    }
  }
  const SequenceRun& acc_run = have_sample ? sample : gen;
  const GroundTruth& acc_gt = have_sample ? sample_gt : gen_gt;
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
        Status s = RunCore(c, distractors, acc_run.sift, acc_run.points, offset, &results, &cpu);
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

  // ---- (b) step-1 query time against stored maps ----
  std::printf("\n(b) step 1 (M_t vs every location and M_0): median thread-CPU ms per query "
              "frame, %zu real query frames (%s), %zu real locations + "
              "distractors of ~%d PIRFs\n",
              queries.size(), have_sample ? "rtabmap-samples revisits" : "generated lap 2",
              real.size(), o.pirfs_per_location);
  std::vector<Step1Row> rows;
  {
    Status s = Step1Table(o, pool, real, queries, &rows, &mean_angle);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-bench: %s\n", s.message());
      return 1;
    }
  }
  std::printf("  distractors: real descriptors (%zu places) + N(0, %.3f^2) per "
              "component, clamped >= 0, renormalised: mean %.1f deg from source\n",
              pool.size(), o.noise, mean_angle);
  std::printf("  %9s", "PIRFs");
  for (int v = 0; v < kNumVariants; ++v) std::printf(" %10s", kVariants[v].name);
  for (int v = 1; v < kNumVariants; ++v) {
    std::printf("  | %s: ratio best%% pairR%% pairP%% M0%% s-err", kVariants[v].name);
  }
  std::printf("\n");
  for (const Step1Row& r : rows) {
    std::printf("  %9d", r.n_pirfs);
    for (int v = 0; v < kNumVariants; ++v) std::printf(" %10.3f", r.ms[v]);
    for (int v = 1; v < kNumVariants; ++v) {
      std::printf("  | %*s %5.1fx %5.1f %6.1f %6.1f %5.1f %.4f",
                  static_cast<int>(std::strlen(kVariants[v].name)), "",
                  r.ms[0] / std::max(r.ms[v], 1e-6), 100.0 * r.best_agree[v],
                  100.0 * r.pair_recall[v], 100.0 * r.pair_precision[v],
                  100.0 * r.virtual_agree[v], r.score_error[v]);
    }
    std::printf("\n");
  }

  // ---- (c) memory ----
  std::printf("\n(c) memory\n");
  {
    Config c;
    kVariants[kIndexVariant].apply(&c);
    Result<MemoryBudget> b = PirfNav::Budget(c);
    if (b.ok()) {
      std::printf("  default capacities (%d PIRFs, %d locations), variant %s:\n  ",
                  c.max_stored_pirfs, c.max_locations, kVariants[kIndexVariant].name);
      b.value().Print(stdout);
      h.bytes_per_pirf = static_cast<double>(b.value().pirf_store + b.value().index) /
                         c.max_stored_pirfs;
      std::printf("  bytes per stored PIRF (store + index + index scratch, at "
                  "capacity): %.1f; with the location records: %.1f\n",
                  h.bytes_per_pirf,
                  static_cast<double>(b.value().pirf_store + b.value().index +
                                      b.value().locations) /
                      c.max_stored_pirfs);
    }
    if (!rows.empty()) {
      std::printf("  step-1 table, %d PIRFs: fixed memory per variant:",
                  rows.back().n_pirfs);
      for (int v = 0; v < kNumVariants; ++v) {
        std::printf(" %s %.1f MiB", kVariants[v].name,
                    static_cast<double>(rows.back().bytes[v]) / (1024.0 * 1024.0));
      }
      std::printf("\n");
    }
  }

  // ---- (f) SIFT settings for a real-time default ----
  if (!o.quick) {
    std::printf("\n(f) SIFT settings (core: index + compact sequential): generated "
                "640x480 median ms per frame and accuracy (half-view ground "
                "truth), rtabmap-samples accuracy at the same settings\n");
    Status s = SettingsTable(o, have_sample, sample_gt, &h.e2e_ms_realtime,
                             &h.e2e_cpu_realtime);
    if (!s.ok()) {
      std::fprintf(stderr, "pirfnav-bench: %s\n", s.message());
      return 1;
    }
  }

  // ---- (g) geometric verification alone ----
  GeometryTable(defaults, &h.geometry_150_ms);

  // ---- (e) the headline figures, machine-readable ----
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
  return 0;
}
