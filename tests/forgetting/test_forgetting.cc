// Long-term operation (pirfnav/map/forgetting.h): usefulness scores, the
// policies for a full store, M_0 and the index staying consistent, the
// ordinal distances of steps 2-4, model update.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <vector>

#include "../core/test_util.h"
#include "pirfnav/decision/loop_detector.h"
#include "pirfnav/map/forgetting.h"
#include "pirfnav/pirfnav.h"

namespace pirfnav {
namespace {

using test::Axis;

// A non-negative unit descriptor with small components, like (Root)SIFT,
// which the uint8 store's scale assumes (index/compact.h).
Descriptor Feature(std::uint64_t id) {
  Descriptor d = test::WorldFeature(id);
  for (float& x : d.v) x = std::fabs(x);
  d.Normalize();
  return d;
}

// A map of hand-sized locations: location i holds sizes[i] PIRFs, PIRF k
// of location i along axis (i * 8 + k) % 128.
struct Fixture {
  Arena arena;
  LocationMap map;
  VirtualLocation v;
  Forgetting forgetting;

  // world: PIRF k of location i is Feature(i * 8 + k) instead (spread
  // like real descriptors, which the uint8 store's scale assumes).
  Fixture(const Config& c, const std::vector<int>& sizes, MapStoreOptions o = {},
          bool world = false) {
    REQUIRE(test::CarveExact(&arena, [&](Arena* a) {
      // Every Init runs in the sizing pass too (no short circuit).
      const bool m = map.Init(a, c.max_locations, c.max_stored_pirfs, o);
      const bool vl = v.Init(a, c.virtual_capacity, c.virtual_samples_per_model, 7);
      const bool fg = forgetting.Init(a, c);
      return m && vl && fg;
    }));
    v.set_sample_fraction(0.0);
    for (std::size_t i = 0; i < sizes.size(); ++i) {
      std::vector<Descriptor> p;
      for (int k = 0; k < sizes[i]; ++k) {
        const int f = static_cast<int>(i) * 8 + k;
        p.push_back(world ? Feature(static_cast<std::uint64_t>(f)) : Axis(f % 128));
      }
      const int frame = 10 * static_cast<int>(i);
      REQUIRE(map.Add(frame, p.data(), sizes[i]).ok());
      v.AddModelSamples(frame, map.location(map.size() - 1).first_pirf, p.data(), sizes[i]);
    }
  }
  // Source frames of the locations, in order.
  std::vector<int> Frames() const {
    std::vector<int> f;
    for (int i = 0; i < map.size(); ++i) f.push_back(map.location(i).source_frame);
    return f;
  }
  // The axis each stored PIRF lies along, in store order.
  std::vector<int> Axes() const {
    std::vector<int> a;
    for (std::uint32_t i = 0; i < map.stored_pirfs(); ++i) {
      const Descriptor d = map.pirf(i);
      int best = 0;
      for (int k = 1; k < kDescriptorLength; ++k) if (d.v[k] > d.v[best]) best = k;
      a.push_back(best);
    }
    return a;
  }
};

Config SmallConfig(int policy, int locations, int pirfs) {
  Config c;
  c.forget_policy = policy;
  c.max_locations = locations;
  c.max_stored_pirfs = pirfs;
  c.max_pirfs_per_image = 10;
  c.n_pirf_min = 1;
  c.virtual_capacity = 12;
  c.virtual_samples_per_model = 2;
  c.forget_fraction = 0.1;
  c.forget_hit_frames = 100;
  return c;
}

// Every M_0 sample is a copy of a PIRF the map still stores, of the
// location its source frame names.
void CheckVirtualConsistent(const LocationMap& map, const VirtualLocation& v) {
  for (int s = 0; s < v.size(); ++s) {
    CAPTURE(s);
    const std::uint32_t id = v.store_ids()[s];
    REQUIRE(id < map.stored_pirfs());
    const int loc = map.LocationOfPirf(id);
    CHECK(map.location(loc).source_frame == v.source_frames()[s]);
    if (map.compact()) {
      CompactDescriptor q;
      Quantise(v.pirfs()[s], &q);
      CHECK(std::memcmp(q.v, map.compact_pirfs()[id].v, sizeof q.v) == 0);
    } else {
      CHECK(test::MaxAbsDiff(v.pirfs()[s], map.pirf(id)) == 0.f);
    }
  }
}

TEST_CASE("usefulness scores: +1 in the winner's neighbourhood, -1 elsewhere (hand-computed)") {
  Config c = SmallConfig(0, 8, 80);
  Fixture f(c, {3, 3, 3, 3, 3});  // ids: location i owns 3i..3i+2
  // Matches: PIRF 1 (loc 0), 4 and 4 again (loc 1, matched by two PIRFs of
  // M_t), 7 (loc 2), 10 (loc 3), 13 (loc 4). Winner 2, neighbourhood 1.
  const std::uint32_t ids[] = {1, 4, 4, 7, 10, 13};
  UpdatePirfScores(&f.map, ids, 6, 2, 1);
  const std::int16_t* s = f.map.scores();
  CHECK(s[1] == -1);
  CHECK(s[4] == 2);
  CHECK(s[7] == 1);
  CHECK(s[10] == 1);
  CHECK(s[13] == -1);
  for (std::uint32_t i : {0u, 2u, 3u, 5u, 6u, 8u, 9u, 11u, 12u, 14u}) CHECK(s[i] == 0);
  // Neighbourhood 0: only the winner itself.
  UpdatePirfScores(&f.map, ids, 6, 2, 0);
  CHECK(s[4] == 0);   // 2 - 2
  CHECK(s[7] == 2);
  CHECK(s[10] == 0);
  // Saturation at the int16 bounds.
  f.map.mutable_scores()[7] = INT16_MAX;
  f.map.mutable_scores()[1] = INT16_MIN;
  UpdatePirfScores(&f.map, ids, 6, 2, 0);
  CHECK(s[7] == INT16_MAX);
  CHECK(s[1] == INT16_MIN);
}

TEST_CASE("step 1 reports the nearest stored PIRF of every match (what gets scored)") {
  Config c = SmallConfig(0, 8, 80);
  c.exclusion_window = 0;
  for (int compact = 0; compact < 3; ++compact) {
    CAPTURE(compact);
    c.compact_store = compact == 1;
    c.pirf_index = compact == 2;
    MapStoreOptions o;
    o.compact = compact > 0;
    o.index = compact == 2;
    Fixture f(c, {3, 3, 3}, o, true);  // features 0-2, 8-10, 16-18: ids 0-8
    Arena a;
    LoopDetector det;
    REQUIRE(test::CarveExact(&a, [&](Arena* x) { return det.Init(x, c); }));
    // M_t: feature 9 seen again (matches id 4 of location 1), feature 17
    // (id 7 of location 2), and a feature never stored (nothing).
    Rng noise(5);
    const Descriptor m_t[] = {test::Observe(Feature(9), 0.005f, &noise),
                              test::Observe(Feature(17), 0.005f, &noise),
                              Feature(1000)};
    const Step1Result r = det.Step1(100, m_t, 3, f.map, &f.v);
    REQUIRE(r.n_candidates == 3);
    std::multiset<std::uint32_t> got(det.match_ids(), det.match_ids() + det.n_match_ids());
    CHECK(got == std::multiset<std::uint32_t>{4, 7});
    CHECK(det.lost_match_ids() == 0);
  }
}

// Runs MakeRoom on a fresh fixture and returns the state it leaves.
struct After {
  std::vector<int> frames, axes, m0_frames;
  std::vector<std::uint32_t> m0_ids;
  ForgetOutcome out;
  bool operator==(const After& o) const {
    return frames == o.frames && axes == o.axes && m0_frames == o.m0_frames &&
           m0_ids == o.m0_ids && out.locations == o.out.locations &&
           out.pirfs == o.out.pirfs && out.virtual_replaced == o.out.virtual_replaced;
  }
};

After Forget(const Config& c, const std::vector<int>& sizes, int n_new,
             const std::vector<std::pair<std::uint32_t, int>>& scores,
             MapStoreOptions o = {}) {
  Fixture f(c, sizes, o);
  for (const auto& s : scores) f.map.mutable_scores()[s.first] = static_cast<std::int16_t>(s.second);
  // Location 1 was revisited twice (hits 2), last at frame 45.
  f.map.MarkSeen(1, 40);
  f.map.MarkSeen(1, 45);
  REQUIRE_FALSE(f.map.Fits(n_new));
  After a;
  a.out = f.forgetting.MakeRoom(n_new, &f.map, &f.v);
  CHECK(f.map.Fits(n_new));
  CheckVirtualConsistent(f.map, f.v);
  if (f.map.index() != nullptr) {
    CHECK(f.map.index()->Verify());
    CHECK(f.map.index()->size() == static_cast<int>(f.map.stored_pirfs()));
  }
  // Ordinals survive compaction (a forgotten location leaves a hole).
  for (int i = 0; i < f.map.size(); ++i) {
    CHECK(f.map.ordinals()[i] == static_cast<std::uint32_t>(f.map.location(i).source_frame / 10));
  }
  a.frames = f.Frames();
  a.axes = f.Axes();
  a.m0_frames.assign(f.v.source_frames(), f.v.source_frames() + f.v.size());
  a.m0_ids.assign(f.v.store_ids(), f.v.store_ids() + f.v.size());
  return a;
}

TEST_CASE("policy pirfs: a full PIRF store drops the lowest-scored PIRFs, each place keeps its best") {
  // 4 locations x 5 PIRFs = 20 of 20; a new one of 5. Target: max(5, 0.1 x
  // 20 = 2) = 5. Scores: id 0: -3, id 6: -1, id 12: +2, others 0. Each
  // place keeps its most useful PIRF (score, earlier in the model): ids 1,
  // 5, 12, 15. Candidates by (score, later first, id): 0 (-3), 6 (-1), then
  // the zeros of rank 4 (ids 4, 9, 14, 19) by id: 4, 9, 14.
  const Config c = SmallConfig(1, 8, 20);
  const std::vector<std::pair<std::uint32_t, int>> scores = {{0, -3}, {6, -1}, {12, 2}};
  const After a = Forget(c, {5, 5, 5, 5}, 5, scores);
  CHECK(a.out.pirfs == 5u);
  CHECK(a.out.locations == 0);
  CHECK(a.frames == std::vector<int>{0, 10, 20, 30});
  CHECK(a.axes == std::vector<int>{1, 2, 3, 8, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27, 28});
  CHECK(a == Forget(c, {5, 5, 5, 5}, 5, scores));  // deterministic
  // The same with the compact store and the index.
  MapStoreOptions o;
  o.compact = o.index = true;
  const After b = Forget(c, {5, 5, 5, 5}, 5, scores, o);
  CHECK(b.axes == a.axes);
  CHECK(b == Forget(c, {5, 5, 5, 5}, 5, scores, o));
}

TEST_CASE("policy locations: the least useful locations go (last_seen + hits x forget_hit_frames)") {
  // Keys: loc 0: 0, loc 1: 45 + 2 x 100 = 245, loc 2: 20, loc 3: 30.
  // PIRF store full (20 of 20, 5 more): forget until >= 5 PIRFs freed:
  // location 0 only.
  const Config c = SmallConfig(2, 8, 20);
  const After a = Forget(c, {5, 5, 5, 5}, 5, {});
  CHECK(a.out.locations == 1);
  CHECK(a.out.pirfs == 5u);
  CHECK(a.frames == std::vector<int>{10, 20, 30});
  CHECK(a == Forget(c, {5, 5, 5, 5}, 5, {}));
  // 8 more would need two: locations 0 and 2 (loc 1's hits keep it).
  Config c8 = c;
  c8.max_pirfs_per_image = 10;
  const After b = Forget(c8, {5, 5, 5, 5}, 8, {});
  CHECK(b.out.locations == 2);
  CHECK(b.frames == std::vector<int>{10, 30});
  // Location store full (4 of 4): 0.1 x 4 rounds up to 1 location.
  const After l = Forget(SmallConfig(2, 4, 100), {5, 5, 5, 5}, 5, {});
  CHECK(l.out.locations == 1);
  CHECK(l.frames == std::vector<int>{10, 20, 30});
  // 13 more: three go; location 1 (hits) stays.
  CHECK(Forget(c8, {5, 5, 5, 5}, 13, {}).frames == std::vector<int>{10});
}

TEST_CASE("policy both: PIRFs down to n_pirf_min per place, then locations for the rest") {
  // n_pirf_min 4: each place of 5 offers its least useful PIRF, by
  // (score, later first, id): loc 0 (scores -3 0 0 0 0): id 0; loc 1 (0 -1
  // 0 0 0): id 6; loc 2 (0 0 +2 0 0): id 14; loc 3 (0 -2 0 0 0): id 16.
  // Target max(5, 2) = 5: those 4, then location 0 (key 0) for the rest
  // frees its other 4. Removed 8.
  Config c = SmallConfig(3, 8, 20);
  c.n_pirf_min = 4;
  const std::vector<std::pair<std::uint32_t, int>> scores = {{0, -3}, {6, -1}, {16, -2}, {12, 2}};
  const After a = Forget(c, {5, 5, 5, 5}, 5, scores);
  CHECK(a.out.locations == 1);
  CHECK(a.out.pirfs == 8u);
  CHECK(a.frames == std::vector<int>{10, 20, 30});
  CHECK(a.axes == std::vector<int>{8, 10, 11, 12, 16, 17, 18, 19, 24, 26, 27, 28});
  CHECK(a == Forget(c, {5, 5, 5, 5}, 5, scores));
  // Unscored: each place's last PIRF (ids 4, 9, 14, 19), then location 0.
  const After u = Forget(c, {5, 5, 5, 5}, 5, {});
  CHECK(u.frames == std::vector<int>{10, 20, 30});
  CHECK(u.axes == std::vector<int>{8, 9, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27});
}

TEST_CASE("policy pirfs thins an unscored store evenly (later PIRFs of each place first)") {
  // 4 x 5, target 5: ranks 4 of every place (ids 4, 9, 14, 19), then rank 3
  // of the oldest (id 3).
  const After a = Forget(SmallConfig(1, 8, 20), {5, 5, 5, 5}, 5, {});
  CHECK(a.axes == std::vector<int>{0, 1, 2, 8, 9, 10, 11, 16, 17, 18, 19, 24, 25, 26, 27});
}

TEST_CASE("policy pirfs falls back to forgetting when every place is down to one PIRF") {
  const Config c = SmallConfig(1, 8, 4);
  Config c1 = c;
  c1.max_pirfs_per_image = 1;
  c1.n_pirf_min = 1;
  const After a = Forget(c1, {1, 1, 1, 1}, 1, {});
  CHECK(a.out.locations == 1);
  CHECK(a.frames == std::vector<int>{10, 20, 30});
}

TEST_CASE("M_0 after forgetting: samples of forgotten places removed, of dropped PIRFs replaced") {
  // 6 locations x 4 PIRFs, M_0 of 12 = 2 samples each; forget many.
  Config c = SmallConfig(2, 8, 24);
  c.forget_fraction = 0.5;  // 12 PIRFs: three locations
  Fixture f(c, {4, 4, 4, 4, 4, 4});
  REQUIRE(f.v.size() == 12);
  const ForgetOutcome out = f.forgetting.MakeRoom(4, &f.map, &f.v);
  CHECK(out.locations == 3);
  CHECK(f.Frames() == std::vector<int>{30, 40, 50});
  CHECK(out.virtual_replaced == 6);  // the 2 samples of each forgotten place
  CHECK(f.v.size() == 6);            // removed, not refilled
  CheckVirtualConsistent(f.map, f.v);
  CHECK(std::vector<int>(f.v.source_frames(), f.v.source_frames() + 6) ==
        std::vector<int>{30, 30, 40, 40, 50, 50});
  // Policy pirfs: a dropped PIRF's sample becomes another PIRF of its place.
  Config p = SmallConfig(1, 8, 24);
  p.forget_fraction = 0.5;  // 12 of 24: every place keeps 2 of 4
  Fixture g(p, {4, 4, 4, 4, 4, 4});
  const ForgetOutcome o2 = g.forgetting.MakeRoom(4, &g.map, &g.v);
  CHECK(o2.locations == 0);
  CHECK(o2.pirfs == 12u);
  CHECK(g.v.size() == 12);
  CHECK(o2.virtual_replaced > 0);
  CheckVirtualConsistent(g.map, g.v);
}

TEST_CASE("steps 2-4 over ordinals: a forgotten location is a hole, not a closer neighbour") {
  double kernel[LoopDetector::kMaxOmega + 1];
  LoopDetector::GaussianKernel(2, 2.0, false, kernel);
  const double s[] = {1.0, 2.0, 4.0, 8.0};
  // Without holes, ordinals = indices: the same as no ordinals.
  const std::uint32_t plain[] = {0, 1, 2, 3};
  double b0[4], b1[4];
  LoopDetector::SmoothNeighbours(s, 4, 2, kernel, b0);
  LoopDetector::SmoothNeighbours(s, 4, 2, kernel, b1, plain);
  for (int i = 0; i < 4; ++i) CHECK(b0[i] == b1[i]);
  // Ordinal 2 forgotten: 0, 1, 3, 4. beta_1 = s0 k1 + s1 k0 + s2 k2
  // (ordinal 3 is 2 away), beta_2 (ordinal 3) = s1 k2 + s2 k0 + s3 k1.
  const std::uint32_t hole[] = {0, 1, 3, 4};
  double b[4];
  LoopDetector::SmoothNeighbours(s, 4, 2, kernel, b, hole);
  CHECK(b[1] == doctest::Approx(1.0 * kernel[1] + 2.0 + 4.0 * kernel[2]));
  CHECK(b[2] == doctest::Approx(2.0 * kernel[2] + 4.0 + 8.0 * kernel[1]));
  CHECK(b[0] == doctest::Approx(1.0 + 2.0 * kernel[1]));
  // Step 4: the hole counts as pad. C = 1, 1, 3, 1 and pad 0.5.
  const double cc[] = {1.0, 1.0, 3.0, 1.0};
  double cp[4];
  LoopDetector::Relocalise(cc, 4, 2, kernel, 0.5, cp, hole);
  // ordinal 3: d=-2 -> ord 1 (C 1), d=-1 -> ord 2 (hole, 0.5), d=0 -> 3,
  // d=1 -> ord 4 (C 1), d=2 -> ord 5 (beyond, 0.5).
  CHECK(cp[2] == doctest::Approx(1.0 * kernel[2] + 0.5 * kernel[1] + 3.0 +
                                 1.0 * kernel[1] + 0.5 * kernel[2]));
  double cq[4], cr[4];
  LoopDetector::Relocalise(cc, 4, 2, kernel, 0.5, cq);
  LoopDetector::Relocalise(cc, 4, 2, kernel, 0.5, cr, plain);
  for (int i = 0; i < 4; ++i) CHECK(cq[i] == cr[i]);
  // Step 3's l_n window spans ordinals: l_n 1 around ordinal 4 (index 3)
  // holds indices 2 (ordinal 3) and 3; with ordinals 2 and 9, index 3 only.
  double c4[4];
  const double beta[] = {0.0, 0.0, 2.0, 6.0};
  const Normalisation n = LoopDetector::Normalise(beta, 4, 1, c4, hole);
  CHECK(n.mean == doctest::Approx(4.0));
  const std::uint32_t far[] = {0, 1, 2, 9};
  const Normalisation n2 = LoopDetector::Normalise(beta, 4, 1, c4, far);
  CHECK(n2.mean == doctest::Approx(6.0));  // index 2 is 7 ordinals away
}

TEST_CASE("MergeInto grows a model in the middle of the store, the index and M_0 follow") {
  Config c = SmallConfig(0, 8, 40);
  MapStoreOptions o;
  o.compact = o.index = true;
  Fixture f(c, {3, 3, 3}, o);
  const Descriptor extra[] = {Axis(100), Axis(101)};
  const std::uint32_t at = f.map.group_begin()[1];
  f.map.MergeInto(0, extra, 2);
  f.v.ShiftStoreIds(at, 2);
  CHECK(f.map.location(0).n_pirf == 5);
  CHECK(f.map.location(1).first_pirf == 5u);
  CHECK(f.map.stored_pirfs() == 11u);
  CHECK(f.Axes() == std::vector<int>{0, 1, 2, 100, 101, 8, 9, 10, 16, 17, 18});
  CHECK(f.map.index()->Verify());
  CHECK(f.map.index()->size() == 11);
  CheckVirtualConsistent(f.map, f.v);
  // Every stored PIRF is found at its own id.
  Arena a;
  IndexScratch scratch;
  REQUIRE(test::CarveExact(&a, [&](Arena* x) {
    return scratch.Init(x, 16, f.map.index()->max_leaves(), 4, 8);
  }));
  std::vector<QueryDescriptor> q(11);
  for (std::uint32_t i = 0; i < 11; ++i) WidenQuery(f.map.pirf(i), &q[i]);
  IndexSearchParams p;
  p.max_hits = 1;
  std::vector<IndexHit> hits(11);
  std::vector<int> counts(11);
  f.map.index()->Search(q.data(), 11, p, &scratch, hits.data(), counts.data());
  for (std::uint32_t i = 0; i < 11; ++i) {
    CAPTURE(i);
    REQUIRE(counts[i] == 1);
    CHECK(hits[i].id == i);
  }
}

// ----------------------------------------------------- whole pipeline runs

struct Run {
  std::vector<FrameResult> results;
  std::uint64_t events = 0;
};

// The cyclic route of the core tests (60 positions), `laps` times, with a
// config's store (SmallStoreConfig: 1500 PIRFs, less than one lap's ~2900).
Run RunSmallStore(Config c, int frames, bool check_each_frame) {
  PirfNav nav;
  REQUIRE(nav.Init(c).ok());
  test::Route route;
  std::vector<Descriptor> d(route.per_frame);
  std::vector<ImagePoint> p(route.per_frame);  // keypoint positions (geometry)
  Run run;
  for (int t = 0; t < frames; ++t) {
    route.Frame(t % route.length(), 1000u + static_cast<std::uint64_t>(t), d.data());
    route.Points(t % route.length(), 1000u + static_cast<std::uint64_t>(t), p.data());
    FrameResult r;
    REQUIRE(nav.ProcessFrame(t, d.data(), p.data(), route.per_frame, &r).ok());
    run.results.push_back(r);
    if (check_each_frame) {
      CAPTURE(t);
      CheckVirtualConsistent(nav.map(), nav.virtual_location());
      if (nav.map().index() != nullptr) {
        REQUIRE(nav.map().index()->size() == static_cast<int>(nav.map().stored_pirfs()));
      }
    }
  }
  run.events = nav.forgetting().events();
  if (nav.map().index() != nullptr) CHECK(nav.map().index()->Verify());
  return run;
}

Config SmallStoreConfig(int policy) {
  Config c;
  c.max_keypoints = 256;
  c.max_locations = 40;
  c.max_stored_pirfs = 1500;
  c.forget_policy = policy;
  c.forget_fraction = 0.1;
  c.virtual_rebuild_period = 50;
  return c;
}

TEST_CASE("pipeline with a small store: every policy keeps storing, M_0 and index consistent, reproducible") {
  for (int policy = 1; policy <= 3; ++policy) {
    for (int variant = 0; variant < 2; ++variant) {
      CAPTURE(policy);
      CAPTURE(variant);
      Config c = SmallStoreConfig(policy);
      c.pirf_index = variant == 1;
      c.model_update = variant == 1;
      const Run a = RunSmallStore(c, 400, true);
      int full = 0, added = 0, closures = 0;
      for (const FrameResult& r : a.results) {
        full += r.store == StoreOutcome::kStoreFull;
        added += r.store == StoreOutcome::kAdded;
        closures += r.decision == Decision::kLoopClosure;
        CHECK(r.n_stored_pirfs <= 1500u);
        CHECK(r.n_locations <= 40);
      }
      CHECK(full == 0);
      CHECK(added > 40);
      CHECK(a.events > 0);
      MESSAGE("policy " << policy << " variant " << variant << ": added " << added
                        << ", loop closures " << closures << ", forgetting events " << a.events);
      const Run b = RunSmallStore(c, 400, false);
      REQUIRE(b.results.size() == a.results.size());
      for (std::size_t t = 0; t < a.results.size(); ++t) {
        CAPTURE(t);
        CHECK(a.results[t].decision == b.results[t].decision);
        CHECK(a.results[t].matched_frame == b.results[t].matched_frame);
        CHECK(a.results[t].n_stored_pirfs == b.results[t].n_stored_pirfs);
        CHECK(a.results[t].removed_pirfs == b.results[t].removed_pirfs);
      }
    }
  }
  // Policy none: the same store reports kStoreFull once full.
  const Run none = RunSmallStore(SmallStoreConfig(0), 200, false);
  int full = 0;
  for (const FrameResult& r : none.results) full += r.store == StoreOutcome::kStoreFull;
  CHECK(full > 0);
  CHECK(none.events == 0);
}

TEST_CASE("model_update: off changes nothing, on merges new PIRFs at loop closures") {
  Config c;
  c.max_keypoints = 256;
  c.max_locations = 500;
  c.max_stored_pirfs = 30000;
  const Run off = RunSmallStore(c, 180, false);
  c.model_update = true;
  const Run on = RunSmallStore(c, 180, true);
  int merged = 0, closures = 0;
  for (const FrameResult& r : off.results) CHECK(r.merged_pirfs == 0);
  for (const FrameResult& r : on.results) {
    merged += r.merged_pirfs;
    closures += r.decision == Decision::kLoopClosure;
    if (r.store == StoreOutcome::kMerged) CHECK(r.merged_pirfs > 0);
  }
  MESSAGE("model_update: " << closures << " loop closures, " << merged << " PIRFs merged");
  CHECK(closures > 0);
  CHECK(merged > 0);
}

}  // namespace
}  // namespace pirfnav
