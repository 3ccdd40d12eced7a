#include "pirfnav/map/location_map.h"

#include <algorithm>
#include <cstring>

#include "pirfnav/core/bits.h"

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
  ordinal_ = arena->Take<std::uint32_t>(n_loc);
  scores_ = arena->Take<std::int16_t>(static_cast<std::size_t>(max_stored_pirfs));
  points_ = arena->Take<StoredPoint>(static_cast<std::size_t>(max_stored_pirfs));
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
  const std::size_t before_sets = arena->used();
  const bool sets =
      sets_.Init(arena, max_locations, options.keypoint_capacity, options.view_keypoints);
  sets_bytes_ = arena->used() - before_sets;
  size_ = 0;
  next_ordinal_ = 0;
  return locations_ && group_begin_ && ordinal_ && scores_ && points_ && store && sets;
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
  next_ordinal_ = 0;
  group_begin_[0] = 0;
  sets_.Clear();
  if (has_index_) index_.Clear();
}

bool LocationMap::Fits(int n_pirf) const {
  return size_ < max_locations_ &&
         group_begin_[size_] + static_cast<std::uint32_t>(n_pirf) <= max_pirfs_;
}

void LocationMap::StorePirfs(std::uint32_t at, const Descriptor* pirfs,
                             const StoredPoint* points, int n) {
  if (compact_ != nullptr) {
    for (int k = 0; k < n; ++k) Quantise(pirfs[k], compact_ + at + k);
    if (has_index_) {
      for (int k = 0; k < n; ++k) {
        index_.Insert(at + static_cast<std::uint32_t>(k));  // room: checked by the caller
      }
    }
  } else {
    std::memcpy(static_cast<void*>(pirfs_ + at), pirfs,
                static_cast<std::size_t>(n) * sizeof(Descriptor));
  }
  std::fill(scores_ + at, scores_ + at + n, std::int16_t{0});
  if (points != nullptr) {
    std::memcpy(points_ + at, points, static_cast<std::size_t>(n) * sizeof(StoredPoint));
  } else {
    std::fill(points_ + at, points_ + at + n, StoredPoint{});
  }
}

void LocationMap::MovePirfs(std::uint32_t to, std::uint32_t from,
                            std::uint32_t n) {
  if (compact_ != nullptr) {
    std::memmove(static_cast<void*>(compact_ + to), compact_ + from,
                 n * sizeof(CompactDescriptor));
  } else {
    std::memmove(static_cast<void*>(pirfs_ + to), pirfs_ + from,
                 n * sizeof(Descriptor));
  }
  std::memmove(scores_ + to, scores_ + from, n * sizeof(std::int16_t));
  std::memmove(points_ + to, points_ + from, n * sizeof(StoredPoint));
}

Status LocationMap::Add(int source_frame, const Descriptor* pirfs,
                        int n_pirf) {
  return Add(source_frame, pirfs, nullptr, n_pirf);
}

Status LocationMap::Add(int source_frame, const Descriptor* pirfs,
                        const StoredPoint* points, int n_pirf) {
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
  StorePirfs(begin, pirfs, points, n_pirf);
  AppendRecord(source_frame, n_pirf);
  return Status::Ok();
}

void LocationMap::AppendRecord(int source_frame, int n_pirf) {
  const std::uint32_t begin = group_begin_[size_];
  Location loc;
  loc.source_frame = source_frame;
  loc.first_pirf = begin;
  loc.n_pirf = static_cast<std::uint16_t>(n_pirf);
  loc.last_seen = source_frame;
  locations_[size_] = loc;
  ordinal_[size_] = next_ordinal_++;
  group_begin_[size_ + 1] = begin + static_cast<std::uint32_t>(n_pirf);
  ++size_;
  sets_.AppendEmpty();
}

void LocationMap::RestoreLocation(int source_frame, int n_pirf) {
  AppendRecord(source_frame, n_pirf);
}

