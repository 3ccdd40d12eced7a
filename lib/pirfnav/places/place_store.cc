#include "pirfnav/places/place_store.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace pirfnav {

bool PlaceStore::Init(Arena* arena, int max_places, int max_pirfs) {
  max_places_ = max_places;
  max_pirfs_ = static_cast<std::uint32_t>(max_pirfs);
  const auto n = static_cast<std::size_t>(max_pirfs);
  const auto np = static_cast<std::size_t>(max_places);
  pirfs_ = arena->Take<Descriptor>(n);
  scores_ = arena->Take<std::int32_t>(n);
  pending_ = arena->Take<std::uint16_t>(n);
  place_of_ = arena->Take<std::uint16_t>(n);
  group_begin_ = arena->Take<std::uint32_t>(np + 1);
  order_ = arena->Take<std::uint32_t>(n);
  drop_ = arena->Take<std::uint8_t>(n);
  left_ = arena->Take<std::uint32_t>(np);
  places_ = 0;
  return pirfs_ && scores_ && pending_ && place_of_ && group_begin_ &&
         order_ && drop_ && left_;
}

void PlaceStore::Clear() {
  places_ = 0;
  group_begin_[0] = 0;
}

int PlaceStore::Add(const Descriptor* pirfs, int n) {
  if (n < 0 || !CanAdd(n)) return -1;
  const std::uint32_t begin = total_pirfs();
  const auto count = static_cast<std::size_t>(n);
  if (count > 0) std::memcpy(pirfs_ + begin, pirfs, count * sizeof(Descriptor));
  for (std::uint32_t i = begin; i < begin + count; ++i) {
    scores_[i] = 0;
    pending_[i] = 0;
    place_of_[i] = static_cast<std::uint16_t>(places_);
  }
  group_begin_[places_ + 1] = begin + static_cast<std::uint32_t>(count);
  return places_++;
}

void PlaceStore::CommitHits(int right_place) {
  const std::uint32_t total = total_pirfs();
  for (std::uint32_t i = 0; i < total; ++i) {
    if (pending_[i] == 0) continue;
    const std::int32_t hits = pending_[i];
    scores_[i] += place_of_[i] == right_place ? hits : -hits;
    pending_[i] = 0;
  }
}

void PlaceStore::ClearHits() {
  std::memset(pending_, 0, total_pirfs() * sizeof(std::uint16_t));
}

void PlaceStore::SortByScore(std::uint32_t* begin, std::uint32_t* end) const {
  // Unique keys (index breaks ties), so std::sort is deterministic and,
  // unlike std::stable_sort, never allocates.
  std::sort(begin, end, [this](std::uint32_t a, std::uint32_t b) {
    return scores_[a] < scores_[b] || (scores_[a] == scores_[b] && a > b);
  });
}

std::uint32_t PlaceStore::Reduce(double rate, bool per_place) {
  const std::uint32_t total = total_pirfs();
  if (total == 0 || !(rate > 0.0)) return 0;
  rate = std::min(rate, 1.0);
  std::memset(drop_, 0, total);
  std::uint32_t dropped = 0;
  for (int p = 0; p < places_; ++p) left_[p] = place_size(p);
  auto mark = [&](const std::uint32_t* begin, const std::uint32_t* end,
                  std::uint32_t target) {
    for (const std::uint32_t* it = begin; it != end && target > 0; ++it) {
      const int p = place_of_[*it];
      if (left_[p] <= 1) continue;
      drop_[*it] = 1;
      --left_[p];
      --target;
      ++dropped;
    }
  };
  if (per_place) {
    for (int p = 0; p < places_; ++p) {
      std::uint32_t* b = order_ + group_begin_[p];
      std::uint32_t* e = order_ + group_begin_[p + 1];
      for (std::uint32_t i = group_begin_[p]; i < group_begin_[p + 1]; ++i) order_[i] = i;
      SortByScore(b, e);
      mark(b, e, static_cast<std::uint32_t>(std::floor(rate * place_size(p))));
    }
  } else {
    for (std::uint32_t i = 0; i < total; ++i) order_[i] = i;
    SortByScore(order_, order_ + total);
    mark(order_, order_ + total, static_cast<std::uint32_t>(std::floor(rate * total)));
  }
  // Compact in order; dictionary boundaries move down with their PIRFs.
  std::uint32_t w = 0;
  int p = 0;
  for (std::uint32_t i = 0; i < total; ++i) {
    while (p < places_ && i == group_begin_[p + 1]) group_begin_[++p] = w;
    if (drop_[i]) continue;
    if (w != i) {
      pirfs_[w] = pirfs_[i];
      scores_[w] = scores_[i];
      pending_[w] = pending_[i];
      place_of_[w] = place_of_[i];
    }
    ++w;
  }
  while (p < places_) group_begin_[++p] = w;
  return dropped;
}

}  // namespace pirfnav
