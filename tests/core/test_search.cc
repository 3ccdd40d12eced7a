// The angle ratio test and the grouped nearest-two search.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/descriptor_search.h"
#include "test_util.h"

namespace pirfnav {
namespace {

using test::Axis;
using test::Mix;
using test::Raw;

constexpr float kPi = 3.14159265358979f;
constexpr float kDeg90 = kPi / 2.f;

NearestTwo NT(float best, float second, int index = 0) {
  NearestTwo n;
  n.best = best;
  n.second = second;
  n.best_index = index;
  return n;
}

TEST_CASE("Descriptor: Normalize and Dot") {
  Descriptor d = Raw({{0, 3.f}, {1, 4.f}});
  CHECK(d.Normalize());
  CHECK(d.v[0] == doctest::Approx(0.6));
  CHECK(d.v[1] == doctest::Approx(0.8));
  CHECK(d.Dot(d) == doctest::Approx(1.0));
  CHECK(d.Dot(Axis(1)) == doctest::Approx(0.8));
  Descriptor z{};
  CHECK_FALSE(z.Normalize());
  CHECK(z.v[0] == 0.f);
}

TEST_CASE("PassesAngleRatio: acos(best) < theta times acos(second)") {
  // No reference at all.
  CHECK_FALSE(PassesAngleRatio(NT(0.9f, 0.1f, -1), 0.5f, kDeg90));
  // cos 0.96 -> 16.26 deg; cos 0.6 -> 53.13 deg: 16.26 < 26.57.
  CHECK(PassesAngleRatio(NT(0.96f, 0.6f), 0.5f, kDeg90));
  // second cos 0.8 -> 36.87 deg: 16.26 < 18.43 passes at theta 0.5 ...
  CHECK(PassesAngleRatio(NT(0.96f, 0.8f), 0.5f, kDeg90));
  // ... but not at theta 0.4 (16.26 < 14.75 is false).
  CHECK_FALSE(PassesAngleRatio(NT(0.96f, 0.8f), 0.4f, kDeg90));
  // A perfect second match (angle 0) rejects even a perfect best (0 < 0).
  CHECK_FALSE(PassesAngleRatio(NT(1.f, 1.f), 0.5f, kDeg90));
  // Two orthogonal candidates: 90 < 45 false.
  CHECK_FALSE(PassesAngleRatio(NT(0.f, 0.f), 0.5f, kDeg90));
  // Cosines just outside [-1, 1] from rounding are clamped (angle 0).
  CHECK(PassesAngleRatio(NT(1.0000001f, 0.5f), 0.5f, kDeg90));
}

TEST_CASE("PassesAngleRatio: a lone reference uses lone_second_angle") {
  // second = -2 means "no second nearest".
  // best cos 0.8 -> 36.87 deg < 0.5 * 90 = 45: pass.
  CHECK(PassesAngleRatio(NT(0.8f, -2.f), 0.5f, kDeg90));
  // best cos 0.6 -> 53.13 deg > 45: fail.
  CHECK_FALSE(PassesAngleRatio(NT(0.6f, -2.f), 0.5f, kDeg90));
  // lone angle 60 deg: 36.87 < 30 false.
  CHECK_FALSE(PassesAngleRatio(NT(0.8f, -2.f), 0.5f, kPi / 3.f));
}

// Collects done(group, query, nearest) into a [group][query] table.
struct Table {
  int n_groups, nq;
  std::vector<NearestTwo> cell;
  std::vector<int> calls;
  Table(int g, int q) : n_groups(g), nq(q), cell(g * q), calls(g * q, 0) {}
  auto Callback() {
    return [this](int g, int q, const NearestTwo& n) {
      REQUIRE(g >= 0);
      REQUIRE(g < n_groups);
      REQUIRE(q >= 0);
      REQUIRE(q < nq);
      cell[g * nq + q] = n;
      ++calls[g * nq + q];
    };
  }
  const NearestTwo& at(int g, int q) const { return cell[g * nq + q]; }
};

struct Scratch {
  std::vector<float> dots = std::vector<float>(kSearchScratchFloats);
  std::vector<NearestTwo> state = std::vector<NearestTwo>(kSearchQueryBlock);
};

void CheckNT(const NearestTwo& n, int index, float best, float second) {
  CHECK(n.best_index == index);
  CHECK(n.best == doctest::Approx(best).epsilon(1e-5));
  CHECK(n.second == doctest::Approx(second).epsilon(1e-5));
}

TEST_CASE("SearchNearestTwo: hand-computed groups, lone and empty group, mask") {
  // Queries.
  const Descriptor q[3] = {Axis(0), Raw({{0, 0.8f}, {1, 0.6f}}), Axis(5)};
  // References, groups laid out contiguously:
  //   group 0 = refs 0..2, group 1 = ref 3 (lone), group 2 = empty,
  //   group 3 = refs 4..6.
  const Descriptor r[7] = {
      Axis(0),                          // 0
      Raw({{0, 0.96f}, {2, 0.28f}}),    // 1
      Axis(1),                          // 2
      Raw({{0, 0.6f}, {1, 0.8f}}),      // 3 (lone)
      Axis(5),                          // 4
      Axis(1),                          // 5
      Raw({{5, 0.8f}, {3, 0.6f}}),      // 6
  };
  const std::uint32_t groups[5] = {0, 3, 4, 4, 7};
  Scratch s;

  SUBCASE("no mask") {
    Table t(4, 3);
    SearchNearestTwo(q, 3, r, groups, 4, nullptr, s.dots.data(), s.state.data(),
                     t.Callback());
    for (int c : t.calls) CHECK(c == 1);  // every (group, query) exactly once
    // Group 0: q0 . r = (1, 0.96, 0); q1 . r = (0.8, 0.8*0.96=0.768, 0.6);
    // q2 . r = (0, 0, 0): ties keep the first reference.
    CheckNT(t.at(0, 0), 0, 1.f, 0.96f);
    CheckNT(t.at(0, 1), 0, 0.8f, 0.768f);
    CheckNT(t.at(0, 2), 0, 0.f, 0.f);
    // Group 1 (lone r3 = 0.6 e0 + 0.8 e1): no second (-2).
    CheckNT(t.at(1, 0), 3, 0.6f, -2.f);
    CheckNT(t.at(1, 1), 3, 0.8f * 0.6f + 0.6f * 0.8f, -2.f);  // 0.96
    CheckNT(t.at(1, 2), 3, 0.f, -2.f);
    // Group 2 is empty: reported with nothing found.
    for (int k = 0; k < 3; ++k) CheckNT(t.at(2, k), -1, -2.f, -2.f);
    // Group 3: q0 . r = (0,0,0); q1 . r = (0, 0.6, 0); q2 . r = (1, 0, 0.8).
    CheckNT(t.at(3, 0), 4, 0.f, 0.f);
    CheckNT(t.at(3, 1), 5, 0.6f, 0.f);
    CheckNT(t.at(3, 2), 4, 1.f, 0.8f);
    // And the ratio test on these: q0 in group 0 has best 0 deg, second
    // 16.26 deg: 0 < 8.13 passes; q1 in group 0: 36.87 vs 39.83 fails.
    CHECK(PassesAngleRatio(t.at(0, 0), 0.5f, kDeg90));
    CHECK_FALSE(PassesAngleRatio(t.at(0, 1), 0.5f, kDeg90));
    // q1 vs the lone r3: cos 0.96 = 16.26 deg < 45 passes; q0 vs r3: cos
    // 0.6 = 53.13 deg fails.
    CHECK(PassesAngleRatio(t.at(1, 1), 0.5f, kDeg90));
    CHECK_FALSE(PassesAngleRatio(t.at(1, 0), 0.5f, kDeg90));
    CHECK_FALSE(PassesAngleRatio(t.at(2, 0), 0.5f, kDeg90));
  }
  SUBCASE("mask disables r0 and the lone r3") {
    const std::uint8_t mask[7] = {0, 1, 1, 0, 1, 1, 1};
    Table t(4, 3);
    SearchNearestTwo(q, 3, r, groups, 4, mask, s.dots.data(), s.state.data(),
                     t.Callback());
    // Group 0 without r0: q0 . (r1, r2) = (0.96, 0); q1 . = (0.768, 0.6).
    CheckNT(t.at(0, 0), 1, 0.96f, 0.f);
    CheckNT(t.at(0, 1), 1, 0.768f, 0.6f);
    // Group 1 fully masked: nothing.
    for (int k = 0; k < 3; ++k) CheckNT(t.at(1, k), -1, -2.f, -2.f);
    // Group 3 unchanged.
    CheckNT(t.at(3, 2), 4, 1.f, 0.8f);
  }
  SUBCASE("groups need not start at reference 0") {
    const std::uint32_t tail[3] = {4, 6, 7};  // {r4, r5}, {r6}
    Table t(2, 3);
    SearchNearestTwo(q, 3, r, tail, 2, nullptr, s.dots.data(), s.state.data(),
                     t.Callback());
    CheckNT(t.at(0, 2), 4, 1.f, 0.f);
    CheckNT(t.at(0, 1), 5, 0.6f, 0.f);
    CheckNT(t.at(1, 2), 6, 0.8f, -2.f);
  }
  SUBCASE("zero groups: no callback") {
    int calls = 0;
    SearchNearestTwo(q, 3, r, groups, 0, nullptr, s.dots.data(), s.state.data(),
                     [&](int, int, const NearestTwo&) { ++calls; });
    CHECK(calls == 0);
  }
}

// Brute force over Descriptor::Dot.
NearestTwo Brute(const Descriptor& query, const Descriptor* refs,
                 std::uint32_t begin, std::uint32_t end,
                 const std::uint8_t* mask) {
  NearestTwo n;
  for (std::uint32_t r = begin; r < end; ++r) {
    if (mask != nullptr && !mask[r]) continue;
    const float d = query.Dot(refs[r]);
    if (d > n.best) {
      n.second = n.best;
      n.best = d;
      n.best_index = static_cast<int>(r);
    } else if (d > n.second) {
      n.second = d;
    }
  }
  return n;
}

TEST_CASE("SearchNearestTwo: block boundaries match a brute-force search") {
  // 2 full query blocks + 7 (2*160+7 = 327 queries) and 2 full reference
  // blocks + 50 (2*256+50 = 562 refs). Group boundaries: 300 and 520 cross
  // the reference block edges at 256 and 512; [301, 301) is empty; 300..301
  // is a lone reference.
  const int nq = 2 * kSearchQueryBlock + 7;
  const int nr = 2 * kSearchRefBlock + 50;
  REQUIRE(nq == 327);
  REQUIRE(nr == 562);
  std::vector<Descriptor> queries(nq), refs(nr);
  for (int i = 0; i < nq; ++i) queries[i] = test::WorldFeature(1000 + i);
  for (int i = 0; i < nr; ++i) refs[i] = test::WorldFeature(5000 + i);
  // Make some queries near-copies of references so nearest values are
  // not all small random cosines.
  for (int i = 0; i < nq; i += 3) {
    Rng noise(i);
    queries[i] = test::Observe(refs[(i * 7) % nr], 0.03f, &noise);
  }
  const std::uint32_t groups[] = {0, 100, 300, 301, 301, 520, 562};
  const int n_groups = 6;
  std::vector<std::uint8_t> mask(nr, 1);
  for (int i = 0; i < nr; i += 5) mask[i] = 0;
  for (std::uint32_t i = 520; i < 562; ++i) mask[i] = 0;  // last group masked off

  for (int use_mask = 0; use_mask < 2; ++use_mask) {
    CAPTURE(use_mask);
    const std::uint8_t* m = use_mask ? mask.data() : nullptr;
    Scratch s;
    Table t(n_groups, nq);
    SearchNearestTwo(queries.data(), nq, refs.data(), groups, n_groups, m,
                     s.dots.data(), s.state.data(), t.Callback());
    int mismatches = 0, bad_calls = 0;
    for (int g = 0; g < n_groups; ++g) {
      for (int k = 0; k < nq; ++k) {
        if (t.calls[g * nq + k] != 1) ++bad_calls;
        const NearestTwo want =
            Brute(queries[k], refs.data(), groups[g], groups[g + 1], m);
        const NearestTwo& got = t.at(g, k);
        if (got.best_index != want.best_index ||
            std::fabs(got.best - want.best) > 1e-5f ||
            std::fabs(got.second - want.second) > 1e-5f) {
          ++mismatches;
        }
      }
    }
    CHECK(bad_calls == 0);
    CHECK(mismatches == 0);
    // Spot checks of the special groups.
    CHECK(t.at(3, 0).best_index == -1);        // empty group
    CHECK(t.at(2, 0).second == -2.f);          // lone ref 300 (or none)
    if (!use_mask) CHECK(t.at(2, 0).best_index == 300);
    if (use_mask) {
      CHECK(t.at(5, 0).best_index == -1);      // all masked
      CHECK(t.at(2, 0).best_index == -1);      // ref 300 is masked (300 % 5 == 0)
    }
  }
}

TEST_CASE("DotBlock: column-major nq x nr dot products") {
  const Descriptor q[2] = {Axis(0), Raw({{0, 0.6f}, {1, 0.8f}})};
  const Descriptor r[3] = {Axis(1), Axis(0), Raw({{0, 0.8f}, {1, 0.6f}})};
  float out[6] = {};
  DotBlock(q, 2, r, 3, out);
  // out[j * nq + i] = q_i . r_j
  CHECK(out[0] == doctest::Approx(0.0));   // q0.r0
  CHECK(out[1] == doctest::Approx(0.8));   // q1.r0
  CHECK(out[2] == doctest::Approx(1.0));   // q0.r1
  CHECK(out[3] == doctest::Approx(0.6));   // q1.r1
  CHECK(out[4] == doctest::Approx(0.8));   // q0.r2
  CHECK(out[5] == doctest::Approx(0.96));  // q1.r2 = 0.48 + 0.48
}

}  // namespace
}  // namespace pirfnav
