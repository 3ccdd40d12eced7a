// The onboard loop allocates nothing per frame: events, health lines and
// the summary are built in fixed buffers, percentiles in a fixed window.
// Counted over the whole Run() (thousands of frames, a health line after
// every one), unpaced and paced (producer thread included). The processor
// is scripted: SIFT's own allocations are measured in tests/core.
// Own executable: it replaces the allocation functions.
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>

#include "alloc_count.h"
#include "onboard_loop.h"
#include "paced_source.h"
#include "pirfnav/port/generated_source.h"
#include "test_util.h"

using namespace pirfnav;
using namespace onboard_test;

namespace {

GeneratedSequenceOptions Small(int laps) {
  GeneratedSequenceOptions o;
  o.width = 64;
  o.height = 48;
  o.step_px = 8;
  o.laps = laps;
  return o;
}

// /dev/null with a buffer of our own: stdio allocates nothing on write.
std::FILE* NullOut() {
  static char buffer[1 << 14];
  std::FILE* f = std::fopen("/dev/null", "w");
  REQUIRE(f != nullptr);
  std::setvbuf(f, buffer, _IOFBF, sizeof buffer);
  return f;
}

}  // namespace

TEST_CASE("Run() over 5,000 frames with a health line per frame: zero allocations") {
  GeneratedSource gen;
  REQUIRE(gen.Open(Small(40)).ok());  // 4,810 frames
  ScriptedProcessor proc;
  std::FILE* out = NullOut();
  LoopSettings settings;
  settings.health_seconds = 1e-9;
  settings.source_name = "generated";
  OnboardLoop loop(&proc, ScriptedStage(), &gen, nullptr, out, settings);
  const long before = pirfnav_test::Allocations();
  CHECK(loop.Run(nullptr) == kExitOk);
  const long after = pirfnav_test::Allocations();
  std::fclose(out);
  CHECK(loop.totals().frames == gen.size());
  CHECK(after - before == 0);
}

TEST_CASE("paced: producer thread, handoff and Run(): zero allocations after Start()") {
  GeneratedSource gen;
  REQUIRE(gen.Open(Small(10)).ok());  // 1,210 frames
  PacedSource paced;
  ScriptedProcessor proc;
  std::FILE* out = NullOut();
  LoopSettings settings;
  settings.health_seconds = 0.01;
  // Count from once the producer thread runs: what Start() allocates is
  // known (the frame buffers, the thread), and so is what a new thread
  // takes for itself on its first steps (under ASan, its runtime's
  // thread-local blocks arrive through malloc then). Everything after must
  // be nothing.
  REQUIRE(paced.Start(&gen, 1000.0, 64, 48, 50).ok());
  for (int spin = 0; paced.published() == 0 && spin < 5000; ++spin) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  REQUIRE(paced.published() > 0);
  FeatureStage* stage = ScriptedStage();  // its slots: taken at Init, before the count
  const long before = pirfnav_test::Allocations();
  OnboardLoop loop(&proc, stage, &paced, nullptr, out, settings);
  CHECK(loop.Run(nullptr) == kExitOk);
  paced.Stop();
  const long after = pirfnav_test::Allocations();
  std::fclose(out);
  CHECK(paced.published() == 1210);
  CHECK(after - before == 0);
}

// NoFeatures whose first call on each thread waits (up to 5 s) until two
// threads have made one: both workers then take their frame copy on the
// first two frames, however the scheduler runs them (with a describer this
// quick and a loaded machine, one worker could otherwise read hundreds of
// frames alone and the other copy its first inside the count).
class BothWorkersFirst final : public FrameDescriber {
 public:
  Result<int> Describe(const GrayImageView&, Descriptor*, ImagePoint*) const override {
    thread_local bool seen = false;
    if (!seen) {
      seen = true;
      arrived_.fetch_add(1);
      for (int spin = 0; arrived_.load() < 2 && spin < 5000; ++spin) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    return 0;
  }
  int arrived() const { return arrived_.load(); }

 private:
  mutable std::atomic<int> arrived_{0};
};

TEST_CASE("feature stage with 2 workers: zero allocations per frame once each worker has its frame copy") {
  GeneratedSource gen;
  REQUIRE(gen.Open(Small(10)).ok());  // 1,210 frames
  static BothWorkersFirst describer;
  FeatureStage stage;
  Config config;
  config.max_keypoints = 16;
  REQUIRE(stage.Init(config, 2, &describer).ok());
  REQUIRE(stage.Start(&gen).ok());
  // The first frames: the threads' own first steps and each worker's copy
  // of a frame (taken once, at the first frame that worker describes).
  const FeatureSlot* slot = nullptr;
  for (int i = 0; i < 200; ++i) REQUIRE(stage.Next(&slot).ok());
  REQUIRE(describer.arrived() == 2);
  const long before = pirfnav_test::Allocations();
  int frames = 200;
  while (stage.Next(&slot).ok()) {
    CHECK(slot->index == frames);
    ++frames;
  }
  const long after = pirfnav_test::Allocations();
  stage.Stop();
  CHECK(frames == 1210);
  CHECK(after - before == 0);
}
