// End to end on the real rtabmap-samples sequence (84 frames, a corridor
// loop walked twice): files -> SIFT -> PIRFs -> map -> decisions, scored
// against its ground truth at tolerance 0 with the library's defaults.
//
// The data lives outside the repository (never copied in). Its folder comes
// from $PIRFNAV_DATA_DIR, else the CMake cache variable PIRFNAV_DATA_DIR
// (default ../shared/data). Without it the test exits 77, which CTest
// reports as skipped, and says why.
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "e2e_run.h"
#include "pirfnav/port/file_source.h"

namespace {

// Measured with the defaults on x86-64: precision 1.000, recall 0.682
// (30/44). Geometric verification (on by default) vetoes closures steps
// 1-4 accepted, most on 0-5 matched PIRFs, too few to fit a camera motion
// (thesis decision alone: 38/44, docs/results.md); n_pirf_shrink keeps
// locations large enough to be verified (0.455 without it). The floor leaves
// room for floating-point differences between builds (other CPUs, -march)
// that may flip a marginal frame or two, not more.
constexpr double kRecallFloor = 0.63;

int Fail(const char* what) {
  std::fprintf(stderr, "FAIL: %s\n", what);
  return 1;
}

}  // namespace

int main() {
  const char* env = std::getenv("PIRFNAV_DATA_DIR");
  const std::string root = env != nullptr ? env : PIRFNAV_DEFAULT_DATA_DIR;
  const std::string frames = root + "/rtabmap-samples/frames";
  const std::string gt_path = root + "/rtabmap-samples/ground_truth.csv";
  struct stat st;
  if (stat(frames.c_str(), &st) != 0 || stat(gt_path.c_str(), &st) != 0) {
    std::printf("SKIPPED: %s not found; set PIRFNAV_DATA_DIR (or the CMake "
                "variable of that name) to the folder holding rtabmap-samples/\n",
                frames.c_str());
    return 77;
  }

  pirfnav::GroundTruth gt;
  pirfnav::Status s = gt.Load(gt_path.c_str());
  if (!s.ok()) return Fail(s.message());
  pirfnav::FileSource source;
  s = source.Open(frames.c_str(), pirfnav::FileSourceOptions{});
  if (!s.ok()) return Fail(s.message());
  std::vector<pirfnav::Outcome> outcomes;
  s = pirfnav::RunDefaultPipeline(
      &source, &outcomes,
      [](const pirfnav::Frame&, const pirfnav::FrameResult&) {});
  if (!s.ok()) return Fail(s.message());
  const int frames_seen = static_cast<int>(outcomes.size());
  const pirfnav::Metrics m = pirfnav::Evaluate(outcomes, gt, 0);
  std::printf("rtabmap-samples: %d frames, %d queries, TP %d, FP %d, "
              "precision %.3f, recall %.3f (floor %.2f)\n",
              frames_seen, m.queries, m.true_positives, m.false_positives,
              m.precision(), m.recall(), kRecallFloor);
  if (frames_seen != 84) return Fail("expected 84 frames");
  if (m.queries != 44) return Fail("expected 44 ground-truth queries");
  if (m.false_positives != 0) return Fail("precision below 1.00");
  if (m.recall() < kRecallFloor) return Fail("recall below the floor");
  std::printf("PASS\n");
  return 0;
}
