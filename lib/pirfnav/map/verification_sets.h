// Verification sets: keypoints of the frame each location was made from,
// kept for geometric verification (Config::geom_keypoints).
//
// A location's PIRFs are the few features that survived the whole window
// (often 10-40 on real scenes), so a revisit shares too few of them for a
// two-view fit; the frame itself had hundreds of keypoints. Each location
// keeps the strongest K of them (position and an 8-bit RootSIFT code, the
// compact store's Quantise: 132 bytes a keypoint), and the verifier matches
// the query frame's own keypoints against that set.
//
// One pool for all locations, in map order, like the PIRF store: location i
// owns keypoints [begin(i), begin(i + 1)), so a map of many small sets and
// one of few large ones both fit the capacity taken at Init. The map
// (LocationMap) owns the sets and keeps them index for index with its
// locations: Add appends an empty set, Compact moves the survivors' sets
// down with them. Only the newest location's set can be filled (Fill);
// when the pool has no room for it, the sets of the least useful older
// locations are dropped first (MakeRoom; those places fall back to PIRF
// verification, their PIRFs stay).
//
// Two views. A frame with too few PIRFs to be a location (a bad image,
// thesis 4.2: the first frame of a run, a turn that cuts the chains) still
// shows its place, often with as many keypoints as its neighbours; real
// sequences have many (the rtabmap sample: 6 of its first 40 frames), and
// a revisit of what only that frame saw had nothing to verify against.
// Such a frame's keypoints are held (Hold) until the next frame: if that
// one makes a location, they become the location's second view, the tail
// of its set; any other outcome drops them (a featureless frame that
// skip_featureless_frames keeps out of the window is no outcome: it
// leaves them held). The two views are two camera poses, so each is
// fitted on its own (one F cannot explain both).
#pragma once

#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/image_point.h"
#include "pirfnav/index/compact.h"

namespace pirfnav {

struct Location;

// The set of a frame: its first n keypoints (strongest first) with a
// known position, as 8-bit codes (Quantise) and stored positions, at most
// cap of them; returns how many. The rule the map's sets follow (Fill), and
// what pirfnav-bench's chance table verifies against.
int EncodeSet(const Descriptor* descriptors, const ImagePoint* points, int n, int cap,
              CompactDescriptor* codes, StoredPoint* stored);

class VerificationSets {
 public:
  // capacity 0: no sets (every set stays empty and nothing is taken).
  // hold_cap: the held view's capacity in keypoints (0: no second views).
  bool Init(Arena* arena, int max_locations, std::uint32_t capacity, int hold_cap = 0);
  void Clear();

  int size() const { return size_; }
  std::uint32_t capacity() const { return capacity_; }
  std::uint32_t stored() const { return begin_ != nullptr ? begin_[size_] : 0; }
  std::uint32_t begin(int i) const { return begin_ != nullptr ? begin_[i] : 0; }
  int count(int i) const {
    return begin_ != nullptr ? static_cast<int>(begin_[i + 1] - begin_[i]) : 0;
  }
  // The set's views: its source frame's keypoints [begin(i), begin(i) +
  // own_count(i)), then the second view's (second_count(i), 0 when none)
  // from frame second_frame(i) (-1 when none).
  int second_count(int i) const { return second_ != nullptr ? second_[i] : 0; }
  int own_count(int i) const { return count(i) - second_count(i); }
  int second_frame(int i) const { return second_count(i) > 0 ? second_frame_[i] : -1; }
  const CompactDescriptor* descriptors() const { return descriptors_; }
  const StoredPoint* points() const { return points_; }

  // A new last location, with an empty set.
  void AppendEmpty();
  // Fills the last location's (empty) set with n keypoints, as many as the
  // pool holds, then the held view as its second (dropped either way);
  // returns how many were kept in all. Points that are not known are left
  // out (a set is for fitting).
  int Fill(const Descriptor* descriptors, const ImagePoint* points, int n);

  // The held view: a bad image's strongest keypoints (at most the
  // hold_cap given to Init), waiting to become the second view of the
  // location the next frame makes. Hold replaces what was held; returns
  // how many were kept.
  int Hold(const Descriptor* descriptors, const ImagePoint* points, int n, int frame);
  void DropHeld() { held_count_ = 0; held_frame_ = -1; }
  int held_count() const { return held_count_; }
  int held_frame() const { return held_frame_; }
  int hold_capacity() const { return hold_cap_; }
  const CompactDescriptor* held_descriptors() const { return held_codes_; }
  const StoredPoint* held_points() const { return held_points_; }
  // Frees room for `need` keypoints, and at least `slice` (the cost of the
  // compaction is then paid once per slice of new sets), by emptying the
  // sets of the least useful locations but the last: lowest last_seen +
  // hit_frames x hits, ties to the older (the forgetting rule, map/
  // forgetting.h). Returns the sets emptied.
  int MakeRoom(std::uint32_t need, std::uint32_t slice, const Location* locations,
               int hit_frames);
  // Compaction, in location order: the set of old location `from` becomes
  // that of location `to` (to <= from, called with increasing both), then
  // Truncate(kept) ends it.
  void MoveSet(int from, int to);
  void Truncate(int n);

  // Persistence: append a location whose n keypoints (the last `second`
  // of them the second view, from frame second_frame) the loader writes at
  // mutable_*()[stored()..stored() + n) itself (n <= room, second <= n).
  void RestoreSet(int n, int second, int second_frame);
  CompactDescriptor* mutable_descriptors() { return descriptors_; }
  StoredPoint* mutable_points() { return points_; }
  // ... and the held view, n <= hold_capacity() keypoints written at
  // mutable_held_*() by the loader.
  void RestoreHeld(int n, int frame) { held_count_ = n; held_frame_ = n > 0 ? frame : -1; }
  CompactDescriptor* mutable_held_descriptors() { return held_codes_; }
  StoredPoint* mutable_held_points() { return held_points_; }

 private:
  // Moves the n keypoints at `from` to `to` (to <= from).
  void MoveKeypoints(std::uint32_t to, std::uint32_t from, std::uint32_t n);

  std::uint32_t* begin_ = nullptr;  // max_locations + 1 (nullptr: no sets)
  CompactDescriptor* descriptors_ = nullptr;  // capacity
  StoredPoint* points_ = nullptr;             // capacity
  int* order_ = nullptr;                      // max_locations (MakeRoom)
  std::uint16_t* second_ = nullptr;           // max_locations: second view's count
  std::int32_t* second_frame_ = nullptr;      // max_locations: its frame
  CompactDescriptor* held_codes_ = nullptr;   // hold_cap
  StoredPoint* held_points_ = nullptr;        // hold_cap
  int hold_cap_ = 0;
  int held_count_ = 0;
  int held_frame_ = -1;
  std::uint32_t capacity_ = 0;
  int max_locations_ = 0;
  int size_ = 0;
  // MoveSet's write position.
  std::uint32_t write_ = 0;
};

}  // namespace pirfnav
