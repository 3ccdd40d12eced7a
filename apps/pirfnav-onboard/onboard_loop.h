// The processing loop of pirfnav-onboard: frames in, one JSON line per
// event out, a health line every few seconds, camera loss handled with a
// backoff, and a summary line at the end.
//
// Events (one JSON object a line, each with "event" and "t", seconds since
// the loop started):
//   new_place     frame, location (-1 if not stored), store, n_pirf, ms
//   loop_closure  frame, matched_frame, matched_location, score, ms
//   bad_frame     frame, reason (a FrameResult reason, or decode_error for
//                 a frame the source could not deliver), message
//   camera_lost   source, message            (then Reopen() with backoff,
//   camera_back   source, attempts, down_s    initial doubling up to max)
//   health        frames, processed, threads, fps (since the last health line),
//                 ms_p50, ms_p99, ms_window (frames they cover),
//                 cpu_ms_p50, cpu_ms_p99 (the processing thread's CPU time
//                 for SIFT + core: wall time minus waiting for the CPU), dropped,
//                 locations, locations_capacity, pirfs, pirfs_capacity,
//                 rss_kb (resident memory, /proc/self/statm; -1 without /proc)
//   map_saved     frame (the last one in the map), path, bytes, locations,
//                 ms (--save-map: every --save-every frames and at the end)
//   map_save_failed  frame, path, message (periodic: the loop goes on;
//                 the final save failing makes the exit code 1)
//   error         message (fatal: the loop ends with exit code 1)
//   summary       reason (signal | max_frames | end_of_source | error),
//                 exit_code, frames, processed, new_places, loop_closures,
//                 bad_frames, dropped, camera_lost, seconds, fps, ms_p50,
//                 ms_p99, ms_window, cpu_ms_p50/p99, store fill as in
//                 health, store_full, forget_events, forgotten_locations,
//                 removed_pirfs, rss_kb
//
// "frames" counts what the source delivered (processed + bad source
// frames); --max-frames counts the same. ms/frame is a frame's latency:
// its decode, then from the source delivering it to its decision (SIFT on
// a feature worker, port/stage, and the core on the loop's thread, with
// any wait between them); cpu_ms is that frame's own compute: SIFT's CPU
// time on its worker plus the core's on the loop's thread. "threads"
// (health, summary) is the cores the run uses (--threads).
//
// Allocation: Run() allocates nothing (fixed-size lines and windows); the
// processor (SIFT) and the source are accounted for by their own tests.
#pragma once

#include <csignal>
#include <cstdint>
#include <cstdio>

#include "json_line.h"
#include "latency_window.h"
#include "pirfnav/core/status.h"
#include "pirfnav/decision/frame_result.h"
#include "pirfnav/pipeline.h"
#include "pirfnav/port/feature_stage.h"
#include "pirfnav/port/frame_source.h"

namespace pirfnav {

// Exit codes of pirfnav-onboard (also in --help and its README).
inline constexpr int kExitOk = 0;
inline constexpr int kExitRuntime = 1;      // init failed, fatal source or output error
inline constexpr int kExitUsage = 2;        // bad command line, parameter or config file
inline constexpr int kExitUnavailable = 3;  // the source cannot be opened at start
inline constexpr int kExitMap = 4;          // --load-map refused (missing, corrupt, foreign, other config)

struct StoreFill {
  int locations = 0;
  int locations_capacity = 0;
  std::uint64_t pirfs = 0;
  std::uint64_t pirfs_capacity = 0;
  // Forgetting (Config::forget_policy): events, locations forgotten and
  // PIRFs removed since start.
  std::uint64_t forget_events = 0;
  std::uint64_t forgotten_locations = 0;
  std::uint64_t removed_pirfs = 0;
};

// What the loop runs a described frame through (the second stage): the
// core in the app.
class FrameProcessor {
 public:
  virtual ~FrameProcessor() = default;
  virtual Status Process(int frame_index, const FeatureSlot& frame, FrameResult* result) = 0;
  virtual StoreFill fill() const = 0;
};

class CoreProcessor final : public FrameProcessor {
 public:
  explicit CoreProcessor(PirfNav* core) : core_(core) {}
  Status Process(int frame_index, const FeatureSlot& frame, FrameResult* result) override {
    return ProcessFeatures(core_, frame_index, frame.descriptors, frame.points, frame.count,
                           frame.width, frame.verify(), frame.features, frame.features_ms, result);
  }
  StoreFill fill() const override {
    const LocationMap& map = core_->map();
    const Forgetting& f = core_->forgetting();
    return {map.size(), map.capacity(), map.stored_pirfs(), map.pirf_capacity(),
            f.events(), f.forgotten_locations(), f.removed_pirfs()};
  }

