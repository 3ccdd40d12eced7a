// Resume is exact: frames 0..k, save, load into a fresh PirfNav, frames
// k+1..N give the decisions of one uninterrupted run, and the state at the
// end is the same bytes. On a synthetic route (float, compact and indexed
// stores, with M_0 replacement and rebuilds), on the generated image
// sequence and on the real sample (SIFT once per frame, then the core).
#include <doctest/doctest.h>

#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "persist_util.h"
#include "skip.h"
#include "pirfnav/persist/index_section.h"
#include "pirfnav/port/file_source.h"
#include "pirfnav/port/generated_source.h"

namespace pirfnav::test {
namespace {

struct Reference {
  std::vector<std::string> decisions;
  std::vector<std::uint8_t> final_state;
  int loop_closures = 0;
  // What the uninterrupted run went through (the cases check it was what
  // they meant to resume across).
  std::uint64_t forgetting_events = 0;
  int merged_pirfs = 0;
  bool index_verified = false;
};

Reference Uninterrupted(const Config& config, const Sequence& seq, const std::string& dir) {
  Reference ref;
  PirfNav nav;
  REQUIRE(nav.Init(config).ok());
  std::vector<FrameResult> results;
  REQUIRE(Run(&nav, seq, 0, static_cast<int>(seq.size()), &results).ok());
  for (const FrameResult& r : results) {
    ref.decisions.push_back(DecisionLine(r));
    ref.loop_closures += r.decision == Decision::kLoopClosure;
    ref.merged_pirfs += r.merged_pirfs;
  }
  ref.forgetting_events = nav.forgetting().events();
  ref.index_verified = nav.map().index() != nullptr && nav.map().index()->Verify();
  ref.final_state = StateBytes(nav, dir);
  REQUIRE(!ref.final_state.empty());
  return ref;
}

// Frames 0..k in one PirfNav, save, load into another, k+1.. there.
void CheckResumeAt(const Config& config, const Sequence& seq, const Reference& ref, int k,
                   const std::string& dir) {
  CAPTURE(k);
  const int n = static_cast<int>(seq.size());
  const std::string path = dir + "/resume.map";
  std::vector<FrameResult> results;
  static MapFile file;
  std::vector<std::uint8_t> saved;
  {
    PirfNav first;
    REQUIRE(first.Init(config).ok());
    REQUIRE(Run(&first, seq, 0, k + 1, &results).ok());
    const Status s = file.Save(first, path.c_str());
    REQUIRE_MESSAGE(s.ok(), s.message());
    saved = ReadAll(path);
  }
  PirfNav second;
  REQUIRE(second.Init(config).ok());
  const Status s = file.Load(path.c_str(), &second);
  REQUIRE_MESSAGE(s.ok(), s.message());
  CHECK(second.last_frame() == k);
  // Loaded state saves to the very bytes it was loaded from.
  CHECK(StateBytes(second, dir) == saved);
  REQUIRE(Run(&second, seq, k + 1, n, &results).ok());
  REQUIRE(results.size() == ref.decisions.size());
  int differing = 0;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const std::string line = DecisionLine(results[i]);
    if (line != ref.decisions[i] && ++differing <= 3) {
      MESSAGE("frame " << i << ": resumed '" << line << "' vs uninterrupted '"
                       << ref.decisions[i] << "'");
    }
  }
  CHECK(differing == 0);
  CHECK(StateBytes(second, dir) == ref.final_state);
}

Reference CheckResume(const Config& config, const Sequence& seq, std::initializer_list<int> ks) {
  const std::string dir = TempDir();
  Reference ref = Uninterrupted(config, seq, dir);
  MESSAGE(seq.size() << " frames, " << ref.loop_closures << " loop closures, map file "
                     << ref.final_state.size() << " bytes");
  CHECK(ref.loop_closures > 0);  // the run has revisits to get right
  for (int k : ks) CheckResumeAt(config, seq, ref, k, dir);
  return ref;
}

Config SmallVirtual(Config c) {
  // M_0 fills and replaces within the run, and is rebuilt every 17 frames.
  c.virtual_capacity = 60;
  c.virtual_rebuild_period = 17;
  c.max_keypoints = 200;
  return c;
}

}  // namespace

TEST_CASE("resume: synthetic route, float store") {
  const Sequence seq = RouteSequence();
  CheckResume(SmallVirtual(Config{}), seq, {0, 1, 4, 16, 17, 59, 80, 120});
}

TEST_CASE("resume: synthetic route, compact store and compact sequential matching") {
  Config c = SmallVirtual(Config{});
  c.compact_store = true;
  c.compact_sequential = true;
  CheckResume(c, RouteSequence(true), {2, 33, 74, 133});
}

TEST_CASE("resume: synthetic route, PIRF index (tree saved in INDX)") {
  Config c = SmallVirtual(Config{});
  c.pirf_index = true;
  c.virtual_skip_recent = false;  // M_0 searched for hits on recent PIRFs too
  CheckResume(c, RouteSequence(true), {3, 50, 75, 101});
}

TEST_CASE("resume: synthetic route, window persisted, featureless frames skipped") {
  Config c = SmallVirtual(Config{});
  c.window_persist = true;
  Sequence seq = RouteSequence();
  for (int f : {20, 21, 63, 64, 65}) seq[static_cast<std::size_t>(f)].resize(3);  // blank views
  CheckResume(c, seq, {20, 21, 62, 65, 66});
}

