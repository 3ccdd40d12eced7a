// PirfNav end to end on synthetic descriptors: Init (heap and caller
// buffer), argument checks, and the decision / reason / store outcome of
// every kind of frame.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include "pirfnav/pirf/frame_window.h"  // sizeof(WindowFrame): the Budget test
#include "pirfnav/pirfnav.h"
#include "test_util.h"

namespace pirfnav {
namespace {

TEST_CASE("Budget: hand-computed byte counts") {
  // The capacities the arithmetic below uses (the thesis-sized defaults,
  // with 1500 keypoints), pinned so the numbers do not follow tuning.
  Config c;
  c.max_keypoints = 1500;
  c.window_max = 5;
  c.max_locations = 4000;
  c.max_stored_pirfs = 120000;
  c.virtual_capacity = 3000;
  c.max_pirfs_per_image = 150;
  c.forget_policy = 3;
  Result<MemoryBudget> b = PirfNav::Budget(c);
  REQUIRE(b.ok());
  // Every Take pads by 64 in the sizing pass.
  // window: 5 WindowFrame = 5 x 40 B + 64 on a 64-bit target (four
  //   pointers and two ints; 24 B on 32-bit Arm: the one pointer-sized
  //   part of the budget);
  //   per slot (1500 features): descriptors 768000 + 64, match_prev
  //   6000 + 64, match_cos 6000 + 64, chain_len 1500 + 64 = 781756;
  //   264 + 5 * 781756 = 3909044 on 64-bit.
  const std::size_t frames_bytes = 5 * sizeof(WindowFrame) + 64;
  const std::size_t window = frames_bytes + 5 * 781756u;
  if (sizeof(void*) == 8) CHECK(window == 3909044u);
  CHECK(b.value().window == window);
  // map: Location (16 B) x 4000 = 64000 + 64, group_begin 4001 x 4 = 16004
  //   + 64, ordinals 4000 x 4 = 16000 + 64, scores 120000 x 2 = 240000 + 64,
  //   keypoint positions 120000 x 4 = 480000 + 64,
  //   PIRFs 120000 x 512 = 61440000 + 64 -> 62256388, reported as
  //   locations = 4000 x (16 + 4 + 4) + 4 = 96004 and pirf_store = the rest.
  CHECK(b.value().locations == 96004u);
  CHECK(b.value().pirf_store == 62256388u - 96004u);
  // M_0: 3000 x 512 + 64, 3000 x 4 + 64 (source frames), 3000 x 4 + 64
  //   (store ids), 3000 x 1 + 64 = 1563256.
  CHECK(b.value().virtual_location == 1563256u);
  // scratch: search (160 x 256 floats = 163840 + 64; 160 NearestTwo x 12 =
  //   1920 + 64) = 165888; extractor candidates 1500 x 8 + 64 = 12064;
  //   detector: matched bits 4000 x 3 x 8 + 64 = 96064, match_count 16064,
  //   matched store ids 9600 x 4 + 64 = 38464 and their PIRFs of M_t
  //   9600 + 64 = 9664, 4 x (4000 doubles + 64) = 128256, its own search
  //   165888, geometry: 150 point pairs x 16 + 64 = 2464, the zoom's log
  //   ratios 150 x 8 floats + 64 = 4864 and the verifier's scratch (4 masks
  //   4 x (150 + 64), points 150 x 4 doubles + 64, two index lists
  //   2 x (600 + 64)) = 7048 -> 468776; M_t 150 x 512 + 64 =
  //   76864; I_t's keypoint positions 1500 x 8 + 64 = 12064, M_t's feature
  //   indices 600 + 64, positions 1200 + 64 and stored positions 600 + 64
  //   = 2592; the keypoint matcher of the verification sets (500 query
  //   keypoints against sets of 150): widened queries 500 x 256 + 64 =
  //   128064, a block of dots 16 x 500 x 4 + 64 = 32064, per query three
  //   ints 3 x (2000 + 64) = 6192, per set keypoint two 2 x (600 + 64) =
  //   1328 -> 167648; the zoom bracket's fits 8 x 176 + 64 = 1472; a raw
  //   query's model 150 x 512 + 64 = 76864 and positions 150 x 8 + 64 =
  //   1264 (bad_image_query, thin_query_pirfs) -> 78128. Total
  //   985496 without forgetting (forget_policy 0). Forgetting
  //   (policy 3, the default): PIRF marks 120000 bits = 1876 words x 8 =
  //   15008 + 64, location marks 4000 + 64, id map 120000 x 4 = 480000 + 64,
  //   location order 4000 x 4 = 16000 + 64 = 515264, reported apart.
  CHECK(b.value().scratch == 985496u);
  CHECK(b.value().forgetting == 515264u);
  // Verification sets (geom_keypoint_store 150000 keypoints): offsets 4001
  //   x 4 + 64 = 16068, codes 150000 x 128 + 64 = 19200064, positions
  //   150000 x 4 + 64 = 600064, MakeRoom's order 4000 x 4 + 64 = 16064,
  //   second views' counts 4000 x 2 + 64 = 8064 and frames 4000 x 4 + 64 =
  //   16064, the held view (150 keypoints) 150 x 128 + 64 = 19264 and
  //   150 x 4 + 64 = 664 -> 19876316.
  CHECK(b.value().verification_sets == 19876316u);
  CHECK(b.value().total ==
        window + 62256388u + 19876316u + 1563256u + 515264u + 985496u);
  c.forget_policy = 0;
  Result<MemoryBudget> none = PirfNav::Budget(c);
  REQUIRE(none.ok());
  CHECK(none.value().forgetting == 0u);
  CHECK(none.value().scratch == 985496u);
  CHECK(none.value().total == b.value().total - 515264u);
  CHECK(b.value().window + b.value().locations + b.value().pirf_store +
            b.value().verification_sets + b.value().virtual_location +
            b.value().forgetting + b.value().scratch ==
        b.value().total);

  Config bad;
  bad.omega = -1;
  Result<MemoryBudget> e = PirfNav::Budget(bad);
  CHECK(e.status().code() == StatusCode::kInvalidArgument);
}

TEST_CASE("Init with a caller buffer of exactly Budget().total bytes, one less fails") {
  const Config c;
  Result<MemoryBudget> b = PirfNav::Budget(c);
  REQUIRE(b.ok());
  const std::size_t total = b.value().total;
  // Over-allocate so we can hand in a deliberately misaligned start.
  std::vector<unsigned char> storage(total + 64);
  for (std::size_t offset : {std::size_t{0}, std::size_t{1}, std::size_t{37}}) {
    CAPTURE(offset);
    PirfNav nav;
    const Status s = nav.Init(c, storage.data() + offset, total);
    REQUIRE(s.ok());
    CHECK(nav.budget().total == total);
    // It works: a frame goes through.
    FrameResult r;
    const Descriptor d = test::Axis(0);
    const ImagePoint p{10.f, 10.f};
    CHECK(nav.ProcessFrame(0, &d, &p, 1, &r).ok());
    CHECK(r.decision == Decision::kBadImage);
  }
  PirfNav nav;
  const Status s = nav.Init(c, storage.data(), total - 1);
  CHECK(s.code() == StatusCode::kResourceExhausted);
  FrameResult r;
  CHECK(nav.ProcessFrame(0, nullptr, 0, &r).code() == StatusCode::kFailedPrecondition);

  Config bad;
  bad.tau1 = -1.0;
  PirfNav nav2;
  const Status sb = nav2.Init(bad, storage.data(), total);
  CHECK(sb.code() == StatusCode::kInvalidArgument);
  CHECK(std::string(sb.message()).find("config.tau1") != std::string::npos);
  PirfNav nav3;
  CHECK(nav3.Init(c, nullptr, total).code() == StatusCode::kInvalidArgument);
}

TEST_CASE("ProcessFrame argument checks") {
  Config c;
  c.max_keypoints = 16;
  c.max_locations = 8;
  c.max_stored_pirfs = 1000;
  PirfNav nav;
  FrameResult r;
  CHECK(nav.ProcessFrame(0, nullptr, 0, &r).code() == StatusCode::kFailedPrecondition);
  REQUIRE(nav.Init(c).ok());
  CHECK(nav.ProcessFrame(5, nullptr, 0, &r).ok());
  CHECK(r.frame == 5);
  CHECK(nav.ProcessFrame(5, nullptr, 0, &r).code() == StatusCode::kInvalidArgument);
  CHECK(nav.ProcessFrame(4, nullptr, 0, &r).code() == StatusCode::kInvalidArgument);
  CHECK(nav.ProcessFrame(6, nullptr, 1, &r).code() == StatusCode::kInvalidArgument);
  const Descriptor d = test::Axis(0);
  CHECK(nav.ProcessFrame(6, &d, -1, &r).code() == StatusCode::kInvalidArgument);
  CHECK(nav.frames_processed() == 1);  // rejected calls are not frames
  // More descriptors than max_keypoints: the extra ones are ignored.
  std::vector<Descriptor> many(40);
  std::vector<ImagePoint> at(40);
  for (int i = 0; i < 40; ++i) many[i] = test::Axis(i);
  CHECK(nav.ProcessFrame(7, many.data(), at.data(), 40, &r).ok());
  CHECK(r.n_keypoints == 16);
}

// The synthetic route of test_util.h: 60 features per frame, shifted by 6
// per frame (a feature is seen in 10 consecutive frames), a loop of 60
// positions. Frame t of a lap sees features [6t, 6t + 60) mod 360.
//  - frame 0: all chains have length 1 -> bad image.
//  - frame 1: 54 chains of 2 -> w shrinks to 2: 54 PIRFs.
//  - frame >= 2: 48 chains of >= 3 at w = 3 (in [10, 100]).
//  - frames 1..11: no location is older than E = 10 frames -> no candidates.
//  - lap 2 (frames 60..119) revisits lap 1.
struct RunLog {
  std::vector<FrameResult> results;
  std::vector<int> n_locations;
};

// The thesis's decision alone (steps 1-4): geometric verification is
// tested below with positions.
Config RouteConfig() {
  Config c;
  c.max_keypoints = 256;
  c.max_locations = 500;
  c.max_stored_pirfs = 30000;
  c.geom_verify = false;
  return c;
}

// How RunRoute gives keypoint positions to the core.
// kTrack: as kRoute, but on lap 2 every frame other than an anchor (lap-2
// positions 2, 22 and 42) knows the position of only its first kTrackTrue
// features (the rest NaN, which verification drops): too few inliers for
// the full test, enough for a continuation of the track.
enum class Positions { kNone, kRoute, kScrambled, kTrack, kTurned, kFaded, kBetween, kBeyond };
constexpr int kTrackTrue = 10;
// kFaded: as kRoute, but on lap 2 every frame other than an anchor (lap-2
// positions 0-2 of every 20, so the anchor's chains are clean too) sees its
// features with kFadedSigma of noise (lap 1: Route::sigma). With a strict
// step-1 ratio (match_theta 0.16, set by the test) the faded PIRFs match
// nothing in step 1 while the anchors' do; the keypoint matching's looser
// Lowe ratio (geom_keypoint_ratio 0.8) still pairs the frame's own
// keypoints with the location's set: what a revisit past trees and parked
// cars looks like to the two.
constexpr float kFadedSigma = 0.045f;
// kTurned: lap 2 sees each feature this far right of where lap 1 saw it
// (of a 640 px frame): the same facade from a camera turned so that what
// both views share has moved nearly half across the frame.
constexpr float kTurnedPx = 295.f;
// kBetween: lap 1 sees the wall alternately from two distances (odd
// frames at half the scale of even ones, about the view's centre: a step
// that zooms by 2), lap 2 from half-way between them (scale 1/sqrt 2): a
// lap-2 frame sees its odd neighbour's picture larger and its even one's
// smaller, each by sqrt 2, beyond the zoom limit (1.25) of both.
// kBeyond: lap 2 at 1 / (2 sqrt 2), smaller than both by sqrt 2 or more.
float ZoomOf(Positions positions, int t, int lap) {
  if (positions != Positions::kBetween && positions != Positions::kBeyond) return 1.f;
  if (t < lap) return t % 2 == 1 ? 0.5f : 1.f;
  const float between = 0.70710678f;
  return positions == Positions::kBetween ? between : 0.5f * between;
}

// image_width: what ProcessFrame is told (0: the core takes the span of the
// frame's keypoints, 590 px on the route).
RunLog RunRoute(PirfNav* nav, int frames, int first_frame = 0,
                Positions positions = Positions::kNone, float image_width = 640.f) {
  test::Route route;
  RunLog log;
  std::vector<Descriptor> d(route.per_frame);
  std::vector<ImagePoint> p(route.per_frame);
  Rng scramble(77);
  for (int t = first_frame; t < first_frame + frames; ++t) {
    const bool faded = positions == Positions::kFaded && t >= route.length() &&
                       (t - route.length()) % 20 > 2;
    test::Route view = route;
    if (faded) view.sigma = kFadedSigma;
    view.Frame(t % route.length(), 1000u + static_cast<std::uint64_t>(t), d.data());
    route.Points(t % route.length(), 1000u + static_cast<std::uint64_t>(t), p.data());
    if (positions == Positions::kScrambled) {
      // Same features, but where they lie is unrelated from frame to frame:
      // what a repeated texture elsewhere looks like to step 1.
      for (ImagePoint& q : p) {
        q = ImagePoint{static_cast<float>(scramble.Below(640)),
                       static_cast<float>(scramble.Below(480))};
      }
    }
    if (positions == Positions::kTrack && t >= route.length() &&
        (t - route.length()) % 20 != 2) {
      const float unknown = std::numeric_limits<float>::quiet_NaN();
      for (std::size_t i = kTrackTrue; i < p.size(); ++i) p[i] = ImagePoint{unknown, unknown};
    }
    if (positions == Positions::kTurned && t >= route.length()) {
      for (ImagePoint& q : p) q.x += kTurnedPx;
    }
    const float zoom = ZoomOf(positions, t, route.length());
    for (ImagePoint& q : p) q = ImagePoint{320.f + zoom * (q.x - 320.f), 240.f + zoom * (q.y - 240.f)};
    FrameResult r;
    // The route's camera is 640 px wide (WallPoints spans 590 of it).
    REQUIRE(nav->ProcessFrame(t, d.data(),
                              positions == Positions::kNone ? nullptr : p.data(),
                              route.per_frame, image_width, &r).ok());
    log.results.push_back(r);
    log.n_locations.push_back(nav->map().size());
  }
  return log;
}

// Route positions from frame b to frame a, on the 60-frame loop (frame 59
// is beside frame 0): in [-30, 30].
int RouteOffset(int a, int b) {
  int d = a % 60 - b % 60;
  if (d > 30) d -= 60;
  if (d < -30) d += 60;
  return d;
}

// Both laps of the route in a PirfNav of its own.
RunLog RunTwoLaps(const Config& config, Positions positions) {
  PirfNav nav;
  REQUIRE(nav.Init(config).ok());
  return RunRoute(&nav, 120, 0, positions);
}

TEST_CASE("PirfNav run: bad image, no candidates, rejections added, revisits accepted") {
  PirfNav nav;
  REQUIRE(nav.Init(RouteConfig()).ok());
  const RunLog log = RunRoute(&nav, 120);
  const auto& r = log.results;

  // Frame 0: the first frame is always a bad image; nothing stored.
  CHECK(r[0].decision == Decision::kBadImage);
  CHECK(r[0].reason == Reason::kNotEnoughPirfs);
  CHECK(r[0].store == StoreOutcome::kNotStored);
  CHECK(r[0].n_pirf == 0);
  CHECK(r[0].window == 2);
  CHECK(r[0].n_locations == 0);
  CHECK_FALSE(r[0].has_score);

  // Frame 1: 54 sequential matches, 54 PIRFs at w = 2.
  CHECK(r[1].n_sequential_matches == 54);
  CHECK(r[1].window == 2);
  CHECK(r[1].n_pirf == 54);
  // Frame 2 on: w = 3, 48 PIRFs.
  CHECK(r[2].window == 3);
  CHECK(r[2].n_pirf == 48);

  // Frames 1..11: new places with no candidates, each added.
  for (int t = 1; t <= 11; ++t) {
    CAPTURE(t);
    CHECK(r[t].decision == Decision::kNewPlace);
    CHECK(r[t].reason == Reason::kNoCandidates);
    CHECK(r[t].store == StoreOutcome::kAdded);
    CHECK(r[t].n_locations == t);
    CHECK(r[t].n_candidates == 0);
  }
  // Frame 12: location 0 (frame 1) is 11 > 10 frames old: one candidate.
  CHECK(r[12].n_candidates == 1);

  // Lap 1 before the loop closes (frames 12..45 share no feature with any
  // candidate): every ratio test fails on unrelated random directions, so
  // s_i = s_0 = 0 and M_0 wins the tie. Rejected, added, the map grows.
  for (int t = 12; t <= 45; ++t) {
    CAPTURE(t);
    CHECK(r[t].decision == Decision::kNewPlace);
    CHECK(r[t].reason == Reason::kVirtualWon);
    CHECK(r[t].best_step1_score == 0.0);
    CHECK(r[t].store == StoreOutcome::kAdded);
    CHECK(r[t].n_locations == t);
    CHECK(r[t].has_score);
  }

  // From here on every frame revisits: lap 1 closes on its own start
  // (position 54 sees features [324, 384) mod 360, which frame 1 saw), then
  // lap 2 replays it. An accepted frame discards M_t (the map stops
  // growing) and reports a location that shares PIRF features with it:
  // PIRFs of position p are features [6p, 6p + 48), so overlap means a
  // cyclic position distance < 8.
  int accepted = 0;
  for (int t = 46; t < 120; ++t) {
    CAPTURE(t);
    if (r[t].decision != Decision::kLoopClosure) {
      CHECK(t < 60);  // only possible before the map has the whole loop
      CHECK(r[t].store == StoreOutcome::kAdded);
      CHECK(log.n_locations[t] == log.n_locations[t - 1] + 1);
      continue;
    }
    ++accepted;
    CHECK(r[t].reason == Reason::kAccepted);
    CHECK(r[t].store == StoreOutcome::kDiscarded);
    CHECK(log.n_locations[t] == log.n_locations[t - 1]);
    CHECK(nav.map().location(r[t].matched_location).source_frame == r[t].matched_frame);
    const int d = std::abs(r[t].matched_frame - t % 60);
    CHECK(std::min(d, 60 - d) < 8);
    // Mid-lap 2, where the same position and both neighbours are stored,
    // the match is exactly the lap-1 frame at the same position.
    if (t >= 65 && t <= 105) CHECK(r[t].matched_frame == t - 60);
  }
  CHECK(accepted >= 60);  // all of lap 2 at least
  CHECK(r[119].n_locations == r[59].n_locations);
}

TEST_CASE("PirfNav run: a full store still decides every frame") {
  // Without forgetting (policy 0): the store stays as it is and every frame
  // still gets its decision. The policies are tests/forgetting's.
  Config c = RouteConfig();
  c.forget_policy = 0;
  c.max_locations = 20;
  PirfNav nav;
  REQUIRE(nav.Init(c).ok());
  const RunLog log = RunRoute(&nav, 120);
  const auto& r = log.results;
  for (int t = 1; t <= 20; ++t) CHECK(r[t].store == StoreOutcome::kAdded);
  CHECK(log.n_locations[20] == 20);
  int full = 0, accepted_while_full = 0;
  for (int t = 21; t < 120; ++t) {
    CAPTURE(t);
    CHECK(r[t].n_locations == 20);  // never grows past capacity
    CHECK(r[t].n_stored_pirfs == log.results[20].n_stored_pirfs);
    if (r[t].decision == Decision::kLoopClosure) {
      CHECK(r[t].store == StoreOutcome::kDiscarded);
      ++accepted_while_full;
    } else {
      CHECK(r[t].decision == Decision::kNewPlace);
      CHECK(r[t].store == StoreOutcome::kStoreFull);
      CHECK(r[t].reason != Reason::kAccepted);
      ++full;
    }
  }
  CHECK(full > 0);
  // Lap 2 positions 2..19 revisit stored locations: still recognised.
  CHECK(accepted_while_full >= 10);
  for (int t = 62; t < 80; ++t) CHECK(r[t].decision == Decision::kLoopClosure);

  // PIRF store full instead of the location records: 54 + 48 + 48 = 150
  // PIRFs after frames 1..3; max 160 refuses frame 4's 48.
  Config p = RouteConfig();
  p.forget_policy = 0;
  p.max_stored_pirfs = 160;
  PirfNav nav_p;
  REQUIRE(nav_p.Init(p).ok());
  const RunLog lp = RunRoute(&nav_p, 8);
  CHECK(lp.results[3].store == StoreOutcome::kAdded);
  CHECK(lp.results[3].n_stored_pirfs == 150u);
  CHECK(lp.results[4].store == StoreOutcome::kStoreFull);
  CHECK(lp.results[4].decision == Decision::kNewPlace);
  CHECK(lp.results[4].reason == Reason::kNoCandidates);
  CHECK(lp.results[4].n_stored_pirfs == 150u);
  CHECK(lp.results[7].n_locations == 3);
}

TEST_CASE("PirfNav: identical runs are identical, Reset forgets everything") {
  PirfNav a, b;
  REQUIRE(a.Init(RouteConfig()).ok());
  REQUIRE(b.Init(RouteConfig()).ok());
  const RunLog la = RunRoute(&a, 90);
  const RunLog lb = RunRoute(&b, 90);
  int diffs = 0;
  for (int t = 0; t < 90; ++t) {
    const FrameResult& x = la.results[t];
    const FrameResult& y = lb.results[t];
    if (x.decision != y.decision || x.reason != y.reason || x.store != y.store ||
        x.matched_frame != y.matched_frame || x.score != y.score ||
        x.n_pirf != y.n_pirf) {
      ++diffs;
    }
  }
  CHECK(diffs == 0);

  a.Reset();
  CHECK(a.map().size() == 0);
  CHECK(a.virtual_location().size() == 0);
  CHECK(a.frames_processed() == 0);
  CHECK(a.window().size() == 0);
  // Frame indices may start over, and the run replays exactly.
  const RunLog again = RunRoute(&a, 90);
  int diffs2 = 0;
  for (int t = 0; t < 90; ++t) {
    if (again.results[t].decision != la.results[t].decision ||
        again.results[t].score != la.results[t].score) {
      ++diffs2;
    }
  }
  CHECK(diffs2 == 0);
}

// Geometric verification in the decision (lib/pirfnav/geometry): the same
// route, with keypoint positions that one camera motion explains.
// Verification on step 1's PIRF matches (geom_keypoints 0, no verification
// sets): the formulas below are those of PIRF fits; the sets have their own
// cases further down.
Config GeometryRouteConfig() {
  Config c = RouteConfig();
  c.geom_verify = true;
  c.geom_keypoints = 0;
  return c;
}

// The route through a fresh nav with geometry on.
RunLog RunGeometryRoute(PirfNav* nav, int frames, Positions positions) {
  REQUIRE(nav->Init(GeometryRouteConfig()).ok());
  return RunRoute(nav, frames, 0, positions);
}

TEST_CASE("PirfNav run with geometry: revisits verified and accepted with their inliers") {
  const Config c = GeometryRouteConfig();
  PirfNav nav;
  const RunLog log = RunGeometryRoute(&nav, 120, Positions::kRoute);
  const auto& r = log.results;
  int accepted = 0;
  for (int t = 60; t < 120; ++t) {
    CAPTURE(t);
    if (r[t].decision != Decision::kLoopClosure) continue;
    ++accepted;
    CHECK(r[t].verified);
    CHECK(r[t].geom_inliers >= c.geom_min_inliers);
    CHECK(r[t].geom_inliers <= r[t].geom_correspondences);
    CHECK(r[t].geom_model != GeometryModel::kNone);
    // The reported location is the candidate, and the score is its inliers.
    CHECK(r[t].candidate_location == r[t].matched_location);
    CHECK(r[t].candidate_frame == r[t].matched_frame);
    CHECK(r[t].geom_share == doctest::Approx(static_cast<double>(r[t].geom_inliers) / r[t].n_pirf));
    // Every margin is 1 at its threshold, the score the weakest of them.
    double expected = std::min(static_cast<double>(r[t].geom_inliers) / c.geom_min_inliers,
                               r[t].geom_share / c.geom_min_share);
    // The view limits, zoom and shift, bound every closure's margin.
    double view = std::numeric_limits<double>::infinity();
    if (r[t].geom_zoom > 0.0 && r[t].geom_zoom != 1.0) {
      view = std::log(c.geom_max_zoom) / std::fabs(std::log(r[t].geom_zoom));
    }
    CHECK(r[t].geom_shift > 0.0);  // positions and a view width are known
    view = std::min(view, c.geom_max_shift / r[t].geom_shift);
    expected = std::min(expected, view);
    // On the track (it continues the previous frame's closure) the
    // continuation's margin counts too: inliers against the track's bar,
    // the view limits as for any closure.
    if (r[t].geom_on_track) {
      const double track = static_cast<double>(r[t].geom_inliers) / c.geom_track_min_inliers;
      expected = std::max(expected, std::min(track, view));
    }
    CHECK(r[t].score == doctest::Approx(expected));
    if (r[t].geom_zoom > 0.0) {  // 0: too few pairs to measure
      CHECK(r[t].geom_zoom * c.geom_max_zoom >= 1.0);
      CHECK(r[t].geom_zoom <= c.geom_max_zoom);
    }
    CHECK(r[t].geom_shift <= c.geom_max_shift);
    CHECK(r[t].score >= 1.0);
    CHECK(r[t].in_sweep);
    const int d = std::abs(r[t].matched_frame - t % 60);
    CHECK(std::min(d, 60 - d) < 8);
  }
  CHECK(accepted >= 55);  // lap 2, as without geometry
  // Frames rejected before verification never ran it.
  for (int t = 12; t <= 45; ++t) {
    CHECK_FALSE(r[t].verified);
    CHECK(r[t].geom_locations == 0);
  }
}

TEST_CASE("PirfNav run with verification sets: revisits fitted on the frame's own keypoints") {
  // The default geometry: every location keeps its frame's keypoints, and a
  // revisit is verified on matches of its own keypoints with that set.
  Config c = RouteConfig();
  c.geom_verify = true;
  REQUIRE(c.geom_keypoints >= 60);  // a whole route frame fits a set
  PirfNav nav;
  REQUIRE(nav.Init(c).ok());
  const RunLog log = RunRoute(&nav, 120, 0, Positions::kRoute);
  const auto& r = log.results;
  // Every location made on lap 1 (frames with positions) has its set; the
  // one made right after a bad image (frame 0: no window yet) also has
  // that frame's keypoints, as its second view.
  int with_set = 0;
  for (int t = 0; t < 60; ++t) {
    CAPTURE(t);
    if (r[t].decision == Decision::kBadImage) CHECK(r[t].held_keypoints == 60);
    if (r[t].store != StoreOutcome::kAdded) continue;
    const int held = t > 0 && r[t - 1].decision == Decision::kBadImage ? 60 : 0;
    CHECK(r[t].set_keypoints == 60 + held);
    ++with_set;
  }
  REQUIRE(r[0].decision == Decision::kBadImage);
  CHECK(nav.map().sets().second_frame(0) == 0);
  CHECK(with_set >= 40);
  CHECK(nav.map().sets().size() == nav.map().size());
  int accepted = 0;
  int second_views = 0;
  for (int t = 60; t < 120; ++t) {
    CAPTURE(t);
    if (r[t].decision != Decision::kLoopClosure) continue;
    ++accepted;
    CHECK(r[t].geom_keypoints);
    CHECK(r[t].geom_inliers >= c.geom_keypoint_min_inliers);
    // The share is of the smaller keypoint set matched (60 each side).
    CHECK(r[t].geom_share == doctest::Approx(r[t].geom_inliers / 60.0));
    // One wall seen square on: the views differ by a shift of 60 px per
    // frame between the query and the location's frame, which the
    // reported homography maps query -> stored.
    REQUIRE(r[t].geom_model == GeometryModel::kHomography);
    // The model is of the view that fitted: the location's own frame, or
    // (frame 0's place) the bad image before it.
    const double* h = r[t].geom_matrix;
    const int view = r[t].geom_model_frame;
    CHECK((view == r[t].matched_frame || view == nav.map().sets().second_frame(
                                                     r[t].matched_location)));
    if (view != r[t].matched_frame) ++second_views;
    const int d = RouteOffset(t, view);
    CHECK(h[0] == doctest::Approx(1.0).epsilon(0.01));
    CHECK(h[4] == doctest::Approx(1.0).epsilon(0.01));
    CHECK(h[8] == 1.0);
    CHECK(std::fabs(h[2] - 60.0 * d) < 2.0);
    CHECK(std::fabs(h[5]) < 2.0);
  }
  CHECK(accepted >= 55);
  CHECK(second_views >= 1);  // frame 0's view is the better fit near it
  // geom_keypoints 0: the same run verifies step 1's PIRF matches again.
  Config pirfs = c;
  pirfs.geom_keypoints = 0;
  PirfNav nav0;
  REQUIRE(nav0.Init(pirfs).ok());
  CHECK(nav0.budget().verification_sets == 0u);
  const RunLog log0 = RunRoute(&nav0, 120, 0, Positions::kRoute);
  for (int t = 60; t < 120; ++t) {
    CHECK_FALSE(log0.results[t].geom_keypoints);
    CHECK(log0.results[t].set_keypoints == 0);
  }
  // geom_bad_image_views off: no view is held, every set has one.
  Config one = c;
  one.geom_bad_image_views = false;
  PirfNav nav1;
  REQUIRE(nav1.Init(one).ok());
  CHECK(nav1.budget().verification_sets < nav.budget().verification_sets);
  const RunLog log1 = RunRoute(&nav1, 120, 0, Positions::kRoute);
  CHECK(log1.results[0].held_keypoints == 0);
  for (int t = 0; t < 120; ++t) {
    const FrameResult& x = log1.results[t];
    if (x.store == StoreOutcome::kAdded) CHECK(x.set_keypoints == 60);
    if (x.decision == Decision::kLoopClosure) CHECK(x.geom_model_frame == x.matched_frame);
  }
  CHECK(nav1.map().sets().second_count(0) == 0);
}

TEST_CASE("PirfNav run with verification sets: a revisit between two views beyond the zoom limit") {
  // The default geometry (verification sets). Lap 1's step zooms by 2, so
  // a revisit half-way between two of its frames is sqrt 2 off both: the
  // zoom limit rejects every lap-2 frame, and the zoom bracket (the view
  // before seen larger, the next one smaller) accepts them.
  Config c = RouteConfig();
  c.geom_verify = true;
  REQUIRE(std::sqrt(2.0) > c.geom_max_zoom);
  REQUIRE(c.geom_zoom_bracket);
  const RunLog between = RunTwoLaps(c, Positions::kBetween);
  int accepted = 0;
  for (int t = 60; t < 120; ++t) {
    CAPTURE(t);
    const FrameResult& x = between.results[t];
    if (x.decision != Decision::kLoopClosure) continue;
    ++accepted;
    CHECK(x.geom_zoom_bracket);
    CHECK(x.score >= 1.0);
    // Seen sqrt 2 off either way; the report is one of the two views.
    CHECK(std::fabs(std::fabs(std::log(x.geom_zoom)) - 0.5 * std::log(2.0)) < 0.05);
    // Zoom places the query between two successive views; along the wall
    // (60 px a frame) the pair may be one further on, which the shift limit
    // bounds: 0.35 x 640 px is 3 frames of wall.
    const int d = RouteOffset(t, x.geom_model_frame);
    CHECK(std::abs(d) <= static_cast<int>(c.geom_max_shift * 640.0 / 60.0));
  }
  CHECK(accepted >= 50);
  // Without the bracket: the zoom limit turns every one of them away.
  Config off = c;
  off.geom_zoom_bracket = false;
  const RunLog limited = RunTwoLaps(off, Positions::kBetween);
  // (Lap 2's rejected frames become places of lap 2's own scale, which its
  // last frames, beside its first on the loop, revisit at zoom 1.)
  auto to_lap1 = [](const FrameResult& x) {
    return x.decision == Decision::kLoopClosure && x.matched_frame < 60;
  };
  for (int t = 60; t < 120; ++t) {
    CAPTURE(t);
    CHECK_FALSE(to_lap1(limited.results[t]));
    CHECK_FALSE(limited.results[t].geom_zoom_bracket);
  }
  // Beyond both views (smaller than either): no bracket, nothing accepted.
  const RunLog beyond = RunTwoLaps(c, Positions::kBeyond);
  for (int t = 60; t < 120; ++t) {
    CAPTURE(t);
    CHECK_FALSE(to_lap1(beyond.results[t]));
    CHECK_FALSE(beyond.results[t].geom_zoom_bracket);
  }
}

TEST_CASE("PirfNav run with verification keypoints given apart: sets and queries are those") {
  // What the feature stage passes for a frame wider than
  // geom_feature_max_width: verification's keypoints from a detection of
  // their own. Here the first 40 of each frame's own (strongest first),
  // so every set holds 40, and the revisits still verify on them.
  Config c = RouteConfig();
  c.geom_verify = true;
  constexpr int kApart = 40;
  PirfNav nav;
  REQUIRE(nav.Init(c).ok());
  test::Route route;
  std::vector<Descriptor> d(static_cast<std::size_t>(route.per_frame));
  std::vector<ImagePoint> p(d.size());
  int added = 0, closed = 0, on_pirfs = 0;
  for (int t = 0; t < 120; ++t) {
    CAPTURE(t);
    route.Frame(t % route.length(), 1000u + static_cast<std::uint64_t>(t), d.data());
    route.Points(t % route.length(), 1000u + static_cast<std::uint64_t>(t), p.data());
    // Frame 31: a detection of their own that found nothing (a blank wide
    // frame) is given too, with no keypoint: its location has no set, and
    // it is not the frame's own keypoints instead.
    const KeypointView apart{d.data(), p.data(), t == 31 ? 0 : kApart};
    FrameResult r;
    if (t == 30) {
      // Verification keypoints without their descriptors or positions:
      // refused, nothing changed, the frame can be given again.
      const int size = nav.map().size();
      CHECK(nav.ProcessFrame(t, d.data(), p.data(), route.per_frame, 640.f,
                             KeypointView{nullptr, p.data(), kApart}, &r)
                .code() == StatusCode::kInvalidArgument);
      CHECK(nav.ProcessFrame(t, d.data(), p.data(), route.per_frame, 640.f,
                             KeypointView{d.data(), nullptr, kApart}, &r)
                .code() == StatusCode::kInvalidArgument);
      CHECK(nav.ProcessFrame(t, d.data(), p.data(), route.per_frame, 640.f,
                             KeypointView{d.data(), p.data(), -1}, &r)
                .code() == StatusCode::kInvalidArgument);
      CHECK(nav.map().size() == size);
    }
    REQUIRE(nav.ProcessFrame(t, d.data(), p.data(), route.per_frame, 640.f, apart, &r).ok());
    if (r.decision == Decision::kBadImage) CHECK(r.held_keypoints == kApart);
    if (r.store == StoreOutcome::kAdded) {
      ++added;
      const int held = t == 1 ? kApart : 0;  // frame 0's view (the first frame)
      CHECK(r.set_keypoints == (t == 31 ? 0 : kApart + held));
    }
    if (t == 31) CHECK(r.store == StoreOutcome::kAdded);
    if (t >= 60 && r.decision == Decision::kLoopClosure) {
      ++closed;
      if (r.matched_frame == 31) {
        // No set: verified on step 1's PIRF matches, as a location without one.
        ++on_pirfs;
        CHECK_FALSE(r.geom_keypoints);
      } else {
        CHECK(r.geom_keypoints);
        CHECK(r.geom_inliers <= kApart);
        CHECK(std::abs(RouteOffset(t, r.geom_model_frame)) < 8);
      }
    }
  }
  CHECK(added >= 40);
  CHECK(closed >= 55);
  CHECK(on_pirfs >= 1);
}

// A frame of the thin-frame test: `own` features of its own (world ids from
// 100000 + own_first, new to the map) at the left, then the rest of a lap-1
// route frame at route position `pos` (its features and wall positions from
// the 12th on), so the frame shares only its own with the frame before.
void ThinFrame(const test::Route& route, int own_first, int own, int pos, std::uint64_t seed,
               Descriptor* d, ImagePoint* p) {
  Rng noise(seed);
  std::vector<ImagePoint> wall(static_cast<std::size_t>(route.per_frame));
  route.Points(pos, seed, wall.data());
  for (int i = 0; i < route.per_frame; ++i) {
    const bool is_own = i < own;
    const int f = is_own ? 100000 + own_first + i : (pos * route.shift + i) % route.pool_size;
    const std::uint64_t id = static_cast<std::uint64_t>(f);
    d[i] = test::Observe(test::WorldFeature(route.world + id), route.sigma, &noise);
    p[i] = wall[static_cast<std::size_t>(i)];
  }
}

TEST_CASE("PirfNav run with verification sets: a thin frame closes on its raw keypoints") {
  // Lap 1 of the route, then a cut to a view of its own (a bad image), then
  // a frame that keeps 12 of that view's features (its only PIRFs: fewer
  // than thin_query_pirfs, more than n_pirf_min) and shows lap 1's wall at
  // position 30 with the rest. Its PIRFs match nothing stored; its raw
  // keypoints find and verify position 30's location.
  Config c = RouteConfig();
  c.geom_verify = true;
  constexpr int kOwn = 12;
  REQUIRE(kOwn >= c.n_pirf_min);
  REQUIRE(kOwn < c.thin_query_pirfs);
  auto run = [](const Config& config, int second_own_first, std::vector<FrameResult>* out,
                int* locations_before) {
    PirfNav nav;
    REQUIRE(nav.Init(config).ok());
    test::Route route;
    RunRoute(&nav, 60, 0, Positions::kRoute);
    std::vector<Descriptor> d(static_cast<std::size_t>(route.per_frame));
    std::vector<ImagePoint> p(d.size());
    // Frame 60: the view of its own, all new features (pos is unused: own
    // covers the frame).
    ThinFrame(route, 0, route.per_frame, 0, 60, d.data(), p.data());
    FrameResult r60, r61;
    REQUIRE(nav.ProcessFrame(60, d.data(), p.data(), route.per_frame, 640.f, &r60).ok());
    *locations_before = nav.map().size();
    // Frame 61: 12 of frame 60's features, then lap 1's position 30 (or,
    // with second_own_first >= 0, more features of its own: nothing known).
    ThinFrame(route, 0, kOwn, 30, 61, d.data(), p.data());
    if (second_own_first >= 0) {
      std::vector<Descriptor> extra(d.size());
      std::vector<ImagePoint> ep(d.size());
      ThinFrame(route, second_own_first, route.per_frame, 0, 62, extra.data(), ep.data());
      for (int i = kOwn; i < route.per_frame; ++i) d[i] = extra[i];
    }
    REQUIRE(nav.ProcessFrame(61, d.data(), p.data(), route.per_frame, 640.f, &r61).ok());
    *out = {r60, r61};
    out->push_back(FrameResult{});
    out->back().n_locations = nav.map().size();
    out->back().n_pirf = nav.map().location(nav.map().size() - 1).n_pirf;
  };
  std::vector<FrameResult> r;
  int before = 0;
  run(c, -1, &r, &before);
  CHECK(r[0].decision == Decision::kBadImage);
  const FrameResult& thin = r[1];
  CHECK(thin.n_pirf == kOwn);
  CHECK(thin.raw_query);
  REQUIRE(thin.decision == Decision::kLoopClosure);
  CHECK(thin.geom_keypoints);
  CHECK(thin.geom_inliers >= c.geom_keypoint_min_inliers);
  CHECK(std::abs(RouteOffset(thin.matched_frame, 30)) <= 2);
  CHECK(thin.store == StoreOutcome::kDiscarded);  // a closure's M_t is not stored
  CHECK(r[2].n_locations == before);
  // Off (thin_query_pirfs 0), or a bar at the frame's own PIRF count (not
  // fewer than it): the PIRFs' outcome, a new place of 12 PIRFs.
  for (int bar : {0, kOwn}) {
    CAPTURE(bar);
    Config off = c;
    off.thin_query_pirfs = bar;
    run(off, -1, &r, &before);
    CHECK_FALSE(r[1].raw_query);
    CHECK(r[1].decision == Decision::kNewPlace);
    CHECK(r[1].store == StoreOutcome::kAdded);
    CHECK(r[2].n_locations == before + 1);
  }
  // Raw keypoints that find nothing either: queried, then stored from its
  // PIRFs (the location holds the 12 PIRFs, not the raw keypoints), with
  // the raw query's reason kept apart.
  run(c, 1000, &r, &before);
  CHECK(r[1].raw_query);
  CHECK(r[1].decision == Decision::kNewPlace);
  CHECK(r[1].store == StoreOutcome::kAdded);
  CHECK(r[1].reason == r[1].steps_reason);
  CHECK(r[2].n_locations == before + 1);
  CHECK(r[2].n_pirf == kOwn);
}

TEST_CASE("PirfNav run with geometry: a view turned half a frame away is no revisit") {
  // The features are the revisited place's and their layout fits one
  // homography exactly (inliers, share and zoom all pass); only where the
  // shared part lies in the frame tells the views apart.
  // Only j' is verified: on this wall the turned view is nearly the
  // picture of places a few frames back (60 px of wall per frame), which
  // the neighbourhood would find (next test); here the limit alone is
  // judged.
  Config c = GeometryRouteConfig();
  c.geom_neighbours = 0;
  c.geom_top_matches = 0;
  REQUIRE(kTurnedPx / 640.f > c.geom_max_shift);
  PirfNav nav;
  REQUIRE(nav.Init(c).ok());
  const RunLog turned = RunRoute(&nav, 120, 0, Positions::kTurned);
  Config off = c;
  off.geom_max_shift = 0.0;
  PirfNav nav_off;
  REQUIRE(nav_off.Init(off).ok());
  const RunLog without = RunRoute(&nav_off, 120, 0, Positions::kTurned);
  // Without the image width the keypoints' span (590 px) stands in.
  PirfNav nav_span;
  REQUIRE(nav_span.Init(c).ok());
  const RunLog span = RunRoute(&nav_span, 120, 0, Positions::kTurned, 0.f);
  int verified = 0, accepted_without = 0;
  for (int t = 60; t < 120; ++t) {
    CAPTURE(t);
    const FrameResult& r = turned.results[static_cast<std::size_t>(t)];
    // Lap 2's own new places are seen the same way by its later frames.
    if (r.candidate_frame >= 60) continue;
    CHECK(r.decision != Decision::kLoopClosure);
    const FrameResult& q = span.results[static_cast<std::size_t>(t)];
    CHECK(q.decision != Decision::kLoopClosure);
    if (q.verified && q.geom_model != GeometryModel::kNone) {
      CHECK(q.geom_shift > c.geom_max_shift);
      // The same move in pixels, over the span instead of the width.
      if (q.candidate_location == r.candidate_location) {
        CHECK(q.geom_shift * 590.0 == doctest::Approx(r.geom_shift * 640.0).epsilon(0.01));
      }
    }
    if (r.verified && r.geom_model != GeometryModel::kNone) {
      ++verified;
      CHECK(r.reason == Reason::kRejectedByGeometry);
      CHECK(r.geom_inliers >= c.geom_min_inliers);
      CHECK(r.geom_shift > c.geom_max_shift);
      CHECK(r.score < 1.0);
    }
    accepted_without += without.results[static_cast<std::size_t>(t)].decision ==
                        Decision::kLoopClosure;
  }
  CHECK(verified >= 55);
  CHECK(accepted_without >= 55);  // the limit, nothing else, turned them away
}

TEST_CASE("PirfNav run with geometry: the neighbour whose view agrees is reported, not the one with most inliers") {
  // The turned lap 2 again, with the neighbourhood verified: the place
  // itself shares the most inliers but its view moved 295 px; a location
  // made b frames earlier sees the wall 60 b px on, so its picture lies
  // within the shift limit of the query's for b = 2..8 (those sharing 13
  // PIRFs or more: b <= 5). Judged by the acceptance test, one of those is
  // reported, never the place itself (the old rule, most inliers, reported
  // the place and rejected every frame).
  const Config c = GeometryRouteConfig();
  REQUIRE(c.geom_neighbours >= 2);
  PirfNav nav;
  const RunLog turned = RunGeometryRoute(&nav, 120, Positions::kTurned);
  int accepted = 0;
  for (int t = 60; t < 120; ++t) {
    CAPTURE(t);
    const FrameResult& r = turned.results[static_cast<std::size_t>(t)];
    if (r.decision != Decision::kLoopClosure) continue;
    ++accepted;
    CHECK(r.geom_shift <= c.geom_max_shift);
    CHECK(r.score >= 1.0);
    CHECK(r.matched_frame == r.candidate_frame);
    if (r.matched_frame < 60) {
      const int back = ((t % 60) - r.matched_frame + 60) % 60;
      CHECK(back >= 1);  // never the place the camera turned away from
      // Its picture is where the query sees it, within the limit.
      CHECK(std::fabs(kTurnedPx - 60.f * static_cast<float>(back)) <=
            c.geom_max_shift * 640.0 + 5.0);
    }
  }
  CHECK(accepted >= 40);
}

TEST_CASE("PirfNav run with geometry: the track carries a revisit past frames too weak to verify alone") {
  Config c = GeometryRouteConfig();
  c.geom_min_share = 0.0;  // inliers alone decide, to isolate the track
  REQUIRE(c.geom_track_ordinals > 0);
  REQUIRE(c.geom_track_min_inliers < kTrackTrue);
  REQUIRE(kTrackTrue < c.geom_min_inliers);
  auto run = [](const Config& config) { return RunTwoLaps(config, Positions::kTrack); };
  const RunLog on = run(c);
  Config off_config = c;
  off_config.geom_track_ordinals = 0;
  const RunLog off = run(off_config);
  int accepted_on = 0, accepted_off = 0, on_track = 0;
  for (int t = 60; t < 120; ++t) {
    CAPTURE(t);
    const FrameResult& r = on.results[static_cast<std::size_t>(t)];
    const FrameResult& q = off.results[static_cast<std::size_t>(t)];
    accepted_off += q.decision == Decision::kLoopClosure;
    CHECK_FALSE(q.geom_on_track);
    if (q.decision == Decision::kLoopClosure) CHECK(q.geom_inliers >= c.geom_min_inliers);
    if (r.decision != Decision::kLoopClosure) continue;
    ++accepted_on;
    const int d = std::abs(r.matched_frame - t % 60);
    CHECK(std::min(d, 60 - d) < 8);  // the right place
    CHECK(r.score >= 1.0);
    if (r.geom_inliers >= c.geom_min_inliers) continue;
    // Accepted below the full test's bar: only as a continuation of the
    // previous frame's closure, a few locations on.
    ++on_track;
    CHECK(r.geom_on_track);
    CHECK(r.geom_inliers >= c.geom_track_min_inliers);
    const FrameResult& before = on.results[static_cast<std::size_t>(t - 1)];
    REQUIRE(before.decision == Decision::kLoopClosure);
    // Nothing is forgotten here: location indices are the creation ordinals.
    CHECK(r.matched_location >= before.matched_location);
    CHECK(r.matched_location - before.matched_location <= c.geom_track_ordinals);
    // The route's views of the wall are the same size: the zoom is 1.
    CHECK(r.geom_zoom == doctest::Approx(1.0).epsilon(0.05));
    CHECK(r.score == doctest::Approx(static_cast<double>(r.geom_inliers) /
                                     c.geom_track_min_inliers));
  }
  MESSAGE("lap 2: " << accepted_on << " loop closures with the track (" << on_track
                    << " on it below the full bar), " << accepted_off << " without");
  // Without the track only the anchors (and frames that happen to keep
  // enough consistent positions) verify; with it the revisit carries on.
  CHECK(accepted_off <= 10);
  CHECK(on_track >= 30);
  CHECK(accepted_on >= accepted_off + 30);

  // A track starts only at a closure that passed the full test: with a bar
  // no anchor reaches (48 inliers), nothing is accepted, track or not.
  Config unreachable = c;
  unreachable.geom_min_inliers = 49;
  const RunLog none = run(unreachable);
  for (const FrameResult& r : none.results) {
    CAPTURE(r.frame);
    CHECK(r.decision != Decision::kLoopClosure);
    CHECK_FALSE(r.geom_on_track);
  }
}

TEST_CASE("PirfNav run with verification sets: the track verifies continuations that steps 1-4 reject") {
  Config c = RouteConfig();
  c.geom_verify = true;
  c.match_theta = 0.16;  // see kFaded
  REQUIRE(c.geom_track_verify);
  REQUIRE(c.geom_track_ordinals > 0);
  auto run = [](const Config& config) { return RunTwoLaps(config, Positions::kFaded); };
  const RunLog on = run(c);
  Config off_config = c;
  off_config.geom_track_verify = false;
  const RunLog off = run(off_config);
  int rescued = 0, accepted_off = 0;
  for (int t = 60; t < 120; ++t) {
    CAPTURE(t);
    const FrameResult& r = on.results[static_cast<std::size_t>(t)];
    const FrameResult& q = off.results[static_cast<std::size_t>(t)];
    // Without it, steps 1-4 have the last word but where they accept.
    if (q.steps_reason != Reason::kAccepted) {
      CHECK(q.decision != Decision::kLoopClosure);
      CHECK_FALSE(q.verified);
    }
    accepted_off += q.decision == Decision::kLoopClosure;
    if (r.decision != Decision::kLoopClosure || r.steps_reason == Reason::kAccepted) continue;
    // Closed on geometry alone: only as a continuation of the previous
    // frame's closure, on one of the next few locations, at the right place.
    ++rescued;
    CHECK(r.reason == Reason::kAccepted);
    CHECK(r.verified);
    CHECK(r.geom_on_track);
    CHECK(r.geom_keypoints);
    CHECK(r.score >= 1.0);
    CHECK(r.geom_inliers >= c.geom_keypoint_track_min_inliers);
    const FrameResult& before = on.results[static_cast<std::size_t>(t - 1)];
    REQUIRE(before.decision == Decision::kLoopClosure);
    CHECK(r.matched_location >= before.matched_location);
    CHECK(r.matched_location - before.matched_location <= c.geom_track_ordinals);
    const int d = std::abs(r.matched_frame - t % 60);
    CHECK(std::min(d, 60 - d) < 8);
  }
  MESSAGE("lap 2: " << rescued << " continuations closed on geometry alone, "
                    << accepted_off << " closures without the track's own verification");
  CHECK(rescued >= 30);
  // A track still starts only at a closure that steps 1-4 and the full test
  // accepted: with a full-test bar no anchor reaches (more inliers than a
  // frame has keypoints), nothing is accepted.
  Config never = c;
  never.geom_keypoint_min_inliers = 61;  // above a whole frame: no anchor passes
  const RunLog none = run(never);
  for (const FrameResult& r : none.results) {
    CAPTURE(r.frame);
    CHECK(r.decision != Decision::kLoopClosure);
  }
}

TEST_CASE("PirfNav run with verification sets: a track that stops keeping up stops vouching") {
  // Lap 2 runs along lap 1 to position 20, then the camera stands there:
  // one clean frame (a closure by the full test: the track's head), then
  // faded ones (kFaded's noise) that, once their PIRFs' chains hold faded
  // frames only (w = 3), only the track can close. Lap 1 made a location a
  // frame, so the head's span is 1 frame and the track vouches for it up
  // to 4 frames after it was reached.
  Config c = RouteConfig();
  c.geom_verify = true;
  c.match_theta = 0.16;  // see kFaded
  REQUIRE(c.geom_track_max_stay > 0.0);
  constexpr int kStand = 20, kClean = 1, kFadedFrames = 10;
  auto run = [&](const Config& config) {
    PirfNav nav;
    REQUIRE(nav.Init(config).ok());
    test::Route route;
    std::vector<Descriptor> d(route.per_frame);
    std::vector<ImagePoint> p(route.per_frame);
    std::vector<FrameResult> out;
    const int n = route.length() + kStand + kClean + kFadedFrames;
    for (int t = 0; t < n; ++t) {
      const int pos = t < route.length() + kStand ? t % route.length() : kStand;
      test::Route view = route;
      if (t >= route.length() + kStand + kClean) view.sigma = kFadedSigma;
      const auto seed = 1000u + static_cast<std::uint64_t>(t);
      view.Frame(pos, seed, d.data());
      route.Points(pos, seed, p.data());
      FrameResult r;
      REQUIRE(nav.ProcessFrame(t, d.data(), p.data(), route.per_frame, 640.f, &r).ok());
      out.push_back(r);
    }
    return out;
  };
  const std::vector<FrameResult> limited = run(c);
  Config unlimited_config = c;
  unlimited_config.geom_track_max_stay = 0.0;
  const std::vector<FrameResult> unlimited = run(unlimited_config);
  const int head = 60 + kStand;  // the first frame standing at the place
  REQUIRE(limited[head].decision == Decision::kLoopClosure);
  const int place = limited[head].matched_location;
  int kept = 0, rescued = 0, stopped = 0, kept_unlimited = 0;
  for (int t = head + kClean; t < head + kClean + kFadedFrames; ++t) {
    CAPTURE(t);
    const FrameResult& r = limited[static_cast<std::size_t>(t)];
    const FrameResult& u = unlimited[static_cast<std::size_t>(t)];
    const bool all_faded = t - head >= c.window_initial;
    if (all_faded) CHECK(r.steps_reason != Reason::kAccepted);  // only the track closes these
    if (u.decision == Decision::kLoopClosure) {
      ++kept_unlimited;
      CHECK(u.matched_location == place);
    }
    const bool within = t - head < c.geom_track_max_stay * 1;
    if (r.decision == Decision::kLoopClosure) {
      ++kept;
      rescued += r.steps_reason != Reason::kAccepted;
      CHECK(within);
      CHECK(r.matched_location == place);
      CHECK(r.geom_on_track);
    } else {
      ++stopped;
      CHECK_FALSE(within);
      CHECK_FALSE(r.geom_on_track);
    }
  }
  MESSAGE("standing: " << kept << " faded frames closed (" << rescued << " by the track alone), "
                       << stopped << " after the stay limit; " << kept_unlimited
                       << " without the limit");
  CHECK(rescued >= 1);
  CHECK(stopped >= kFadedFrames - 3);
  CHECK(kept_unlimited == kFadedFrames);
}

TEST_CASE("PirfNav run with geometry: matching features in unrelated places are rejected_by_geometry") {
  PirfNav nav;
  const RunLog log = RunGeometryRoute(&nav, 120, Positions::kScrambled);
  int verified = 0;
  for (const FrameResult& r : log.results) {
    CAPTURE(r.frame);
    CHECK(r.decision != Decision::kLoopClosure);
    if (r.verified) {
      ++verified;
      CHECK(r.reason == Reason::kRejectedByGeometry);
      CHECK(r.score < 1.0);
      CHECK(r.store == StoreOutcome::kAdded);  // a new place after all
    }
  }
  CHECK(verified >= 55);  // steps 1-4 accepted them, geometry vetoed
}

// Without keypoint positions nothing can be verified, so an embedder of
// the points-less overload would lose every loop closure while each call
// said Ok. The core refuses instead, naming the problem, and a refused
// call changes nothing: the same frame given again with its positions
// decides exactly what it would have decided without the refusals.
TEST_CASE("PirfNav with geometry but no positions: ProcessFrame refuses, changing nothing") {
  const Config c = GeometryRouteConfig();
  REQUIRE(c.geom_verify);
  PirfNav refused, plain;
  REQUIRE(refused.Init(c).ok());
  REQUIRE(plain.Init(c).ok());
  test::Route route;
  std::vector<Descriptor> d(route.per_frame);
  std::vector<ImagePoint> p(route.per_frame);
  int closures = 0;
  for (int t = 0; t < 120; ++t) {
    CAPTURE(t);
    route.Frame(t % route.length(), 1000u + static_cast<std::uint64_t>(t), d.data());
    route.Points(t % route.length(), 1000u + static_cast<std::uint64_t>(t), p.data());
    const int last = refused.last_frame();
    const int frames = refused.frames_processed();
    const int locations = refused.map().size();
    const std::uint32_t pirfs = refused.map().stored_pirfs();
    const int window = refused.window().size();
    for (int form = 0; form < 3; ++form) {
      CAPTURE(form);
      FrameResult r;
      r.frame = -77;  // a refused call leaves the caller's result alone
      const Status s =
          form == 0   ? refused.ProcessFrame(t, d.data(), route.per_frame, &r)
          : form == 1 ? refused.ProcessFrame(t, d.data(), nullptr, route.per_frame, &r)
                      : refused.ProcessFrame(t, d.data(), nullptr, route.per_frame, 640.f, &r);
      CHECK(s.code() == StatusCode::kInvalidArgument);
      CHECK(std::string(s.message()).find("geom_verify") != std::string::npos);
      CHECK(std::string(s.message()).find("positions") != std::string::npos);
      CHECK(r.frame == -77);
      CHECK(refused.last_frame() == last);
      CHECK(refused.frames_processed() == frames);
      CHECK(refused.map().size() == locations);
      CHECK(refused.map().stored_pirfs() == pirfs);
      CHECK(refused.window().size() == window);
    }
    FrameResult a, b;
    REQUIRE(refused.ProcessFrame(t, d.data(), p.data(), route.per_frame, 640.f, &a).ok());
    REQUIRE(plain.ProcessFrame(t, d.data(), p.data(), route.per_frame, 640.f, &b).ok());
    CHECK(a.decision == b.decision);
    CHECK(a.reason == b.reason);
    CHECK(a.matched_frame == b.matched_frame);
    CHECK(a.score == b.score);
    CHECK(a.store == b.store);
    CHECK(a.n_pirf == b.n_pirf);
    CHECK(a.geom_inliers == b.geom_inliers);
    closures += a.decision == Decision::kLoopClosure;
  }
  CHECK(closures >= 50);  // the revisits are closed, as with positions alone

  // A frame without keypoints needs no positions, and without geom_verify
  // the overload is what it always was.
  FrameResult r;
  CHECK(refused.ProcessFrame(120, nullptr, 0, &r).ok());
  Config off = c;
  off.geom_verify = false;
  PirfNav nav;
  REQUIRE(nav.Init(off).ok());
  CHECK(nav.ProcessFrame(0, d.data(), route.per_frame, &r).ok());
}

TEST_CASE("PirfNav run with geometry: the map keeps each PIRF's keypoint position") {
  PirfNav nav;
  RunGeometryRoute(&nav, 20, Positions::kRoute);
  // Location 0 is frame 1's model: 54 PIRFs whose keypoints are those of
  // frame 1 (route position 1) on the grid of test::Route::Points.
  REQUIRE(nav.map().size() > 0);
  const Location& loc = nav.map().location(0);
  REQUIRE(loc.source_frame == 1);
  test::Route route;
  std::vector<ImagePoint> p(route.per_frame);
  route.Points(1, 1001u, p.data());
  for (std::uint32_t id = loc.first_pirf; id < loc.first_pirf + loc.n_pirf; ++id) {
    const StoredPoint s = nav.map().points()[id];
    REQUIRE(s.known());
    const ImagePoint q = s.ToImage();
    bool found = false;
    for (const ImagePoint& k : p) {
      found = found || (std::fabs(k.x - q.x) <= 0.0625f && std::fabs(k.y - q.y) <= 0.0625f);
    }
    CHECK(found);
  }
}

}  // namespace
}  // namespace pirfnav
