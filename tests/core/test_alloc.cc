// Allocation accounting: the core's ProcessFrame must never touch the heap;
// the OpenCV SIFT step does, and this test measures and names it.
//
// This executable replaces, for the whole process (tests/alloc_count.h):
//  - malloc, calloc, realloc, aligned_alloc, posix_memalign, memalign,
//    valloc, pvalloc (forwarding to glibc's __libc_* entry points), so
//    allocations by Eigen, libstdc++, OpenCV and glibc itself are counted;
//  - every global operator new / delete (counted separately, then served
//    by the counted malloc).
// mallinfo2() (glibc >= 2.33) is a second, independent check: the bytes in
// use (uordblks + hblkhd) must be unchanged across each core call; under
// ASan (PIRFNAV_SANITIZE) the heap is the sanitizer's, so the same figure
// comes from __sanitizer_get_current_allocated_bytes().
#include <doctest/doctest.h>

#include <malloc.h>

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/pirfnav.h"
#include "pirfnav/places/place_recogniser.h"
#include "test_util.h"

// ------------------------------------------------------------------ counting

#include "../alloc_count.h"  // malloc & co. and operator new, counted

namespace pirfnav {
namespace {

struct Snapshot {
  long mallocs, news;
  std::size_t in_use;  // mallinfo2: arena bytes in use + mmapped bytes
};
#if defined(PIRFNAV_SANITIZE)
extern "C" std::size_t __sanitizer_get_current_allocated_bytes();
std::size_t BytesInUse() { return __sanitizer_get_current_allocated_bytes(); }
#else
std::size_t BytesInUse() {
  const struct mallinfo2 mi = mallinfo2();
  return mi.uordblks + mi.hblkhd;
}
#endif
Snapshot Take() {
  return {pirfnav_test::Allocations(), pirfnav_test::News(),
          BytesInUse()};
}

TEST_CASE("the counting hooks see malloc, operator new and aligned new") {
  const Snapshot a = Take();
  void* p = std::malloc(100);
  int* q = new int[10];
  auto* d = new Descriptor;  // alignas(64): the aligned operator new
  const Snapshot b = Take();
  delete d;
  delete[] q;
  std::free(p);
  const Snapshot c = Take();
  // (No assertion between the snapshots: doctest itself may allocate.)
  CHECK(b.mallocs - a.mallocs == 3);  // malloc + the two news' mallocs
  CHECK(b.news - a.news == 2);
  CHECK(b.in_use > a.in_use);
  // Eigen's heap path is seen too (a dynamic matrix mallocs its storage).
  const Snapshot e0 = Take();
  {
    Eigen::MatrixXf m(64, 64);
    m.setZero();
    CHECK(m(0, 0) == 0.f);
  }
  const Snapshot e1 = Take();
  CHECK(e1.mallocs - e0.mallocs >= 1);
  // Freed chunks may stay in glibc's per-thread cache, which mallinfo2
  // still reports as in use, so only "not more than before the frees".
  CHECK(c.in_use <= b.in_use);
  CHECK(c.mallocs == b.mallocs);  // free is not an allocation
}

// ------------------------------------------------------------- the core

// A cyclic route of `positions` positions; each frame sees 360 world
// features, the view shifting by 85 features a frame, so a feature is seen
// in 5 frames: from frame 4 on, the window grows 3 -> 4 -> 5 (190 and 105
// chains exceed n_pirf_max = 100), w = 5's 20 chains are under n_pirf_shrink
// (26), so it steps back to w = 4: a frame's PIRFs are the 105 features
// [85p, 85p + 105) of its position p (checked below). Lap 1 is new ground;
// the `revisits` frames after it revisit its first positions. The defaults,
// but M_0 holds 500 (not 3000): a 105-PIRF model gives 5 samples, so M_0
// fills by frame ~104 and new locations replace samples; it is rebuilt at
// frame `rebuild_period` (from the locations so far: 1 each + the rest
// extra, back to 500) and the locations added after the rebuild replace
// samples again (checked). Sequential matching of 360 x 360 descriptors
// runs full 160 x 256 search blocks. Every size a frame's calls see is the
// same in both cases below; the long lap only has more locations to score.
struct Lap {
  int positions;
  int revisits;
  int rebuild_period;
};

void CheckLapMakesNoAllocation(const Lap& lap) {
  Config config;  // the defaults but for:
  config.virtual_capacity = 500;
  config.virtual_rebuild_period = lap.rebuild_period;
  // Bad images are queried with their raw keypoints too (geometry on both
  // paths).
  config.bad_image_query = true;
  REQUIRE(Validate(config).ok());
  const int positions = lap.positions;
  constexpr int kPerFrame = 360, kShift = 85;
  const int pool = positions * kShift;  // world features
  const int frames = positions + lap.revisits;
  // M_0 is full before the rebuild, which is inside lap 1 with new
  // locations after it, and there is one rebuild only.
  REQUIRE(lap.rebuild_period > 110);
  REQUIRE(lap.rebuild_period + 10 < positions);
  REQUIRE(frames < 2 * lap.rebuild_period);

  std::vector<Descriptor> world(pool);
  for (int f = 0; f < pool; ++f) world[f] = test::WorldFeature(7000000u + f);
  std::vector<Descriptor> frame(kPerFrame);
  std::vector<ImagePoint> points(kPerFrame);

  PirfNav nav;
  const Snapshot before_init = Take();
  REQUIRE(nav.Init(config).ok());
  const Snapshot after_init = Take();
  // Init takes exactly one block (the arena), sized by Budget().
  CHECK(after_init.news - before_init.news == 1);
  CHECK(after_init.in_use - before_init.in_use >= nav.budget().total);
  MESSAGE("Init: " << nav.budget().total << " bytes in one block");

  long allocating_calls = 0, total_mallocs = 0, total_news = 0;
  long in_use_changes = 0;
  int accepted = 0, rejected = 0, bad = 0, verified = 0;
  int stepped_back = 0;  // frames whose model is w = 4's 105 PIRFs
  std::uint64_t max_replacements = 0, replacements_at_rebuild = 0;
  for (int t = 0; t < frames; ++t) {
    const int pos = t % positions;
    Rng noise(900000u + static_cast<std::uint64_t>(t));
    for (int i = 0; i < kPerFrame; ++i) {
      frame[i] = test::Observe(world[(pos * kShift + i) % pool], 0.02f, &noise);
    }
    test::WallPoints(kPerFrame, pos * kShift, pool, 1.7f, &noise, points.data());
    FrameResult r;
    const Snapshot a = Take();
    const Status s = nav.ProcessFrame(t, frame.data(), points.data(), kPerFrame, &r);
    const Snapshot b = Take();
    REQUIRE(s.ok());
    const long m = b.mallocs - a.mallocs, n = b.news - a.news;
    if (m != 0 || n != 0) ++allocating_calls;
    total_mallocs += m;
    total_news += n;
    if (b.in_use != a.in_use) ++in_use_changes;
    if (r.decision == Decision::kLoopClosure) ++accepted;
    if (r.decision == Decision::kNewPlace && r.reason != Reason::kNoCandidates) ++rejected;
    if (r.decision == Decision::kBadImage) ++bad;
    verified += r.verified;
    stepped_back += r.window == 4 && r.n_pirf == 105;
    max_replacements = std::max(max_replacements, nav.virtual_location().replacements());
    if (t + 1 == lap.rebuild_period) replacements_at_rebuild = max_replacements;
  }
  MESSAGE("frames " << frames << ": accepted " << accepted << ", rejected " << rejected
                    << ", bad " << bad << ", locations " << nav.map().size()
                    << ", M_0 rebuilds " << nav.virtual_location().rebuilds()
                    << ", M_0 replacements " << replacements_at_rebuild << " before the rebuild, "
                    << max_replacements << " in all, verified " << verified
                    << ", w=4 models " << stepped_back);
  // The scenario exercised what it claims.
  CHECK(stepped_back >= frames - 8);
  CHECK(accepted > 0);
  CHECK(verified > 0);
  CHECK(rejected > 0);
  CHECK(bad >= 1);  // frame 0
  CHECK(nav.virtual_location().rebuilds() == 1);  // frame rebuild_period
  CHECK(replacements_at_rebuild > 0);
  CHECK(max_replacements > replacements_at_rebuild);
  CHECK(nav.virtual_location().size() == config.virtual_capacity);
  // The claim.
  CHECK(allocating_calls == 0);
  CHECK(total_mallocs == 0);
  CHECK(total_news == 0);
  CHECK(in_use_changes == 0);
}

// 320 positions and 64 revisits at the default rebuild period (frame 300):
// about 8 s natively. Not run under qemu-aarch64 (.ci/cross-arm64 leaves it
// out by name: 9 minutes there), where the short lap below covers it.
TEST_CASE("PirfNav::ProcessFrame makes zero allocations over a lap and 64 revisits") {
  CheckLapMakesNoAllocation({320, 64, 300});
}

// The same states on 124 positions and 16 revisits, M_0 rebuilt at frame
// 112 (M_0 is full by frame ~104, and the rebuild needs new locations after
// it inside lap 1): about a fifth of the step-1 work (it grows with the
// locations scored). This is the emulated run's (about 1.5 minutes under
// qemu-aarch64).
TEST_CASE("PirfNav::ProcessFrame makes zero allocations over a short lap across an M_0 rebuild") {
  CheckLapMakesNoAllocation({124, 16, 112});
}

// ------------------------------------------------- place recognition (ch. 3)

// 20 trained places of 6 images (place p, image k sees world features
// [63p + 4k, +84) with noise), then every query-time call: single-image
// recognition, the batch re-test and reduction, and robot steps, known
// ones and unknown ones that become new places until the store is full and
// online reduction has to make room.
TEST_CASE("PlaceRecogniser: zero allocations after Init (recognise, score, reduce, robot steps)") {
  Config config;
  config.max_keypoints = 300;
  config.place_max_places = 64;
  config.place_max_pirfs_per_place = 840;
  config.place_max_stored_pirfs = 6720;
  config.place_online_scoring = true;
  config.place_reduction_rate = 0.25;
  REQUIRE(Validate(config).ok());
  constexpr int kPlaces = 20, kImages = 6, kSeen = 84;
  auto observe = [](std::uint64_t first, std::uint64_t seed, std::vector<Descriptor>* out) {
    Rng noise(seed);
    out->resize(kSeen);
    for (int i = 0; i < kSeen; ++i) {
      (*out)[i] = test::Observe(test::WorldFeature(5000000u + first + i), 0.02f, &noise);
    }
  };
  PlaceRecogniser places;
  const Snapshot before_init = Take();
  REQUIRE(places.Init(config).ok());
  const Snapshot after_init = Take();
  CHECK(after_init.news - before_init.news <= 1);
  CHECK(after_init.mallocs - before_init.mallocs == 1);  // the arena block
  MESSAGE("PlaceRecogniser::Init: " << places.bytes() << " bytes in one block");

  // All images are made before counting; the counted calls only see them.
  std::vector<std::vector<Descriptor>> train(kPlaces * kImages), query(kPlaces * 3),
      unknown(30 * 3);
  for (int p = 0; p < kPlaces; ++p) {
    for (int k = 0; k < kImages; ++k) {
      observe(63u * p + 4u * k, 100u + p * 10u + k, &train[p * kImages + k]);
    }
    for (int k = 0; k < 3; ++k) observe(63u * p + 4u * k, 9000u + p * 10u + k, &query[p * 3 + k]);
  }
  for (int u = 0; u < 30; ++u) {
    for (int k = 0; k < 3; ++k) observe(900000u + 168u * u + 4u * k, 70000u + u * 10u + k, &unknown[u * 3 + k]);
  }
  long allocating_calls = 0, total = 0;
  int correct = 0, recognised_steps = 0, new_places = 0;
  std::uint32_t reduced = 0;
  auto count = [&](const Snapshot& a) {
    const Snapshot b = Take();
    const long m = (b.mallocs - a.mallocs) + (b.news - a.news);
    if (m != 0 || b.in_use != a.in_use) ++allocating_calls;
    total += m;
  };
  for (int p = 0; p < kPlaces; ++p) {
    Snapshot a = Take();
    REQUIRE(places.BeginPlace().ok());
    for (int k = 0; k < kImages; ++k) {
      REQUIRE(places.AddPlaceImage(train[p * kImages + k].data(), kSeen).ok());
    }
    Result<int> id = places.EndPlace();
    count(a);
    REQUIRE(id.ok());
  }
  for (int p = 0; p < kPlaces; ++p) {
    ImageRecognition r;
    Snapshot a = Take();
    REQUIRE(places.Recognise(query[p * 3].data(), kSeen, &r).ok());
    count(a);
    correct += r.place == p;
    a = Take();
    REQUIRE(places.ScoreImage(train[p * kImages].data(), kSeen, p, &r).ok());
    count(a);
  }
  {
    const Snapshot a = Take();
    Result<std::uint32_t> dropped = places.Reduce(0.25);
    count(a);
    REQUIRE(dropped.ok());
    CHECK(dropped.value() > 0);
  }
  auto step = [&](const std::vector<std::vector<Descriptor>>& images, int first) {
    StepDecision d;
    ImageRecognition r;
    const Snapshot a = Take();
    REQUIRE(places.BeginStep().ok());
    for (int k = 0; k < 3; ++k) {
      REQUIRE(places.AddStepImage(images[first + k].data(), kSeen, &r).ok());
    }
    const Status s = places.EndStep(&d);
    count(a);
    REQUIRE_MESSAGE(s.ok(), s.message());
    recognised_steps += d.recognised;
    new_places += d.new_place >= 0;
    reduced += d.reduced;
  };
  for (int p = 0; p < kPlaces; ++p) step(query, p * 3);
  for (int u = 0; u < 30; ++u) step(unknown, u * 3);
  MESSAGE("places: " << correct << "/" << kPlaces << " queries right, " << recognised_steps
                     << " steps recognised, " << new_places << " new places, " << reduced
                     << " PIRFs dropped online, " << places.store().total_pirfs() << " stored");
  // The scenario exercised what it claims.
  CHECK(correct == kPlaces);
  CHECK(recognised_steps == kPlaces);
  CHECK(new_places == 30);
  CHECK(reduced > 0);
  // The claim.
  CHECK(allocating_calls == 0);
  CHECK(total == 0);
}

// The same kind of route: two laps of a `loop`-position loop (lap 2
// revisits: scores, hits, merges), then `fresh` positions of new ground,
// with a store for about `store_pirfs` / 20 places and every forgetting
// policy (and model update): once the new ground has filled the store,
// every new place needs room, each policy forgets several times (whole
// locations too, but policy 1), forgetting events compact the store and
// M_0 in place, and nothing touches the heap. Sizes per frame are those of
// the defaults; more frames would repeat the same calls.
struct ForgettingRoute {
  int loop;
  int fresh;
  int store_pirfs;
};

void CheckForgettingMakesNoAllocation(const ForgettingRoute& route) {
  constexpr int kPerFrame = 360, kShift = 85;
  const int loop = route.loop;
  const int pool = (loop + route.fresh) * kShift + kPerFrame;
  const int n_frames = 2 * loop + route.fresh;
  auto position = [&](int t) { return t < 2 * loop ? t % loop : t - loop; };
  std::vector<Descriptor> world(static_cast<std::size_t>(pool));
  for (int f = 0; f < pool; ++f) world[f] = test::WorldFeature(7000000u + f);
  // The frames (the same for every configuration) are made once: their
  // noise (cos and log per descriptor element) cost as much as the core
  // itself, several times more under qemu-aarch64.
  std::vector<Descriptor> frames(static_cast<std::size_t>(n_frames) * kPerFrame);
  std::vector<ImagePoint> frame_points(frames.size());
  for (int t = 0; t < n_frames; ++t) {
    const int pos = position(t);
    Rng noise(900000u + static_cast<std::uint64_t>(t));
    Descriptor* frame = &frames[static_cast<std::size_t>(t) * kPerFrame];
    for (int i = 0; i < kPerFrame; ++i) {
      // The loop closes on itself (features wrap within it).
      const int f = t < 2 * loop ? (pos * kShift + i) % (loop * kShift) : pos * kShift + i;
      frame[i] = test::Observe(world[f], 0.02f, &noise);
    }
    const int first = t < 2 * loop ? (pos * kShift) % (loop * kShift) : pos * kShift;
    test::WallPoints(kPerFrame, first, t < 2 * loop ? loop * kShift : pool, 1.7f, &noise,
                     &frame_points[static_cast<std::size_t>(t) * kPerFrame]);
  }
  for (int policy = 1; policy <= 3; ++policy) {
    for (int variant = 0; variant < 2; ++variant) {
      CAPTURE(policy);
      CAPTURE(variant);
      Config config;
      config.forget_policy = policy;
      config.max_locations = 400;
      config.max_stored_pirfs = route.store_pirfs;  // locations of 20 PIRFs
      // Sized for the thesis's window rule (20 PIRFs a location at w = 3);
      // n_pirf_shrink would take w = 2, with more PIRFs a location, and the
      // store would forget lap 1 before lap 2 could close on it.
      config.n_pirf_shrink = 0;
      config.model_update = variant == 1;
      // The compact store and the index need non-negative descriptors
      // (index/compact.h); these are signed. Their allocation-free
      // forgetting is covered by tests/forgetting (index consistency) and
      // the soak (pirfnav-soak runs them on the generated camera).
      config.forget_fraction = variant == 1 ? 0.02 : 0.05;
      // M_0 rebuilds refill it to capacity from the few places the store
      // keeps, which then out-scores every revisit (see README); off here
      // so that lap 2 has loop closures to score and merge.
      config.virtual_rebuild_period = 0;
      PirfNav nav;
      REQUIRE(nav.Init(config).ok());
      long allocating_calls = 0, in_use_changes = 0;
      int accepted = 0, full = 0, merged = 0;
      for (int t = 0; t < n_frames; ++t) {
        const std::size_t at = static_cast<std::size_t>(t) * kPerFrame;
        FrameResult r;
        const Snapshot a = Take();
        const Status s = nav.ProcessFrame(t, &frames[at], &frame_points[at], kPerFrame, &r);
        const Snapshot b = Take();
        REQUIRE(s.ok());
        if (b.mallocs != a.mallocs || b.news != a.news) ++allocating_calls;
        if (b.in_use != a.in_use) ++in_use_changes;
        accepted += r.decision == Decision::kLoopClosure;
        full += r.store == StoreOutcome::kStoreFull;
        merged += r.merged_pirfs;
      }
      MESSAGE("policy " << policy << " variant " << variant << ": forgetting events "
                        << nav.forgetting().events() << ", locations forgotten "
                        << nav.forgetting().forgotten_locations() << ", PIRFs removed "
                        << nav.forgetting().removed_pirfs() << ", accepted " << accepted
                        << ", merged " << merged);
      // The route crossed what it claims: several forgetting events, whole
      // locations forgotten (policy 1 thins PIRFs only), closures on lap 2,
      // and never a full store.
      CHECK(nav.forgetting().events() >= 3);
      if (policy != 1) CHECK(nav.forgetting().forgotten_locations() > 0);
      CHECK(accepted > 0);
      CHECK(full == 0);
      // The claim.
      CHECK(allocating_calls == 0);
      CHECK(in_use_changes == 0);
    }
  }
}

// 40 positions, 140 of new ground, a store of about 90 places: from about
// the 50th new position every new place needs room (90 frames of it; policy
// 3 forgets 3 whole locations at once from about the 135th). About 3 s
// natively; not run under qemu-aarch64 (.ci/cross-arm64 leaves it out by
// name: 2.5 minutes there), where the short route below covers it.
TEST_CASE("PirfNav::ProcessFrame with forgetting active makes zero allocations") {
  CheckForgettingMakesNoAllocation({40, 140, 1800});
}

// The same states, and more of them, on a store of about 50 places and 80
// positions of new ground: every new place needs room from about the 10th,
// policy 3 forgets whole locations 10-23 times and model update merges
// PIRFs (the emulated run's: 160 frames, a smaller map to score).
TEST_CASE("PirfNav::ProcessFrame with forgetting active makes zero allocations on a short route") {
  CheckForgettingMakesNoAllocation({40, 80, 1000});
}

// --------------------------------------------------------- the SIFT edge

// A 320x240 textured scene (smooth blobs plus a checker of varying cell
// size) panned by 2 pixels a frame.
void RenderScene(int frame, std::vector<std::uint8_t>* pixels) {
  const int w = 320, h = 240;
  pixels->resize(static_cast<std::size_t>(w) * h);
  const int dx = 2 * frame;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double u = x + dx, v = y;
      double value = 128.0 + 50.0 * std::sin(u * 0.07) * std::cos(v * 0.05) +
                     30.0 * std::sin(u * 0.013 + v * 0.021);
      const int cell = 8 + static_cast<int>(u / 64.0) % 4 * 4;
      if ((static_cast<int>(u) / cell + y / cell) % 2 == 0) value += 35.0;
      (*pixels)[static_cast<std::size_t>(y) * w + x] =
          static_cast<std::uint8_t>(std::clamp(value, 0.0, 255.0));
    }
  }
}

