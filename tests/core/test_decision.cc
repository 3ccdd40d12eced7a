// LoopDetector: the pure parts of steps 2-4 by hand, step 1's idf scoring
// on a hand-built map, and the step 2-4 decision reasons.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "pirfnav/decision/loop_detector.h"
#include "pirfnav/map/location_map.h"
#include "pirfnav/map/virtual_location.h"
#include "test_util.h"

namespace pirfnav {
namespace {

using doctest::Approx;
using test::Axis;
using test::Mix;

const double kLog2 = std::log(2.0);
const double kLog3 = std::log(3.0);

// ------------------------------------------------------------ pure functions

TEST_CASE("GaussianKernel: peak 1, exp(-d^2/8) for sigma 2, normalised sums to 1") {
  double k[4];
  LoopDetector::GaussianKernel(3, 2.0, false, k);
  CHECK(k[0] == 1.0);
  CHECK(k[1] == Approx(std::exp(-1.0 / 8.0)));  // 0.8824969
  CHECK(k[1] == Approx(0.8824969));
  CHECK(k[2] == Approx(0.6065307));             // exp(-4/8)
  CHECK(k[3] == Approx(0.3246525));             // exp(-9/8)

  double n[4];
  LoopDetector::GaussianKernel(3, 2.0, true, n);
  // Sum over d = -3..3: 1 + 2 (0.8824969 + 0.6065307 + 0.3246525) = 4.6273601.
  CHECK(n[0] == Approx(1.0 / 4.6273601));  // 0.2161058
  CHECK(n[0] + 2.0 * (n[1] + n[2] + n[3]) == Approx(1.0));
  CHECK(n[1] / n[0] == Approx(k[1]));

  double one[1];
  LoopDetector::GaussianKernel(0, 2.0, true, one);  // omega 0: a single tap
  CHECK(one[0] == 1.0);
}

TEST_CASE("SmoothNeighbours: eq. 4.4 clipped at both ends") {
  // Kernel (1, 0.5), omega 1, s = (1, 0, 0, 2, 0):
  //  beta0 = 1*1 + 0*.5          = 1     (left end clipped)
  //  beta1 = 1*.5 + 0 + 0*.5     = 0.5
  //  beta2 = 0*.5 + 0 + 2*.5     = 1
  //  beta3 = 0*.5 + 2 + 0*.5     = 2
  //  beta4 = 2*.5 + 0            = 1     (right end clipped)
  const double kernel[2] = {1.0, 0.5};
  const double s[5] = {1, 0, 0, 2, 0};
  double beta[5];
  LoopDetector::SmoothNeighbours(s, 5, 1, kernel, beta);
  CHECK(beta[0] == Approx(1.0));
  CHECK(beta[1] == Approx(0.5));
  CHECK(beta[2] == Approx(1.0));
  CHECK(beta[3] == Approx(2.0));
  CHECK(beta[4] == Approx(1.0));

  // Thesis kernel (omega 3, sigma 2) on a spike of 3 at index 4 of 6:
  //  beta = 3 * (k4?=0, k3, k2, k1, k0, k1) = (0, .9739574, 1.8195920,
  //  2.6474907, 3, 2.6474907); index 0 is 4 away (> omega).
  double k[4];
  LoopDetector::GaussianKernel(3, 2.0, false, k);
  const double spike[6] = {0, 0, 0, 0, 3, 0};
  double b[6];
  LoopDetector::SmoothNeighbours(spike, 6, 3, k, b);
  CHECK(b[0] == 0.0);
  CHECK(b[1] == Approx(0.9739574));
  CHECK(b[2] == Approx(1.8195920));
  CHECK(b[3] == Approx(2.6474907));
  CHECK(b[4] == Approx(3.0));
  CHECK(b[5] == Approx(2.6474907));
}

TEST_CASE("Normalise: eq. 4.5-4.7 by hand") {
  SUBCASE("window covers the whole map") {
    // beta = (1, 2, 6, 2, 1), j0 = 2, l_n = 7 clipped to 0..4.
    // mean = 12/5 = 2.4; squared deviations 1.96 .16 12.96 .16 1.96 = 17.2;
    // population variance 3.44, sigma = 1.8547237, T = 4.2547237.
    // Only beta2 = 6 >= T: C2 = (6 - 1.8547237) / 2.4 = 1.7271985.
    const double beta[5] = {1, 2, 6, 2, 1};
    double c[5];
    const Normalisation n = LoopDetector::Normalise(beta, 5, 7, c);
    CHECK(n.mean == Approx(2.4));
    CHECK(n.deviation == Approx(1.8547237));
    CHECK(n.T == Approx(4.2547237));
    CHECK(n.j == 2);
    CHECK(c[2] == Approx(1.7271985));
    CHECK(c[0] == 1.0);
    CHECK(c[1] == 1.0);
    CHECK(c[3] == 1.0);
    CHECK(c[4] == 1.0);
  }
  SUBCASE("l_n = 1: only beta1..beta3") {
    // (2, 6, 2): mean 10/3; squared deviations 16/9 + 64/9 + 16/9 = 96/9;
    // variance 32/9, sigma = 1.8856181, T = 5.2189514.
    // C2 = (6 - 1.8856181) / (10/3) = 1.2343146.
    const double beta[5] = {1, 2, 6, 2, 1};
    double c[5];
    const Normalisation n = LoopDetector::Normalise(beta, 5, 1, c);
    CHECK(n.mean == Approx(10.0 / 3.0));
    CHECK(n.deviation == Approx(1.8856181));
    CHECK(n.T == Approx(5.2189514));
    CHECK(n.j == 2);
    CHECK(c[2] == Approx(1.2343146));
  }
  SUBCASE("C is computed for every location, not only inside the window") {
    // beta = (9, 0, 0, 0, 10, 0), l_n = 1: window 3..5 = (0, 10, 0):
    // mean 10/3, variance (100/9 * 2 + 400/9) / 3 = 600/27, sigma 4.7140452,
    // T = 8.0473785. beta0 = 9 >= T too: C0 = (9 - 4.7140452) / (10/3)
    // = 1.2857864, C4 = (10 - 4.7140452) / (10/3) = 1.5857864: j = 4.
    const double beta[6] = {9, 0, 0, 0, 10, 0};
    double c[6];
    const Normalisation n = LoopDetector::Normalise(beta, 6, 1, c);
    CHECK(n.deviation == Approx(4.7140452));
    CHECK(n.T == Approx(8.0473785));
    CHECK(c[0] == Approx(1.2857864));
    CHECK(c[4] == Approx(1.5857864));
    CHECK(n.j == 4);
  }
  SUBCASE("plateau guard: no beta reaches T, j = argmax beta (not 0)") {
    // beta = (0, 1, 1, 1): mean .75, squared deviations .5625 + 3 * .0625 =
    // .75, variance .1875, sigma .4330127, T = 1.1830127 > max beta = 1.
    // Every C_i = 1, so eq. 4.7 alone would pick location 0; the guard keeps
    // the first argmax of beta, 1.
    const double beta[4] = {0, 1, 1, 1};
    double c[4];
    const Normalisation n = LoopDetector::Normalise(beta, 4, 7, c);
    CHECK(n.mean == Approx(0.75));
    CHECK(n.deviation == Approx(0.4330127));
    CHECK(n.T == Approx(1.1830127));
    for (double x : c) CHECK(x == 1.0);
    CHECK(n.j == 1);
  }
  SUBCASE("all-zero scores: C = 1 everywhere, j = 0, no division by zero") {
    const double beta[3] = {0, 0, 0};
    double c[3];
    const Normalisation n = LoopDetector::Normalise(beta, 3, 7, c);
    CHECK(n.mean == 0.0);
    CHECK(n.T == 0.0);
    CHECK(n.j == 0);
    for (double x : c) CHECK(x == 1.0);
  }
  SUBCASE("empty input") {
    double c[1];
    CHECK(LoopDetector::Normalise(nullptr, 0, 7, c).j == -1);
  }
}

TEST_CASE("Relocalise: eq. 4.8-4.9 with padding beyond the map") {
  // Kernel (1, .5), omega 1, C = (1.9, 1, 1, 1, 1.6, 1.2).
  const double kernel[2] = {1.0, 0.5};
  const double c[6] = {1.9, 1, 1, 1, 1.6, 1.2};
  double cp[6];
  // pad 1: C'0 = 1*.5 + 1.9 + 1*.5 = 2.9, C'1 = .95 + 1 + .5 = 2.45,
  // C'2 = 2, C'3 = .5 + 1 + .8 = 2.3, C'4 = .5 + 1.6 + .6 = 2.7,
  // C'5 = .8 + 1.2 + 1*.5 = 2.5  -> j = 0.
  CHECK(LoopDetector::Relocalise(c, 6, 1, kernel, 1.0, cp) == 0);
  CHECK(cp[0] == Approx(2.9));
  CHECK(cp[1] == Approx(2.45));
  CHECK(cp[2] == Approx(2.0));
  CHECK(cp[3] == Approx(2.3));
  CHECK(cp[4] == Approx(2.7));
  CHECK(cp[5] == Approx(2.5));
  // pad 0 (no padding): C'0 = 2.4, C'5 = 2.0 -> the end loses: j = 4.
  CHECK(LoopDetector::Relocalise(c, 6, 1, kernel, 0.0, cp) == 4);
  CHECK(cp[0] == Approx(2.4));
  CHECK(cp[5] == Approx(2.0));
}

// ------------------------------------------------------------ step 1

// A map of locations with given PIRFs and source frames, M_0, a detector.
struct DetectorRig {
  Config config;
  Arena arena;
  LocationMap map;
  VirtualLocation v;
  LoopDetector detector;

