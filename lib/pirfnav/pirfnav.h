// PirfNav: the core pipeline on one frame's features.
//
//   descriptors of I_t -> sequential matching -> PIRFs (M_t)
//                      -> step 1..4 against the map -> FrameResult
//
// Init() takes every byte the pipeline will ever use, sized from the
// config's capacities (see MemoryBudget), from the heap in one block or
// from a buffer the caller hands in. ProcessFrame() never allocates.
// OpenCV is not involved here: the SIFT edge lives in pirfnav/features.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdio>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/config.h"
#include "pirfnav/core/keypoint_view.h"
#include "pirfnav/decision/frame_result.h"
#include "pirfnav/decision/loop_detector.h"
#include "pirfnav/index/compact_sequential.h"
#include "pirfnav/map/forgetting.h"
#include "pirfnav/map/location_map.h"
#include "pirfnav/map/virtual_location.h"
#include "pirfnav/pirf/frame_window.h"
#include "pirfnav/pirf/pirf_extractor.h"
#include "pirfnav/pirf/sequential_matcher.h"

namespace pirfnav {

// Bytes taken at Init, per part (alignment padding included in total).
struct MemoryBudget {
  std::size_t window = 0;      // ring buffer of w_max frames
  std::size_t locations = 0;   // location records
  std::size_t pirf_store = 0;  // all models' PIRFs
  std::size_t index = 0;       // PIRF index and its search scratch (pirf_index)
  std::size_t verification_sets = 0;  // keypoints kept per location (geom_keypoints)
  std::size_t virtual_location = 0;
  std::size_t forgetting = 0;  // marks, id map, order (forget_policy > 0)
  std::size_t scratch = 0;     // M_t, step-1 scores, search blocks
  std::size_t total = 0;
  void Print(std::FILE* out) const;
};

class PirfNav {
 public:
  PirfNav() = default;
  PirfNav(const PirfNav&) = delete;
  PirfNav& operator=(const PirfNav&) = delete;

  // What Init() will take for this config (validates it first).
  static Result<MemoryBudget> Budget(const Config& config);

  // Validates config (InvalidArgument naming the field) and takes memory
  // from the heap (one block) ...
  Status Init(const Config& config);
  // ... or from `buffer` (at least Budget(config).total bytes, any alignment).
  Status Init(const Config& config, void* buffer, std::size_t bytes);

  // Processes frame `frame_index` (strictly increasing; gaps allowed for
  // skipped input) given its descriptors (unit length, n <= max_keypoints;
  // extra ones are ignored). Fills every field of *result except
  // time.decode_ms and time.features_ms, which belong to the caller.
  // Without keypoint positions (this overload, or points == nullptr below)
  // no closure can be verified, so while geom_verify is on (the default) a
  // frame with n > 0 is refused with InvalidArgument, changing nothing,
  // rather than answered Ok with every candidate rejected_by_geometry. Use
  // this overload with geom_verify 0.
  Status ProcessFrame(int frame_index, const Descriptor* descriptors, int n,
                      FrameResult* result);
  // The same with each keypoint's position in pixels (index for index with
  // the descriptors), which geometric verification needs.
  Status ProcessFrame(int frame_index, const Descriptor* descriptors,
                      const ImagePoint* points, int n, FrameResult* result);
  // The same with the width in pixels of the image the points lie in, which
  // the shift limit (geom_max_shift) is a fraction of. Without it (<= 0,
  // or the overload above) the width is taken as the span of the frame's
  // keypoints, which SIFT spreads from border to border of a frame with
  // texture enough to close a loop on.
  Status ProcessFrame(int frame_index, const Descriptor* descriptors,
                      const ImagePoint* points, int n, float image_width,
                      FrameResult* result);
  // The same with the keypoints geometric verification uses given apart
  // (`verify`, strongest first, positions in the same pixels as `points`):
  // the query's keypoints for this frame, and the verification set if it
  // becomes a location. For a detection at a fixed working width
  // (geom_feature_max_width) while the PIRFs come from a finer one, so the
  // verification's bars mean the same at every input size. verify.count 0
  // (or the overloads above): the frame's own keypoints. Read during the
  // call only (what is kept is copied).
  Status ProcessFrame(int frame_index, const Descriptor* descriptors,
                      const ImagePoint* points, int n, float image_width,
                      const KeypointView& verify, FrameResult* result);

  // Adds a location to the map as if frame `source_frame` had been a new
  // place (M_0 samples included): for loading a map built elsewhere or for
  // benchmarking at a given map size. source_frame must exceed every frame
  // seen so far, later ProcessFrame() indices must exceed it, and n_pirf is
  // in [1, max_pirfs_per_image]. ResourceExhausted when the map is full
  // (with a forget_policy, forgetting makes room first, as for a frame).
  Status AddLocation(int source_frame, const Descriptor* pirfs, int n_pirf);
  // The same with each PIRF's keypoint position (nullptr: unknown).
  Status AddLocation(int source_frame, const Descriptor* pirfs,
                     const ImagePoint* points, int n_pirf);

