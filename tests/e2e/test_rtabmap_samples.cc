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

// Measured with the defaults (the thesis profile) on x86-64: precision
// 1.000, recall 0.909 (40/44); --profile realtime the same. Geometric
// verification fits each verified location on the frame's own keypoints
// (detected at 320 px in both profiles) against its verification set,
// thin frames and bad images are queried with their raw keypoints; the
// misses are a blank wall, a frame with 37 keypoints, and revisits seen
// shifted or from another distance along the corridor, which the shift
// and zoom limits turn away (docs/results.md, "The sample now").
// The floor is the best recall main has reached, in both profiles (the
// issue's figure is 0.90): floors only rise, never follow a regression
// down (docs/ci.md, "Accuracy floors").
constexpr double kRecallFloor = 40.0 / 44.0;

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
  for (const char* profile : {"thesis", "realtime"}) {
    pirfnav::FileSource source;
    s = source.Open(frames.c_str(), pirfnav::FileSourceOptions{});
    if (!s.ok()) return Fail(s.message());
    std::vector<pirfnav::Outcome> outcomes;
    s = pirfnav::RunDefaultPipeline(
        &source, &outcomes, [](const pirfnav::Frame&, const pirfnav::FrameResult&) {}, profile);
    if (!s.ok()) return Fail(s.message());
    const int frames_seen = static_cast<int>(outcomes.size());
    const pirfnav::Metrics m = pirfnav::Evaluate(outcomes, gt, 0);
    std::printf("rtabmap-samples, profile %s: %d frames, %d queries, TP %d, FP %d, "
                "precision %.3f, recall %.3f (floor %.3f)\n",
                profile, frames_seen, m.queries, m.true_positives, m.false_positives,
                m.precision(), m.recall(), kRecallFloor);
    if (frames_seen != 84) return Fail("expected 84 frames");
    if (m.queries != 44) return Fail("expected 44 ground-truth queries");
    if (m.false_positives != 0) return Fail("precision below 1.00");
    if (m.recall() < kRecallFloor) return Fail("recall below the floor");
  }
  std::printf("PASS\n");
  return 0;
}
