// LocationMap and the virtual location M_0.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>
#include <vector>

#include "pirfnav/map/location_map.h"
#include "pirfnav/map/virtual_location.h"
#include "pirfnav/pirfnav.h"
#include "test_util.h"

namespace pirfnav {
namespace {

using test::Axis;

// Model m has PIRFs tagged (m, i): normalize(e0 + m/100 e1 + i/100 e2), so a
// sample can be traced back to its model and index.
Descriptor Tagged(int m, int i) {
  return test::Mix({{0, 1.f}, {1, static_cast<float>(m) / 100.f},
                    {2, static_cast<float>(i) / 100.f}});
}
void Untag(const Descriptor& d, int* m, int* i) {
  *m = static_cast<int>(std::lround(100.0 * d.v[1] / d.v[0]));
  *i = static_cast<int>(std::lround(100.0 * d.v[2] / d.v[0]));
}
std::vector<Descriptor> Model(int m, int n) {
  std::vector<Descriptor> v;
  for (int i = 0; i < n; ++i) v.push_back(Tagged(m, i));
  return v;
}

struct MapRig {
  Arena arena;
  LocationMap map;
  MapRig(int max_locations, int max_pirfs) {
    REQUIRE(test::CarveExact(&arena, [&](Arena* a) {
      return map.Init(a, max_locations, max_pirfs);
    }));
    map.Clear();
  }
};

TEST_CASE("LocationMap: Add keeps models contiguous with group_begin") {
  MapRig r(4, 20);
  CHECK(r.map.size() == 0);
  CHECK(r.map.capacity() == 4);
  CHECK(r.map.pirf_capacity() == 20);
  CHECK(r.map.stored_pirfs() == 0);
  const auto m0 = Model(0, 3), m1 = Model(1, 5), m2 = Model(2, 1);
  REQUIRE(r.map.Add(7, m0.data(), 3).ok());
  REQUIRE(r.map.Add(9, m1.data(), 5).ok());
  REQUIRE(r.map.Add(15, m2.data(), 1).ok());
  CHECK(r.map.size() == 3);
  CHECK(r.map.stored_pirfs() == 9);  // 3 + 5 + 1
  const std::uint32_t* g = r.map.group_begin();
  CHECK(g[0] == 0);
  CHECK(g[1] == 3);
  CHECK(g[2] == 8);
  CHECK(g[3] == 9);
  CHECK(r.map.location(1).source_frame == 9);
  CHECK(r.map.location(1).first_pirf == 3);
  CHECK(r.map.location(1).n_pirf == 5);
  int m, i;
  Untag(r.map.pirfs()[7], &m, &i);  // the 5th PIRF of model 1
  CHECK(m == 1);
  CHECK(i == 4);
  Untag(r.map.pirfs()[8], &m, &i);
  CHECK(m == 2);
  CHECK(i == 0);
  r.map.Clear();
  CHECK(r.map.size() == 0);
  CHECK(r.map.stored_pirfs() == 0);
}

// A map with verification sets of `capacity` keypoints.
struct SetRig {
  Arena arena;
  LocationMap map;
  SetRig(int max_locations, int max_pirfs, std::uint32_t capacity, int hold = 0) {
    MapStoreOptions options;
    options.keypoint_capacity = capacity;
    options.view_keypoints = hold;
    REQUIRE(test::CarveExact(&arena, [&](Arena* a) {
      return map.Init(a, max_locations, max_pirfs, options);
    }));
    map.Clear();
  }
  // Frame f's n keypoints: tagged (f, k), keypoint k at (f, k) px.
  struct Keypoints {
    std::vector<Descriptor> d;
    std::vector<ImagePoint> p;
  };
  static Keypoints FrameKeypoints(int f, int n) {
    Keypoints out;
    for (int k = 0; k < n; ++k) {
      out.d.push_back(Tagged(f, k));
      out.p.push_back(ImagePoint{static_cast<float>(f), static_cast<float>(k)});
    }
    return out;
  }
  // Location of source frame f with a set of its n keypoints; returns the
  // keypoints kept.
  int Add(int f, int n, std::uint32_t slice = 1, int hit_frames = 0) {
    const auto pirfs = Model(f, 2);
    REQUIRE(map.Add(f, pirfs.data(), 2).ok());
    const Keypoints k = FrameKeypoints(f, n);
    return map.StoreKeypoints(k.d.data(), k.p.data(), n, slice, hit_frames);
  }
  // A bad image f's n keypoints, held for the next set.
  int Hold(int f, int n) {
    const Keypoints k = FrameKeypoints(f, n);
    return map.HoldView(k.d.data(), k.p.data(), n, f);
  }
  // The source frame and keypoint index each keypoint of location i's set
  // was made from (from its position).
  std::vector<std::pair<int, int>> Set(int i) const {
    std::vector<std::pair<int, int>> out;
    const VerificationSets& s = map.sets();
    for (int k = 0; k < s.count(i); ++k) {
      const ImagePoint p = s.points()[s.begin(i) + k].ToImage();
      out.emplace_back(static_cast<int>(p.x), static_cast<int>(p.y));
    }
    return out;
  }
};

TEST_CASE("Verification sets: one per location, compacted with the map, full pool frees the least useful") {
  SetRig r(8, 100, 20);
  CHECK(r.Add(10, 6) == 6);
  CHECK(r.Add(20, 0) == 0);  // a location without a set (PIRF verification)
  CHECK(r.Add(30, 5) == 5);
  CHECK(r.map.sets().size() == 3);
  CHECK(r.map.sets().stored() == 11u);
  CHECK(r.map.sets().count(1) == 0);
  CHECK(r.Set(2) == std::vector<std::pair<int, int>>{{30, 0}, {30, 1}, {30, 2}, {30, 3}, {30, 4}});
  // Codes: the keypoint's descriptor quantised (the compact store's Quantise).
  CompactDescriptor want;
  Quantise(Tagged(30, 3), &want);
  CHECK(std::memcmp(r.map.sets().descriptors()[r.map.sets().begin(2) + 3].v, want.v, 128) == 0);
  // Forgetting location 0: its set goes with it, the others move down.
  std::vector<std::uint8_t> drop(8, 0);
  drop[0] = 1;
  std::vector<std::uint32_t> ids(100);
  r.map.Compact(nullptr, drop.data(), ids.data());
  REQUIRE(r.map.size() == 2);
  CHECK(r.map.sets().size() == 2);
  CHECK(r.map.sets().stored() == 5u);
  CHECK(r.map.sets().count(0) == 0);
  CHECK(r.Set(1)[4] == std::pair<int, int>{30, 4});
  // Unknown positions are left out of a set.
  {
    const auto pirfs = Model(35, 2);
    REQUIRE(r.map.Add(35, pirfs.data(), 2).ok());
    const Descriptor d[2] = {Tagged(35, 0), Tagged(35, 1)};
    const ImagePoint p[2] = {{std::nanf(""), 1.f}, {35.f, 1.f}};
    CHECK(r.map.StoreKeypoints(d, p, 2, 1, 0) == 1);
    CHECK(r.Set(2) == std::vector<std::pair<int, int>>{{35, 1}});
  }
  // Fill to 20 of 20, then a new set needs room: the least useful older
  // set (lowest last_seen + hit_frames x hits) is emptied, its PIRFs stay.
  CHECK(r.Add(40, 14) == 14);
  CHECK(r.map.sets().stored() == 20u);
  r.map.MarkSeen(1, 45);  // frame 30's location, seen again at 45: more useful than 35's
  CHECK(r.Add(50, 4) == 4);
  CHECK(r.map.size() == 5);
  CHECK(r.map.sets().count(1) == 5);  // 30: kept (last seen 45)
  CHECK(r.map.sets().count(2) == 0);  // 35: emptied (last seen 35)
  CHECK(r.map.sets().count(3) == 0);  // 40: emptied too (35's one keypoint was not room enough)
  CHECK(r.Set(4).size() == 4u);
  CHECK(r.map.sets().stored() == 9u);
  CHECK(r.map.location(2).n_pirf == 2);  // the place itself is kept
  // A set larger than the pool keeps what fits.
  SetRig small(4, 100, 3);
  CHECK(small.Add(1, 5) == 3);
  r.map.Clear();
  CHECK(r.map.sets().size() == 0);
  CHECK(r.map.sets().stored() == 0u);
}

TEST_CASE("Verification sets: a bad image's keypoints become the next location's second view") {
  SetRig r(8, 100, 40, 6);
  // Held: at most the hold capacity, the strongest (first) ones.
  CHECK(r.Hold(9, 8) == 6);
  CHECK(r.map.sets().held_count() == 6);
  CHECK(r.map.sets().held_frame() == 9);
  // The next location takes them as the tail of its set.
  CHECK(r.Add(10, 4) == 10);
  const VerificationSets& s = r.map.sets();
  CHECK(s.held_count() == 0);
  CHECK(s.own_count(0) == 4);
  CHECK(s.second_count(0) == 6);
  CHECK(s.second_frame(0) == 9);
  CHECK(r.Set(0) == std::vector<std::pair<int, int>>{{10, 0}, {10, 1}, {10, 2}, {10, 3}, {9, 0},
                                                     {9, 1}, {9, 2}, {9, 3}, {9, 4}, {9, 5}});
  // Without a held view a set has one view.
  CHECK(r.Add(20, 3) == 3);
  CHECK(s.second_count(1) == 0);
  CHECK(s.second_frame(1) == -1);
  // A held view that is dropped (the frame after it closed a loop) goes
  // to no location; one that is replaced leaves the newer.
  CHECK(r.Hold(25, 2) == 2);
  r.map.DropHeldView();
  CHECK(r.Hold(27, 3) == 3);
  CHECK(r.Hold(28, 2) == 2);
  CHECK(r.Add(30, 5) == 7);
  CHECK(s.second_frame(2) == 28);
  CHECK(s.second_count(2) == 2);
  // The views move with their set when the map is compacted.
  std::vector<std::uint8_t> drop(8, 0);
  drop[1] = 1;
  std::vector<std::uint32_t> ids(100);
  r.map.Compact(nullptr, drop.data(), ids.data());
  REQUIRE(r.map.size() == 2);
  CHECK(s.own_count(0) == 4);
  CHECK(s.second_frame(0) == 9);
  CHECK(s.own_count(1) == 5);
  CHECK(s.second_count(1) == 2);
  CHECK(s.second_frame(1) == 28);
  CHECK(r.Set(1).back() == std::pair<int, int>{28, 1});
  // A view that would not fit whole is not kept (its location keeps its
  // own); emptying a set for room drops its second view too.
  CHECK(s.stored() == 17u);
  CHECK(r.Hold(35, 6) == 6);
  CHECK(r.Add(40, 20) == 26);  // 17 + 26 > 40: location 0 (10 keypoints, least useful) emptied
  CHECK(s.count(0) == 0);
  CHECK(s.second_count(0) == 0);
  CHECK(s.second_frame(0) == -1);
  CHECK(s.second_count(2) == 6);
  CHECK(r.Hold(45, 6) == 6);
  SetRig tight(4, 100, 5, 6);
  CHECK(tight.Hold(1, 6) == 6);
  CHECK(tight.Add(2, 3) == 3);  // 3 of its own; the 6 held do not fit the 2 left
  CHECK(tight.map.sets().second_count(0) == 0);
  CHECK(tight.map.sets().held_count() == 0);
  // No hold capacity (geom_bad_image_views off): nothing is held.
  SetRig off(4, 100, 20);
  CHECK(off.Hold(1, 6) == 0);
  CHECK(off.Add(2, 3) == 3);
  CHECK(off.map.sets().second_count(0) == 0);
  // Clear drops a held view.
  r.map.Clear();
  CHECK(s.held_count() == 0);
}

TEST_CASE("LocationMap: CandidateCount excludes the last E frames") {
  MapRig r(8, 40);
  const auto m = Model(0, 2);
  for (int frame : {0, 5, 10, 20}) REQUIRE(r.map.Add(frame, m.data(), 2).ok());
  // A location is a candidate when frame - source_frame > E.
  CHECK(r.map.CandidateCount(30, 10) == 3);  // 30-20 = 10, not > 10
  CHECK(r.map.CandidateCount(31, 10) == 4);  // 11 > 10
  CHECK(r.map.CandidateCount(20, 10) == 2);  // 0 and 5 (20-10 = 10 excluded)
  CHECK(r.map.CandidateCount(21, 10) == 3);
  CHECK(r.map.CandidateCount(10, 10) == 0);
  CHECK(r.map.CandidateCount(21, 0) == 4);   // E = 0: all older frames
  CHECK(r.map.CandidateCount(20, 0) == 3);   // same frame is never a candidate
}

TEST_CASE("LocationMap: a full store refuses with ResourceExhausted, changing nothing") {
  SUBCASE("location records") {
    MapRig r(2, 100);
    const auto m = Model(0, 3);
    REQUIRE(r.map.Add(0, m.data(), 3).ok());
    REQUIRE(r.map.Add(1, m.data(), 3).ok());
    const Status s = r.map.Add(2, m.data(), 3);
    CHECK(s.code() == StatusCode::kResourceExhausted);
    CHECK(r.map.size() == 2);
    CHECK(r.map.stored_pirfs() == 6);
    CHECK(r.map.location(1).source_frame == 1);
  }
  SUBCASE("PIRF store") {
    MapRig r(10, 5);
    const auto a = Model(1, 3), b = Model(2, 3), c = Model(3, 2);
    REQUIRE(r.map.Add(0, a.data(), 3).ok());
    const Status s = r.map.Add(1, b.data(), 3);  // 3 + 3 > 5
    CHECK(s.code() == StatusCode::kResourceExhausted);
    CHECK(r.map.size() == 1);
    CHECK(r.map.stored_pirfs() == 3);
    CHECK(r.map.group_begin()[1] == 3);
    // Exactly filling the store works: 3 + 2 = 5, and nothing of b leaked in.
    REQUIRE(r.map.Add(2, c.data(), 2).ok());
    CHECK(r.map.stored_pirfs() == 5);
    int m, i;
    Untag(r.map.pirfs()[3], &m, &i);
    CHECK(m == 3);
    CHECK(i == 0);
    CHECK(r.map.location(1).source_frame == 2);
  }
}

// ---------------------------------------------------------------- M_0

struct VRig {
  Arena arena;
  VirtualLocation v;
  VRig(int capacity, int samples, std::uint64_t seed) {
    REQUIRE(test::CarveExact(&arena, [&](Arena* a) {
      return v.Init(a, capacity, samples, seed);
    }));
  }
  int CountFrom(int source_frame) const {
    return static_cast<int>(std::count(v.source_frames(),
                                       v.source_frames() + v.size(), source_frame));
  }
};

TEST_CASE("M_0: 5 samples per model appended until full, then 5 replaced") {
  for (std::uint64_t seed : {1ull, 2ull, 3ull, 99ull}) {
    CAPTURE(seed);
    VRig r(10, 5, seed);
    const auto m1 = Model(1, 5), m2 = Model(2, 5), m3 = Model(3, 5);
    r.v.AddModelSamples(100, m1.data(), 5);
    CHECK(r.v.size() == 5);
    CHECK(r.v.replacements() == 0);
    r.v.AddModelSamples(200, m2.data(), 5);
    CHECK(r.v.size() == 10);
    CHECK(r.v.replacements() == 0);
    CHECK(r.CountFrom(100) == 5);
    CHECK(r.CountFrom(200) == 5);
    // Full: the third model's 5 samples replace 5 distinct slots.
    r.v.AddModelSamples(300, m3.data(), 5);
    CHECK(r.v.size() == 10);
    CHECK(r.v.replacements() == 5);
    CHECK(r.CountFrom(300) == 5);
    CHECK(r.CountFrom(100) + r.CountFrom(200) == 5);
    // A model of 5 sampled 5 times without replacement: all of it, once.
    std::set<int> seen;
    for (int s = 0; s < r.v.size(); ++s) {
      if (r.v.source_frames()[s] != 300) continue;
      int m, i;
      Untag(r.v.pirfs()[s], &m, &i);
      CHECK(m == 3);
      seen.insert(i);
    }
    CHECK(seen == std::set<int>{0, 1, 2, 3, 4});
  }
}

TEST_CASE("M_0: samples are distinct PIRFs of their model, small models give all") {
  VRig r(3000, 5, 7);
  const auto big = Model(4, 20);
  r.v.AddModelSamples(40, big.data(), 20);
  REQUIRE(r.v.size() == 5);
  std::set<int> idx;
  for (int s = 0; s < 5; ++s) {
    int m, i;
    Untag(r.v.pirfs()[s], &m, &i);
    CHECK(m == 4);
    CHECK(i >= 0);
    CHECK(i < 20);
    idx.insert(i);
    CHECK(r.v.source_frames()[s] == 40);
  }
  CHECK(idx.size() == 5);  // without replacement
  const auto small = Model(5, 3);
  r.v.AddModelSamples(41, small.data(), 3);
  CHECK(r.v.size() == 8);  // 5 + all 3
  CHECK(r.CountFrom(41) == 3);
}

// When M_0 fills up in the middle of a model's samples, the remaining
// samples must replace OLD samples ("each new sample replaces a distinct,
// uniformly chosen old one"), not the slots this same model has just
// appended. Capacity 7: model 1 appends 5; model 2 appends 2 (slots 5, 6)
// and replaces 3 of slots 0..4. All 5 samples of model 2 must be present.
TEST_CASE("M_0: filling up mid-model never overwrites this model's own new samples") {
  int failures = 0;
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    VRig r(7, 5, seed);
    const auto m1 = Model(1, 5), m2 = Model(2, 5);
    r.v.AddModelSamples(1, m1.data(), 5);
    r.v.AddModelSamples(2, m2.data(), 5);
    if (r.CountFrom(2) != 5 || r.CountFrom(1) != 2 || r.v.replacements() != 3) {
      ++failures;
    }
  }
  CHECK(failures == 0);
}

struct MapAndVirtual {
  MapRig map;
  VRig v;
  MapAndVirtual(int capacity, std::uint64_t seed) : map(16, 200), v(capacity, 5, seed) {}
};

std::vector<int> PerModel(const VRig& r, int n_models) {
  std::vector<int> counts(n_models, 0);
  for (int s = 0; s < r.v.size(); ++s) {
    int m, i;
    Untag(r.v.pirfs()[s], &m, &i);
    REQUIRE(m >= 0);
    REQUIRE(m < n_models);
    ++counts[m];
    // Sample of location m carries its source frame (10 * m here).
    CHECK(r.v.source_frames()[s] == 10 * m);
  }
  return counts;
}

TEST_CASE("M_0 Rebuild: refills evenly from all models") {
  SUBCASE("capacity 12 from 4 models of 5: 3 each") {
    MapAndVirtual r(12, 1);
    for (int m = 0; m < 4; ++m) {
      const auto model = Model(m, 5);
      REQUIRE(r.map.map.Add(10 * m, model.data(), 5).ok());
    }
    r.v.v.Rebuild(r.map.map);
    CHECK(r.v.v.rebuilds() == 1);
    CHECK(r.v.v.size() == 12);
    CHECK(PerModel(r.v, 4) == (std::vector<int>{3, 3, 3, 3}));
  }
  SUBCASE("capacity 10 from 4 models: 10 = 4*2 + 2, so two models give 3") {
    for (std::uint64_t seed : {1ull, 5ull, 17ull, 1234ull}) {
      CAPTURE(seed);
      MapAndVirtual r(10, seed);
      for (int m = 0; m < 4; ++m) {
        const auto model = Model(m, 5);
        REQUIRE(r.map.map.Add(10 * m, model.data(), 5).ok());
      }
      r.v.v.Rebuild(r.map.map);
      CHECK(r.v.v.size() == 10);
      const std::vector<int> c = PerModel(r.v, 4);
      CHECK(std::count(c.begin(), c.end(), 3) == 2);
      CHECK(std::count(c.begin(), c.end(), 2) == 2);
    }
  }
  SUBCASE("a model smaller than its share gives all it has (no redistribution)") {
    MapAndVirtual r(12, 3);
    const int sizes[4] = {5, 5, 1, 5};
    for (int m = 0; m < 4; ++m) {
      const auto model = Model(m, sizes[m]);
      REQUIRE(r.map.map.Add(10 * m, model.data(), sizes[m]).ok());
    }
    r.v.v.Rebuild(r.map.map);
    // share 3: 3 + 3 + 1 + 3 = 10 < 12.
    CHECK(r.v.v.size() == 10);
    CHECK(PerModel(r.v, 4) == (std::vector<int>{3, 3, 1, 3}));
  }
  SUBCASE("with sample_fraction a model gives at most that share of its PIRFs") {
    // Capacity 12 / 4 models = 3 each, but fraction 0.25 of 5 PIRFs caps a
    // model at 1 (floor(1.25)), and of 8 PIRFs at 2: M_0 stays a sample of
    // the map instead of a copy of it.
    MapAndVirtual r(12, 3);
    r.v.v.set_sample_fraction(0.25);
    const int sizes[4] = {5, 8, 5, 20};
    for (int m = 0; m < 4; ++m) {
      const auto model = Model(m, sizes[m]);
      REQUIRE(r.map.map.Add(10 * m, model.data(), sizes[m]).ok());
    }
    r.v.v.Rebuild(r.map.map);
    CHECK(PerModel(r.v, 4) == (std::vector<int>{1, 2, 1, 3}));
    CHECK(r.v.v.size() == 7);
  }
  SUBCASE("rebuild empties the previous content and an empty map leaves M_0 empty") {
    MapAndVirtual r(12, 3);
    const auto junk = Model(9, 5);
    r.v.v.AddModelSamples(999, junk.data(), 5);
    REQUIRE(r.v.v.size() == 5);
    r.v.v.Rebuild(r.map.map);  // map is empty
    CHECK(r.v.v.size() == 0);
    CHECK(r.v.v.rebuilds() == 1);
  }
}

TEST_CASE("M_0: same seed, same samples, different seed, different samples") {
  auto run = [](std::uint64_t seed) {
    VRig r(10, 5, seed);
    for (int m = 0; m < 6; ++m) {
      const auto model = Model(m, 20);
      r.v.AddModelSamples(m, model.data(), 20);
    }
    std::vector<int> tags;
    for (int s = 0; s < r.v.size(); ++s) {
      int m, i;
      Untag(r.v.pirfs()[s], &m, &i);
      tags.push_back(100 * m + i);
    }
    return std::make_pair(tags, r.v.rng().state());
  };
  const auto a = run(42), b = run(42), c = run(43);
  CHECK(a.first == b.first);
  CHECK(a.second == b.second);
  CHECK(a.first != c.first);

  // Reset(seed) restarts the sequence.
  VRig r(10, 5, 42);
  const auto model = Model(0, 20);
  r.v.AddModelSamples(0, model.data(), 20);
  r.v.Reset(42);
  CHECK(r.v.size() == 0);
  CHECK(r.v.replacements() == 0);
  CHECK(r.v.rng().state() == Rng(42).state());
}

TEST_CASE("M_0 EnabledMask: 1 where frame - source_frame > E") {
  VRig r(20, 1, 1);
  for (int f : {0, 5, 10, 15, 20}) {
    const Descriptor d = Axis(f);
    r.v.AddModelSamples(f, &d, 1);
  }
  const std::uint8_t* m = r.v.EnabledMask(25, 10);
  // 25-0=25, 25-5=20, 25-10=15 > 10; 25-15 = 10 not > 10; 25-20 = 5.
  CHECK(m[0] == 1);
  CHECK(m[1] == 1);
  CHECK(m[2] == 1);
  CHECK(m[3] == 0);
  CHECK(m[4] == 0);
  m = r.v.EnabledMask(26, 10);
  CHECK(m[3] == 1);
  CHECK(m[4] == 0);
}

TEST_CASE("PirfNav rebuilds M_0 every virtual_rebuild_period input frames") {
  Config c;
  c.max_keypoints = 16;
  c.max_locations = 16;
  c.max_stored_pirfs = 1000;
  c.virtual_rebuild_period = 300;
  PirfNav nav;
  REQUIRE(nav.Init(c).ok());
  FrameResult r;
  // Empty frames are bad images; the period counts input frames anyway.
  int t = 0;
  for (; t < 299; ++t) REQUIRE(nav.ProcessFrame(t, nullptr, 0, &r).ok());
  CHECK(r.decision == Decision::kBadImage);
  CHECK(nav.virtual_location().rebuilds() == 0);
  REQUIRE(nav.ProcessFrame(t++, nullptr, 0, &r).ok());  // the 300th frame
  CHECK(nav.frames_processed() == 300);
  CHECK(nav.virtual_location().rebuilds() == 1);
  // Gaps in frame indices do not matter: it counts frames processed.
  for (int k = 0; k < 299; ++k, t += 2) REQUIRE(nav.ProcessFrame(t, nullptr, 0, &r).ok());
  CHECK(nav.virtual_location().rebuilds() == 1);
  REQUIRE(nav.ProcessFrame(t, nullptr, 0, &r).ok());  // 600th
  CHECK(nav.frames_processed() == 600);
  CHECK(nav.virtual_location().rebuilds() == 2);

  // Period 0 never rebuilds.
  Config never = c;
  never.virtual_rebuild_period = 0;
  PirfNav nav0;
  REQUIRE(nav0.Init(never).ok());
  for (int k = 0; k < 600; ++k) REQUIRE(nav0.ProcessFrame(k, nullptr, 0, &r).ok());
  CHECK(nav0.virtual_location().rebuilds() == 0);
}

}  // namespace
}  // namespace pirfnav
