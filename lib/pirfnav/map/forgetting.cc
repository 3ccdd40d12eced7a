#include "pirfnav/map/forgetting.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace pirfnav {

void UpdatePirfScores(LocationMap* map, const std::uint32_t* ids, int n,
                      int winner, int neighbourhood) {
  const std::uint32_t* ordinal = map->ordinals();
  const std::uint32_t w = ordinal[winner];
  std::int16_t* score = map->mutable_scores();
  for (int k = 0; k < n; ++k) {
    const std::uint32_t o = ordinal[map->LocationOfPirf(ids[k])];
    const std::uint32_t d = o > w ? o - w : w - o;
    std::int16_t& s = score[ids[k]];
    if (d <= static_cast<std::uint32_t>(neighbourhood)) {
      if (s < INT16_MAX) ++s;
    } else if (s > INT16_MIN) {
      --s;
    }
  }
}

bool Forgetting::Init(Arena* arena, const Config& config) {
  policy_ = static_cast<ForgetPolicy>(config.forget_policy);
  fraction_ = config.forget_fraction;
  hit_frames_ = config.forget_hit_frames;
  keep_floor_ = config.n_pirf_min;
  ResetCounters();
  drop_pirf_ = nullptr;
  drop_location_ = nullptr;
  ids_ = nullptr;
  order_ = nullptr;
  if (!enabled()) return true;
  const auto p = static_cast<std::size_t>(config.max_stored_pirfs);
  const auto l = static_cast<std::size_t>(config.max_locations);
  drop_pirf_ = arena->Take<std::uint64_t>(BitWords(p));
  drop_location_ = arena->Take<std::uint8_t>(l);
  ids_ = arena->Take<std::uint32_t>(p);
  order_ = arena->Take<std::int32_t>(l);
  return drop_pirf_ && drop_location_ && ids_ && order_;
}

std::uint32_t Forgetting::MarkPirfs(const LocationMap& map,
                                    std::uint32_t target, int keep) {
  const std::int16_t* score = map.scores();
  // A PIRF's rank in its model, from the map (a binary search over the
  // locations): a byte per PIRF for it would be most of forgetting's memory,
  // and an event is rare (each frees forget_fraction of the store).
  auto rank = [&map](std::uint32_t id) {
    return id - map.location(map.LocationOfPirf(id)).first_pirf;
  };
  // Less useful first: (score, later in its model first, id), a total
  // order, so every choice below is unique.
  auto lower = [score, &rank](std::uint32_t a, std::uint32_t b) {
    if (score[a] != score[b]) return score[a] < score[b];
    const std::uint32_t ra = rank(a), rb = rank(b);
    if (ra != rb) return ra > rb;
    return a < b;
  };
  std::uint32_t m = 0;
  for (int i = 0; i < map.size(); ++i) {
    const Location& loc = map.location(i);
    const std::uint32_t n = loc.n_pirf;
    const std::uint32_t k = std::min<std::uint32_t>(n, static_cast<std::uint32_t>(keep));
    for (std::uint32_t r = 0; r < n; ++r) ids_[m + r] = loc.first_pirf + r;
    // The place's n - k least useful PIRFs become candidates.
    if (k > 0 && k < n) std::nth_element(ids_ + m, ids_ + m + (n - k), ids_ + m + n, lower);
    m += n - k;
  }
  const std::uint32_t d = std::min(target, m);
  if (d < m) std::nth_element(ids_, ids_ + d, ids_ + m, lower);
  for (std::uint32_t k = 0; k < d; ++k) BitSet(drop_pirf_, ids_[k]);
  return d;
}

int Forgetting::MarkLocations(const LocationMap& map, int min_locations,
                              std::uint32_t min_pirfs) {
  const int n = map.size();
  for (int i = 0; i < n; ++i) order_[i] = i;
  auto key = [&](int i) {
    const Location& loc = map.location(i);
    return static_cast<std::int64_t>(loc.last_seen) + hit_frames_ * loc.hits;
  };
  std::sort(order_, order_ + n, [&](std::int32_t a, std::int32_t b) {
    const std::int64_t ka = key(a), kb = key(b);
    return ka != kb ? ka < kb : a < b;
  });
  int marked = 0;
  std::uint32_t freed = 0;
  for (int r = 0; r < n && (marked < min_locations || freed < min_pirfs); ++r) {
    const Location& loc = map.location(order_[r]);
    drop_location_[order_[r]] = 1;
    for (std::uint32_t id = loc.first_pirf; id < loc.first_pirf + loc.n_pirf; ++id) {
      freed += !BitTest(drop_pirf_, id);
    }
    ++marked;
  }
  return marked;
}

ForgetOutcome Forgetting::MakeRoom(int n_pirf, LocationMap* map,
                                   VirtualLocation* v) {
  ForgetOutcome out;
  if (!enabled() || map->Fits(n_pirf)) return out;
  const std::uint32_t stored = map->stored_pirfs();
  const std::uint32_t cap = map->pirf_capacity();
  BitClear(drop_pirf_, stored);
  std::memset(drop_location_, 0, static_cast<std::size_t>(map->size()));

  const std::uint32_t need = stored + static_cast<std::uint32_t>(n_pirf) > cap
                                 ? stored + static_cast<std::uint32_t>(n_pirf) - cap
                                 : 0;
  const bool pirfs_full = need > 0;
  const bool locations_full = map->size() == map->capacity();
  const auto slice = [this](double capacity) {
    return static_cast<std::uint32_t>(std::ceil(fraction_ * capacity));
  };
  const std::uint32_t pirf_target =
      pirfs_full ? std::max(need, slice(cap)) : 0;
  const int location_target =
      locations_full
          ? std::max(1, static_cast<int>(slice(map->capacity())))
          : 0;

  std::uint32_t dropped = 0;
  if (pirfs_full && (policy_ == ForgetPolicy::kPirfs || policy_ == ForgetPolicy::kBoth)) {
    dropped = MarkPirfs(*map, pirf_target,
                        policy_ == ForgetPolicy::kBoth ? keep_floor_ : 1);
  }
  // What forgetting locations must still free, in PIRFs.
  std::uint32_t rest = 0;
  if (pirfs_full) {
    const std::uint32_t goal = policy_ == ForgetPolicy::kPirfs ? need : pirf_target;
    rest = goal > dropped ? goal - dropped : 0;
  }
  if (location_target > 0 || rest > 0) {
    out.locations = MarkLocations(*map, location_target, rest);
  }
  out.pirfs = map->Compact(drop_pirf_, drop_location_, ids_);
  out.virtual_replaced = v->Remap(*map, ids_, stored);
  ++events_;
  forgotten_locations_ += static_cast<std::uint64_t>(out.locations);
  removed_pirfs_ += out.pirfs;
  return out;
}

}  // namespace pirfnav
