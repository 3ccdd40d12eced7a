// A synthetic image sequence with known revisits (GENERATED, not a dataset).
//
// Lets pirfnav run its main job on a machine that has no dataset, and gives
// exact ground truth for free. A virtual camera walks a closed route through
// a procedurally textured world, several laps:
//
//   frames [0, F)            lap 1: new places, until its last frames come
//                            back round to where lap 1 began
//   frames [F, F+N)          new territory: a detour never seen before or
//                            after, so a detector with a full map must still
//                            say "new place"
//   frames [F+N, F+N+k*F)    laps 2..: revisit lap-1 positions with a small
//                            camera offset, a brightness/contrast change and
//                            per-pixel noise
//
// with F = frames_per_lap, N = new_territory_frames. The world is one long
// grayscale panorama, periodic along the route (route length F*step_px), so
// the lap boundary is seamless and any number of laps costs no extra
// memory. Each frame is a crop of it at the camera position; consecutive
// frames move by step_px. The detour has its own, separately seeded strip;
// entering and leaving it is a cut (as if the camera turned a corner).
//
// Everything derives from `seed` through a PRNG defined here (not std::
// distributions, whose output differs between standard libraries), so a
// (seed, options) pair names one sequence on every platform.
//
// Sessions (the kidnapped robot, thesis 4.4): `start_place` starts every
// lap at another point of the same route, and `session` >= 1 makes the
// sequence a later visit of the same world (same seed): every lap, the
// first included, differs from session 0's pixels as a revisit does, and
// the detour is a strip of its own. Two sources over one world can then be
// run one after the other, and CrossReferences() gives the ground truth of
// the second against the first. The defaults (start 0, session 0) are the
// sequence described above, pixel for pixel.
//
// Memory: one block, allocated in Open() and stated by memory_bytes()
// (5.2 MB at the defaults). Next() renders into it and never allocates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>

#include "pirfnav/core/image.h"
#include "pirfnav/core/status.h"
#include "pirfnav/port/frame_source.h"

namespace pirfnav {

struct GeneratedSequenceOptions {
  int width = 640;
  int height = 480;
  // Route = frames_per_lap * step_px = 7680 px, 12 frame widths: most
  // places on the loop share no pixel with each other.
  int frames_per_lap = 120;
  int laps = 2;
  int new_territory_frames = 10;  // after lap 1, before lap 2; 0 = none
  // Camera motion per frame. A place stays in view for width / step_px
  // frames; 64 px (90% overlap between neighbours, 60% across a 5-frame
  // PIRF window) makes that 10 frames, matching the detector's default
  // exclusion window. At 12 px a place stayed in view for 53 frames and
  // every lap-1 frame "closed a loop" with its own recent past.
  int step_px = 64;
  std::uint64_t seed = 1;

  // How much a revisit (lap >= 2) differs from lap 1. Zeros make revisits
  // pixel-identical to lap 1 (useful to isolate the detector from noise).
  float revisit_offset_px = 2.0f;  // max |camera offset| per axis, <= 8
  float revisit_gain = 0.10f;      // contrast in 1 +- gain, brightness +- gain*128
  int revisit_noise = 4;           // per-pixel uniform noise in [-n, n]

  // Where on the route every lap starts, as a place (a frame of a lap that
  // starts at 0): frame i of a lap shows place (start_place + i) mod
  // frames_per_lap. In [0, frames_per_lap), or kRandomStartPlace: a place
  // drawn from (seed, session), the same on every platform (see
  // GeneratedSource::start_place() for the one drawn). 0 = today's route.
  int start_place = 0;
  // 0: the first visit of this world (the sequence as it always was).
  // k >= 1: a later visit of the same world (the route drawn from `seed`):
  // lap 1 is rendered like a revisit too (camera offset, look and noise
  // drawn from (seed, session), never session 0's pixels) and the detour
  // is new territory of its own (drawn from (seed, session)). In [0, 2^20].
  int session = 0;
};

// GeneratedSequenceOptions::start_place: draw the start from (seed, session).
constexpr int kRandomStartPlace = -1;

enum class GeneratedSegment : unsigned char {
  kFirstLap,      // lap 1, new places
  kNewTerritory,  // the detour, never revisited
  kRevisit,       // laps >= 2
};

// Where the camera was for one frame (the ground truth behind References()).
struct GeneratedFrameInfo {
  GeneratedSegment segment = GeneratedSegment::kFirstLap;
  int lap = 1;      // 1-based; the detour counts as lap 1
  int place = 0;    // frame index within its lap (or within the detour)
  // The place on the route: (start_place + place) mod frames_per_lap; -1
  // for the detour. Equal to `place` when the laps start at 0.
  int route_place = 0;
  double x_px = 0;  // camera position along its strip, [0, route length)
  double y_px = 0;  // vertical offset from lap 1's camera height
};

class GeneratedSource final : public FrameSource {
 public:
  GeneratedSource() = default;
  GeneratedSource(const GeneratedSource&) = delete;
  GeneratedSource& operator=(const GeneratedSource&) = delete;

