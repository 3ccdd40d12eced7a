// End to end on the GENERATED sequence the main job falls back to: a
// synthetic route, a detour never revisited, then a second lap. Guards the
// whole pipeline on a machine without any dataset.
#include <cstdio>
#include <vector>

#include "e2e_run.h"
#include "pirfnav/port/generated_source.h"

namespace {

// Ground truth: lap-1 frames whose view overlaps the query's by at least
// half (GeneratedSource::half_view_tolerance_px), scored at tolerance 0.
// kRecallFloor is the best recall main has measured here (the run prints
// today's figure; README and docs/ci.md quote it), kPrecisionFloor the
// issue's 1: floors only rise, never follow a regression down (docs/ci.md,
// "Accuracy floors"), so a better measurement raises kRecallFloor.
constexpr int kTolerance = 0;
constexpr double kRecallFloor = 123.0 / 125.0;
constexpr double kPrecisionFloor = 1.0;

int Fail(const char* what) {
  std::fprintf(stderr, "FAIL: %s\n", what);
  return 1;
}

}  // namespace

int main() {
  pirfnav::GeneratedSource source;
  pirfnav::Status s = source.Open(pirfnav::GeneratedSequenceOptions{});
  if (!s.ok()) return Fail(s.message());
  pirfnav::GroundTruth gt;
  int refs[64];
  for (int q = 0; q < source.size(); ++q) {
    pirfnav::Result<int> n =
        source.References(q, source.half_view_tolerance_px(), refs, 64);
    if (!n.ok()) return Fail(n.status().message());
    for (int k = 0; k < n.value() && k < 64; ++k) gt.Add(q, refs[k]);
  }
  std::vector<pirfnav::Outcome> outcomes;
  int loops_in_lap2 = 0;
  s = pirfnav::RunDefaultPipeline(
      &source, &outcomes,
      [&](const pirfnav::Frame& frame, const pirfnav::FrameResult& r) {
        const auto info = source.Info(frame.index);
        if (info.ok() &&
            info.value().segment == pirfnav::GeneratedSegment::kRevisit &&
            r.decision == pirfnav::Decision::kLoopClosure) {
          ++loops_in_lap2;
        }
      });
  if (!s.ok()) return Fail(s.message());
  const pirfnav::Metrics m = pirfnav::Evaluate(outcomes, gt, kTolerance);
  std::printf("generated: %zu frames, %d queries, TP %d, FP %d, precision "
              "%.3f, recall %.3f (tolerance %d), %d closures in lap 2\n",
              outcomes.size(), m.queries, m.true_positives, m.false_positives,
              m.precision(), m.recall(), kTolerance, loops_in_lap2);
  if (m.queries < 100) return Fail("generated ground truth has too few queries");
  if (m.recall() < kRecallFloor) return Fail("recall below the floor");
  if (m.precision() < kPrecisionFloor) return Fail("precision below the floor");
  std::printf("PASS\n");
  return 0;
}
