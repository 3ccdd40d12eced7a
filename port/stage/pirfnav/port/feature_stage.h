// FeatureStage: the first of the two stages a frame goes through (frames ->
// features | PIRFs -> map -> decision). Reading, decoding and SIFT run on
// worker threads of their own, a whole frame each, while the caller's
// thread runs the core on the frame before: a board's cores share the
// frames' work.
//
//   workers (1 .. kMaxWorkers)               caller thread
//   [source.Next, copy] SIFT ─▶ [slot ring] ─▶ Next(): frame t, its features
//                             ◀─ free slots ─ (back at the next Next)
//
// Why whole frames per worker, not OpenCV's parallel loops inside one SIFT:
// a good part of SIFT (the Gaussian pyramid) runs on one thread there, and
// the second core idled through it (measured: 19.7 ms per 640x480 frame on
// 2 cores against 16.5 for a perfect split); frames are independent, so two
// SIFTs side by side have no serial part but the reading.
//
// Order and loss: the source is read under a lock of its own, one frame at
// a time, in order (the ring's lock is not held while a camera blocks);
// each frame gets the slot of its sequence number in a fixed ring,
// and Next() hands the slots out strictly in sequence order (waiting for a
// slow worker), so no frame is lost or reordered between the stages. A slow
// core back-pressures the workers (a full ring stops the reading); a live
// camera then drops frames itself, oldest first, as without the stage (the
// paced source, the camera ports' newest-frame handoff).
//
// Priority: the workers run at nice + kWorkerNice (each thread its own,
// Linux), so the caller's thread, downstream, gets a core first when both
// want one: frames already described reach their decision sooner, and the
// workers still take every cycle it leaves (docs/speed.md, "All cores").
//
// Memory: the slots (descriptors and positions of max_keypoints keypoints
// each, and of verification's own detection where it runs) are taken in
// Init(); each worker keeps a copy of the frame it
// describes (the source's buffer is only valid until its next read), grown
// only when a frame is larger than any before it (for a camera: once; the
// one-thread path describes the source's own buffer, no copy);
// nothing else is allocated per frame except OpenCV's own working memory
// inside SIFT, per worker, as in the one-thread path
// (tests/core/test_alloc.cc measures it).
//
// threads <= 1 runs both stages on the caller's thread, frame by frame,
// through the same Read() and Describe(): the decisions cannot depend on
// the thread count.
// The apps keep OpenCV's own parallel loops at one thread
// (SetFeatureThreads(1)) when they use the workers.
#pragma once

#include <pthread.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "pirfnav/core/config.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/image_point.h"
#include "pirfnav/core/keypoint_view.h"
#include "pirfnav/core/status.h"
#include "pirfnav/features/sift_extractor.h"
#include "pirfnav/port/frame_source.h"

namespace pirfnav {

// The cores online now (sysconf), at least 1: the default thread count of
// the apps.
int OnlineCores();

// One frame between the stages.
struct FeatureSlot {
  static constexpr int kNameCapacity = 256;
  int index = -1;
  char name[kNameCapacity] = {};
  Status read;       // the source's status: not ok = a skipped frame, no features
  Status features;   // SIFT's: not ok = the core sees the frame without features
  bool described = false;  // SIFT ran (false: read failed, or index before `first`)
  int count = 0;           // keypoints
  float width = 0.f;       // image width in pixels (the shift limit's scale)
  double decode_ms = 0.0;
  double features_ms = 0.0;
  double features_cpu_ms = 0.0;  // SIFT's CPU time on the thread that ran it
  // When the source delivered the frame (its read returned): a frame's
  // latency is decode_ms + (decision time - arrived), the time from the
  // frame being there to its decision, waiting for a camera not included.
  std::chrono::steady_clock::time_point arrived;
  Descriptor* descriptors = nullptr;  // max_keypoints
  ImagePoint* points = nullptr;       // max_keypoints
  // Geometric verification's keypoints, in verify_descriptors /
  // verify_points, when a detection of their own ran
  // (VerificationSift::Describe: the frame wider than
  // geom_feature_max_width; it may find none); otherwise verify() is no
  // view and the frame's own keypoints above serve.
  Descriptor* verify_descriptors = nullptr;  // VerificationSift::capacity()
  ImagePoint* verify_points = nullptr;
  KeypointView verify_view;
  const KeypointView& verify() const { return verify_view; }
};

// What describes a frame: SIFT by default, or a stand-in (the tests of the
// loops around the stage, which count their own allocations without
// SIFT's). Called from the worker threads at once: must be thread-safe.
class FrameDescriber {
 public:
  virtual ~FrameDescriber() = default;
  virtual Result<int> Describe(const GrayImageView& image, Descriptor* out,
                               ImagePoint* points) const = 0;
};

class FeatureStage {
 public:
  static constexpr int kMaxWorkers = 16;
  static constexpr int kWorkerNice = 5;  // workers' nice above the caller's
  static constexpr int kMaxSlots = 2 * kMaxWorkers + 2;