  // Validates options (kInvalidArgument naming the field), allocates the
  // one block (kResourceExhausted if that fails) and draws the world.
  // May be called again to start a different sequence.
  Status Open(const GeneratedSequenceOptions& options);
  bool is_open() const { return block_ != nullptr; }
  const GeneratedSequenceOptions& options() const { return options_; }
  // The place every lap starts at: options().start_place, or the one drawn
  // for kRandomStartPlace. 0 before Open().
  int start_place() const { return start_place_; }
  // Whether `other` shows the same world: same seed, height and route
  // length (frames_per_lap * step_px). Both must be open.
  bool SameWorld(const GeneratedSource& other) const;

  // Bytes of the block taken by Open(): panorama, detour strip, frame.
  // Independent of `laps`.
  std::size_t memory_bytes() const { return block_bytes_; }

  // Next() continues from `index` (0 <= index <= size()).
  Status Seek(int index);

  // Random access: renders frame `index` into a caller's buffer of exactly
  // width x height. Const and allocation-free, so several threads (or a
  // test holding two frames) can render at once.
  Status RenderTo(int index, GrayImageSpan out) const;

  Result<GeneratedFrameInfo> Info(int index) const;

  // The tolerance used for the ground truth unless told otherwise: frames
  // within two steps share more than 95% of their pixels at the defaults.
  double default_tolerance_px() const { return 2.0 * options_.step_px; }
  // "Same place" as an evaluation uses it: the two views share at least
  // half of their pixels (camera positions within half a frame width).
  // Looser than default_tolerance_px(): a detector that reports a frame
  // three steps away has found the right place, not a false one.
  double half_view_tolerance_px() const { return 0.5 * options_.width; }

  // Ground truth for one query: the earlier frames whose camera position
  // is within tolerance_px of the query's (Euclidean, along the closed
  // loop): lap-1 frames in route order, then frames of revisit laps. Revisit
  // frames have references; detour frames never do; where a lap closes (its
  // last frames are near its first ones) its own first frames count too,
  // but a reference in the query's own lap must be at least half a lap back,
  // so the frames just passed never count. So a revisit lap's end matched to
  // that lap's start (a detector may store it as a place) is right, as is,
  // from lap 3 on, a frame of an earlier revisit lap. Writes at most
  // `capacity` indices to `out` (may be null when capacity is 0) and, like
  // snprintf, returns the full count.
  Result<int> References(int query, double tolerance_px, int* out,
                         int capacity) const;

  // All (query, reference) pairs as CSV lines "query,reference" (0-based
  // frame indices) after a '#' comment header that labels the sequence as
  // generated and records options, segments and tolerance. Frames not
  // listed as a query have no reference.
  Status WriteGroundTruthCsv(std::FILE* file, double tolerance_px) const;

  // Ground truth across sessions: the frames of `earlier` (another source,
  // run before this one in one stream) whose camera position is within
  // tolerance_px of this source's frame `query` (Euclidean, both offsets
  // counted, along the closed route): every lap of `earlier`, in lap
  // order, each in route order. None when the worlds differ (SameWorld) or
  // for a detour frame (unless both sources are the same session with the
  // same detour, whose frames then count as the same strip). Indices are
  // `earlier`'s own (0-based); output as References.
  Result<int> CrossReferences(const GeneratedSource& earlier, int query,
                              double tolerance_px, int* out, int capacity) const;

 private:
  // Calls add(ref) for every reference of `query` (info q), as References
  // lists them.
  template <typename Visit>
  void VisitReferences(int query, const GeneratedFrameInfo& q, double tolerance_px,
                       Visit&& add) const;
  Status DoNext(Frame* frame) override;
  int DoSize() const override { return total_frames_; }

  // Camera top-left in the stored strip, in 1/16 px.
  struct Pose {
    const std::uint8_t* strip = nullptr;
    std::ptrdiff_t stride = 0;
    int x16 = 0;
    int y16 = 0;
    int lap = 1;
    bool perturbed = false;
  };
  Pose PoseOf(int index) const;
  Status CheckIndex(int index) const;

  GeneratedSequenceOptions options_;
  std::unique_ptr<std::uint8_t[]> block_;
  std::size_t block_bytes_ = 0;
  std::uint8_t* loop_ = nullptr;    // route panorama, periodic in x
  std::uint8_t* detour_ = nullptr;  // new-territory strip
  std::uint8_t* frame_ = nullptr;   // what Next() hands out
  std::ptrdiff_t loop_stride_ = 0;
  std::ptrdiff_t detour_stride_ = 0;
  int route_px_ = 0;
  int start_place_ = 0;
  int total_frames_ = 0;
  int next_index_ = 0;
  char name_[32] = {};
};

}  // namespace pirfnav
