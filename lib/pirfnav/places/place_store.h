// The PIRF dictionaries of all places, D = (D^1 .. D^N) (thesis eq. 3.1),
// in one contiguous store so that a single grouped nearest-neighbour search
// votes for every place at once (eq. 3.3): dictionary p is the PIRF range
// [group_begin(p), group_begin(p + 1)).
//
// Each PIRF carries a usefulness score alpha (thesis 3.3.4.1): +1 for every
// vote it casts for the right place, -1 for every vote for a wrong place.
// Votes are first counted as pending hits (one image, or one robot step),
// then committed once the right place is known, because in robot mode that
// is only decided after the whole step.
//
// Reduction drops the lowest-scored fraction R and compacts the store in
// place (order kept), so it needs no memory beyond what Init took.
#pragma once

#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/descriptor.h"

namespace pirfnav {

class PlaceStore {
 public:
  bool Init(Arena* arena, int max_places, int max_pirfs);
  void Clear();

  int places() const { return places_; }
  int max_places() const { return max_places_; }
  std::uint32_t total_pirfs() const { return group_begin_[places_]; }
  std::uint32_t max_pirfs() const { return max_pirfs_; }
  std::uint32_t place_size(int p) const {
    return group_begin_[p + 1] - group_begin_[p];
  }

  bool CanAdd(int n) const {
    return places_ < max_places_ &&
           total_pirfs() + static_cast<std::uint32_t>(n) <= max_pirfs_;
  }
  // Appends dictionary D^{places()} (scores 0); returns its id, or -1 when
  // CanAdd(n) is false.
  int Add(const Descriptor* pirfs, int n);

  const Descriptor* pirfs() const { return pirfs_; }
  const std::uint32_t* group_begin() const { return group_begin_; }
  std::int32_t score(std::uint32_t pirf) const { return scores_[pirf]; }
  int place_of(std::uint32_t pirf) const { return place_of_[pirf]; }

  void AddHit(std::uint32_t pirf) {
    if (pending_[pirf] != 0xFFFFu) ++pending_[pirf];
  }
  // alpha += hits for the PIRFs of `right_place`, alpha -= hits for all
  // others; pending hits are cleared. right_place < 0: everything is wrong.
  void CommitHits(int right_place);
  void ClearHits();

  // Drops floor(rate * n) of the lowest-scored PIRFs, n being all PIRFs
  // (per_place false) or each dictionary's own count (per_place true).
  // Ties drop the later PIRF first (older PIRFs were scored longer). A
  // dictionary always keeps at least one PIRF: reduction thins places, it
  // does not forget them (that is 3.3.4.2). Returns the number dropped.
  std::uint32_t Reduce(double rate, bool per_place);

 private:
  void SortByScore(std::uint32_t* begin, std::uint32_t* end) const;

  Descriptor* pirfs_ = nullptr;       // max_pirfs
  std::int32_t* scores_ = nullptr;    // max_pirfs
  std::uint16_t* pending_ = nullptr;  // max_pirfs (saturates)
  std::uint16_t* place_of_ = nullptr; // max_pirfs
  std::uint32_t* group_begin_ = nullptr;  // max_places + 1
  std::uint32_t* order_ = nullptr;    // max_pirfs: Reduce scratch
  std::uint8_t* drop_ = nullptr;      // max_pirfs: Reduce scratch
  std::uint32_t* left_ = nullptr;     // max_places: Reduce scratch
  int max_places_ = 0;
  std::uint32_t max_pirfs_ = 0;
  int places_ = 0;
};

}  // namespace pirfnav
