#include "pirfnav/map/virtual_location.h"

#include <algorithm>
#include <cmath>

namespace pirfnav {

bool VirtualLocation::Init(Arena* arena, int capacity, int samples_per_model,
                           std::uint64_t seed) {
  capacity_ = capacity;
  samples_per_model_ = samples_per_model;
  const auto n = static_cast<std::size_t>(capacity);
  pirfs_ = arena->Take<Descriptor>(n);
  source_frame_ = arena->Take<int>(n);
  store_id_ = arena->Take<std::uint32_t>(n);
  enabled_ = arena->Take<std::uint8_t>(n);
  Reset(seed);
  return pirfs_ && source_frame_ && store_id_ && enabled_;
}

void VirtualLocation::Reset(std::uint64_t seed) {
  rng_ = Rng(seed);
  size_ = 0;
  replacements_ = 0;
  rebuilds_ = 0;
}

int VirtualLocation::SampleWithoutReplacement(int n, int k) {
  // Partial Fisher-Yates over 0..n-1.
  n = std::min(n, static_cast<int>(sizeof picks_ / sizeof picks_[0]));
  k = std::min(k, n);
  for (int i = 0; i < n; ++i) picks_[i] = i;
  for (int i = 0; i < k; ++i) {
    const int j = i + static_cast<int>(rng_.Below(static_cast<std::uint32_t>(n - i)));
    std::swap(picks_[i], picks_[j]);
  }
  return k;
}

void VirtualLocation::Put(int slot, int source_frame, std::uint32_t store_id,
                          const Descriptor& pirf) {
  pirfs_[slot] = pirf;
  source_frame_[slot] = source_frame;
  store_id_[slot] = store_id;
}

void VirtualLocation::Resample(int slot, const LocationMap& map, int loc) {
  const Location& l = map.location(loc);
  const std::uint32_t id =
      l.first_pirf + rng_.Below(static_cast<std::uint32_t>(l.n_pirf));
  Put(slot, l.source_frame, id, map.pirf(id));
}

int VirtualLocation::Remap(const LocationMap& map, const std::uint32_t* new_id,
                           std::uint32_t old_ids) {
  int changed = 0, kept = 0;
  for (int i = 0; i < size_; ++i) {
    const std::uint32_t old = store_id_[i];
    const std::uint32_t id = old < old_ids ? new_id[old] : old;
    const int loc = map.FindBySourceFrame(source_frame_[i]);
    if (loc < 0) {  // a forgotten place: its samples go
      ++changed;
      continue;
    }
    pirfs_[kept] = pirfs_[i];
    source_frame_[kept] = source_frame_[i];
    store_id_[kept] = id;
    if (old != kNoStoreId && id == kRemovedPirf) {  // its PIRF was dropped
      Resample(kept, map, loc);
      ++changed;
    }
    ++kept;
  }
  size_ = kept;
  return changed;
}

void VirtualLocation::ShiftStoreIds(std::uint32_t from, std::uint32_t delta) {
  for (int i = 0; i < size_; ++i) {
    if (store_id_[i] != kNoStoreId && store_id_[i] >= from) store_id_[i] += delta;
  }
}

int VirtualLocation::SamplesFor(int n_pirf) const {
  if (sample_fraction_ <= 0.0) return samples_per_model_;
  const int share = std::max(
      1, static_cast<int>(std::lround(sample_fraction_ * n_pirf)));
  return std::min(samples_per_model_, share);
}

void VirtualLocation::AddModelSamples(int source_frame, std::uint32_t first_id,
                                      const Descriptor* pirfs, int n_pirf) {
  const int k = SampleWithoutReplacement(n_pirf, SamplesFor(n_pirf));
  int replaced[256];
  int n_replaced = 0;
  for (int i = 0; i < k; ++i) {
    const Descriptor& sample = pirfs[picks_[i]];
    const std::uint32_t id =
        first_id == kNoStoreId ? kNoStoreId
                               : first_id + static_cast<std::uint32_t>(picks_[i]);
    if (size_ < capacity_) {
      // Remembered too: if M_0 fills up mid-model, the remaining samples
      // must not overwrite the ones this model just appended.
      replaced[n_replaced++] = size_;
      Put(size_++, source_frame, id, sample);
      continue;
    }
    // Full: replace a slot not already taken by this model's samples.
    int slot;
    bool fresh;
    do {
      slot = static_cast<int>(rng_.Below(static_cast<std::uint32_t>(capacity_)));
      fresh = std::find(replaced, replaced + n_replaced, slot) ==
              replaced + n_replaced;
    } while (!fresh);
    replaced[n_replaced++] = slot;
    Put(slot, source_frame, id, sample);
    ++replacements_;
  }
}

void VirtualLocation::Rebuild(const LocationMap& map) {
  size_ = 0;
  ++rebuilds_;
  const int n = map.size();
  if (n == 0) return;
  const int share = capacity_ / n;
  int extra_left = capacity_ % n;
  for (int i = 0; i < n; ++i) {
    // Selection sampling (Knuth's algorithm S): exactly extra_left of the
    // remaining n - i models get one more sample, uniformly.
    int quota = share;
    if (extra_left > 0 &&
        static_cast<int>(rng_.Below(static_cast<std::uint32_t>(n - i))) <
            extra_left) {
      ++quota;
      --extra_left;
    }
    const Location& loc = map.location(i);
    if (sample_fraction_ > 0.0) {
      quota = std::min(quota, std::max(1, static_cast<int>(sample_fraction_ * loc.n_pirf)));
    }
    const int k = SampleWithoutReplacement(loc.n_pirf, quota);
    for (int s = 0; s < k && size_ < capacity_; ++s) {
      // Through the map's accessor: a compact map holds no floats.
      const std::uint32_t id = loc.first_pirf + static_cast<std::uint32_t>(picks_[s]);
      Put(size_++, loc.source_frame, id, map.pirf(id));
    }
  }
}

const std::uint8_t* VirtualLocation::EnabledMask(int frame,
                                                 int exclusion_window) {
  for (int i = 0; i < size_; ++i) {
    enabled_[i] = frame - source_frame_[i] > exclusion_window ? 1 : 0;
  }
  return enabled_;
}

}  // namespace pirfnav