TEST_CASE("OpenCV SIFT step (NOT allocation-free): allocations per frame are "
          "bounded and memory returns to baseline") {
  // The feature step is the library's OpenCV edge; OpenCV allocates inside
  // detectAndCompute (pyramids, keypoint lists). This is measured and
  // documented here; only the core after it is allocation-free.
  const Config config;
  SiftExtractor sift;
  REQUIRE(sift.Init(config).ok());
  std::vector<Descriptor> out(static_cast<std::size_t>(config.max_keypoints));
  std::vector<std::uint8_t> pixels;
  constexpr int kFrames = 50, kWarmup = 5;
  std::vector<long> mallocs, news;
  std::vector<std::size_t> in_use_after;
  std::vector<int> keypoints;
  for (int t = 0; t < kFrames; ++t) {
    RenderScene(t, &pixels);
    const GrayImageView view{pixels.data(), 320, 240, 320};
    const Snapshot a = Take();
    Result<int> n = sift.Extract(view, out.data());
    const Snapshot b = Take();
    REQUIRE(n.ok());
    mallocs.push_back(b.mallocs - a.mallocs);
    news.push_back(b.news - a.news);
    in_use_after.push_back(b.in_use);
    keypoints.push_back(n.value());
  }
  std::printf("SIFT 320x240, per frame: keypoints / malloc-family calls / operator new calls\n");
  for (int t = 0; t < kFrames; ++t) {
    std::printf("  frame %2d: %4d kp  %6ld mallocs  %5ld news  in use %zu B\n", t,
                keypoints[t], mallocs[t], news[t], in_use_after[t]);
  }
  const long max_steady = *std::max_element(mallocs.begin() + kWarmup, mallocs.end());
  const long min_steady = *std::min_element(mallocs.begin() + kWarmup, mallocs.end());
  MESSAGE("SIFT allocations per frame after warm-up: " << min_steady << ".." << max_steady
                                                       << " (first frame " << mallocs[0] << ")");
  // The scene has texture: SIFT finds features on every frame.
  for (int t = 0; t < kFrames; ++t) CHECK(keypoints[t] > 20);
  // Bounded: the per-frame count does not grow with the frame index. It
  // varies with the keypoints found, so allow 2x the smallest steady frame.
  CHECK(max_steady <= 2 * min_steady + 100);
  // Memory returns to baseline: after warm-up, bytes in use after each
  // frame stay within 256 KiB of the level after the warm-up frames.
  const std::size_t baseline = in_use_after[kWarmup - 1];
  std::size_t worst = 0;
  for (int t = kWarmup; t < kFrames; ++t) {
    const std::size_t d = in_use_after[t] > baseline ? in_use_after[t] - baseline
                                                     : baseline - in_use_after[t];
    worst = std::max(worst, d);
  }
  MESSAGE("SIFT: largest drift of bytes in use from baseline: " << worst);
  CHECK(worst < 256u * 1024u);
  CHECK(in_use_after[kFrames - 1] <= baseline + 64u * 1024u);
}

}  // namespace
}  // namespace pirfnav
