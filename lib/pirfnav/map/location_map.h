// The map: locations L_1..L_n in creation order, each with its model M_i.
//
// All models live in one contiguous PIRF store, location after location, so
// that step 1 can treat the store as one matrix and a location as a row
// range (group_begin). Creation order means index neighbours are time
// neighbours, which steps 2 and 4 rely on.
//
// Policy when full: Add() returns ResourceExhausted and changes nothing;
// the caller still reports a decision for the frame (forgetting is a later
// policy, see issue "Long-term operation").
//
// The store holds floats (pirfs()) or, with MapStoreOptions::compact, 128
// bytes per PIRF (compact_pirfs(), see pirfnav/index/compact.h); pirf(i)
// reads either as a float descriptor.
#pragma once

#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/status.h"
#include "pirfnav/index/compact.h"
#include "pirfnav/index/pirf_index.h"

namespace pirfnav {

struct Location {
  int source_frame = -1;      // the input frame whose model this is
  std::uint32_t first_pirf = 0;
  std::uint16_t n_pirf = 0;
};

struct MapStoreOptions {
  bool compact = false;  // uint8 store (Config::compact_store)
  bool index = false;    // PirfIndex over it (Config::pirf_index; implies compact)
};

class LocationMap {
 public:
  bool Init(Arena* arena, int max_locations, int max_stored_pirfs);
  bool Init(Arena* arena, int max_locations, int max_stored_pirfs,
            const MapStoreOptions& options);

  Status Add(int source_frame, const Descriptor* pirfs, int n_pirf);
  void Clear();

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
  std::size_t index_bytes() const { return index_bytes_; }
  // The location owning stored PIRF i (i < stored_pirfs()).
  int LocationOfPirf(std::uint32_t i) const;
  // The location created by `source_frame`, or -1.
  int FindBySourceFrame(int source_frame) const;
  // size() + 1 entries: location i owns PIRFs [group_begin[i], group_begin[i+1]).
  const std::uint32_t* group_begin() const { return group_begin_; }

  // Persistence hooks (lib/pirfnav/persist), for records the loader has
  // already validated (frames increasing, counts within capacity): append a
  // location whose n_pirf PIRFs the loader writes into the store itself,
  // then rebuild the index from the store in id order.
  void RestoreLocation(int source_frame, int n_pirf);
  Descriptor* mutable_pirfs() { return pirfs_; }
  CompactDescriptor* mutable_compact_pirfs() { return compact_; }
  void RebuildIndex();

  // Locations eligible as loop-closure candidates at `frame`: those created
  // more than `exclusion_window` frames ago. They form a prefix of the map.
  int CandidateCount(int frame, int exclusion_window) const;

 private:
  Location* locations_ = nullptr;
  std::uint32_t* group_begin_ = nullptr;
  Descriptor* pirfs_ = nullptr;
  CompactDescriptor* compact_ = nullptr;
  PirfIndex index_;
  bool has_index_ = false;
  std::size_t index_bytes_ = 0;
  int max_locations_ = 0;
  std::uint32_t max_pirfs_ = 0;
  int size_ = 0;
};

}  // namespace pirfnav