int LocationMap::StoreKeypoints(const Descriptor* descriptors, const ImagePoint* points,
                                int n, std::uint32_t slice, int hit_frames) {
  if (size_ == 0 || n <= 0 || sets_.capacity() == 0) {
    sets_.DropHeld();
    return 0;
  }
  const auto need = static_cast<std::uint32_t>(n + sets_.held_count());
  sets_.MakeRoom(need, slice, locations_, hit_frames);  // if full
  return sets_.Fill(descriptors, points, n);
}

void LocationMap::RebuildIndex() {
  if (!has_index_) return;
  // Without forgetting and model update, Add() inserts every PIRF in id
  // order and nothing else changes the index, so inserting them again in
  // that order rebuilds the very same tree (Insert is deterministic).
  // Compact() (Remap) and MergeInto() (ShiftIds) change it in other ways:
  // after those the rebuilt tree holds the same ids in another shape, and
  // index searches (approximate by design) may differ from the
  // uninterrupted run's. The map file therefore saves the tree itself
  // (INDX, persist/index_section.h) and rebuilds only maps without it.
  index_.Clear();
  for (std::uint32_t i = 0; i < stored_pirfs(); ++i) index_.Insert(i);
}

std::uint32_t LocationMap::Compact(const std::uint64_t* drop_pirf,
                                   const std::uint8_t* drop_location,
                                   std::uint32_t* new_id) {
  const std::uint32_t before = group_begin_[size_];
  std::uint32_t w = 0;
  int kept = 0;
  for (int i = 0; i < size_; ++i) {
    Location loc = locations_[i];
    const bool gone = drop_location != nullptr && drop_location[i] != 0;
    const std::uint32_t first = w;
    const std::uint32_t end = loc.first_pirf + loc.n_pirf;
    for (std::uint32_t id = loc.first_pirf; id < end; ++id) {
      if (gone || (drop_pirf != nullptr && BitTest(drop_pirf, id))) {
        new_id[id] = kRemovedPirf;
        continue;
      }
      new_id[id] = w;
      if (w != id) MovePirfs(w, id, 1);  // w < id: never overwrites unread rows
      ++w;
    }
    if (w == first) continue;  // forgotten, or left without PIRFs
    loc.first_pirf = first;
    loc.n_pirf = static_cast<std::uint16_t>(w - first);
    locations_[kept] = loc;
    ordinal_[kept] = ordinal_[i];
    group_begin_[kept] = first;
    sets_.MoveSet(i, kept);
    ++kept;
  }
  size_ = kept;
  sets_.Truncate(kept);
  group_begin_[kept] = w;
  if (has_index_) index_.Remap(new_id, before);
  return before - w;
}

void LocationMap::MergeInto(int i, const Descriptor* pirfs, int n) {
  if (n <= 0) return;
  const auto un = static_cast<std::uint32_t>(n);
  const std::uint32_t at = group_begin_[i + 1];
  const std::uint32_t end = group_begin_[size_];
  MovePirfs(at + un, at, end - at);
  if (has_index_) index_.ShiftIds(at, un);
  for (int k = i + 1; k < size_; ++k) locations_[k].first_pirf += un;
  for (int k = i + 1; k <= size_; ++k) group_begin_[k] += un;
  locations_[i].n_pirf = static_cast<std::uint16_t>(locations_[i].n_pirf + n);
  StorePirfs(at, pirfs, nullptr, n);
}

void LocationMap::MarkSeen(int i, int frame) {
  Location& loc = locations_[i];
  if (loc.hits < 0xffff) ++loc.hits;
  loc.last_seen = frame;
}

int LocationMap::CandidateCount(int frame, int exclusion_window) const {
  int n = size_;
  while (n > 0 && frame - locations_[n - 1].source_frame <= exclusion_window) {
    --n;
  }
  return n;
}

}  // namespace pirfnav
