// The map: locations L_1..L_n in creation order, each with its model M_i.
//
// All models live in one contiguous PIRF store, location after location, so
// that step 1 can treat the store as one matrix and a location as a row
// range (group_begin). Creation order means index neighbours are time
// neighbours, which steps 2 and 4 rely on.
//
// When full, Add() returns ResourceExhausted and changes nothing; with a
// forgetting policy (Config::forget_policy, pirfnav/map/forgetting.h) the
// caller first frees room with Compact(). Compact() and MergeInto() move
// PIRFs in place, so a location stays a row range of one contiguous store.
//
// Each location also has a creation ordinal (how many locations were added
// before it, forgotten ones included). Without forgetting it equals the
// index; after forgetting, steps 2-4 measure "time neighbour" distance in
// ordinals (see LoopDetector), so a gap left by a forgotten place stays a
// gap instead of pulling the places either side of it together.
//
// Every stored PIRF carries a usefulness score (thesis 3.3.4.1, updated by
// UpdatePirfScores in forgetting.h) and the position of its keypoint in the
// location's source frame (for geometric verification; StoredPoint::kUnknown
// when added without positions or merged from another frame), both moved
// with it by Compact/MergeInto.
//
// The store holds floats (pirfs()) or, with MapStoreOptions::compact, 128
// bytes per PIRF (compact_pirfs(), see pirfnav/index/compact.h); pirf(i)
// reads either as a float descriptor.
#pragma once

#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/image_point.h"
#include "pirfnav/core/status.h"
#include "pirfnav/index/compact.h"
#include "pirfnav/index/pirf_index.h"
#include "pirfnav/map/verification_sets.h"

namespace pirfnav {

struct Location {
  int source_frame = -1;      // the input frame whose model this is
  std::uint32_t first_pirf = 0;
  std::uint16_t n_pirf = 0;
  std::uint16_t hits = 0;     // accepted loop closures to it (saturates)
  int last_seen = -1;         // its source frame, then its last loop closure
};

// Compact()'s new_id entry of a removed PIRF.
inline constexpr std::uint32_t kRemovedPirf = 0xffffffffu;

struct MapStoreOptions {
  bool compact = false;  // uint8 store (Config::compact_store)
  bool index = false;    // PirfIndex over it (Config::pirf_index; implies compact)
  // Keypoints of all verification sets together (Config::geom_keypoint_store;
  // 0: none, verification uses the PIRFs alone).
  std::uint32_t keypoint_capacity = 0;
  // Keypoints of a bad image held for the next location's second view
  // (Config::geom_keypoints with geom_bad_image_views; 0: no second views).
  int view_keypoints = 0;
};

class LocationMap {
 public:
  bool Init(Arena* arena, int max_locations, int max_stored_pirfs);
  bool Init(Arena* arena, int max_locations, int max_stored_pirfs,
            const MapStoreOptions& options);

  Status Add(int source_frame, const Descriptor* pirfs, int n_pirf);
  // The same with each PIRF's keypoint position (nullptr: unknown).
  Status Add(int source_frame, const Descriptor* pirfs,
             const StoredPoint* points, int n_pirf);
  // Whether Add() of n_pirf PIRFs would find room.
  bool Fits(int n_pirf) const;
  void Clear();

  // Removes, in place, every PIRF whose bit is set in drop_pirf (bit id % 64
  // of word id / 64) and every
  // location with drop_location[i] != 0 (all its PIRFs with it; a location
  // left without PIRFs goes too). What remains keeps its order. new_id
  // (pirf_capacity() entries) receives each old id's new id, kRemovedPirf
  // for the removed; the index follows. Returns the PIRFs removed.
  std::uint32_t Compact(const std::uint64_t* drop_pirf,
                        const std::uint8_t* drop_location, std::uint32_t* new_id);
  // Appends n PIRFs to location i's model (score 0, position unknown: they
  // were seen from another frame than the location's), moving the models
  // after it up in place; ids >= the insertion point shift by n (the index
  // follows; callers holding store ids shift them too). The caller checks
  // room (store and per-image cap).
  void MergeInto(int i, const Descriptor* pirfs, int n);
  // A loop closure to location i at `frame` (hits, last_seen).
  void MarkSeen(int i, int frame);

  // The verification sets, index for index with the locations: Add gives
  // the new location an empty one, Compact keeps a survivor's with it.
  const VerificationSets& sets() const { return sets_; }
  // Fills the newest location's set with n keypoints of its source frame,
  // strongest first, and the held view as its second; when the pool is
  // full, the sets of the least useful older locations are emptied first
  // (VerificationSets::MakeRoom, at least `slice` keypoints at a time).
  // Returns the keypoints kept (both views).
  int StoreKeypoints(const Descriptor* descriptors, const ImagePoint* points, int n,
                     std::uint32_t slice, int hit_frames);
  // A bad image's keypoints, held for the next location (VerificationSets::
  // Hold); dropped by anything but that location.
  int HoldView(const Descriptor* descriptors, const ImagePoint* points, int n, int frame) {
    return sets_.Hold(descriptors, points, n, frame);
  }
  void DropHeldView() { sets_.DropHeld(); }
  VerificationSets& mutable_sets() { return sets_; }