 private:
  PirfNav* core_;
};

// What a live source adds to FrameSource: frames it dropped, and loss of
// the device. Not needed for sources that cannot disappear.
class SourceControl {
 public:
  virtual ~SourceControl() = default;
  virtual std::uint64_t dropped() const { return 0; }
  // After Next() returned kUnavailable: is the device gone?
  virtual bool lost() const { return false; }
  virtual Status Reopen() {
    return Status::Error(StatusCode::kFailedPrecondition, "this source cannot be reopened");
  }
};

// Saves the map (--save-map): periodically and when the loop ends.
class MapCheckpoint {
 public:
  virtual ~MapCheckpoint() = default;
  virtual Status Save() = 0;
  virtual const char* path() const = 0;
  virtual std::uint64_t bytes() const = 0;  // of the last save
  virtual int locations() const = 0;
  virtual int last_frame() const = 0;
};

struct LoopSettings {
  long long max_frames = 0;     // 0: no limit
  double health_seconds = 5.0;  // 0: no health lines
  const char* source_name = "";
  double backoff_initial_s = 0.5;
  double backoff_max_s = 5.0;
  // Added to the source's frame indices (after --load-map: the map's last
  // frame + 1, so that indices keep increasing across runs).
  int frame_offset = 0;
  MapCheckpoint* checkpoint = nullptr;  // null: no saving
  long long save_every = 0;             // processed frames; 0: only at the end
  int threads = 1;                      // reported in health and summary
};

// 0.5 s, 1 s, 2 s, 4 s, 5 s, 5 s, ... (initial doubling up to max).
class Backoff {
 public:
  Backoff(double initial_s, double max_s) : initial_(initial_s), max_(max_s), next_(initial_s) {}
  double Next() {
    const double d = next_;
    next_ = next_ * 2.0 > max_ ? max_ : next_ * 2.0;
    return d;
  }
  void Reset() { next_ = initial_; }

 private:
  double initial_;
  double max_;
  double next_;
};

struct LoopTotals {
  long long frames = 0;     // delivered by the source
  long long processed = 0;  // went through the processor
  long long new_places = 0;
  long long loop_closures = 0;
  long long bad_frames = 0;  // bad images, feature errors, bad source frames
  long long store_full = 0;  // new places not stored (forget_policy 0)
  long long camera_lost = 0;
  long long camera_back = 0;
};

enum class StopReason : unsigned char { kSignal, kMaxFrames, kEndOfSource, kError };
const char* StopReasonName(StopReason reason);

class OnboardLoop {
 public:
  // `control` may be null (a source that cannot drop or disappear). The
  // stage (Init()ed) reads and describes the source's frames.
  OnboardLoop(FrameProcessor* processor, FeatureStage* stage, FrameSource* source,
              SourceControl* control, std::FILE* out, const LoopSettings& settings)
      : processor_(processor), stage_(stage), source_(source), control_(control), out_(out),
        settings_(settings) {}

  // Runs until *stop is nonzero (set by a signal handler), --max-frames,
  // the end of the source or a fatal error, then writes the summary line.
  // Returns the exit code (kExitOk, or kExitRuntime after a fatal error or
  // when the output cannot be written).
  int Run(const volatile std::sig_atomic_t* stop);

  const LoopTotals& totals() const { return totals_; }
  StopReason stop_reason() const { return reason_; }

 private:
  double Now() const;  // seconds since Run() started
  void OnFrame(const FeatureSlot& frame);
  void OnSourceError(const FeatureSlot& frame, const Status& status);
  // Camera gone: reports it, reopens with backoff until it is back or
  // *stop. False if stopped.
  bool Reconnect(const Status& why, const volatile std::sig_atomic_t* stop);
  void MaybeHealth(double now);
  void Health(double now);
  void Summary(double now, int exit_code);
  // Saves through the checkpoint and reports it; false if it failed.
  bool SaveMap();
  std::uint64_t Dropped() const { return control_ != nullptr ? control_->dropped() : 0; }
  void Write(JsonLine& line);

  FrameProcessor* processor_;
  FeatureStage* stage_;
  FrameSource* source_;
  SourceControl* control_;
  std::FILE* out_;
  LoopSettings settings_;

  LoopTotals totals_;
  LatencyWindow latency_;      // wall ms per frame
  LatencyWindow cpu_latency_;  // processing thread CPU ms (no decode)
  StopReason reason_ = StopReason::kEndOfSource;
  bool output_failed_ = false;
  std::int64_t start_ns_ = 0;
  double next_health_ = 0.0;
  double last_health_ = 0.0;
  long long last_health_processed_ = 0;
};

}  // namespace pirfnav