  FeatureStage() = default;
  FeatureStage(const FeatureStage&) = delete;
  FeatureStage& operator=(const FeatureStage&) = delete;
  ~FeatureStage();

  // threads <= 1: no worker (one thread, frame after frame). Otherwise
  // `threads` workers (at most kMaxWorkers), each with its own SIFT, and a
  // ring of threads + 2 slots: one per worker, one held by the core, one
  // ready ahead.
  // describer: null for SIFT (config's feature settings), else it
  // describes every frame instead (and OpenCV is not touched).
  Status Init(const Config& config, int threads, const FrameDescriber* describer = nullptr);
  // Starts reading `source`. Frames with an index below `first` are read
  // (a file source cannot seek) but not described; reading stops after
  // index `last` (< 0: the end).
  Status Start(FrameSource* source, int first = 0, int last = -1);
  // The next frame in source order; blocks while a worker describes it.
  // kOutOfRange once the source has ended (or passed `last`). The slot
  // stays valid until the next call to Next() or Stop().
  Status Next(const FeatureSlot** slot);
  // Reads no further frame: Next() goes on handing out the frames already
  // read (described by then), then returns kOutOfRange. A stop that loses
  // nothing read (pirfnav-onboard on a signal).
  void StopReading();
  // Asks the workers to stop after the frame each is on, and joins them;
  // frames described and not handed out are discarded. Safe to call twice.
  void Stop();

  // Runs f() while no worker reads the source (e.g. a camera's Reopen()
  // after it was lost: the source is not shared).
  template <typename F>
  void WithSourceLocked(F&& f) {
    std::lock_guard<std::mutex> lock(read_mutex_);
    f();
  }

  int threads() const { return threads_; }
  int workers() const { return n_workers_; }
  // Bytes of the slots (OpenCV's working memory and the workers' frame
  // copies are not included).
  std::size_t slot_bytes() const;

 private:
  struct Worker {
    FeatureStage* stage = nullptr;
    SiftExtractor sift;
    VerificationSift verify_sift;  // SIFT only (no describer)
    std::uint8_t* image = nullptr;  // the frame being described (a copy)
    std::size_t image_bytes = 0;
    pthread_t thread{};
    bool started = false;
  };
  static void* WorkerMain(void* worker);
  void Work(Worker* w);
  // Reads the next frame into s (under mutex_ when there are workers: the
  // source is not shared), copying its pixels to w's buffer; then (without
  // the lock) describes it. false once the source is done.
  bool Read(Worker* w, FeatureSlot* s, GrayImageView* image, bool copy);
  void Describe(Worker* w, FeatureSlot* s, const GrayImageView& image);
  void FreeAll();

  Worker workers_[kMaxWorkers];
  Worker inline_;  // threads <= 1
  FeatureSlot slots_[kMaxSlots];
  bool ready_flag_[kMaxSlots] = {};
  int n_slots_ = 0;
  int n_workers_ = 0;
  int max_keypoints_ = 0;
  int verify_capacity_ = 0;  // keypoints of verification's own detection (0: it never runs)
  int threads_ = 1;
  const FrameDescriber* describer_ = nullptr;
  FrameSource* source_ = nullptr;
  int first_ = 0;
  int last_ = -1;

  // Ring state (guarded by mutex_): frame number s (in reading order) uses
  // slot s % n_slots_; next_read_ is the next to read, next_take_ the next
  // Next() hands out; the caller holds next_take_ - 1 while holding_.
  std::mutex mutex_;
  std::mutex read_mutex_;  // held by the one worker reading the source (taken first)
  std::condition_variable ready_;  // a slot was described, or the reading ended
  std::condition_variable space_;  // a slot was given back, or stop
  std::int64_t next_read_ = 0;
  std::int64_t next_take_ = 0;
  bool holding_ = false;
  bool ended_ = false;  // the source is done: no more reads
  bool stop_ = false;
};

}  // namespace pirfnav
