// Tests of lib/pirfnav/index: compact descriptors and kernels, the PIRF tree
// index (structure, search, removal, fallback), and step 1 through the index
// against the exact search on the generated sequence (real SIFT on
// synthetic frames), with the agreement floors stated below.
//
// This executable counts heap allocations (operator new and malloc) to
// check that ProcessFrame stays allocation-free with the index.
#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>
#include <set>
#include <vector>

#include "pirfnav/core/rng.h"
#include "pirfnav/decision/loop_detector.h"
#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/index/compact.h"
#include "pirfnav/index/pirf_index.h"
#include "pirfnav/map/forgetting.h"
#include "pirfnav/map/location_map.h"
#include "pirfnav/map/virtual_location.h"
#include "pirfnav/pirfnav.h"
#include "pirfnav/port/generated_source.h"
#include "generated_sift.h"

// ------------------------------------------------------ allocation count

#include "../alloc_count.h"  // malloc & co. and operator new, counted


namespace {

using namespace pirfnav;
using pirfnav::test::GeneratedData;

// ------------------------------------------------------------- helpers

double Normal(Rng* rng) {
  const double u1 = (static_cast<double>(rng->Next() >> 11) + 0.5) * 0x1p-53;
  const double u2 = static_cast<double>(rng->Next() >> 11) * 0x1p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

// Non-negative unit descriptors with SIFT-like sparsity: a few strong bins.
Descriptor SiftLike(Rng* rng) {
  Descriptor d;
  for (float& x : d.v) {
    const double g = Normal(rng);
    x = g > 0.8 ? static_cast<float>(g) : 0.05f * static_cast<float>(rng->Below(3));
  }
  d.Normalize();
  return d;
}

Descriptor Perturb(const Descriptor& d, double sigma, Rng* rng) {
  Descriptor o;
  for (int i = 0; i < kDescriptorLength; ++i) {
    const double x = d.v[i] + sigma * Normal(rng);
    o.v[i] = x > 0.0 ? static_cast<float>(x) : 0.f;
  }
  if (!o.Normalize()) o = d;
  return o;
}

// Owns an arena and carves objects from it in one sizing + filling pass.
template <typename CarveFn>
std::unique_ptr<Arena> CarveAll(CarveFn carve) {
  auto arena = std::make_unique<Arena>();
  arena->BeginSizing();
  carve(arena.get());
  const std::size_t bytes = arena->used();
  REQUIRE(arena->Allocate(bytes).ok());
  REQUIRE(carve(arena.get()));
  return arena;
}

const GeneratedData& Generated() {
  static GeneratedData data = [] {
    GeneratedData d;
    if (test::LoadGeneratedSift(std::getenv("PIRFNAV_SIFT_CACHE"), &d)) return d;
    const Status s = test::ComputeGeneratedSift(&d);
    REQUIRE_MESSAGE(s.ok(), s.message());
    return d;
  }();
  return data;
}

// M_t of every frame of a run (empty for bad images), and the results.
struct CoreRun {
  std::vector<FrameResult> results;
  std::vector<std::vector<Descriptor>> models;
};

// Every frame through an initialised nav (stops at the first error);
// returns the heap allocations it made.
long ProcessCounting(PirfNav* nav, const GeneratedData& g,
                     std::vector<FrameResult>* results) {
  const std::vector<std::vector<Descriptor>>& frames = g.frames;
  results->assign(frames.size(), FrameResult{});
  const long before = pirfnav_test::Allocations();
  for (std::size_t f = 0; f < frames.size(); ++f) {
    if (!nav->ProcessFrame(static_cast<int>(f), frames[f].data(), g.points[f].data(),
                           static_cast<int>(frames[f].size()), &(*results)[f]).ok()) {
      break;
    }
  }
  return pirfnav_test::Allocations() - before;
}

CoreRun RunCore(const Config& c, const GeneratedData& g) {
  const std::vector<std::vector<Descriptor>>& frames = g.frames;
  CoreRun run;
  auto nav = std::make_unique<PirfNav>();
  REQUIRE(nav->Init(c).ok());
  for (std::size_t f = 0; f < frames.size(); ++f) {
    FrameResult r;
    REQUIRE(nav->ProcessFrame(static_cast<int>(f), frames[f].data(), g.points[f].data(),
                              static_cast<int>(frames[f].size()), &r).ok());
    run.results.push_back(r);
    run.models.emplace_back();
    if (r.decision != Decision::kBadImage) {
      run.models.back().assign(nav->last_model(), nav->last_model() + r.n_pirf);
    }
  }
  return run;
}

// ------------------------------------------------------------- compact

TEST_CASE("compact: quantisation round-trips and the kernels equal a scalar reference") {
  Rng rng(3);
  std::vector<Descriptor> d(40);
  for (auto& x : d) x = SiftLike(&rng);
  std::vector<CompactDescriptor> c(d.size());
  std::vector<QueryDescriptor> q(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) {
    Quantise(d[i], &c[i]);
    WidenQuery(d[i], &q[i]);
    Descriptor back;
    Dequantise(c[i], &back);
    CompactDescriptor again;
    Quantise(back, &again);
    CHECK(std::equal(c[i].v, c[i].v + kDescriptorLength, again.v));
  }
  auto reference = [](const QueryDescriptor& a, const CompactDescriptor& b) {
    std::int64_t s = 0;
    for (int k = 0; k < kDescriptorLength; ++k) s += a.v[k] * static_cast<int>(b.v[k]);
    return static_cast<std::int32_t>(s);
  };
  const int nq = static_cast<int>(q.size());
  std::vector<std::int32_t> out(q.size() * d.size());
  DotsQueriesRefs(q.data(), nq, c.data(), static_cast<int>(c.size()), out.data());
  std::vector<std::int32_t> one(q.size());
  std::vector<std::int32_t> ids(d.size());
  for (std::size_t j = 0; j < c.size(); ++j) {
    ids[j] = static_cast<std::int32_t>(c.size() - 1 - j);
    DotsQueriesRef(q.data(), nq, c[j], one.data());
    for (int i = 0; i < nq; ++i) {
      CHECK(out[j * q.size() + static_cast<std::size_t>(i)] == reference(q[i], c[j]));
      CHECK(one[static_cast<std::size_t>(i)] == reference(q[i], c[j]));
    }
  }
  std::vector<std::int32_t> gathered(c.size());
  DotsQueryGather(q[5], c.data(), ids.data(), static_cast<int>(c.size()), gathered.data());
  for (std::size_t j = 0; j < c.size(); ++j) {
    CHECK(gathered[j] == reference(q[5], c[static_cast<std::size_t>(ids[j])]));
  }
  const std::int32_t subset[3] = {7, 0, 39};
  std::int32_t sub[3];
  DotsQueriesRefIndexed(q.data(), subset, 3, c[2], sub);
  for (int k = 0; k < 3; ++k) CHECK(sub[k] == reference(q[static_cast<std::size_t>(subset[k])], c[2]));
}

TEST_CASE("compact: cosines within 0.004 of the float dot product on real SIFT") {
  const GeneratedData& g = Generated();
  const std::vector<Descriptor>& a = g.frames[20];
  const std::vector<Descriptor>& b = g.frames[21];
  REQUIRE(a.size() > 50);
  REQUIRE(b.size() > 50);
  float worst = 0.f;
  float largest_component = 0.f;
  for (std::size_t i = 0; i < 50; ++i) {
    QueryDescriptor q;
    WidenQuery(a[i], &q);
    for (std::size_t j = 0; j < 50; ++j) {
      CompactDescriptor c;
      Quantise(b[j], &c);
      std::int32_t dot;
      DotsQueriesRef(&q, 1, c, &dot);
      const float cosine = static_cast<float>(dot) / kQueryStoredScale;
      worst = std::max(worst, std::fabs(cosine - a[i].Dot(b[j])));
    }
    for (float x : a[i].v) largest_component = std::max(largest_component, x);
  }
  MESSAGE("largest |cos error| " << worst << ", largest component " << largest_component);
  CHECK(worst < 0.004f);
  CHECK(largest_component < 255.f / kCompactScale);  // nothing clamps
}

// --------------------------------------------------------------- index

struct IndexFixture {
  std::vector<CompactDescriptor> store;
  std::unique_ptr<Arena> arena;
  PirfIndex index;
  IndexScratch scratch;

  IndexFixture(int n, int capacity, std::uint64_t seed) {
    Rng rng(seed);
    // Clusters of near-duplicates, as tracked features are.
    std::vector<Descriptor> centres(static_cast<std::size_t>(n / 20 + 1));
    for (auto& c : centres) c = SiftLike(&rng);
    store.resize(static_cast<std::size_t>(capacity));
    for (int i = 0; i < n; ++i) {
      Quantise(Perturb(centres[static_cast<std::size_t>(i) % centres.size()], 0.03, &rng),
               &store[static_cast<std::size_t>(i)]);
    }
    arena = CarveAll([&](Arena* a) {
      const bool ok = index.Init(a, capacity, store.data());
      return scratch.Init(a, 150, index.max_leaves(), kIndexMaxBeam, kIndexMaxProbes) && ok;
    });
  }

  // The query's hits with generous parameters.
  std::vector<IndexHit> Search(const CompactDescriptor& c, int probes, int beam,
                               std::uint32_t id_end = 0xffffffffu) {
    QueryDescriptor q;
    Descriptor d;
    Dequantise(c, &d);
    WidenQuery(d, &q);
    IndexSearchParams p;
    p.probes = probes;
    p.beam = beam;
    p.max_hits = 8;
    p.min_dot = static_cast<std::int32_t>(0.5f * kQueryStoredScale);
    p.id_end = id_end;
    std::vector<IndexHit> hits(8);
    int count = 0;
    index.Search(&q, 1, p, &scratch, hits.data(), &count);
    hits.resize(static_cast<std::size_t>(count));
    return hits;
  }
};

TEST_CASE("PirfIndex: grows into a balanced tree in which every id finds itself") {
  constexpr int kN = 20000;
  IndexFixture f(kN, kN, 11);
  for (int i = 0; i < kN; ++i) REQUIRE(f.index.Insert(static_cast<std::uint32_t>(i)));
  CHECK(f.index.Verify());
  CHECK(f.index.size() == kN);
  CHECK(f.index.fallback_inserts() == 0u);
  CHECK(f.index.depth() >= 2);
  // Leaves hold at least C/2 when made, so at most 2N/C + 1 exist.
  CHECK(f.index.leaves() <= 2 * kN / kIndexLeafCapacity + 1);
  MESSAGE("leaves " << f.index.leaves() << ", internal " << f.index.internal_nodes()
                    << ", depth " << f.index.depth());
  int found = 0;
  for (int i = 0; i < kN; i += 37) {
    const auto hits = f.Search(f.store[static_cast<std::size_t>(i)], 12, 8);
    found += !hits.empty() && hits[0].id == static_cast<std::uint32_t>(i);
  }
  const int tried = (kN + 36) / 37;
  MESSAGE("self found first: " << found << " / " << tried);
  CHECK(found >= tried * 98 / 100);
  // id_end hides ids at and above it.
  for (const IndexHit& h : f.Search(f.store[kN - 1], 12, 8, kN - 100)) {
    CHECK(h.id < static_cast<std::uint32_t>(kN - 100));
  }
}

TEST_CASE("PirfIndex: RemoveRange drops and renumbers ids, frees nodes, and inserts go on") {
  constexpr int kN = 6000;
  IndexFixture f(kN, kN, 5);
  for (int i = 0; i < kN; ++i) REQUIRE(f.index.Insert(static_cast<std::uint32_t>(i)));

  // Remove [1000, 4000) without renumbering: those ids never come back.
  f.index.RemoveRange(1000, 4000, false);
  CHECK(f.index.Verify());
  CHECK(f.index.size() == kN - 3000);
  for (int i = 1000; i < 4000; i += 97) {
    for (const IndexHit& h : f.Search(f.store[static_cast<std::size_t>(i)], 32, 16)) {
      CHECK((h.id < 1000u || h.id >= 4000u));
    }
  }
  // Compact the store as forgetting would and renumber: [4000, 6000) ->
  // [1000, 3000).
  std::copy(f.store.begin() + 4000, f.store.end(), f.store.begin() + 1000);
  f.index.RemoveRange(1000, 4000, true);  // nothing left there; shifts the rest
  CHECK(f.index.Verify());
  int found = 0;
  for (int i = 1000; i < 3000; i += 41) {
    const auto hits = f.Search(f.store[static_cast<std::size_t>(i)], 16, 8);
    found += !hits.empty() && hits[0].id == static_cast<std::uint32_t>(i);
  }
  CHECK(found >= 47);  // of 49
  // Everything out, then in again.
  f.index.RemoveRange(0, kN, false);
  CHECK(f.index.size() == 0);
  CHECK(f.index.Verify());
  CHECK(f.index.leaves() == 1);
  for (int i = 0; i < 3000; ++i) REQUIRE(f.index.Insert(static_cast<std::uint32_t>(i)));
  CHECK(f.index.Verify());
  CHECK(f.index.size() == 3000);
}

TEST_CASE("PirfIndex: when the leaf pool is used up, ids go to leaves with room") {
  // Replace half of the content with new clusters, again and again: the old
  // leaves stay half full while the new content keeps splitting, until the
  // leaf pool runs out.
  constexpr int kCap = 3000;
  IndexFixture f(kCap, kCap, 9);
  for (int i = 0; i < kCap; ++i) REQUIRE(f.index.Insert(static_cast<std::uint32_t>(i)));
  CHECK(!f.index.Insert(0));  // full
  Rng rng(77);
  for (int round = 0; round < 12; ++round) {
    const std::uint32_t lo = round % 2 ? 0 : kCap / 2;
    const std::uint32_t hi = lo + kCap / 2;
    f.index.RemoveRange(lo, hi, false);
    std::vector<Descriptor> centres(8);
    for (auto& c : centres) c = SiftLike(&rng);
    for (std::uint32_t i = lo; i < hi; ++i) {
      Quantise(Perturb(centres[i % centres.size()], 0.03, &rng), &f.store[i]);
    }
    for (std::uint32_t i = lo; i < hi; ++i) REQUIRE(f.index.Insert(i));
    REQUIRE(f.index.Verify());
  }
  CHECK(f.index.size() == kCap);
  CHECK(f.index.leaves() <= f.index.max_leaves());
  MESSAGE("leaves " << f.index.leaves() << " of " << f.index.max_leaves()
                    << ", fallback inserts " << f.index.fallback_inserts());
  // Every id is still reachable by an exhaustive search.
  int found = 0;
  for (int i = 0; i < kCap; i += 29) {
    const auto hits = f.Search(f.store[static_cast<std::size_t>(i)], kIndexMaxProbes, kIndexMaxBeam);
    found += std::any_of(hits.begin(), hits.end(),
                         [&](const IndexHit& h) { return h.id == static_cast<std::uint32_t>(i); });
  }
  CHECK(found == (kCap + 28) / 29);
}

// ------------------------------------------- step 1 against exact search

// Floors for the index at its default parameters on the generated
// sequence (measured on x86-64: pair recall 0.997, pair precision 0.999,
// same best location 1.00, same decisions on 210 of 210 frames - see the
// MESSAGE lines): they catch a broken index, not a marginal pair.
constexpr double kPairRecallFloor = 0.95;
constexpr double kPairPrecisionFloor = 0.98;
constexpr double kBestAgreementFloor = 0.90;

TEST_CASE("step 1 through the index agrees with the exact search on the generated sequence") {
  const GeneratedData& g = Generated();
  const CoreRun exact_run = RunCore(Config{}, g);
  // The map: lap-1 models, plus distractor locations (lap-1 PIRFs moved by
  // noise) to give the index a 20k map; queries: lap-2 models.
  std::vector<std::vector<Descriptor>> locations, queries;
  for (int f = 0; f < g.frames_per_lap; ++f) {
    if (exact_run.models[static_cast<std::size_t>(f)].size() >= 10 &&
        exact_run.results[static_cast<std::size_t>(f)].store == StoreOutcome::kAdded) {
      locations.push_back(exact_run.models[static_cast<std::size_t>(f)]);
    }
  }
  const std::size_t real = locations.size();
  Rng rng(21);
  int stored = 0;
  for (const auto& l : locations) stored += static_cast<int>(l.size());
  while (stored < 20000) {
    const auto& src = locations[rng.Below(static_cast<std::uint32_t>(real))];
    std::vector<Descriptor> loc;
    for (const Descriptor& d : src) loc.push_back(Perturb(d, 0.06, &rng));
    stored += static_cast<int>(loc.size());
    locations.push_back(std::move(loc));
  }
  std::rotate(locations.begin(), locations.begin() + static_cast<long>(real), locations.end());
  for (std::size_t f = static_cast<std::size_t>(g.frames_per_lap) + 10; f < g.frames.size(); ++f) {
    if (exact_run.models[f].size() >= 10) queries.push_back(exact_run.models[f]);
  }
  REQUIRE(queries.size() > 50);

  struct Setup {
    Config c;
    LocationMap map;
    VirtualLocation v;
    LoopDetector d;
    std::unique_ptr<Arena> arena;
  };
  auto make = [&](bool indexed) {
    auto s = std::make_unique<Setup>();
    s->c.pirf_index = indexed;
    s->c.max_locations = static_cast<int>(locations.size()) + 1;
    s->c.max_stored_pirfs = stored + 1;
    s->arena = CarveAll([&](Arena* a) {
      MapStoreOptions o;
      o.compact = o.index = indexed;
      bool ok = s->map.Init(a, s->c.max_locations, s->c.max_stored_pirfs, o);
      ok = s->v.Init(a, s->c.virtual_capacity, s->c.virtual_samples_per_model, 1) && ok;
      return s->d.Init(a, s->c) && ok;
    });
    s->map.Clear();
    for (std::size_t i = 0; i < locations.size(); ++i) {
      REQUIRE(s->map.Add(static_cast<int>(i), locations[i].data(),
                         static_cast<int>(locations[i].size())).ok());
      s->v.AddModelSamples(static_cast<int>(i), locations[i].data(),
                           static_cast<int>(locations[i].size()));
    }
    return s;
  };
  auto exact = make(false);
  auto indexed = make(true);
  const int frame = static_cast<int>(locations.size()) + 100;
  long both = 0, in_exact = 0, in_index = 0, v_same = 0, v_total = 0;
  int best_same = 0;
  for (const auto& q : queries) {
    const int n = static_cast<int>(q.size());
    const Step1Result e = exact->d.Step1(frame, q.data(), n, exact->map, &exact->v);
    const Step1Result i = indexed->d.Step1(frame, q.data(), n, indexed->map, &indexed->v);
    REQUIRE(e.n_candidates == i.n_candidates);
    best_same += e.best == i.best;
    for (int gi = 0; gi < e.n_candidates; ++gi) {
      for (int k = 0; k < n; ++k) {
        const bool a = exact->d.matched(gi, k), b = indexed->d.matched(gi, k);
        in_exact += a;
        in_index += b;
        both += a && b;
      }
    }
    for (int k = 0; k < n; ++k) {
      v_same += exact->d.virtual_matched(k) == indexed->d.virtual_matched(k);
      ++v_total;
    }
  }
  const double recall = static_cast<double>(both) / static_cast<double>(in_exact);
  const double precision = static_cast<double>(both) / static_cast<double>(in_index);
  const double best = static_cast<double>(best_same) / static_cast<double>(queries.size());
  MESSAGE("map " << stored << " PIRFs in " << locations.size() << " locations, "
          << queries.size() << " queries: exact matches " << in_exact
          << ", pair recall " << recall << ", pair precision " << precision
          << ", same best location " << best << ", same M_0 decision "
          << static_cast<double>(v_same) / static_cast<double>(v_total));
  CHECK(recall >= kPairRecallFloor);
  CHECK(precision >= kPairPrecisionFloor);
  CHECK(best >= kBestAgreementFloor);
  CHECK(indexed->d.unmapped_virtual_slots() == 0);
}

TEST_CASE("PirfNav with the index: same loop closures as exact, no allocation, budget adds up") {
  const GeneratedData& g = Generated();
  Config exact_config;
  Config index_config;
  index_config.pirf_index = true;
  index_config.virtual_rebuild_period = 50;  // exercise M_0 rebuilds
  exact_config.virtual_rebuild_period = 50;

  Result<MemoryBudget> b = PirfNav::Budget(index_config);
  REQUIRE(b.ok());
  const MemoryBudget& m = b.value();
  CHECK(m.window + m.locations + m.pirf_store + m.index + m.verification_sets + m.virtual_location +
            m.forgetting + m.scratch ==
        m.total);
  // Forgetting is on by default; its per-PIRF part (mark bit, id map)
  // counts, its 5 B per location go with the location records.
  REQUIRE(index_config.forget_policy != 0);
  const std::size_t forgetting_per_pirfs = Forgetting::PirfCapacityBytes(
      static_cast<std::size_t>(index_config.max_stored_pirfs));
  CHECK(m.forgetting > forgetting_per_pirfs);
  const double per_pirf =
      static_cast<double>(m.pirf_store + m.index + forgetting_per_pirfs) /
      index_config.max_stored_pirfs;
  MESSAGE("bytes per stored PIRF with the index and forgetting: " << per_pirf);
  // The bound: 150 B per stored PIRF, index, keypoint position
  // (4 B) and forgetting (4.1 B) included.
  CHECK(per_pirf <= 150.0);

  const CoreRun exact = RunCore(exact_config, g);
  auto nav = std::make_unique<PirfNav>();
  REQUIRE(nav->Init(index_config).ok());
  std::vector<FrameResult> results;
  CHECK(ProcessCounting(nav.get(), g, &results) == 0);
  int same = 0, loops_exact = 0, loops_index = 0, loops_same = 0;
  for (std::size_t f = 0; f < results.size(); ++f) {
    const FrameResult& e = exact.results[f];
    const FrameResult& i = results[f];
    same += e.decision == i.decision;
    loops_exact += e.decision == Decision::kLoopClosure;
    loops_index += i.decision == Decision::kLoopClosure;
    loops_same += e.decision == Decision::kLoopClosure &&
                  i.decision == Decision::kLoopClosure &&
                  std::abs(e.matched_frame - i.matched_frame) <= 1;
  }
  MESSAGE("decisions equal on " << same << " of " << results.size()
          << " frames; loop closures exact " << loops_exact << ", index "
          << loops_index << ", same (within 1 frame) " << loops_same
          << "; M_0 rebuilds " << nav->virtual_location().rebuilds());
  CHECK(nav->virtual_location().rebuilds() >= 3);
  CHECK(same >= static_cast<int>(results.size()) * 95 / 100);
  CHECK(loops_same >= loops_exact * 95 / 100);
  CHECK(loops_index <= loops_exact + loops_exact / 20 + 1);
}

}  // namespace

namespace {

TEST_CASE("compact sequential matching: the float matcher's links, decisions and no allocation") {
  const GeneratedData& g = Generated();
  Config float_config;
  Config compact_config;
  compact_config.compact_sequential = true;
  const CoreRun exact = RunCore(float_config, g);
  auto nav = std::make_unique<PirfNav>();
  REQUIRE(nav->Init(compact_config).ok());
  std::vector<FrameResult> results;
  CHECK(ProcessCounting(nav.get(), g, &results) == 0);
  long matches_float = 0, matches_compact = 0;
  int same = 0;
  for (std::size_t f = 0; f < results.size(); ++f) {
    matches_float += exact.results[f].n_sequential_matches;
    matches_compact += results[f].n_sequential_matches;
    same += exact.results[f].decision == results[f].decision;
  }
  MESSAGE("sequential matches float " << matches_float << ", compact " << matches_compact
          << "; decisions equal on " << same << " of " << results.size() << " frames");
  CHECK(std::labs(matches_compact - matches_float) <= matches_float / 50);
  CHECK(same >= static_cast<int>(results.size()) * 95 / 100);
}

}  // namespace