TEST_CASE("resume: synthetic route with forgetting and model update (float and compact)") {
  // A store of 2,500 PIRFs (about 40 locations): every policy forgets
  // during the run; model update merges on loop closures.
  for (int policy = 1; policy <= 3; ++policy) {
    for (bool compact : {false, true}) {
      CAPTURE(policy);
      CAPTURE(compact);
      Config c = SmallVirtual(Config{});
      c.max_stored_pirfs = 2500;
      c.forget_policy = policy;
      c.model_update = policy != 2;
      c.compact_store = compact;
      // Resumed before forgetting starts and after it has run for a while.
      const Reference ref = CheckResume(c, RouteSequence(compact), {45, 121});
      CHECK(ref.forgetting_events > 0);
    }
  }
}

TEST_CASE("resume: synthetic route, PIRF index with every forgetting policy and model update") {
  // Compact (index Remap) and MergeInto (ShiftIds) reshape the tree in ways
  // re-insertion does not reproduce; the INDX section saves the tree, so
  // resume is exact here too (rebuilt, step-1 scores differed from ~55 on).
  for (int policy = 0; policy <= 3; ++policy) {
    for (bool update : {false, true}) {
      if (policy == 0 && !update) continue;  // the case above
      CAPTURE(policy);
      CAPTURE(update);
      Config c = SmallVirtual(Config{});
      c.pirf_index = true;
      c.max_stored_pirfs = 2500;
      c.forget_policy = policy;
      c.model_update = update;
      // 90: past where a rebuilt tree's step-1 scores would differ (~55),
      // with forgetting events and merges both before and after the cut.
      const Reference ref = CheckResume(c, RouteSequence(true), {90});
      if (policy != 0) CHECK(ref.forgetting_events > 0);
      if (update) CHECK(ref.merged_pirfs > 0);
      CHECK(ref.index_verified);
    }
  }
}

TEST_CASE("resume: synthetic route, PIRF index of 600,000 PIRFs (INDX checked in 3 passes)") {
  Config c = SmallVirtual(Config{});
  c.pirf_index = true;
  c.max_stored_pirfs = 600000;
  c.model_update = true;  // ShiftIds: a tree re-insertion would not give
  PirfNav probe;
  REQUIRE(probe.Init(c).ok());
  REQUIRE(persist::IndexSection::Passes(*probe.map().index()) == 3);
  CheckResume(c, RouteSequence(true), {60, 121});
}

TEST_CASE("resume: synthetic route, a revisit's track carried across the save") {
  // Lap 2 (frames 75..134) knows the position of only 10 features a frame
  // (too few inliers for the full test), but at anchors every 20 frames:
  // the frames after an anchor close on its track (geom_track_ordinals).
  // The track is not in the file: the loader finds it from the location
  // the last frame marked seen.
  Sequence seq = RouteSequence();
  REQUIRE(seq.size() == 135u);
  const float unknown = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t f = 75; f < seq.size(); ++f) {
    if ((f - 75) % 20 == 2) continue;
    for (std::size_t i = 10; i < seq[f].points.size(); ++i) {
      seq[f].points[i] = ImagePoint{unknown, unknown};
    }
  }
  // The PIRF track (verification on step 1's matches: no verification
  // sets); the sets' own resume is the generated sequence's below.
  Config c;
  c.geom_keypoints = 0;
  REQUIRE(c.geom_min_inliers > 10);
  std::vector<FrameResult> results;
  {
    PirfNav nav;
    REQUIRE(nav.Init(c).ok());
    REQUIRE(Run(&nav, seq, 0, static_cast<int>(seq.size()), &results).ok());
  }
  // Cut where the next frame is accepted only thanks to the track.
  std::vector<int> cuts;
  for (std::size_t f = 75; f + 1 < results.size() && cuts.size() < 2; ++f) {
    const FrameResult& next = results[f + 1];
    if (results[f].decision == Decision::kLoopClosure &&
        next.decision == Decision::kLoopClosure && next.geom_on_track &&
        next.geom_inliers < c.geom_min_inliers) {
      cuts.push_back(static_cast<int>(f));
      f += 20;  // one per anchor's track
    }
  }
  REQUIRE(cuts.size() == 2u);
  for (int k : cuts) {
    const std::string dir = TempDir();
    const Reference ref = Uninterrupted(c, seq, dir);
    CheckResumeAt(c, seq, ref, k, dir);
  }
}

TEST_CASE("resume: generated image sequence (SIFT once, default config)") {
  // At 320 x 240 (step halved with the width, so a place stays in view as
  // long as at 640 x 480): SIFT costs a quarter, the core sees real
  // descriptors and positions all the same.
  GeneratedSequenceOptions options;
  options.width = 320;
  options.height = 240;
  options.step_px = 32;
  GeneratedSource source;
  REQUIRE(source.Open(options).ok());
  Sequence seq;
  SetFeatureThreads(1);
  REQUIRE(ExtractSequence(&source, Config{}, &seq).ok());
  // Mid-lap 2: closures before and after the cut (the synthetic-route
  // cases above resume at the early and late points).
  CheckResume(Config{}, seq, {129});
  Config indexed;
  indexed.pirf_index = true;
  CheckResume(indexed, seq, {130});
}

TEST_CASE("resume: real sample rtabmap-samples (SIFT once, default config)") {
  const std::string frames = SampleFrames();
  if (frames.empty()) {
    test::SkipTest("rtabmap-samples not found (set PIRFNAV_DATA_DIR or the CMake "
                   "cache variable PIRFNAV_DATA_DIR)");
  }
  FileSource source;
  REQUIRE(source.Open(frames.c_str(), FileSourceOptions{}).ok());
  Sequence seq;
  SetFeatureThreads(1);
  REQUIRE(ExtractSequence(&source, Config{}, &seq).ok());
  REQUIRE(seq.size() == 84);
  CheckResume(Config{}, seq, {10, 19, 41, 42, 70});  // 19: a bad image's view held
  Config compact;
  compact.compact_store = true;
  CheckResume(compact, seq, {41});
}

}  // namespace pirfnav::test
