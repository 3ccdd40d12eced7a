#include "pirfnav/map/location_map.h"

#include <cstring>

namespace pirfnav {

bool LocationMap::Init(Arena* arena, int max_locations, int max_stored_pirfs) {
  return Init(arena, max_locations, max_stored_pirfs, MapStoreOptions{});
}

bool LocationMap::Init(Arena* arena, int max_locations, int max_stored_pirfs,
                       const MapStoreOptions& options) {
  max_locations_ = max_locations;
  max_pirfs_ = static_cast<std::uint32_t>(max_stored_pirfs);
  const auto n_loc = static_cast<std::size_t>(max_locations);
  locations_ = arena->Take<Location>(n_loc);
  group_begin_ = arena->Take<std::uint32_t>(n_loc + 1);
  pirfs_ = nullptr;
  compact_ = nullptr;
  bool store = false;
  has_index_ = options.index;
  index_bytes_ = 0;
  if (options.compact || options.index) {
    compact_ = arena->Take<CompactDescriptor>(static_cast<std::size_t>(max_stored_pirfs));
    store = compact_ != nullptr;
    if (has_index_) {
      const std::size_t before = arena->used();
      store = index_.Init(arena, max_stored_pirfs, compact_) && store;
      index_bytes_ = arena->used() - before;
    }
  } else {
    pirfs_ = arena->Take<Descriptor>(static_cast<std::size_t>(max_stored_pirfs));
    store = pirfs_ != nullptr;
  }
  size_ = 0;
  return locations_ && group_begin_ && store;
}

Descriptor LocationMap::pirf(std::uint32_t i) const {
  if (pirfs_ != nullptr) return pirfs_[i];
  Descriptor d;
  Dequantise(compact_[i], &d);
  return d;
}

int LocationMap::LocationOfPirf(std::uint32_t i) const {
  // Last location whose first PIRF is <= i.
  int lo = 0, hi = size_;  // answer in [lo, hi)
  while (hi - lo > 1) {
    const int mid = lo + (hi - lo) / 2;
    if (group_begin_[mid] <= i) lo = mid; else hi = mid;
  }
  return lo;
}

int LocationMap::FindBySourceFrame(int source_frame) const {
  int lo = 0, hi = size_;  // source frames increase with the index
  while (lo < hi) {
    const int mid = lo + (hi - lo) / 2;
    if (locations_[mid].source_frame < source_frame) lo = mid + 1; else hi = mid;
  }
  return lo < size_ && locations_[lo].source_frame == source_frame ? lo : -1;
}

void LocationMap::Clear() {
  size_ = 0;
  group_begin_[0] = 0;
  if (has_index_) index_.Clear();
}

Status LocationMap::Add(int source_frame, const Descriptor* pirfs,
                        int n_pirf) {
  if (size_ == max_locations_) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "location store full (%d locations)", max_locations_);
  }
  const std::uint32_t begin = group_begin_[size_];
  if (begin + static_cast<std::uint32_t>(n_pirf) > max_pirfs_) {
    return Status::Error(StatusCode::kResourceExhausted,
                         "PIRF store full (%u of %u used, %d more needed)",
                         begin, max_pirfs_, n_pirf);
  }
  if (compact_ != nullptr) {
    for (int k = 0; k < n_pirf; ++k) Quantise(pirfs[k], compact_ + begin + k);
    if (has_index_) {
      for (int k = 0; k < n_pirf; ++k) {
        index_.Insert(begin + static_cast<std::uint32_t>(k));  // room: checked above
      }
    }
  } else {
    std::memcpy(static_cast<void*>(pirfs_ + begin), pirfs,
                static_cast<std::size_t>(n_pirf) * sizeof(Descriptor));
  }
  locations_[size_] = Location{source_frame, begin,
                               static_cast<std::uint16_t>(n_pirf)};
  group_begin_[size_ + 1] = begin + static_cast<std::uint32_t>(n_pirf);
  ++size_;
  return Status::Ok();
}

void LocationMap::RestoreLocation(int source_frame, int n_pirf) {
  const std::uint32_t begin = group_begin_[size_];
  locations_[size_] = Location{source_frame, begin, static_cast<std::uint16_t>(n_pirf)};
  group_begin_[size_ + 1] = begin + static_cast<std::uint32_t>(n_pirf);
  ++size_;
}

void LocationMap::RebuildIndex() {
  if (!has_index_) return;
  // Add() inserts every PIRF in id order and nothing else changes the
  // index, so inserting them again in that order rebuilds the very same
  // tree (Insert is deterministic). A store that removes PIRFs (forgetting)
  // breaks this: then the index itself must be saved.
  index_.Clear();
  for (std::uint32_t i = 0; i < stored_pirfs(); ++i) index_.Insert(i);
}

int LocationMap::CandidateCount(int frame, int exclusion_window) const {
  int n = size_;
  while (n > 0 && frame - locations_[n - 1].source_frame <= exclusion_window) {
    --n;
  }
  return n;
}

}  // namespace pirfnav
