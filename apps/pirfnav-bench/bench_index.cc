// Table (b): step-1 search time and agreement per variant against stored
// maps of growing size (see bench_index.h).
#include "bench_index.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <memory>

#include "bench_distractors.h"
#include "pirfnav/core/arena.h"
#include "pirfnav/decision/loop_detector.h"
#include "pirfnav/map/location_map.h"
#include "pirfnav/map/virtual_location.h"

namespace pirfnav::bench {

namespace {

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

}  // namespace

int Step1SearchTable(const Options& o, const BenchRuns& runs, double* mean_angle_out,
                     std::vector<Step1Row>* rows_out) {
  double& mean_angle = *mean_angle_out;
  std::vector<Step1Row>& rows = *rows_out;
  const bool have_sample = runs.have_sample;
  const Places& pool = runs.pool;
  const Places& real = runs.real;
  const Places& queries = runs.queries;
  std::printf("\n(b) step 1 (M_t vs every location and M_0): median thread-CPU ms per query "
              "frame, %zu real query frames (%s), %zu real locations + "
              "distractors of ~%d PIRFs\n",
              queries.size(), have_sample ? "rtabmap-samples revisits" : "generated lap 2",
              real.size(), o.pirfs_per_location);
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
  return 0;
}

}  // namespace pirfnav::bench
