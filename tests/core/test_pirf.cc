// Frame window, sequential matching, chains and PIRF extraction (thesis 4.2
// and Figure 3.3), the adaptive window and the 150 cap.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "pirfnav/core/config.h"
#include "pirfnav/pirf/frame_window.h"
#include "pirfnav/pirf/pirf_extractor.h"
#include "pirfnav/pirf/sequential_matcher.h"
#include "pirfnav/pirfnav.h"
#include "test_util.h"

namespace pirfnav {
namespace {

using test::Axis;
using test::Mix;
using test::Raw;

constexpr float kLone = 3.14159265358979f / 2.f;  // 90 degrees

// A window + matcher + extractor carved from one exact arena.
struct Rig {
  Config config;
  Arena arena;
  FrameWindow window;
  SearchScratch scratch;
  PirfExtractor extractor;
  std::vector<Descriptor> out = std::vector<Descriptor>(kMaxPirfsPerImageCap);

  explicit Rig(const Config& c) : config(c) {
    REQUIRE(Validate(config).ok());
    const bool ok = test::CarveExact(&arena, [&](Arena* a) {
      bool good = window.Init(a, config.window_max, config.max_keypoints);
      good = scratch.Init(a) && good;
      good = extractor.Init(a, config) && good;
      return good;
    });
    REQUIRE(ok);
  }
  // What PirfNav::ProcessFrame does with a frame's descriptors.
  int Feed(int frame, const Descriptor* d, int n) {
    WindowFrame& cur = window.Push(frame);
    cur.count = n;
    std::memcpy(static_cast<void*>(cur.descriptors), d, sizeof(Descriptor) * n);
    const WindowFrame* prev = window.size() > 1 ? &window.Back(1) : nullptr;
    return MatchSequential(prev, &cur, config.window_max,
                           static_cast<float>(config.theta), kLone, &scratch);
  }
  PirfExtraction Extract(int start_window) {
    return extractor.Extract(window, start_window, out.data());
  }
};

Config SmallConfig() {
  Config c;
  c.max_keypoints = 16;
  c.theta = 0.5;  // the thesis's value; the hand-made angles assume it
  c.window_max = 5;
  c.n_pirf_min = 1;
  c.n_pirf_max = 100;
  c.n_pirf_shrink = 0;  // the thesis's rule: shrink below n_pirf_min only
  return c;
}

TEST_CASE("FrameWindow: ring of max_frames slots, newest first") {
  Arena arena;
  FrameWindow w;
  REQUIRE(test::CarveExact(&arena, [&](Arena* a) { return w.Init(a, 3, 4); }));
  CHECK(w.max_frames() == 3);
  CHECK(w.max_features() == 4);
  CHECK(w.size() == 0);
  // 4 features * (512 + 4 + 4 + 1) bytes.
  CHECK(FrameWindow::BytesPerSlot(4) == 2084);

  WindowFrame& f10 = w.Push(10);
  f10.count = 2;
  Descriptor* slot_of_10 = f10.descriptors;
  w.Push(11);
  CHECK(w.size() == 2);
  CHECK(w.Back(0).frame_index == 11);
  CHECK(w.Back(1).frame_index == 10);
  CHECK(w.Back(1).count == 2);
  w.Push(12);
  WindowFrame& f13 = w.Push(13);  // overwrites the oldest slot (frame 10)
  CHECK(w.size() == 3);
  CHECK(f13.descriptors == slot_of_10);
  CHECK(f13.count == 0);  // reset by Push
  CHECK(w.Back(0).frame_index == 13);
  CHECK(w.Back(1).frame_index == 12);
  CHECK(w.Back(2).frame_index == 11);
  w.Clear();
  CHECK(w.size() == 0);
}

// ---------------------------------------------------------------------------
// Figure 3.3 of the thesis: 4 images of 6 features. The thesis's match index
// vectors point FORWARD (feature of I_q -> feature of I_{q+1}):
//   m1 (I1->I2) = (3, 2, 0, 1, 0, 3)   <- features 1 and 6 of I1 both reach 3
//   m2 (I2->I3) = (1, 2, 6, 0, 3, 0)
//   m3 (I3->I4) = (2, 0, 4, 0, 5, 1)
// so exactly three features of I1 appear in all four images:
//   (1,3,6,1), (4,1,1,2), (6,3,6,1).
// Descriptors (e_k = axis k; pairs with 0.96^2 + 0.28^2 = 0.8^2 + 0.6^2 = 1
// are exact unit vectors; every other pair of axes is orthogonal):
//   I1: f1 = .96e0+.28e10  f2 = e2  f3 = e30  f4 = e1  f5 = e31  f6 = .8e0+.6e11
//   I2: f1 = .96e1+.28e20  f2 = .96e2+.28e22  f3 = e0  f4 = e32  f5 = e3  f6 = e33
//   I3: f1 = e1  f2 = e2  f3 = .96e3+.28e23  f4 = e4  f5 = e5  f6 = .96e0+.28e12
//   I4: f1 = e0  f2 = .96e1+.28e21  f3 = e34  f4 = e3  f5 = .6e4+.8e5  f6 = e35
// Forward ratio tests (theta = 0.5): a linked pair has cos 0.96 (16.26 deg)
// or 0.8 (36.87 deg, I1 f6 -> I2 f3 and I3 f5 -> I4 f5) against a second
// nearest of cos 0 (90 deg): 16.26 or 36.87 < 45 passes. I3 f4 -> I4 f5 has
// cos 0.6 = 53.13 deg > 45: no match. Orthogonal-only features: 90 < 45 no.
struct Figure33 {
  Descriptor img[4][6];
  Figure33() {
    Descriptor i1[6] = {Raw({{0, .96f}, {10, .28f}}), Axis(2), Axis(30), Axis(1),
                        Axis(31), Raw({{0, .8f}, {11, .6f}})};
    Descriptor i2[6] = {Raw({{1, .96f}, {20, .28f}}), Raw({{2, .96f}, {22, .28f}}),
                        Axis(0), Axis(32), Axis(3), Axis(33)};
    Descriptor i3[6] = {Axis(1), Axis(2), Raw({{3, .96f}, {23, .28f}}), Axis(4),
                        Axis(5), Raw({{0, .96f}, {12, .28f}})};
    Descriptor i4[6] = {Axis(0), Raw({{1, .96f}, {21, .28f}}), Axis(34), Axis(3),
                        Raw({{4, .6f}, {5, .8f}}), Axis(35)};
    for (int k = 0; k < 6; ++k) {
      img[0][k] = i1[k];
      img[1][k] = i2[k];
      img[2][k] = i3[k];
      img[3][k] = i4[k];
    }
  }
};

void CheckVector(const WindowFrame& f, const int (&match)[6], const int (&len)[6]) {
  for (int k = 0; k < 6; ++k) {
    CAPTURE(k);
    CHECK(f.match_prev[k] == match[k]);
    CHECK(static_cast<int>(f.chain_len[k]) == len[k]);
  }
}

TEST_CASE("Figure 3.3: the thesis's forward chains give exactly 3 PIRFs at w=4") {
  // The library matches each new frame against the one before it (thesis
  // 4.2). Feeding the four images newest-first (I4, I3, I2, I1) makes that
  // backward link of I_q to I_{q+1} -- exactly the thesis's forward vector
  // m_q -- so the chains of Figure 3.3 end at the features of I1.
  Figure33 fig;
  Rig rig(SmallConfig());
  CHECK(rig.Feed(0, fig.img[3], 6) == 0);  // I4: first frame, nothing to match
  CHECK(rig.Feed(1, fig.img[2], 6) == 4);  // I3 -> I4 = m3: 4 matches
  CHECK(rig.Feed(2, fig.img[1], 6) == 4);  // I2 -> I3 = m2: 4 matches
  CHECK(rig.Feed(3, fig.img[0], 6) == 4);  // I1 -> I2 = m1: 4 matches

  // match_prev (0-based, -1 = none) is m_q - 1; chain_len accumulates.
  CheckVector(rig.window.Back(2), {1, -1, 3, -1, 4, 0}, {2, 1, 2, 1, 2, 2});   // I3
  CheckVector(rig.window.Back(1), {0, 1, 5, -1, 2, -1}, {3, 2, 3, 1, 3, 1});   // I2
  CheckVector(rig.window.Back(0), {2, 1, -1, 0, -1, 2}, {4, 3, 1, 4, 1, 4});   // I1
  // Two features of I1 (1 and 6) reach feature 3 of I2.
  CHECK(rig.window.Back(0).match_prev[0] == rig.window.Back(0).match_prev[5]);
  // Link cosines: 0.96, 0.96 (f1 and f4) and 0.8 (f6).
  CHECK(rig.window.Back(0).match_cos[0] == doctest::Approx(0.96));
  CHECK(rig.window.Back(0).match_cos[5] == doctest::Approx(0.8));
  CHECK(rig.window.Back(0).match_cos[1] == doctest::Approx(0.96));  // f2 -> I2 f2
  CHECK(rig.window.Back(0).match_cos[2] == 0.f);                    // unmatched

  const PirfExtraction x = rig.Extract(4);
  CHECK_FALSE(x.bad_image);
  CHECK(x.window == 4);
  CHECK(x.n_candidates == 3);
  REQUIRE(x.n_pirf == 3);
  // PIRF = normalised sum of the four chained descriptors, in feature order
  // of I1:
  //  (1,3,6,1): (.96e0+.28e10) + e0 + (.96e0+.28e12) + e0
  //             = 3.92 e0 + .28 e10 + .28 e12, |.| = sqrt(15.5232) = 3.939949
  //  (4,1,1,2): e1 + (.96e1+.28e20) + e1 + (.96e1+.28e21)
  //             = 3.92 e1 + .28 e20 + .28 e21
  //  (6,3,6,1): (.8e0+.6e11) + e0 + (.96e0+.28e12) + e0
  //             = 3.76 e0 + .6 e11 + .28 e12,  |.| = sqrt(14.576) = 3.817853
  const Descriptor want[3] = {Mix({{0, 3.92f}, {10, .28f}, {12, .28f}}),
                              Mix({{1, 3.92f}, {20, .28f}, {21, .28f}}),
                              Mix({{0, 3.76f}, {11, .6f}, {12, .28f}})};
  for (int p = 0; p < 3; ++p) {
    CAPTURE(p);
    CHECK(test::MaxAbsDiff(rig.out[p], want[p]) < 1e-6f);
    CHECK(rig.out[p].Dot(rig.out[p]) == doctest::Approx(1.0));
  }
  CHECK(rig.out[0].v[0] == doctest::Approx(3.92 / 3.939949).epsilon(1e-6));
  CHECK(rig.out[2].v[0] == doctest::Approx(3.76 / 3.817853).epsilon(1e-6));
  CHECK(rig.out[2].v[11] == doctest::Approx(0.6 / 3.817853).epsilon(1e-6));

  // At w = 3 (I1..I3) the chains of I1 features 1, 2, 4, 6 qualify.
  const PirfExtraction x3 = rig.Extract(3);
  CHECK(x3.window == 3);
  CHECK(x3.n_pirf == 4);
}

TEST_CASE("Figure 3.3 fed in time order: backward matching keeps 2 of the 3 chains") {
  // In time order each feature of I_t links to ONE feature of I_{t-1}, so
  // the two chains (1,3,6,1) and (6,3,6,1), which share I2..I4, end at the
  // same feature of I4 and can only be one PIRF. Backward ratio test of
  // I2 f3 = e0 against I1: nearest f1 (cos .96, 16.26 deg), second f6
  // (cos .8, 36.87 deg): 16.26 < 18.43 -> links to f1.
  // I4 f5 = .6e4+.8e5 against I3: nearest f5 (36.87), second f4 (53.13):
  // 36.87 < 26.57 fails -- the ambiguity the forward direction did not see.
  Figure33 fig;
  Rig rig(SmallConfig());
  CHECK(rig.Feed(0, fig.img[0], 6) == 0);
  CHECK(rig.Feed(1, fig.img[1], 6) == 3);  // I2 f1, f2, f3
  CHECK(rig.Feed(2, fig.img[2], 6) == 4);  // I3 f1, f2, f3, f6
  CHECK(rig.Feed(3, fig.img[3], 6) == 3);  // I4 f1, f2, f4
  CheckVector(rig.window.Back(2), {3, 1, 0, -1, -1, -1}, {2, 2, 2, 1, 1, 1});  // I2
  CheckVector(rig.window.Back(1), {0, 1, 4, -1, -1, 2}, {3, 3, 2, 1, 1, 3});   // I3
  CheckVector(rig.window.Back(0), {5, 0, -1, 2, -1, -1}, {4, 4, 1, 3, 1, 1});  // I4

  const PirfExtraction x = rig.Extract(4);
  CHECK(x.window == 4);
  REQUIRE(x.n_pirf == 2);
  // I4 f1 <- I3 f6 <- I2 f3 <- I1 f1: chain (1,3,6,1); I4 f2: chain (4,1,1,2).
  CHECK(test::MaxAbsDiff(rig.out[0], Mix({{0, 3.92f}, {10, .28f}, {12, .28f}})) < 1e-6f);
  CHECK(test::MaxAbsDiff(rig.out[1], Mix({{1, 3.92f}, {20, .28f}, {21, .28f}})) < 1e-6f);
}

TEST_CASE("MatchSequential: first frame, empty frames and the chain cap") {
  Config c = SmallConfig();
  c.window_max = 3;
  c.window_initial = 2;
  Rig rig(c);
  const Descriptor d[2] = {Axis(0), Axis(1)};
  CHECK(rig.Feed(0, d, 2) == 0);
  CHECK(rig.window.Back(0).match_prev[0] == -1);
  CHECK(rig.window.Back(0).chain_len[0] == 1);
  CHECK(rig.Feed(1, d, 2) == 2);
  CHECK(rig.Feed(2, d, 2) == 2);
  CHECK(rig.window.Back(0).chain_len[1] == 3);
  CHECK(rig.Feed(3, d, 2) == 2);
  // Capped at max_chain = window_max = 3, not 4.
  CHECK(rig.window.Back(0).chain_len[0] == 3);
  CHECK(rig.window.Back(0).match_cos[0] == doctest::Approx(1.0));
  // A frame with no features breaks every chain.
  CHECK(rig.Feed(4, d, 0) == 0);
  CHECK(rig.Feed(5, d, 2) == 0);
  CHECK(rig.window.Back(0).chain_len[0] == 1);
  CHECK(rig.window.Back(0).match_prev[1] == -1);
}

// ---------------------------------------------------------------------------
// Adaptive window and cap on hand-built windows: 5 frames of n features,
// feature i of every frame links to feature i of the previous frame; the
// newest frame's chain_len and link cosines are set per test. Feature i's
// descriptor is normalize(e0 + (i/1000) e1) in every frame, so a PIRF (the
// mean of identical vectors) decodes back to i.
struct HandWindow {
  Rig rig;
  int n;
  HandWindow(const Config& c, int n_features) : rig(c), n(n_features) {
    for (int t = 0; t < c.window_max; ++t) {
      WindowFrame& f = rig.window.Push(t);
      f.count = n;
      for (int i = 0; i < n; ++i) {
        f.descriptors[i] = Mix({{0, 1.f}, {1, static_cast<float>(i) / 1000.f}});
        f.match_prev[i] = t == 0 ? -1 : i;
        f.match_cos[i] = t == 0 ? 0.f : 1.f;
        f.chain_len[i] = static_cast<std::uint8_t>(t + 1);
      }
    }
  }
  WindowFrame& newest() { return rig.window.Back(0); }
  void SetLen(int from, int to, int len) {
    for (int i = from; i < to; ++i) newest().chain_len[i] = static_cast<std::uint8_t>(len);
  }
  int Decode(int p) const {
    const Descriptor& d = rig.out[p];
    return static_cast<int>(std::lround(1000.0 * d.v[1] / d.v[0]));
  }
  std::vector<int> Kept(int n_pirf) const {
    std::vector<int> v;
    for (int p = 0; p < n_pirf; ++p) v.push_back(Decode(p));
    return v;
  }
};

Config AdaptiveConfig() {
  Config c;
  c.max_keypoints = 256;
  c.window_initial = 3;
  c.window_max = 5;
  c.n_pirf_min = 10;
  c.n_pirf_max = 100;
  c.n_pirf_shrink = 10;  // the thesis's rule: one threshold for both
  c.max_pirfs_per_image = 150;
  return c;
}

std::vector<int> Range(int from, int to) {
  std::vector<int> v;
  for (int i = from; i < to; ++i) v.push_back(i);
  return v;
}

TEST_CASE("Adaptive window grows while n_pirf > n_pirf_max") {
  HandWindow h(AdaptiveConfig(), 200);
  // len 5: 0..49, len 4: 50..119, len 3: 120..149, len 2: 150..199.
  h.SetLen(0, 50, 5);
  h.SetLen(50, 120, 4);
  h.SetLen(120, 150, 3);
  h.SetLen(150, 200, 2);
  // w=3: 150 > 100 -> w=4: 120 > 100 -> w=5: 50, in [10, 100].
  const PirfExtraction x = h.rig.Extract(3);
  CHECK(x.window == 5);
  CHECK(x.n_candidates == 50);
  CHECK(x.n_pirf == 50);
  CHECK_FALSE(x.bad_image);
  CHECK(h.Kept(x.n_pirf) == Range(0, 50));
}

TEST_CASE("Adaptive window stops growing at window_max") {
  HandWindow h(AdaptiveConfig(), 200);
  h.SetLen(0, 120, 5);
  h.SetLen(120, 200, 3);
  // w=3: 200 -> w=4: 120 -> w=5: 120 (still > 100, but w = w_max).
  const PirfExtraction x = h.rig.Extract(3);
  CHECK(x.window == 5);
  CHECK(x.n_candidates == 120);
  CHECK(x.n_pirf == 120);
}

TEST_CASE("Adaptive window: an overshoot below n_pirf_min steps back") {
  HandWindow h(AdaptiveConfig(), 200);
  h.SetLen(0, 5, 5);
  h.SetLen(5, 200, 3);
  // w=3: 200 > 100 -> w=4: 5 (< 10: overshoot) -> back to w=3: 200, capped
  // at 150 PIRFs (all links have cosine 1: ties keep the lowest indices).
  const PirfExtraction x = h.rig.Extract(3);
  CHECK(x.window == 3);
  CHECK(x.n_candidates == 200);
  CHECK(x.n_pirf == 150);
  CHECK(h.Kept(x.n_pirf) == Range(0, 150));

  // Same rule from w=4 to w=5: 0..100 have len 4 (101 features).
  HandWindow g(AdaptiveConfig(), 200);
  g.SetLen(0, 101, 4);
  g.SetLen(101, 200, 1);
  // w=3: 101 > 100 -> w=4: 101 > 100 -> w=5: 0 < 10 -> back to w=4 (101).
  const PirfExtraction y = g.rig.Extract(3);
  CHECK(y.window == 4);
  CHECK(y.n_pirf == 101);
}

TEST_CASE("Adaptive window shrinks while n_pirf < n_pirf_min, bad image at w=2") {
  SUBCASE("shrinks to 2") {
    HandWindow h(AdaptiveConfig(), 50);
    h.SetLen(0, 30, 2);
    h.SetLen(30, 35, 3);
    h.SetLen(35, 50, 1);
    // w=3: 5 < 10 -> w=2: 35.
    const PirfExtraction x = h.rig.Extract(3);
    CHECK(x.window == 2);
    CHECK(x.n_pirf == 35);
    CHECK_FALSE(x.bad_image);
    CHECK(h.Kept(x.n_pirf) == Range(0, 35));
  }
  SUBCASE("bad image") {
    HandWindow h(AdaptiveConfig(), 50);
    h.SetLen(0, 9, 2);
    h.SetLen(9, 50, 1);
    // w=3: 0 -> w=2: 9 < 10: bad image, nothing written.
    const PirfExtraction x = h.rig.Extract(3);
    CHECK(x.bad_image);
    CHECK(x.window == 2);
    CHECK(x.n_pirf == 0);
    CHECK(x.n_candidates == 9);
  }
  SUBCASE("the range is inclusive: exactly n_pirf_min and n_pirf_max stay") {
    HandWindow h(AdaptiveConfig(), 200);
    h.SetLen(0, 10, 3);
    h.SetLen(10, 200, 2);
    CHECK(h.rig.Extract(3).window == 3);  // 10 = n_pirf_min
    HandWindow g(AdaptiveConfig(), 200);
    g.SetLen(0, 100, 3);
    g.SetLen(100, 200, 1);
    const PirfExtraction y = g.rig.Extract(3);
    CHECK(y.window == 3);  // 100 = n_pirf_max
    CHECK(y.n_pirf == 100);
  }
  SUBCASE("start window is clamped to [2, window_max]") {
    HandWindow h(AdaptiveConfig(), 50);
    h.SetLen(0, 50, 5);
    CHECK(h.rig.Extract(9).window == 5);
    CHECK(h.rig.Extract(1).window == 2);  // 50 in range at w=2
  }
}

// A window whose newest frame has `n` features: [0, at_w3) tracked through
// 3 frames, [at_w3, at_w2) through 2, the rest new (every feature set, so
// none keeps HandWindow's default length window_max); extracted from w=3.
PirfExtraction ExtractTracked(const Config& c, int n, int at_w3, int at_w2) {
  HandWindow h(c, n);
  h.SetLen(0, at_w3, 3);
  h.SetLen(at_w3, at_w2, 2);
  h.SetLen(at_w2, n, 1);
  return h.rig.Extract(3);
}

TEST_CASE("n_pirf_shrink: the window shrinks below it, a bad image stays below n_pirf_min") {
  Config c = AdaptiveConfig();
  c.n_pirf_shrink = 26;
  SUBCASE("too few to verify at w=3: w=2 gives more") {
    // 20 chains reach w=3: in [10, 100], under 26; 45 reach w=2.
    const PirfExtraction x = ExtractTracked(c, 60, 20, 45);
    CHECK(x.window == 2);
    CHECK(x.n_pirf == 45);
    CHECK_FALSE(x.bad_image);
    // The thesis's rule keeps w=3 with its 20.
    CHECK(ExtractTracked(AdaptiveConfig(), 60, 20, 45).window == 3);
  }
  SUBCASE("at w=2 between n_pirf_min and n_pirf_shrink: a model, not a bad image") {
    // w=3: 12, enough for the thesis, under 26; w=2: 20, still under 26.
    const PirfExtraction x = ExtractTracked(c, 30, 12, 20);
    CHECK(x.window == 2);
    CHECK(x.n_pirf == 20);
    CHECK_FALSE(x.bad_image);
  }
  SUBCASE("26 stay at w=3") {
    CHECK(ExtractTracked(c, 60, 26, 60).window == 3);  // 26 reach w=3 exactly
  }
  SUBCASE("an overshoot below n_pirf_shrink steps back") {
    HandWindow h(c, 200);
    h.SetLen(0, 20, 4);    // w=4: 20, under 26
    h.SetLen(20, 150, 3);  // w=3: 150 > 100
    h.SetLen(150, 200, 1);
    const PirfExtraction x = h.rig.Extract(3);
    CHECK(x.window == 3);
    CHECK(x.n_pirf == 150);
  }
  SUBCASE("held within [n_pirf_min, n_pirf_max]") {
    Config low = c;
    low.n_pirf_shrink = 0;  // under n_pirf_min: the thesis's rule
    CHECK(ExtractTracked(low, 60, 20, 45).window == 3);
    // w=3 under n_pirf_min: it still shrinks.
    const PirfExtraction y = ExtractTracked(low, 60, 5, 30);
    CHECK(y.window == 2);
    CHECK(y.n_pirf == 30);
    CHECK_FALSE(y.bad_image);
    Config high = c;
    high.n_pirf_max = 30;
    high.n_pirf_shrink = 500;  // over n_pirf_max: shrinks below 30 only
    CHECK(ExtractTracked(high, 60, 30, 45).window == 3);
    CHECK(ExtractTracked(high, 60, 29, 45).window == 2);
  }
}

TEST_CASE("The 150 cap keeps the most stable chains") {
  HandWindow h(AdaptiveConfig(), 200);
  h.SetLen(0, 200, 2);
  // Stability at w=2 is the newest link's cosine. (37 i) mod 200 is a
  // permutation of 0..199 (gcd(37, 200) = 1): feature i gets k/200 with
  // k = 37 i mod 200. The 150 most stable are those with k >= 50.
  std::vector<int> want;
  for (int i = 0; i < 200; ++i) {
    const int k = (37 * i) % 200;
    h.newest().match_cos[i] = static_cast<float>(k) / 200.f;
    if (k >= 50) want.push_back(i);
  }
  REQUIRE(want.size() == 150);
  // w=3: 0 < 10 -> w=2: 200 candidates (shrinking never re-grows).
  const PirfExtraction x = h.rig.Extract(3);
  CHECK(x.window == 2);
  CHECK(x.n_candidates == 200);
  REQUIRE(x.n_pirf == 150);
  CHECK(h.Kept(x.n_pirf) == want);  // in ascending feature order
}

TEST_CASE("Cap stability is the mean cosine over the chain's w-1 links") {
  // Features 0..2 are tracked through 3 frames, 3..5 are new. Links
  // (newest, previous): f0 (.5, .9) mean .7; f1 (.6, .6) mean .6;
  // f2 (.95, .1) mean .525 -- f2 has the best newest link but the worst mean.
  auto kept = [](int cap) {
    Config c = AdaptiveConfig();
    c.n_pirf_min = 1;
    c.n_pirf_shrink = 0;  // the thesis's rule
    c.max_pirfs_per_image = cap;
    HandWindow h(c, 6);
    h.SetLen(0, 3, 3);
    h.SetLen(3, 6, 1);
    const float newest[3] = {.5f, .6f, .95f};
    const float previous[3] = {.9f, .6f, .1f};
    for (int i = 0; i < 3; ++i) {
      h.rig.window.Back(0).match_cos[i] = newest[i];
      h.rig.window.Back(1).match_cos[i] = previous[i];
    }
    const PirfExtraction x = h.rig.Extract(3);
    CHECK(x.window == 3);
    CHECK(x.n_candidates == 3);
    return h.Kept(x.n_pirf);
  };
  CHECK(kept(1) == std::vector<int>{0});
  CHECK(kept(2) == (std::vector<int>{0, 1}));
  CHECK(kept(150) == (std::vector<int>{0, 1, 2}));
}

TEST_CASE("Cap ties go to the lower feature index") {
  Config c = AdaptiveConfig();
  c.n_pirf_min = 1;
  c.max_pirfs_per_image = 2;
  HandWindow h(c, 6);
  h.SetLen(0, 6, 2);
  for (int i = 0; i < 6; ++i) h.newest().match_cos[i] = 0.5f;
  h.newest().match_cos[4] = 0.7f;  // the one clear winner
  const PirfExtraction x = h.rig.Extract(2);
  REQUIRE(x.n_pirf == 2);
  CHECK(h.Kept(2) == (std::vector<int>{0, 4}));
}

// window_persist through PirfNav. Frames 0-3 see e0..e5; frame 4 sees
// e0, e1, e2 (tracked since frame 0, chain 5) and e10, e11, e12 (new).
// n_pirf_min 2, n_pirf_max 4, window 3 initially, w_max 5.
//  frame 0: all chains 1: bad image at w=2 (both modes).
//  frame 1: chains 2: 6 PIRFs at w=2 (persist starts at 2: 6 > 4 -> w=3: 0,
//           overshoot -> back to 2; non-persist: 3 -> 0 < 2 -> 2).
//  frame 2: chains 3: w=3 (-> 4 gives 0: back to 3).
//  frame 3: chains 4: w=4 (3: 6 > 4, 4: 6 > 4, 5: 0 -> back to 4).
//  frame 4: 3 chains of 5. persist starts at 4: 3 in [2, 4] -> w=4;
//           non-persist starts at 3: 3 in range -> w=3.
TEST_CASE("window_persist starts each frame at the previous frame's window") {
  for (int persist = 0; persist < 2; ++persist) {
    CAPTURE(persist);
    Config c;
    c.max_keypoints = 16;
    c.n_pirf_min = 2;
    c.n_pirf_max = 4;
    c.n_pirf_shrink = 0;  // the thesis's rule
    c.window_initial = 3;
    c.window_max = 5;
    c.max_locations = 16;
    c.max_stored_pirfs = 1000;
    c.window_persist = persist != 0;
    c.geom_verify = false;  // the window alone; no positions to verify on
    PirfNav nav;
    REQUIRE(nav.Init(c).ok());
    const Descriptor a[6] = {Axis(0), Axis(1), Axis(2), Axis(3), Axis(4), Axis(5)};
    const Descriptor b[6] = {Axis(0), Axis(1), Axis(2), Axis(10), Axis(11), Axis(12)};
    const int want_persist[5] = {2, 2, 3, 4, 4};
    const int want_plain[5] = {2, 2, 3, 4, 3};
    for (int t = 0; t < 5; ++t) {
      CAPTURE(t);
      FrameResult r;
      REQUIRE(nav.ProcessFrame(t, t < 4 ? a : b, 6, &r).ok());
      CHECK(r.window == (persist ? want_persist[t] : want_plain[t]));
      if (t == 0) CHECK(r.decision == Decision::kBadImage);
      if (t == 4) CHECK(r.n_pirf == 3);
    }
  }
}

// skip_featureless_frames: a frame with fewer keypoints than n_pirf_min
// is a bad image; when skipped it stays out of the window, so the next
// frame links to the last frame with content. 12 constant features (exact
// copies: cos 1 vs 0), n_pirf_min 10; frame 2 has 0 (or 5) keypoints.
TEST_CASE("skip_featureless_frames keeps chains across a blank frame") {
  for (int skip = 0; skip < 2; ++skip) {
    for (int blank_n : {0, 5}) {
      CAPTURE(skip);
      CAPTURE(blank_n);
      Config c;
      c.max_keypoints = 16;
      c.max_locations = 8;
      c.max_stored_pirfs = 1000;
      c.n_pirf_shrink = 0;  // the thesis's rule
      c.skip_featureless_frames = skip != 0;
      c.geom_verify = false;  // the window alone; no positions to verify on
      PirfNav nav;
      REQUIRE(nav.Init(c).ok());
      std::vector<Descriptor> d;
      for (int i = 0; i < 12; ++i) d.push_back(Axis(i));
      FrameResult r;
      REQUIRE(nav.ProcessFrame(0, d.data(), 12, &r).ok());
      REQUIRE(nav.ProcessFrame(1, d.data(), 12, &r).ok());
      CHECK(r.n_pirf == 12);  // w = 2
      REQUIRE(nav.ProcessFrame(2, d.data(), blank_n, &r).ok());
      CHECK(r.decision == Decision::kBadImage);
      CHECK(r.reason == Reason::kNotEnoughPirfs);
      CHECK(r.store == StoreOutcome::kNotStored);
      CHECK(r.n_keypoints == blank_n);
      CHECK(nav.window().size() == (skip ? 2 : 3));
      REQUIRE(nav.ProcessFrame(3, d.data(), 12, &r).ok());
      if (skip) {
        // Frame 3 links to frame 1: chains 0 -> 1 -> 3 of length 3.
        CHECK(r.n_sequential_matches == 12);
        CHECK(r.window == 3);
        CHECK(r.n_pirf == 12);
        CHECK(r.decision == Decision::kNewPlace);
      } else if (blank_n == 0) {
        // The empty frame cut every chain: nothing to match.
        CHECK(r.n_sequential_matches == 0);
        CHECK(r.decision == Decision::kBadImage);
      } else {
        // Frame 2's 5 features (e0..e4) continue 5 chains to length 4, too
        // few (5 < 10) at any window: bad image.
        CHECK(r.n_sequential_matches == 5);
        CHECK(r.decision == Decision::kBadImage);
      }
    }
  }
}

}  // namespace
}  // namespace pirfnav