  // Forgets everything learnt (map, M_0, window, PRNG reset to the seed);
  // keeps the memory.
  void Reset();

  const Config& config() const { return config_; }
  const LocationMap& map() const { return map_; }
  const VirtualLocation& virtual_location() const { return virtual_; }
  const FrameWindow& window() const { return window_; }
  const LoopDetector& detector() const { return detector_; }
  const Forgetting& forgetting() const { return forgetting_; }
  const MemoryBudget& budget() const { return budget_; }
  // M_t of the last processed frame, and its PIRFs' keypoint positions.
  const Descriptor* last_model() const { return model_; }
  const ImagePoint* last_model_points() const { return model_points_; }
  int frames_processed() const { return frames_processed_; }
  // Index of the last frame processed or added (-1: none yet); the next
  // ProcessFrame() index must exceed it.
  int last_frame() const { return last_frame_; }
  bool initialised() const { return initialised_; }

 private:
  // Saves and restores every member below (lib/pirfnav/persist).
  friend class MapFile;

  // buffer == nullptr: take one heap block.
  Status InitInto(const Config& config, void* buffer, std::size_t bytes);
  Status Carve(Arena* arena, MemoryBudget* budget);
  // Bookkeeping every frame ends with (M_0 rebuild schedule, map sizes).
  void FinishFrame(FrameResult* result,
                   std::chrono::steady_clock::time_point start);
  // Adds M_t (n PIRFs) as a location, forgetting first if the policy
  // says so; fills the store outcome.
  // keypoints / keypoint_points (n_keypoints, strongest first): the
  // source frame's own, for the location's verification set (nullptr:
  // none, it is verified on its PIRFs).
  bool StoreModel(int source_frame, const Descriptor* pirfs,
                  const ImagePoint* points, int n, const Descriptor* keypoints,
                  const ImagePoint* keypoint_points, int n_keypoints, FrameResult* result);
  // A frame queried with its raw keypoints (Config::bad_image_query,
  // thin_query_pirfs): steps 1-4 and geometry on up to
  // max_pirfs_per_image of them. True (result a loop closure, scores and
  // last-seen updated) when it closes; otherwise result holds the raw
  // query's own outcome, for the caller to keep or put aside.
  bool QueryRawKeypoints(int frame_index, const WindowFrame& current,
                         FrameResult* result);
  // A bad image queried with its raw keypoints (Config::bad_image_query).
  void QueryBadImage(int frame_index, const WindowFrame& current,
                     FrameResult* result);
  // A thin frame (fewer PIRFs than thin_query_pirfs) its PIRFs did not
  // close, queried with its raw keypoints too; true when that closes.
  bool QueryThinFrame(int frame_index, const WindowFrame& current,
                      FrameResult* result);
  // Loop closure to location j: scores, hits, and model_update's merge.
  void OnLoopClosure(int frame, int j, int n_pirf, FrameResult* result);

  Config config_;
  Arena arena_;
  MemoryBudget budget_;
  FrameWindow window_;
  SearchScratch search_;
  CompactSequentialMatcher compact_matcher_;  // compact_sequential only
  PirfExtractor extractor_;
  LocationMap map_;
  VirtualLocation virtual_;
  LoopDetector detector_;
  Forgetting forgetting_;
  Descriptor* model_ = nullptr;  // M_t, max_pirfs_per_image
  Descriptor* merge_ = nullptr;  // model_update: M_t's new PIRFs
  ImagePoint* points_ = nullptr;        // I_t's keypoints, max_keypoints
  bool have_points_ = false;            // the caller gave them for I_t
  int* model_features_ = nullptr;       // I_t's feature of each PIRF of M_t
  ImagePoint* model_points_ = nullptr;  // position of each PIRF of M_t
  // A raw-keypoint query's model and positions (max_pirfs_per_image), apart
  // from M_t: a thin frame that the query does not close is stored as M_t.
  Descriptor* raw_model_ = nullptr;  // thin_query_pirfs > 0 only
  ImagePoint* raw_points_ = nullptr;
  double raw_step1_ms_ = 0.0;  // this frame's raw-query step 1 (timing only)
  StoredPoint* stored_points_ = nullptr;  // the same as the map keeps them
  int last_window_ = 0;
  int last_frame_ = -1;
  int frames_processed_ = 0;
  bool initialised_ = false;
};

}  // namespace pirfnav