  explicit DetectorRig(const Config& c) : config(c) {
    REQUIRE(Validate(config).ok());
    REQUIRE(test::CarveExact(&arena, [&](Arena* a) {
      bool ok = map.Init(a, config.max_locations, config.max_stored_pirfs);
      ok = v.Init(a, config.virtual_capacity, config.virtual_samples_per_model,
                  1) && ok;
      ok = detector.Init(a, config) && ok;
      return ok;
    }));
    map.Clear();
  }
  void AddLocation(int frame, std::vector<Descriptor> pirfs) {
    REQUIRE(map.Add(frame, pirfs.data(), static_cast<int>(pirfs.size())).ok());
  }
  // samples_per_model >= pirfs.size(): every PIRF goes into M_0.
  void AddVirtual(int frame, std::vector<Descriptor> pirfs) {
    REQUIRE(static_cast<int>(pirfs.size()) <= config.virtual_samples_per_model);
    v.AddModelSamples(frame, pirfs.data(), static_cast<int>(pirfs.size()));
  }
};

Config DetectorConfig() {
  Config c;
  c.max_locations = 16;
  c.max_stored_pirfs = 200;
  c.virtual_capacity = 10;
  c.virtual_samples_per_model = 5;
  c.max_pirfs_per_image = 150;
  c.exclusion_window = 10;
  c.geom_verify = false;  // steps 1-4 as the thesis has them (no positions here)
  return c;
}

// M_t = {e0, e1, e2, e3, e4, e99}; the map (frames 0, 1, 2, query at 100):
//   L0 = {e0, e1, e4, e50}, L1 = {e0, e2, e51}, L2 = {e3, e52}.
// Every reference other than an exact copy is orthogonal (cos 0, 90 deg), so
// an exact copy passes the ratio test (0 < 45 deg) and nothing else does.
const std::vector<Descriptor> kMt = {Axis(0), Axis(1), Axis(2),
                                     Axis(3), Axis(4), Axis(99)};
void AddThreeLocations(DetectorRig* r, int f0, int f1, int f2) {
  r->AddLocation(f0, {Axis(0), Axis(1), Axis(4), Axis(50)});
  r->AddLocation(f1, {Axis(0), Axis(2), Axis(51)});
  r->AddLocation(f2, {Axis(3), Axis(52)});
}

TEST_CASE("Step 1: idf scores s_i = sum log(N / n_wk), N = candidates + 1") {
  DetectorRig r(DetectorConfig());
  AddThreeLocations(&r, 0, 1, 2);
  SUBCASE("empty M_0") {
    // N = 3 + 1 = 4. n_wk: e0 in L0, L1 -> 2; e1 L0; e2 L1; e3 L2; e4 L0 -> 1;
    // e99 nowhere -> weight 0.
    //   s0 = log(4/2) + log 4 + log 4 = 5 log 2 = 3.4657359
    //   s1 = log(4/2) + log 4         = 3 log 2 = 2.0794415
    //   s2 = log 4                    = 2 log 2 = 1.3862944
    const Step1Result s = r.detector.Step1(100, kMt.data(), 6, r.map, &r.v);
    CHECK(s.n_candidates == 3);
    CHECK(r.detector.step1_scores()[0] == Approx(5 * kLog2));
    CHECK(r.detector.step1_scores()[1] == Approx(3 * kLog2));
    CHECK(r.detector.step1_scores()[2] == Approx(2 * kLog2));
    CHECK(s.best == 0);
    CHECK(s.best_score == Approx(3.4657359));
    CHECK(s.best_matches == 3);
    CHECK(s.virtual_score == 0.0);
    CHECK(s.virtual_matches == 0);
  }
  SUBCASE("M_0 = {e1, e3, e70} counts in n_wk and is scored like a model") {
    r.AddVirtual(0, {Axis(1), Axis(3), Axis(70)});
    // e1: L0 + M_0 -> log 2; e3: L2 + M_0 -> log 2; others as before.
    //   s0 = log 2 (e0) + log 2 (e1) + log 4 (e4) = 4 log 2
    //   s1 = log 2 (e0) + log 4 (e2)              = 3 log 2
    //   s2 = log 2 (e3)                           = log 2
    //   s_0(M_0) = log 2 (e1) + log 2 (e3)        = 2 log 2
    const Step1Result s = r.detector.Step1(100, kMt.data(), 6, r.map, &r.v);
    CHECK(r.detector.step1_scores()[0] == Approx(4 * kLog2));
    CHECK(r.detector.step1_scores()[1] == Approx(3 * kLog2));
    CHECK(r.detector.step1_scores()[2] == Approx(kLog2));
    CHECK(s.virtual_score == Approx(2 * kLog2));
    CHECK(s.virtual_matches == 2);
    CHECK(s.best == 0);
  }
  SUBCASE("M_0 wins: it holds e0..e4") {
    r.AddVirtual(0, {Axis(0), Axis(1), Axis(2), Axis(3), Axis(4)});
    // e0: L0, L1, M_0 -> log(4/3); e1..e4: one location + M_0 -> log 2.
    //   s0 = log(4/3) + 2 log 2 = 1.6739764,  s_0 = log(4/3) + 4 log 2
    //   = 3.0602707 > s0.
    const Step1Result s = r.detector.Step1(100, kMt.data(), 6, r.map, &r.v);
    CHECK(s.best_score == Approx(std::log(4.0 / 3.0) + 2 * kLog2));
    CHECK(s.virtual_score == Approx(3.0602707));
    CHECK(s.virtual_matches == 5);
    FrameResult fr;
    r.detector.Steps24(s, r.map, &fr);
    CHECK(fr.decision == Decision::kNewPlace);
    CHECK(fr.reason == Reason::kVirtualWon);
    CHECK(fr.has_score);  // steps 2-3 still ran
    CHECK(fr.virtual_step1_score == Approx(3.0602707));
    CHECK(fr.best_step1_score == Approx(1.6739764));
    CHECK(fr.n_candidates == 3);
  }
  SUBCASE("a tie between M_0 and the best location goes to M_0") {
    r.AddVirtual(0, {Axis(0), Axis(1), Axis(4)});
    // s0 = w(e0) + w(e1) + w(e4) and s_0 = the same three weights.
    const Step1Result s = r.detector.Step1(100, kMt.data(), 6, r.map, &r.v);
    CHECK(s.virtual_score == s.best_score);
    FrameResult fr;
    r.detector.Steps24(s, r.map, &fr);
    CHECK(fr.reason == Reason::kVirtualWon);
  }
}

TEST_CASE("Step 1 -> steps 2-4 on the three-location map: plateau, tau1, tau2") {
  // s = (5, 3, 2) log 2 = (3.4657359, 2.0794415, 1.3862944), thesis kernel:
  //   beta0 = 3.4657359 + 2.0794415 * .8824969 + 1.3862944 * .6065307 = 6.1416648
  //   beta1 = 3.4657359 * .8824969 + 2.0794415 + 1.3862944 * .8824969 = 6.3613414
  //   beta2 = 3.4657359 * .6065307 + 2.0794415 * .8824969 + 1.3862944 = 5.3234701
  // mean 5.9421588, sigma 0.4465777, T = 6.3887364 > beta1: a plateau, so
  // j = argmax beta = 1 and beta_j - T = -0.0273950.
  SUBCASE("default tau1 3: passes tau1, rejected by tau2") {
    DetectorRig r(DetectorConfig());
    AddThreeLocations(&r, 0, 1, 2);
    const Step1Result s = r.detector.Step1(100, kMt.data(), 6, r.map, &r.v);
    FrameResult fr;
    r.detector.Steps24(s, r.map, &fr);
    CHECK(r.detector.beta()[0] == Approx(6.1416648));
    CHECK(r.detector.beta()[1] == Approx(6.3613414));
    CHECK(r.detector.beta()[2] == Approx(5.3234701));
    CHECK(fr.has_score);
    // The candidate is what a closure would report: the re-localised j'.
    // On this plateau every C = 1, so every C' is the same and the first
    // location, 0, is kept (as in the "tau2 below the score" case below),
    // not argmax beta = 1.
    CHECK(fr.candidate_location == 0);
    CHECK(fr.candidate_frame == 0);
    CHECK(fr.tau2_margin == Approx(-0.0273950).epsilon(1e-4));
    CHECK(fr.score == fr.tau2_margin);  // without geometry
    CHECK(fr.in_sweep);  // past step 1
    CHECK(fr.reason == Reason::kRejectedByTau2);
    CHECK(fr.decision == Decision::kNewPlace);
    CHECK(fr.matched_location == -1);
    CHECK(fr.best_step1_matches == 3);
  }
  SUBCASE("tau1 4 on the score: 3.4657 < 4") {
    Config c = DetectorConfig();
    c.tau1 = 4.0;
    DetectorRig r(c);
    AddThreeLocations(&r, 0, 1, 2);
    FrameResult fr;
    r.detector.Steps24(r.detector.Step1(100, kMt.data(), 6, r.map, &r.v), r.map, &fr);
    CHECK(fr.reason == Reason::kBelowTau1);
    CHECK(fr.decision == Decision::kNewPlace);
  }
  SUBCASE("tau1 on the match count: 3 matches pass tau1 3, fail tau1 4") {
    Config c = DetectorConfig();
    c.tau1_on_matches = true;
    c.tau1 = 3.0;
    DetectorRig r(c);
    AddThreeLocations(&r, 0, 1, 2);
    FrameResult fr;
    r.detector.Steps24(r.detector.Step1(100, kMt.data(), 6, r.map, &r.v), r.map, &fr);
    CHECK(fr.reason == Reason::kRejectedByTau2);

    c.tau1 = 4.0;
    DetectorRig r4(c);
    AddThreeLocations(&r4, 0, 1, 2);
    FrameResult fr4;
    r4.detector.Steps24(r4.detector.Step1(100, kMt.data(), 6, r4.map, &r4.v), r4.map, &fr4);
    CHECK(fr4.reason == Reason::kBelowTau1);
  }
  SUBCASE("tau2 below the score accepts") {
    Config c = DetectorConfig();
    c.tau2 = -0.1;  // -0.0274 > -0.1
    DetectorRig r(c);
    AddThreeLocations(&r, 0, 1, 2);
    FrameResult fr;
    r.detector.Steps24(r.detector.Step1(100, kMt.data(), 6, r.map, &r.v), r.map, &fr);
    CHECK(fr.reason == Reason::kAccepted);
    CHECK(fr.decision == Decision::kLoopClosure);
    // Every C = 1 (plateau), so C'_i = sum of the padded kernel = 4.6273601
    // for every i and the first, location 0, is kept.
    CHECK(fr.matched_location == 0);
    CHECK(fr.matched_frame == 0);
  }
}

TEST_CASE("Step 1: the exclusion window removes recent locations from N and n_wk") {
  DetectorRig r(DetectorConfig());
  AddThreeLocations(&r, 0, 10, 20);
  // Query at frame 25, E = 10: L2 (25 - 20 = 5) is not a candidate; L1
  // (15 > 10) is. N = 2 + 1 = 3; e3 is only in L2 -> weight 0.
  //   s0 = log(3/2) + log 3 + log 3 = 2.6026897,  s1 = log(3/2) + log 3.
  SUBCASE("no M_0") {
    const Step1Result s = r.detector.Step1(25, kMt.data(), 6, r.map, &r.v);
    CHECK(s.n_candidates == 2);
    CHECK(r.detector.step1_scores()[0] == Approx(std::log(1.5) + 2 * kLog3));
    CHECK(r.detector.step1_scores()[1] == Approx(std::log(1.5) + kLog3));
    CHECK(s.best_score == Approx(2.6026897));
  }
  SUBCASE("M_0 samples of a recent location are masked (virtual_skip_recent)") {
    r.AddVirtual(0, {Axis(1)});   // old: enabled
    r.AddVirtual(20, {Axis(2)});  // 25 - 20 <= 10: disabled
    // e1: L0 + M_0 -> log(3/2); e2: L1 only (M_0's e2 masked) -> log 3.
    // M_0 seen as the lone e1: e1 matches (0 < 45 deg); e2 does not.
    const Step1Result s = r.detector.Step1(25, kMt.data(), 6, r.map, &r.v);
    CHECK(s.virtual_matches == 1);
    CHECK(s.virtual_score == Approx(std::log(1.5)));
    CHECK(r.detector.step1_scores()[0] == Approx(2 * std::log(1.5) + kLog3));
    CHECK(r.detector.step1_scores()[1] == Approx(std::log(1.5) + kLog3));
  }
  SUBCASE("virtual_skip_recent off: the recent M_0 sample counts") {
    Config c = DetectorConfig();
    c.virtual_skip_recent = false;
    DetectorRig q(c);
    AddThreeLocations(&q, 0, 10, 20);
    q.AddVirtual(0, {Axis(1)});
    q.AddVirtual(20, {Axis(2)});
    const Step1Result s = q.detector.Step1(25, kMt.data(), 6, q.map, &q.v);
    CHECK(s.virtual_matches == 2);
    CHECK(s.virtual_score == Approx(2 * std::log(1.5)));
    CHECK(q.detector.step1_scores()[1] == Approx(2 * std::log(1.5)));
  }
  SUBCASE("nothing old enough: no candidates") {
    const Step1Result s = r.detector.Step1(10, kMt.data(), 6, r.map, &r.v);
    CHECK(s.n_candidates == 0);
    CHECK(s.best == -1);
    FrameResult fr;
    r.detector.Steps24(s, r.map, &fr);
    CHECK(fr.reason == Reason::kNoCandidates);
    CHECK(fr.decision == Decision::kNewPlace);
    CHECK_FALSE(fr.has_score);
  }
}

TEST_CASE("Step 1: a single-PIRF model uses lone_second_angle_deg") {
  // L0 = {.8 e0 + .6 e7} alone, L1 = {e0, e5}; M_t = {e0}. N = 3.
  for (double lone : {90.0, 60.0}) {
    CAPTURE(lone);
    Config c = DetectorConfig();
    c.lone_second_angle_deg = lone;
    DetectorRig r(c);
    r.AddLocation(0, {Mix({{0, .8f}, {7, .6f}})});
    r.AddLocation(1, {Axis(0), Axis(5)});
    const Descriptor q = Axis(0);
    const Step1Result s = r.detector.Step1(100, &q, 1, r.map, &r.v);
    if (lone == 90.0) {
      // 36.87 deg < 0.5 * 90: matched in both -> n_wk 2 -> log(3/2) each;
      // tie: the first location stays best.
      CHECK(r.detector.step1_scores()[0] == Approx(std::log(1.5)));
      CHECK(r.detector.step1_scores()[1] == Approx(std::log(1.5)));
      CHECK(s.best == 0);
    } else {
      // 36.87 < 30 fails: only L1 -> log 3.
      CHECK(r.detector.step1_scores()[0] == 0.0);
      CHECK(r.detector.step1_scores()[1] == Approx(kLog3));
      CHECK(s.best == 1);
      CHECK(s.best_matches == 1);
    }
  }
}

TEST_CASE("Steps 2-4: a clear peak is accepted and re-localised") {
  // 15 locations (frames 0..14) with two private PIRFs each; location 7
  // also holds e0..e9, which are M_t. Query at frame 100, N = 16:
  //   s7 = 10 log(16/1) = 27.7258872, every other s_i = 0.
  //   beta_i = 27.7258872 * k(|i-7|): beta4..10 = 9.0012777, 16.8166007,
  //   24.4680096, 27.7258872, 24.4680096, 16.8166007, 9.0012777.
  //   mean over all 15 = 27.7258872 * 4.6273601 / 15 = 8.5531775,
  //   sigma = 10.3162695, T = 18.8694470, beta7 - T = 8.8564402 > 3.1.
  //   beta6..8 >= T: C7 = (27.7258872 - 10.3162695) / 8.5531775 = 2.0354561,
  //   C6 = C8 = 1.6545594; re-localisation peaks at 7 (C'7 = 6.8181095).
  Config c = DetectorConfig();
  DetectorRig r(c);
  for (int i = 0; i < 15; ++i) {
    std::vector<Descriptor> pirfs = {Axis(20 + 2 * i), Axis(21 + 2 * i)};
    if (i == 7) {
      for (int k = 0; k < 10; ++k) pirfs.push_back(Axis(k));
    }
    r.AddLocation(i, pirfs);
  }
  std::vector<Descriptor> mt;
  for (int k = 0; k < 10; ++k) mt.push_back(Axis(k));
  const Step1Result s = r.detector.Step1(100, mt.data(), 10, r.map, &r.v);
  CHECK(s.n_candidates == 15);
  CHECK(s.best == 7);
  CHECK(s.best_score == Approx(27.7258872));
  CHECK(s.best_matches == 10);
  FrameResult fr;
  r.detector.Steps24(s, r.map, &fr);
  CHECK(r.detector.beta()[4] == Approx(9.0012777));
  CHECK(r.detector.beta()[6] == Approx(24.4680096));
  CHECK(r.detector.normalised()[7] == Approx(2.0354561));
  CHECK(r.detector.normalised()[6] == Approx(1.6545594));
  CHECK(r.detector.normalised()[5] == 1.0);
  CHECK(fr.score == Approx(8.8564402));
  CHECK(fr.candidate_location == 7);
  CHECK_FALSE(fr.verified);
  CHECK(fr.decision == Decision::kLoopClosure);
  CHECK(fr.reason == Reason::kAccepted);
  CHECK(fr.matched_location == 7);
  CHECK(fr.matched_frame == 7);

  // The same map with tau2 = 9: 8.856 <= 9 is rejected.
  Config strict = c;
  strict.tau2 = 9.0;
  DetectorRig q(strict);
  for (int i = 0; i < 15; ++i) {
    std::vector<Descriptor> pirfs = {Axis(20 + 2 * i), Axis(21 + 2 * i)};
    if (i == 7) {
      for (int k = 0; k < 10; ++k) pirfs.push_back(Axis(k));
    }
    q.AddLocation(i, pirfs);
  }
  FrameResult fq;
  q.detector.Steps24(q.detector.Step1(100, mt.data(), 10, q.map, &q.v), q.map, &fq);
  CHECK(fq.reason == Reason::kRejectedByTau2);
  CHECK(fq.candidate_location == 7);
  CHECK(fq.score == Approx(8.8564402));
}

TEST_CASE("InlierZoom: median distance ratio of the inliers, whatever the model") {
  // A grid of 25 points; the query sees it twice as large (and shifted),
  // except for three outliers flagged as such and one gross mismatch
  // flagged as an inlier, which the median must shrug off.
  PointPair pairs[30];
  std::uint8_t inliers[30] = {};
  int n = 0;
  for (int r = 0; r < 5; ++r) {
    for (int c = 0; c < 5; ++c) {
      const float x = 40.f * static_cast<float>(c), y = 40.f * static_cast<float>(r);
      pairs[n] = PointPair{2.f * x + 11.f, 2.f * y - 3.f, x, y};
      inliers[n++] = 1;
    }
  }
  pairs[n] = PointPair{5000.f, 5000.f, 1.f, 1.f};
  inliers[n++] = 1;
  for (int k = 0; k < 3; ++k) {
    pairs[n] = PointPair{9000.f * static_cast<float>(k + 1), 0.f, 0.f, 0.f};
    inliers[n++] = 0;
  }
  float logs[kMaxPirfsPerImageCap * LoopDetector::kZoomPartners];
  CHECK(LoopDetector::InlierZoom(pairs, inliers, n, logs) == doctest::Approx(2.0).epsilon(0.02));
  // The other way round: the stored view is the larger one.
  for (int k = 0; k < n; ++k) {
    pairs[k] = PointPair{pairs[k].x2, pairs[k].y2, pairs[k].x1, pairs[k].y1};
  }
  CHECK(LoopDetector::InlierZoom(pairs, inliers, n, logs) == doctest::Approx(0.5).epsilon(0.02));
  // A pure shift (a camera turning a little) keeps the size.
  for (int k = 0; k < 25; ++k) pairs[k] = PointPair{pairs[k].x1 + 90.f, pairs[k].y1, pairs[k].x1, pairs[k].y1};
  CHECK(LoopDetector::InlierZoom(pairs, inliers, 25, logs) == doctest::Approx(1.0));
  // Too few usable pairs: no measurement rather than a guess. Four
  // inliers give 4 pairs (< kZoomMinPairs); points closer than
  // kZoomMinPx are left out.
  CHECK(LoopDetector::InlierZoom(pairs, inliers, 4, logs) == 0.0);
  PointPair close[12];
  std::uint8_t all[12];
  for (int k = 0; k < 12; ++k) {
    close[k] = PointPair{0.5f * static_cast<float>(k), 0.f, 0.5f * static_cast<float>(k), 0.f};
    all[k] = 1;
  }
  CHECK(LoopDetector::InlierZoom(close, all, 12, logs) == 0.0);
  const std::uint8_t none[30] = {};
  CHECK(LoopDetector::InlierZoom(pairs, none, n, logs) == 0.0);
}

TEST_CASE("InlierShift: median move of the inliers, outliers and mismatches aside") {
  // 21 inliers moved 30 px right and 40 px down (50 px), two gross
  // mismatches flagged as inliers, which the median must shrug off, and
  // outliers flagged as such, which do not count.
  PointPair pairs[30];
  std::uint8_t inliers[30] = {};
  int n = 0;
  for (int k = 0; k < 21; ++k) {
    const float x = 10.f * static_cast<float>(k), y = 5.f * static_cast<float>(k);
    pairs[n] = PointPair{x + 30.f, y + 40.f, x, y};
    inliers[n++] = 1;
  }
  pairs[n] = PointPair{600.f, 0.f, 0.f, 0.f};
  inliers[n++] = 1;
  pairs[n] = PointPair{0.f, 400.f, 0.f, 0.f};
  inliers[n++] = 1;
  for (int k = 0; k < 5; ++k) {
    pairs[n] = PointPair{900.f, 900.f, 0.f, 0.f};
    inliers[n++] = 0;
  }
  float scratch[kMaxPirfsPerImageCap];
  CHECK(LoopDetector::InlierShift(pairs, inliers, n, scratch) == doctest::Approx(50.0));
  // The views the other way round move as far.
  for (int k = 0; k < n; ++k) {
    pairs[k] = PointPair{pairs[k].x2, pairs[k].y2, pairs[k].x1, pairs[k].y1};
  }
  CHECK(LoopDetector::InlierShift(pairs, inliers, n, scratch) == doctest::Approx(50.0));
  // No inliers: nothing to measure.
  const std::uint8_t none[30] = {};
  CHECK(LoopDetector::InlierShift(pairs, none, n, scratch) == 0.0);
  CHECK(LoopDetector::InlierShift(pairs, inliers, 0, scratch) == 0.0);
}

TEST_CASE("InlierZoom spread: even for a scaled view, wide for an oblique one") {
  // The 5 x 5 grid seen twice as large: every distance ratio is 2, so the
  // 10-90 % range of their logs is 0. Seen through a strong projective map
  // (a facade square-on in the stored view, obliquely in the query: its
  // near side enlarged, its far side shrunk), the ratios spread although
  // their median stays near 1.
  PointPair pairs[25];
  std::uint8_t inliers[25];
  float logs[kMaxPirfsPerImageCap * LoopDetector::kZoomPartners];
  double spread = -1.0;
  for (int k = 0; k < 25; ++k) {
    const float x = 40.f * static_cast<float>(k % 5), y = 40.f * static_cast<float>(k / 5);
    pairs[k] = PointPair{2.f * x + 11.f, 2.f * y - 3.f, x, y};
    inliers[k] = 1;
  }
  CHECK(LoopDetector::InlierZoom(pairs, inliers, 25, logs, &spread) ==
        doctest::Approx(2.0).epsilon(0.001));
  CHECK(spread == doctest::Approx(0.0).epsilon(1e-4));
  for (int k = 0; k < 25; ++k) {
    // x' = H x with H = [1.6 0 0; 0 1.6 0; 0.006 0 1]: w grows from 1 to
    // 1.96 across the grid, the local scale from 1.6 to about 0.4.
    const float x = pairs[k].x2, y = pairs[k].y2, w = 1.f + 0.006f * x;
    pairs[k] = PointPair{1.6f * x / w, 1.6f * y / w, x, y};
  }
  const double zoom = LoopDetector::InlierZoom(pairs, inliers, 25, logs, &spread);
  CHECK(zoom > 0.6);
  CHECK(zoom < 1.2);
  CHECK(spread > 0.5);
  // Too few pairs: no zoom, and no spread either.
  spread = -1.0;
  CHECK(LoopDetector::InlierZoom(pairs, inliers, 4, logs, &spread) == 0.0);
  CHECK(spread == 0.0);
}

TEST_CASE("Names of decisions, reasons and store outcomes") {
  CHECK(std::string(DecisionName(Decision::kNewPlace)) == "new_place");
  CHECK(std::string(DecisionName(Decision::kLoopClosure)) == "loop_closure");
  CHECK(std::string(DecisionName(Decision::kBadImage)) == "bad_image");
  CHECK(std::string(ReasonName(Reason::kAccepted)) == "accepted");
  CHECK(std::string(ReasonName(Reason::kNotEnoughPirfs)) == "not_enough_pirfs");
  CHECK(std::string(ReasonName(Reason::kNoCandidates)) == "no_candidates");
  CHECK(std::string(ReasonName(Reason::kVirtualWon)) == "virtual_won");
  CHECK(std::string(ReasonName(Reason::kBelowTau1)) == "below_tau1");
  CHECK(std::string(ReasonName(Reason::kRejectedByTau2)) == "rejected_by_tau2");
  CHECK(std::string(ReasonName(Reason::kFeatureError)) == "feature_error");
  CHECK(std::string(StoreOutcomeName(StoreOutcome::kAdded)) == "added");
  CHECK(std::string(StoreOutcomeName(StoreOutcome::kDiscarded)) == "discarded");
  CHECK(std::string(StoreOutcomeName(StoreOutcome::kNotStored)) == "not_stored");
  CHECK(std::string(StoreOutcomeName(StoreOutcome::kStoreFull)) == "store_full");
}

}  // namespace
}  // namespace pirfnav
