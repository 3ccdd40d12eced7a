// Embedding pirfnav: the core in memory the caller owns, frames from the
// file port or from a raw luma buffer, loop closures printed.
//   embed FOLDER   images from FOLDER (PGM/PPM/JPEG/PNG) through the file port
//   embed          a small generated route, two laps, rendered frame by frame
//                  into a plain luma buffer, as a camera driver hands one over
#include <cstdint>
#include <cstdio>
#include <memory>

#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/pirfnav.h"
#include "pirfnav/port/file_source.h"
#include "pirfnav/port/generated_source.h"

using namespace pirfnav;

int main(int argc, char** argv) {
  Config config;  // defaults; the capacities below set the memory
  config.max_keypoints = 500;     // per frame: sizes the window and our buffers
  config.max_locations = 500;     // map capacity (default 4000) ...
  config.max_stored_pirfs = 20000;  // ... and its PIRF store: most of Budget()
  // 1. Memory: ask what Init takes and hand it over. On a board this is a
  // static array or a reserved region; after Init the core never allocates.
  Result<MemoryBudget> budget = PirfNav::Budget(config);
  if (!budget.ok()) return std::fprintf(stderr, "%s\n", budget.status().message()), 2;
  const std::size_t bytes = budget.value().total;
  std::unique_ptr<unsigned char[]> memory(new unsigned char[bytes]);
  static PirfNav core;  // its own bookkeeping, off the (small, embedded) stack
  SiftExtractor sift;   // the OpenCV edge: allocates inside OpenCV, per frame
  Status s = core.Init(config, memory.get(), bytes);
  if (s.ok()) s = sift.Init(config);
  // Verification works on keypoints at geom_feature_max_width (320 px):
  // frames wider than that after feature_max_width are described a second
  // time for it (the defaults detect PIRFs at full size).
  VerificationSift verify_sift;
  if (s.ok()) s = verify_sift.Init(config);
  if (!s.ok()) return std::fprintf(stderr, "init: %s\n", s.message()), 2;
  std::printf("core: %zu bytes in the caller's buffer\n", bytes);
  // One frame's features: descriptors (64-byte aligned, new[] honours it)
  // and keypoint positions, which geometric verification needs.
  std::unique_ptr<Descriptor[]> desc(new Descriptor[config.max_keypoints]);
  std::unique_ptr<ImagePoint[]> points(new ImagePoint[config.max_keypoints]);
  std::unique_ptr<Descriptor[]> verify_desc(new Descriptor[verify_sift.capacity()]);
  std::unique_ptr<ImagePoint[]> verify_points(new ImagePoint[verify_sift.capacity()]);
  int closures = 0;
  auto feed = [&](int index, const GrayImageView& image) {
    Result<int> n = sift.Extract(image, desc.get(), points.get());
    KeypointView verify;  // none: verification uses the frame's own keypoints
    bool described = n.ok();
    if (described) {
      Result<KeypointView> v = verify_sift.Describe(image, verify_desc.get(), verify_points.get());
      described = v.ok();
      if (v.ok()) verify = v.value();
    }
    FrameResult r;  // a failed feature step still reaches the core (no features)
    Status p = core.ProcessFrame(index, desc.get(), points.get(), described ? n.value() : 0,
                                 static_cast<float>(image.width), verify, &r);
    if (!p.ok()) std::fprintf(stderr, "frame %d: %s\n", index, p.message());
    if (r.decision != Decision::kLoopClosure) return;
    ++closures;
    std::printf("frame %d: loop closure with frame %d (score %.2f)\n", r.frame, r.matched_frame, r.score);
    // What a SLAM back end takes: the verified model between the two views
    // (F: x_stored^T F x_query = 0; H: x_stored ~ H x_query; input pixels),
    // with its inliers out of the correspondences it was fitted on, and the
    // frame whose pixels x_stored are (the location's own, or the bad image
    // before it that is its second view).
    const double* m = r.geom_matrix;
    std::printf("  %s to frame %d on %s matches: %d inliers of %d\n"
                "  [%.6g %.6g %.6g; %.6g %.6g %.6g; %.6g %.6g %.6g]\n",
                GeometryModelName(r.geom_model), r.geom_model_frame,
                r.geom_keypoints ? "keypoint" : "PIRF", r.geom_inliers, r.geom_correspondences,
                m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]);
  };
  // 2a. Frames from files: the port owns its decode buffers (set up in Open).
  FileSource files;
  if (argc > 1) {
    if (!(s = files.Open(argv[1], FileSourceOptions{})).ok()) return std::fprintf(stderr, "%s\n", s.message()), 2;
    for (Frame f; (s = files.Next(&f)).code() != StatusCode::kOutOfRange;) {
      if (s.ok()) feed(f.index, f.image);  // a bad file is reported and skipped
      else std::fprintf(stderr, "skipped: %s\n", s.message());
    }
  } else {
    // 2b. Raw luma: a camera driver fills its own buffer (width x height,
    // any stride); GeneratedSource::RenderTo plays that driver here. Small
    // frames and a short lap keep the run to a few seconds.
    GeneratedSequenceOptions go;
    go.width = 320, go.height = 240, go.step_px = 32, go.frames_per_lap = 20;
    go.new_territory_frames = 5;
    GeneratedSource camera;
    if (!(s = camera.Open(go)).ok()) return std::fprintf(stderr, "%s\n", s.message()), 2;
    std::unique_ptr<std::uint8_t[]> luma(new std::uint8_t[go.width * go.height]);
    for (int i = 0; i < camera.size(); ++i) {
      GrayImageSpan frame{luma.get(), go.width, go.height, go.width};
      if ((s = camera.RenderTo(i, frame)).ok()) feed(i, frame.view());
    }
  }
  std::printf("%d frames, %d loop closures, %d locations\n", core.frames_processed(), closures,
              core.map().size());
  return 0;
}
