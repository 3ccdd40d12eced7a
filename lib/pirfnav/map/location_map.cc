#include "pirfnav/map/location_map.h"

#include <cstring>

namespace pirfnav {

bool LocationMap::Init(Arena* arena, int max_locations, int max_stored_pirfs) {
  max_locations_ = max_locations;
  max_pirfs_ = static_cast<std::uint32_t>(max_stored_pirfs);
  const auto n_loc = static_cast<std::size_t>(max_locations);
  locations_ = arena->Take<Location>(n_loc);
  group_begin_ = arena->Take<std::uint32_t>(n_loc + 1);
  pirfs_ = arena->Take<Descriptor>(static_cast<std::size_t>(max_stored_pirfs));
  size_ = 0;
  return locations_ && group_begin_ && pirfs_;
}

void LocationMap::Clear() {
  size_ = 0;
  group_begin_[0] = 0;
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
  std::memcpy(static_cast<void*>(pirfs_ + begin), pirfs,
              static_cast<std::size_t>(n_pirf) * sizeof(Descriptor));
  locations_[size_] = Location{source_frame, begin,
                               static_cast<std::uint16_t>(n_pirf)};
  group_begin_[size_ + 1] = begin + static_cast<std::uint32_t>(n_pirf);
  ++size_;
  return Status::Ok();
}

int LocationMap::CandidateCount(int frame, int exclusion_window) const {
  int n = size_;
  while (n > 0 && frame - locations_[n - 1].source_frame <= exclusion_window) {
    --n;
  }
  return n;
}

}  // namespace pirfnav