  // Usefulness score of each stored PIRF (stored_pirfs() entries).
  const std::int16_t* scores() const { return scores_; }
  std::int16_t* mutable_scores() { return scores_; }
  // Keypoint position of each stored PIRF (stored_pirfs() entries).
  const StoredPoint* points() const { return points_; }
  StoredPoint* mutable_points() { return points_; }
  // Creation ordinal of each location (size() entries, increasing).
  const std::uint32_t* ordinals() const { return ordinal_; }
  std::uint32_t locations_added() const { return next_ordinal_; }

  int size() const { return size_; }
  int capacity() const { return max_locations_; }
  std::uint32_t stored_pirfs() const { return group_begin_[size_]; }
  std::uint32_t pirf_capacity() const { return max_pirfs_; }
  const Location& location(int i) const { return locations_[i]; }
  bool compact() const { return compact_ != nullptr; }
  // The float store (nullptr when compact) ...
  const Descriptor* pirfs() const { return pirfs_; }
  // ... or the compact one (nullptr when float).
  const CompactDescriptor* compact_pirfs() const { return compact_; }
  // PIRF i of the store as a float descriptor (dequantised when compact).
  Descriptor pirf(std::uint32_t i) const;
  // The index over the store (nullptr unless MapStoreOptions::index), and
  // the bytes it took at Init.
  const PirfIndex* index() const { return has_index_ ? &index_ : nullptr; }
  // For the map file only: it restores a saved tree instead of rebuilding.
  PirfIndex* mutable_index() { return has_index_ ? &index_ : nullptr; }
  std::size_t index_bytes() const { return index_bytes_; }
  // Bytes the verification sets took at Init.
  std::size_t sets_bytes() const { return sets_bytes_; }
  // The location owning stored PIRF i (i < stored_pirfs()).
  int LocationOfPirf(std::uint32_t i) const;
  // The location created by `source_frame`, or -1.
  int FindBySourceFrame(int source_frame) const;
  // size() + 1 entries: location i owns PIRFs [group_begin[i], group_begin[i+1]).
  const std::uint32_t* group_begin() const { return group_begin_; }

  // Persistence hooks (lib/pirfnav/persist), for records the loader has
  // already validated (frames and ordinals increasing, counts within
  // capacity): append a location whose n_pirf PIRFs (scores, points) the loader
  // writes into the store itself, set its forgetting record and the next
  // ordinal, then rebuild the index from the store in id order (maps
  // without a saved tree; with one the loader fills mutable_index()).
  void RestoreLocation(int source_frame, int n_pirf);
  void RestoreSeen(int i, std::uint16_t hits, int last_seen, std::uint32_t ordinal) {
    locations_[i].hits = hits;
    locations_[i].last_seen = last_seen;
    ordinal_[i] = ordinal;
  }
  void RestoreNextOrdinal(std::uint32_t next) { next_ordinal_ = next; }
  Descriptor* mutable_pirfs() { return pirfs_; }
  CompactDescriptor* mutable_compact_pirfs() { return compact_; }
  void RebuildIndex();

  // Locations eligible as loop-closure candidates at `frame`: those created
  // more than `exclusion_window` frames ago. They form a prefix of the map.
  int CandidateCount(int frame, int exclusion_window) const;

 private:
  void StorePirfs(std::uint32_t at, const Descriptor* pirfs,
                  const StoredPoint* points, int n);
  // The record of a new last location whose PIRFs are in the store.
  void AppendRecord(int source_frame, int n_pirf);
  void MovePirfs(std::uint32_t to, std::uint32_t from, std::uint32_t n);

  Location* locations_ = nullptr;
  std::uint32_t* ordinal_ = nullptr;
  std::uint32_t next_ordinal_ = 0;
  std::int16_t* scores_ = nullptr;
  StoredPoint* points_ = nullptr;
  std::uint32_t* group_begin_ = nullptr;
  Descriptor* pirfs_ = nullptr;
  CompactDescriptor* compact_ = nullptr;
  PirfIndex index_;
  VerificationSets sets_;
  bool has_index_ = false;
  std::size_t index_bytes_ = 0;
  std::size_t sets_bytes_ = 0;
  int max_locations_ = 0;
  std::uint32_t max_pirfs_ = 0;
  int size_ = 0;
};

}  // namespace pirfnav
