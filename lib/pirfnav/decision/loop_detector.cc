#include "pirfnav/decision/loop_detector.h"

#include <algorithm>
#include <cstdlib>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "pirfnav/core/bits.h"

namespace pirfnav {

bool LoopDetector::Init(Arena* arena, const Config& config) {
  config_ = config;
  const auto n = static_cast<std::size_t>(config.max_locations);
  matched_ = arena->Take<std::uint64_t>(n * kWords);
  match_count_ = arena->Take<int>(n);
  match_ids_ = arena->Take<std::uint32_t>(kMaxMatchIds);
  static_assert(kMaxPirfsPerImageCap <= 256, "match_query_ holds a PIRF index in a byte");
  match_query_ = arena->Take<std::uint8_t>(kMaxMatchIds);
  use_sets_ = UsesVerificationSets(config);
  max_pairs_ = kMaxPirfsPerImageCap;
  if (use_sets_) {
    max_pairs_ = std::max(max_pairs_, std::min(config.geom_keypoints,
                                               config.geom_query_keypoints));
  }
  const auto pair_cap = static_cast<std::size_t>(max_pairs_);
  pairs_ = arena->Take<PointPair>(pair_cap);
  zoom_logs_ = arena->Take<float>(pair_cap * kZoomPartners);
  zoomed_ = arena->Take<ViewFit>(kMaxZoomedFits);
  bool geometry_ok = verifier_.Init(arena, max_pairs_);
  if (use_sets_) {
    geometry_ok = keypoints_.Init(arena, config.geom_query_keypoints, config.geom_keypoints) &&
                  geometry_ok;
  }
  s_ = arena->Take<double>(n);
  beta_ = arena->Take<double>(n);
  c_ = arena->Take<double>(n);
  c_prime_ = arena->Take<double>(n);
  GaussianKernel(config.omega, config.gaussian_sigma,
                 config.gaussian_normalised, kernel_);
  lone_angle_ =
      static_cast<float>(config.lone_second_angle_deg * 3.14159265358979 / 180.0);
  bool ok = true;
  queries_ = nullptr;
  int_dots_ = nullptr;
  int_state_ = nullptr;
  virtual_compact_ = nullptr;
  virtual_frames_ = nullptr;
  const bool indexed = config.pirf_index;
  if (config.compact_store || indexed) {
    const auto v = static_cast<std::size_t>(config.virtual_capacity);
    queries_ = arena->Take<QueryDescriptor>(kMaxPirfsPerImageCap);
    int_dots_ = arena->Take<std::int32_t>(kCompactScratchInts);
    int_state_ = arena->Take<NearestTwoInt>(kCompactMaxQueries);
    virtual_compact_ = arena->Take<CompactDescriptor>(v);
    virtual_frames_ = arena->Take<int>(v);
    ok = queries_ && int_dots_ && int_state_ && virtual_compact_ && virtual_frames_;
  }
  hits_ = nullptr;
  slot_id_ = nullptr;
  m0_member_ = nullptr;
  index_scratch_bytes_ = 0;
  if (indexed) {
    const std::size_t before = arena->used();
    const std::size_t q = kMaxPirfsPerImageCap;
    const auto h = static_cast<std::size_t>(config.index_hits);
    const auto v = static_cast<std::size_t>(config.virtual_capacity);
    // The index's leaf count for this capacity (same formula as its Init).
    Arena sizing;
    sizing.BeginSizing();
    PirfIndex probe;
    probe.Init(&sizing, config.max_stored_pirfs, nullptr);
    ok = index_scratch_.Init(arena, kMaxPirfsPerImageCap, probe.max_leaves(),
                             config.index_beam, config.index_probes) && ok;
    hits_ = arena->Take<IndexHit>(q * h);
    hit_count_ = arena->Take<int>(q);
    loc_head_ = arena->Take<int>(n);
    pair_next_ = arena->Take<int>(q * h);
    pair_query_ = arena->Take<int>(q * h);
    pair_location_ = arena->Take<int>(q * h);
    loc_queries_ = arena->Take<std::int32_t>(q);
    m0_queries_ = arena->Take<QueryDescriptor>(q);
    m0_query_index_ = arena->Take<int>(q);
    slot_id_ = arena->Take<std::uint32_t>(v);
    m0_member_ = arena->Take<std::uint64_t>(
        BitWords(static_cast<std::size_t>(config.max_stored_pirfs)));
    ok = hits_ && hit_count_ && loc_head_ && pair_next_ && pair_query_ &&
         pair_location_ && loc_queries_ && m0_queries_ &&
         m0_query_index_ && slot_id_ && m0_member_ && ok;
    if (loc_head_ != nullptr) std::fill(loc_head_, loc_head_ + n, -1);
    index_scratch_bytes_ = arena->used() - before;
  }
  InvalidateVirtualCache();
  return scratch_.Init(arena) && matched_ && match_count_ && match_ids_ &&
         match_query_ && pairs_ && zoomed_ && geometry_ok && s_ && beta_ && c_ && c_prime_ && ok;
}

void LoopDetector::InvalidateVirtualCache() {
  virtual_cached_size_ = 0;
  virtual_cached_rebuilds_ = ~std::uint64_t{0};
}

void LoopDetector::SyncVirtual(const VirtualLocation& v, const LocationMap& map) {
  // Slots change by appending (size grows), by replacement (the slot's
  // source frame changes: a model never replaces its own samples) and by
  // rebuild or reset (everything).
  const bool all = v.rebuilds() != virtual_cached_rebuilds_ ||
                   v.size() < virtual_cached_size_;
  const bool indexed = slot_id_ != nullptr;
  if (all && indexed) {
    BitClear(m0_member_, static_cast<std::size_t>(config_.max_stored_pirfs));
    for (int i = 0; i < config_.virtual_capacity; ++i) slot_id_[i] = kNoId;
  }
  const int* frames = v.source_frames();
  for (int i = 0; i < v.size(); ++i) {
    if (all || i >= virtual_cached_size_ || frames[i] != virtual_frames_[i]) {
      Quantise(v.pirfs()[i], virtual_compact_ + i);
      virtual_frames_[i] = frames[i];
      if (indexed) MapSlot(i, map);
    }
  }
  virtual_cached_size_ = v.size();
  virtual_cached_rebuilds_ = v.rebuilds();
  if (indexed) {
    unmapped_slots_ = 0;
    for (int i = 0; i < v.size(); ++i) unmapped_slots_ += slot_id_[i] == kNoId;
  }
}

void LoopDetector::MapSlot(int slot, const LocationMap& map) {
  // The sample is a copy of one PIRF of the location its frame created:
  // the same bytes once quantised.
  const std::uint32_t old = slot_id_[slot];
  slot_id_[slot] = kNoId;
  if (old != kNoId) {
    // Another slot may hold the same PIRF (equal bytes): keep its bit.
    bool shared = false;
    for (int i = 0; i < config_.virtual_capacity && !shared; ++i) shared = slot_id_[i] == old;
    if (!shared) m0_member_[old / 64] &= ~(std::uint64_t{1} << (old % 64));
  }
  const int loc = map.FindBySourceFrame(virtual_frames_[slot]);
  if (loc < 0) return;
  const CompactDescriptor& sample = virtual_compact_[slot];
  for (std::uint32_t i = map.group_begin()[loc]; i < map.group_begin()[loc + 1]; ++i) {
    if (std::memcmp(map.compact_pirfs()[i].v, sample.v, sizeof sample.v) == 0) {
      slot_id_[slot] = i;
      BitSet(m0_member_, i);
      return;
    }
  }
}

void LoopDetector::GaussianKernel(int omega, double sigma, bool normalised,
                                  double* kernel) {
  double sum = 0.0;
  for (int d = 0; d <= omega; ++d) {
    kernel[d] = std::exp(-static_cast<double>(d) * d / (2.0 * sigma * sigma));
    sum += d == 0 ? kernel[d] : 2.0 * kernel[d];
  }
  if (normalised) {
    for (int d = 0; d <= omega; ++d) kernel[d] /= sum;
  }
}

void LoopDetector::RecordMatch(int g, int q, int store_id) {
  matched_[static_cast<std::size_t>(g) * kWords + q / 64] |= std::uint64_t{1}
                                                             << (q % 64);
  if (n_match_ids_ < kMaxMatchIds) {
    match_query_[n_match_ids_] = static_cast<std::uint8_t>(q);
    match_ids_[n_match_ids_++] = static_cast<std::uint32_t>(store_id);
  } else {
    ++lost_match_ids_;
  }
  ++match_count_[g];
  ++n_wk_[q];
}

void LoopDetector::RecordVirtualMatch(int q) {
  virtual_matched_[q] = true;
  ++n_wk_[q];
}

template <typename Search>
void LoopDetector::MatchCandidatesAndVirtual(int frame, int n, const LocationMap& map,
                                             VirtualLocation& virtual_location,
                                             Search&& search) {
  const float theta = static_cast<float>(config_.match_theta);
  search(false, map.group_begin(), n, nullptr, [&](int g, int q, const NearestTwo& nt) {
    if (PassesAngleRatio(nt, theta, lone_angle_)) RecordMatch(g, q, nt.best_index);
  });
  if (virtual_location.size() == 0) return;
  const std::uint8_t* mask =
      config_.virtual_skip_recent
          ? virtual_location.EnabledMask(frame, config_.exclusion_window)
          : nullptr;
  const std::uint32_t groups[2] = {0u, static_cast<std::uint32_t>(virtual_location.size())};
  search(true, groups, 1, mask, [&](int, int q, const NearestTwo& nt) {
    if (PassesAngleRatio(nt, theta, lone_angle_)) RecordVirtualMatch(q);
  });
}

void LoopDetector::MatchFloat(int frame, const Descriptor* m_t, int n_pirf,
                              int n, const LocationMap& map,
                              VirtualLocation* virtual_location) {
  MatchCandidatesAndVirtual(
      frame, n, map, *virtual_location,
      [&](bool in_virtual, const std::uint32_t* groups, int n_groups,
          const std::uint8_t* mask, auto&& visit) {
        SearchNearestTwo(m_t, n_pirf, in_virtual ? virtual_location->pirfs() : map.pirfs(),
                         groups, n_groups, mask, scratch_.dots, scratch_.state, visit);
      });
}

void LoopDetector::MatchCompact(int frame, const Descriptor* m_t, int n_pirf,
                                int n, const LocationMap& map,
                                VirtualLocation* virtual_location) {
  for (int q = 0; q < n_pirf; ++q) WidenQuery(m_t[q], queries_ + q);
  SyncVirtual(*virtual_location, map);
  MatchCandidatesAndVirtual(
      frame, n, map, *virtual_location,
      [&](bool in_virtual, const std::uint32_t* groups, int n_groups,
          const std::uint8_t* mask, auto&& visit) {
        SearchNearestTwoCompact(queries_, n_pirf,
                                in_virtual ? virtual_compact_ : map.compact_pirfs(),
                                groups, n_groups, mask, int_dots_, int_state_, visit);
      });
}

void LoopDetector::MatchIndexed(int frame, const Descriptor* m_t, int n_pirf,
                                int n, const LocationMap& map,
                                VirtualLocation* virtual_location) {
  const float theta = static_cast<float>(config_.match_theta);
  const int max_hits = config_.index_hits;
  for (int q = 0; q < n_pirf; ++q) WidenQuery(m_t[q], queries_ + q);
  IndexSearchParams p;
  p.beam = config_.index_beam;
  p.probes = config_.index_probes;
  p.max_hits = max_hits;
  p.min_dot = static_cast<std::int32_t>(
      std::floor(std::cos(config_.index_match_angle_deg * 3.14159265358979 / 180.0) *
                 kQueryStoredScale));
  // Hits among the candidates only, unless M_0 keeps the samples of recent
  // locations (virtual_skip_recent off): then those may trigger M_0 too.
  const std::uint32_t candidate_end = map.group_begin()[n];
  p.id_end = config_.virtual_skip_recent ? candidate_end : map.stored_pirfs();
  map.index()->Search(queries_, n_pirf, p, &index_scratch_, hits_, hit_count_);
  index_stats_ = Step1IndexStats{};
  for (int q = 0; q < n_pirf; ++q) index_stats_.hits += hit_count_[q];

  // (location, PIRF) pairs to test, listed per location.
  int n_pairs = 0;
  for (int q = 0; q < n_pirf; ++q) {
    const IndexHit* h = hits_ + static_cast<std::size_t>(q) * max_hits;
    const int first_pair = n_pairs;
    for (int k = 0; k < hit_count_[q]; ++k) {
      if (h[k].id >= candidate_end) continue;
      const int g = map.LocationOfPirf(h[k].id);
      bool seen = false;
      for (int e = first_pair; e < n_pairs && !seen; ++e) {
        seen = pair_location_[e] == g;
      }
      if (seen) continue;
      pair_location_[n_pairs] = g;
      pair_query_[n_pairs] = q;
      pair_next_[n_pairs] = loc_head_[g];
      loc_head_[g] = n_pairs++;
    }
  }
  index_stats_.pairs = n_pairs;
  // Each location once, for all its PIRFs of M_t: the exact nearest two.
  for (int e0 = 0; e0 < n_pairs; ++e0) {
    const int g = pair_location_[e0];
    if (loc_head_[g] < 0) continue;  // done
    int n_lq = 0;
    for (int e = loc_head_[g]; e >= 0; e = pair_next_[e]) {
      loc_queries_[n_lq] = pair_query_[e];
      int_state_[n_lq++] = NearestTwoInt{};
    }
    loc_head_[g] = -1;
    ++index_stats_.locations;
    const std::uint32_t end = map.group_begin()[g + 1];
    for (std::uint32_t r0 = map.group_begin()[g]; r0 < end; r0 += kCompactRefBlock) {
      const int nr = static_cast<int>(end - r0 < kCompactRefBlock ? end - r0 : kCompactRefBlock);
      DotsSubsetRefs(queries_, loc_queries_, n_lq, map.compact_pirfs() + r0, nr, int_dots_);
      for (int j = 0; j < nr; ++j) {
        const std::int32_t* row = int_dots_ + static_cast<std::size_t>(j) * n_lq;
        for (int k = 0; k < n_lq; ++k) {
          int_state_[k].Add(row[k], static_cast<int>(r0) + j);
        }
      }
    }
    for (int k = 0; k < n_lq; ++k) {
      if (PassesAngleRatio(int_state_[k].ToCosine(), theta, lone_angle_)) {
        RecordMatch(g, loc_queries_[k], int_state_[k].best_index);
      }
    }
  }

  // M_0, exactly, for the PIRFs with a hit on one of its samples.
  SyncVirtual(*virtual_location, map);
  if (virtual_location->size() == 0) return;
  int n_m0 = 0;
  for (int q = 0; q < n_pirf; ++q) {
    const IndexHit* h = hits_ + static_cast<std::size_t>(q) * max_hits;
    bool trigger = unmapped_slots_ > 0 && hit_count_[q] > 0;
    for (int k = 0; k < hit_count_[q] && !trigger; ++k) {
      trigger = BitTest(m0_member_, h[k].id);
    }
    if (!trigger) continue;
    m0_queries_[n_m0] = queries_[q];
    m0_query_index_[n_m0++] = q;
  }
  index_stats_.virtual_queries = n_m0;
  if (n_m0 == 0) return;
  const std::uint8_t* mask =
      config_.virtual_skip_recent
          ? virtual_location->EnabledMask(frame, config_.exclusion_window)
          : nullptr;
  const std::uint32_t groups[2] = {
      0u, static_cast<std::uint32_t>(virtual_location->size())};
  SearchNearestTwoCompact(m0_queries_, n_m0, virtual_compact_, groups, 1, mask,
                          int_dots_, int_state_,
                          [&](int, int k, const NearestTwo& nt) {
                            if (PassesAngleRatio(nt, theta, lone_angle_)) {
                              RecordVirtualMatch(m0_query_index_[k]);
                            }
                          });
}

Step1Result LoopDetector::Step1(int frame, const Descriptor* m_t, int n_pirf,
                                const LocationMap& map,
                                VirtualLocation* virtual_location) {
  Step1Result r;
  n_query_ = n_pirf;
  n_match_ids_ = 0;
  lost_match_ids_ = 0;
  r.n_candidates = map.CandidateCount(frame, config_.exclusion_window);
  const int n = r.n_candidates;
  if (n == 0) return r;

  std::memset(matched_, 0, static_cast<std::size_t>(n) * kWords * sizeof(std::uint64_t));
  std::fill(match_count_, match_count_ + n, 0);
  std::fill(n_wk_, n_wk_ + n_pirf, 0);
  std::fill(virtual_matched_, virtual_matched_ + n_pirf, false);

  if (map.index() != nullptr && hits_ != nullptr) {
    MatchIndexed(frame, m_t, n_pirf, n, map, virtual_location);
  } else if (map.compact() && queries_ != nullptr) {
    MatchCompact(frame, m_t, n_pirf, n, map, virtual_location);
  } else if (!map.compact()) {
    MatchFloat(frame, m_t, n_pirf, n, map, virtual_location);
  }

  // idf weights of eq. 4.3, once per PIRF of M_t.
  double weight[kMaxPirfsPerImageCap];
  const double models = static_cast<double>(n) + 1.0;
  for (int q = 0; q < n_pirf; ++q) {
    weight[q] = n_wk_[q] > 0 ? std::log(models / n_wk_[q]) : 0.0;
    if (virtual_matched_[q]) {
      r.virtual_score += weight[q];
      ++r.virtual_matches;
    }
  }
  for (int g = 0; g < n; ++g) {
    double s = 0.0;
    if (match_count_[g] > 0) {
      const std::uint64_t* bits = matched_ + static_cast<std::size_t>(g) * kWords;
      for (int w = 0; w < kWords; ++w) {
        for (std::uint64_t b = bits[w]; b != 0; b &= b - 1) {
          s += weight[w * 64 + __builtin_ctzll(b)];
        }
      }
    }
    s_[g] = s;
    if (r.best < 0 || s > r.best_score) {
      r.best = g;
      r.best_score = s;
      r.best_matches = match_count_[g];
    }
  }
  return r;
}

namespace {

// Position of location i in time.
std::uint32_t At(const std::uint32_t* ordinal, int i) {
  return ordinal != nullptr ? ordinal[i] : static_cast<std::uint32_t>(i);
}

// Distance in time between locations i and k.
int Gap(const std::uint32_t* ordinal, int i, int k) {
  const std::uint32_t a = At(ordinal, i), b = At(ordinal, k);
  return static_cast<int>(a > b ? a - b : b - a);
}

}  // namespace

void LoopDetector::SmoothNeighbours(const double* s, int n, int omega,
                                    const double* kernel, double* beta,
                                    const std::uint32_t* ordinal) {
  // Ordinals increase by at least 1 per index, so every location within
  // omega ordinals of i is within omega indices of it.
  for (int i = 0; i < n; ++i) {
    double b = 0.0;
    const int lo = std::max(0, i - omega);
    const int hi = std::min(n - 1, i + omega);
    for (int k = lo; k <= hi; ++k) {
      const int d = Gap(ordinal, i, k);
      if (d <= omega) b += s[k] * kernel[d];
    }
    beta[i] = b;
  }
}

Normalisation LoopDetector::Normalise(const double* beta, int n, int l_n,
                                      double* c, const std::uint32_t* ordinal) {
  Normalisation out;
  if (n <= 0) return out;
  const int j0 = static_cast<int>(std::max_element(beta, beta + n) - beta);
  const int lo = std::max(0, j0 - l_n);
  const int hi = std::min(n - 1, j0 + l_n);
  double sum = 0.0;
  int count = 0;
  for (int i = lo; i <= hi; ++i) {
    if (Gap(ordinal, i, j0) > l_n) continue;
    sum += beta[i];
    ++count;
  }
  out.mean = sum / count;
  double var = 0.0;
  for (int i = lo; i <= hi; ++i) {
    if (Gap(ordinal, i, j0) > l_n) continue;
    var += (beta[i] - out.mean) * (beta[i] - out.mean);
  }
  out.deviation = std::sqrt(var / count);
  out.T = out.mean + out.deviation;

  bool any_peak = false;
  for (int i = 0; i < n; ++i) {
    if (beta[i] >= out.T && out.mean > 0.0) {
      c[i] = (beta[i] - out.deviation) / out.mean;
      any_peak = true;
    } else {
      c[i] = 1.0;
    }
  }
  out.j = any_peak ? static_cast<int>(std::max_element(c, c + n) - c) : j0;
  return out;
}

int LoopDetector::Relocalise(const double* c, int n, int omega,
                             const double* kernel, double pad,
                             double* c_prime, const std::uint32_t* ordinal) {
  int best = 0;
  for (int i = 0; i < n; ++i) {
    // Each ordinal within omega of i counts with the C of its location, or
    // with pad where there is none (beyond the map, forgotten).
    const std::int64_t centre = At(ordinal, i);
    int k = std::max(0, i - omega);
    double v = 0.0;
    for (int d = -omega; d <= omega; ++d) {
      const std::int64_t target = centre + d;
      while (k < n && static_cast<std::int64_t>(At(ordinal, k)) < target) ++k;
      const bool present = k < n && static_cast<std::int64_t>(At(ordinal, k)) == target;
      v += (present ? c[k] : pad) * kernel[std::abs(d)];
    }
    c_prime[i] = v;
    if (v > c_prime[best]) best = i;
  }
  return best;
}

int LoopDetector::Correspondences(int g, const LocationMap& map,
                                  const ImagePoint* query_points,
                                  PointPair* pairs) const {
  if (query_points == nullptr) return 0;
  const std::uint32_t begin = map.group_begin()[g], end = map.group_begin()[g + 1];
  const StoredPoint* stored = map.points();
  int n = 0;
  // Step 1 records at most one match per (location, PIRF of M_t), so a
  // location yields at most kMaxPirfsPerImageCap pairs.
  for (int e = 0; e < n_match_ids_ && n < kMaxPirfsPerImageCap; ++e) {
    const std::uint32_t id = match_ids_[e];
    if (id < begin || id >= end || !stored[id].known()) continue;
    const ImagePoint& q = query_points[match_query_[e]];
    const ImagePoint s = stored[id].ToImage();
    pairs[n++] = PointPair{q.x, q.y, s.x, s.y};
  }
  return n;
}

double LoopDetector::InlierZoom(const PointPair* pairs, const std::uint8_t* inliers,
                                int n, float* logs, double* spread) {
  if (spread != nullptr) *spread = 0.0;
  // Distance ratios rather than a fitted model: F says nothing about
  // scale, and a forward step along a street (the view a revisit must not
  // be confused with) enlarges everything both views share.
  int idx[kMaxVerifyPairs];
  int m = 0;
  for (int i = 0; i < n && m < kMaxVerifyPairs; ++i) {
    if (inliers[i] != 0) idx[m++] = i;
  }
  int count = 0;
  // Offsets up to (m-1)/2 visit each unordered pair at most once.
  const int partners = std::min(kZoomPartners, (m - 1) / 2);
  for (int a = 0; a < m; ++a) {
    for (int o = 1; o <= partners; ++o) {
      const int b = (a + o) % m;
      const PointPair& p = pairs[idx[a]];
      const PointPair& q = pairs[idx[b]];
      const float d1 = std::hypot(p.x1 - q.x1, p.y1 - q.y1);
      const float d2 = std::hypot(p.x2 - q.x2, p.y2 - q.y2);
      if (!(d1 >= kZoomMinPx && d2 >= kZoomMinPx)) continue;
      logs[count++] = std::log(d1 / d2);
    }
  }
  if (count < kZoomMinPairs) return 0.0;
  float* mid = logs + count / 2;
  std::nth_element(logs, mid, logs + count);
  const double median = static_cast<double>(*mid);
  if (spread != nullptr) {
    // nth_element left [0, mid) <= *mid <= (mid, count): each quantile is
    // found within its own side.
    float* low = logs + count / 10;
    float* high = logs + (9 * count) / 10;
    std::nth_element(logs, low, mid);
    std::nth_element(mid, high, logs + count);
    *spread = static_cast<double>(*high) - static_cast<double>(*low);
  }
  return std::exp(median);
}

double LoopDetector::InlierShift(const PointPair* pairs, const std::uint8_t* inliers,
                                 int n, float* scratch) {
  int m = 0;
  for (int i = 0; i < n && m < kMaxVerifyPairs; ++i) {
    if (inliers[i] != 0) {
      scratch[m++] = std::hypot(pairs[i].x1 - pairs[i].x2, pairs[i].y1 - pairs[i].y2);
    }
  }
  if (m == 0) return 0.0;
  float* mid = scratch + m / 2;
  std::nth_element(scratch, mid, scratch + m);
  return static_cast<double>(*mid);
}

double LoopDetector::InlierCoverage(const PointPair* pairs, const std::uint8_t* inliers,
                                    int n, const ImagePoint* query, int n_query) {
  if (query == nullptr || n_query <= 0) return 0.0;
  float x0 = std::numeric_limits<float>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (int i = 0; i < n_query; ++i) {
    if (!std::isfinite(query[i].x) || !std::isfinite(query[i].y)) continue;
    x0 = std::min(x0, query[i].x);
    x1 = std::max(x1, query[i].x);
    y0 = std::min(y0, query[i].y);
    y1 = std::max(y1, query[i].y);
  }
  if (!(x1 > x0) || !(y1 > y0)) return 0.0;
  constexpr int kCells = kCoverageColumns * kCoverageRows;
  const float sx = kCoverageColumns / (x1 - x0), sy = kCoverageRows / (y1 - y0);
  auto cell = [&](float x, float y) {
    const int cx = std::clamp(static_cast<int>((x - x0) * sx), 0, kCoverageColumns - 1);
    const int cy = std::clamp(static_cast<int>((y - y0) * sy), 0, kCoverageRows - 1);
    return cy * kCoverageColumns + cx;
  };
  bool textured[kCells] = {};
  bool covered[kCells] = {};
  for (int i = 0; i < n_query; ++i) {
    if (std::isfinite(query[i].x) && std::isfinite(query[i].y)) {
      textured[cell(query[i].x, query[i].y)] = true;
    }
  }
  for (int i = 0; i < n; ++i) {
    if (inliers[i] == 0 || !std::isfinite(pairs[i].x1) || !std::isfinite(pairs[i].y1)) continue;
    covered[cell(pairs[i].x1, pairs[i].y1)] = true;
  }
  int have = 0, hit = 0;
  for (int c = 0; c < kCells; ++c) {
    have += textured[c];
    hit += textured[c] && covered[c];
  }
  return have > 0 ? static_cast<double>(hit) / have : 0.0;
}

double LoopDetector::JudgeFit(const GeometryResult& fit, const FitInput& input,
                              std::int64_t ordinal, Judgement* j) {
  *j = Judgement{};
  j->share = input.share_base > 0 ? static_cast<double>(fit.inliers) / input.share_base : 0.0;
  if (fit.model == GeometryModel::kNone) return 0.0;
  // Measured now: the verifier's inlier mask does not survive the next fit.
  j->zoom = InlierZoom(pairs_, verifier_.inlier_mask(), input.pairs, zoom_logs_, &j->spread);
  const double shift_px = InlierShift(pairs_, verifier_.inlier_mask(), input.pairs, zoom_logs_);
  j->coverage = InlierCoverage(pairs_, verifier_.inlier_mask(), input.pairs, input.query,
                               input.n_query);
  j->shift = view_width_ > 0.f ? shift_px / view_width_ : 0.0;
  // Margins, each 1 at its threshold: enough inliers to be more than a
  // chance fit; a share of M_t's PIRFs large enough to be the view rather
  // than one repeated object in it; and a zoom near 1: a view that sees
  // what both share larger or smaller by more than geom_max_zoom was taken
  // from elsewhere along the line of sight (the same street, facades seen
  // from 10-30 m further on fit F or H well), not at the place. The score
  // is the weakest margin, so the decision is exactly score >= 1 and a
  // sweep over the score moves the thresholds together.
  const double zoom_off = j->zoom > 0.0 ? std::fabs(std::log(j->zoom)) : 0.0;
  const double zoom_margin = config_.geom_max_zoom > 1.0 && zoom_off > 0.0
                                 ? std::log(config_.geom_max_zoom) / zoom_off
                                 : std::numeric_limits<double>::infinity();
  const int min_inliers =
      input.keypoints ? config_.geom_keypoint_min_inliers : config_.geom_min_inliers;
  // A keypoint fit's share of the view is its coverage (below), not a
  // count: the share of M_t is a PIRF fit's.
  const double min_share = input.keypoints ? 0.0 : config_.geom_min_share;
  const int track_min_inliers =
      input.keypoints ? config_.geom_keypoint_track_min_inliers : config_.geom_track_min_inliers;
  double margin = static_cast<double>(fit.inliers) / min_inliers;
  if (min_share > 0.0) margin = std::min(margin, j->share / min_share);
  // Coverage (keypoint fits): a repeated shopfront or door, real geometry
  // that fits F or H as well as a revisit, fills one corner of the view;
  // a revisit's inliers lie wherever the view has texture (measured on the
  // cities: wrong closures median 0.24, right ones 0.41-0.62).
  if (input.keypoints && config_.geom_keypoint_min_coverage > 0.0) {
    margin = std::min(margin, j->coverage / config_.geom_keypoint_min_coverage);
  }
  // The shift margin, 1 at geom_max_shift: the same place seen turned
  // away by 45-50 degrees, or from a few metres on along a facade, shares
  // a strip of the view that has moved across most of the frame; at a
  // revisit what both views share stays near where it was.
  const double shift_margin = config_.geom_max_shift > 0.0 && j->shift > 0.0
                                  ? config_.geom_max_shift / j->shift
                                  : std::numeric_limits<double>::infinity();
  // Zoom and shift: whether the views were taken from the same place,
  // which every closure must pass, on the track too.
  const double view_margin = std::min(zoom_margin, shift_margin);
  j->zoomless = std::min(margin, shift_margin);
  margin = std::min(margin, view_margin);
  // The track: a revisit runs along the earlier pass, so after a verified
  // loop closure the next frames close on the same location or the next
  // few (creation ordinals; geom_track_ordinals covers a revisit up to that
  // many times the earlier pass's speed). Such a continuation has already
  // been vouched for by its predecessor, so it needs only enough inliers
  // to be more than a chance fit (geom_track_min_inliers; H fits any 4
  // pairs): a wrong street cannot start a track, it has to pass the full
  // test first. Only forward: a pass the other way sees other facades.
  // The view limits stay: a track must not follow the camera down the
  // street while it keeps closing on the location it has left behind.
  if (OnTrack(ordinal)) {
    j->on_track = true;
    double track_view = view_margin;
    if (input.keypoints && config_.geom_keypoint_track_max_zoom > 1.0 && zoom_off > 0.0) {
      // A keypoint continuation needs fewer inliers than a new closure but
      // a closer view: a track that drifts down the street while it keeps
      // closing on the place it left sees that place scaled.
      track_view = std::min(track_view,
                            std::log(config_.geom_keypoint_track_max_zoom) / zoom_off);
    }
    margin = std::max(margin, std::min(static_cast<double>(fit.inliers) / track_min_inliers,
                                       track_view));
    j->zoomless = std::max(j->zoomless, std::min(static_cast<double>(fit.inliers) /
                                                     track_min_inliers,
                                                 shift_margin));
  }
  return margin;
}

int LoopDetector::FindZoomBracket(const std::uint32_t* ordinal, double* margin) const {
  // The zoom limit turns away a view taken further along (or short of) the
  // line of sight, which fits F or H as well as a revisit. Where the
  // earlier pass moved far between two frames relative to the scene's
  // depth (a corridor whose walls are near: one step zooms by 1.5-2), a
  // query between those two frames is beyond the limit of both. Two fits
  // then say where it is: the earlier view seen larger (the query is past
  // it) and the next one smaller (the query is short of it) place it
  // between two successive frames of the earlier pass, which a view
  // further on cannot do (it sees both larger). Successive: the two views
  // of one location, or views of successive locations, from frames at
  // most kBracketFrames apart (a frame without features may lie between).
  // Both must pass all but the zoom limit; the nearer one is reported.
  constexpr int kBracketFrames = 2;
  *margin = 0.0;
  int best = -1;
  for (int a = 0; a < n_zoomed_; ++a) {
    for (int b = 0; b < n_zoomed_; ++b) {
      const ViewFit& before = zoomed_[a];
      const ViewFit& after = zoomed_[b];
      const int frames = after.view_frame - before.view_frame;
      if (frames < 1 || frames > kBracketFrames) continue;
      const std::int64_t gap = static_cast<std::int64_t>(ordinal[after.location]) -
                               static_cast<std::int64_t>(ordinal[before.location]);
      if (gap != 0 && gap != 1) continue;
      const double za = std::log(before.judged.zoom), zb = std::log(after.judged.zoom);
      if (!(za > 0.0 && zb < 0.0)) continue;
      const double m = std::min(before.judged.zoomless, after.judged.zoomless);
      if (m < 1.0 || m <= *margin) continue;
      *margin = m;
      best = za < -zb ? a : b;
    }
  }
  return best;
}

bool LoopDetector::VerifyNeighbourhood(int j, int n, const LocationMap& map,
                                       const ImagePoint* query_points, int n_query,
                                       int frame, FrameResult* result) {
  frame_ = frame;  // Overstayed()
  n_zoomed_ = 0;
  GeometryParams params;
  params.max_error_px = config_.geom_max_error_px;
  params.max_iterations = config_.geom_max_iterations;
  params.confidence = config_.geom_confidence;
  params.homography_ratio = config_.geom_homography_ratio;
  const std::uint32_t* ordinal = map.ordinals();
  const int reach = config_.geom_neighbours;
  ViewFit best;  // location -1: none yet
  double best_score = 0.0;
  // Which neighbours and top matches are worth a fit: with PIRF matches
  // only, one that could pass (geom_min_inliers of them); with sets, the
  // frame's own keypoints decide and the step-1 matches only bound the
  // cost: as many as any candidate needs (tau1).
  const int gate = use_sets_ ? std::max(1, static_cast<int>(std::ceil(config_.tau1)))
                             : config_.geom_min_inliers;
  // Each location is judged by the acceptance test itself, and the one
  // that passes it best is the reported one: the location with the most
  // inliers is often a pass seen from a few metres off (it shares more
  // but zoomed or shifted), and reporting it would reject, or score, the
  // frame by a view the right location does not have.
  const VerificationSets& sets = map.sets();
  // A keypoint fit with fewer pairs than the lowest inlier bar it could be
  // judged by (the track's) cannot pass, whatever RANSAC finds: it is not
  // fitted (score 0), which spares the full iteration budget that chance
  // pairs would take (unrelated views give a median of 7).
  const int least = std::min(config_.geom_keypoint_min_inliers,
                             config_.geom_keypoint_track_min_inliers);
  // One fit: location k on its PIRF matches (view < 0) or on one view of
  // its set (0 its source frame's, 1 the bad image before it).
  auto fit_view = [&](int k, int view) {
    FitInput input;
    int view_frame = map.location(k).source_frame;
    if (view >= 0) {
      const int own = sets.own_count(k);
      const int count = view == 0 ? own : sets.second_count(k);
      const std::uint32_t at = sets.begin(k) + static_cast<std::uint32_t>(view == 0 ? 0 : own);
      if (view == 1) view_frame = sets.second_frame(k);
      input.keypoints = true;
      input.pairs = keypoints_.Match(sets.descriptors() + at, sets.points() + at, count,
                                     config_.geom_keypoint_ratio, pairs_);
      input.share_base = std::min(keypoints_.query_count(), count);
      input.query = keypoints_.query_points();
      input.n_query = keypoints_.query_count();
    } else {
      input.pairs = Correspondences(k, map, query_points, pairs_);
      input.share_base = n_query;
      input.query = query_points;
      input.n_query = n_query;
    }
    const int n_pairs = input.pairs;
    // Same input, same answer: the seed depends on the frame and the
    // view's frame only, never on what ran before (resume stays exact).
    params.seed = static_cast<std::uint64_t>(config_.seed) * 0x9E3779B97F4A7C15ull ^
                  (static_cast<std::uint64_t>(frame) << 20) ^
                  static_cast<std::uint64_t>(view_frame);
    GeometryResult fit;
    fit.correspondences = n_pairs;
    if (!input.keypoints || n_pairs >= least) fit = verifier_.Verify(pairs_, n_pairs, params);
    ViewFit made{k, view_frame, input.keypoints, fit, Judgement{}};
    const double score = JudgeFit(fit, input, ordinal[k], &made.judged);
    if (config_.geom_zoom_bracket && score < 1.0 && made.judged.zoomless >= 1.0 &&
        made.judged.zoom > 0.0 && n_zoomed_ < kMaxZoomedFits) {
      zoomed_[n_zoomed_++] = made;
    }
    // Ties go to more inliers, then to the location (and view) tried
    // first: j', its neighbours outwards, then the top matches.
    if (best.location < 0 || score > best_score ||
        (score == best_score && fit.inliers > best.fit.inliers)) {
      best = made;
      best_score = score;
    }
  };
  auto verify = [&](int k) {
    ++result->geom_locations;
    if (!(use_sets_ && sets.count(k) > 0 && keypoints_.query_count() > 0)) {
      fit_view(k, -1);
      return;
    }
    fit_view(k, 0);  // a set is first its source frame's (never empty)
    if (sets.second_count(k) > 0) fit_view(k, 1);
  };
  // The track's locations are tried whatever step 1 matched in them: the
  // previous frame's closure vouched for them, and a revisit past trees or
  // parked cars shares few PIRFs with its place while its keypoints agree.
  // At most geom_track_ordinals + 1 fits more.
  const bool track_verify = config_.geom_track_verify;
  auto near_j = [&](int k) {
    return j >= 0 && std::abs(k - j) <= reach && Gap(ordinal, k, j) <= reach;
  };
  // j first, then outwards, so that a tie keeps the nearer location.
  for (int d = 0; j >= 0 && d <= reach; ++d) {
    for (int side = 0; side < (d == 0 ? 1 : 2); ++side) {
      const int k = side == 0 ? j + d : j - d;
      if (k < 0 || k >= n) continue;
      if (Gap(ordinal, k, j) > reach) continue;
      if (k != j && match_count_[k] < gate && !(track_verify && OnTrack(ordinal[k]))) continue;
      verify(k);
    }
  }
  // Then the track's locations beyond that neighbourhood (all of them when
  // steps 1-4 rejected the frame). Creation ordinals increase along the
  // map, so the track's window is one run of indices, walked from the
  // previous closure's location while the track vouches (an overstayed
  // track does not for that one, so it adds none here).
  if (track_verify && track_ordinal_ >= 0) {
    const std::uint32_t* first =
        std::lower_bound(ordinal, ordinal + n, static_cast<std::uint32_t>(track_ordinal_));
    for (int k = static_cast<int>(first - ordinal); k < n && OnTrack(ordinal[k]); ++k) {
      if (!near_j(k)) verify(k);
    }
  }
  if (best.location < 0) return false;  // j < 0 and no track location to fit
  // The locations with the most step-1 matches anywhere in the map: the
  // same place is often stored more than once (earlier passes), and the
  // time smoothing of steps 2-4 can settle on a pass whose view agrees
  // less than another's. They join unless already verified above.
  int top[kMaxTopMatches];
  int n_top = 0;
  for (int k = 0; j >= 0 && k < n; ++k) {
    if (match_count_[k] < gate) continue;
    if (Gap(ordinal, k, j) <= reach) continue;
    if (track_verify && OnTrack(ordinal[k])) continue;  // tried above
    int at = n_top < config_.geom_top_matches ? n_top++ : n_top;
    while (at > 0 && match_count_[top[at - 1]] < match_count_[k]) {
      if (at < config_.geom_top_matches) top[at] = top[at - 1];
      --at;
    }
    if (at < config_.geom_top_matches) top[at] = k;
  }
  for (int t = 0; t < n_top; ++t) verify(top[t]);
  if (best_score < 1.0) {
    double margin = 0.0;
    const int z = FindZoomBracket(ordinal, &margin);
    if (z >= 0) {
      best = zoomed_[z];
      best_score = margin;
      result->geom_zoom_bracket = true;
    }
  }
  result->verified = true;
  result->in_sweep = true;
  result->candidate_location = best.location;
  result->candidate_frame = map.location(best.location).source_frame;
  result->geom_correspondences = best.fit.correspondences;
  result->geom_inliers = best.fit.inliers;
  result->geom_model = best.fit.model;
  result->geom_reason = best.fit.reason;
  result->geom_share = best.judged.share;
  result->geom_zoom = best.judged.zoom;
  result->geom_zoom_spread = best.judged.spread;
  result->geom_shift = best.judged.shift;
  result->geom_on_track = best.judged.on_track;
  result->geom_keypoints = best.keypoints;
  result->geom_coverage = best.judged.coverage;
  for (int e = 0; e < 9; ++e) result->geom_matrix[e] = best.fit.matrix[e];
  result->geom_model_frame = best.fit.model != GeometryModel::kNone ? best.view_frame : -1;
  result->score = best_score;
  return result->score >= 1.0;
}

namespace {
// Frames the map's location i was the newest for: to the next location's
// source frame (at least 1; 1 for the newest).
int SpanOf(const LocationMap& map, int i) {
  if (i + 1 >= map.size()) return 1;
  return std::max(1, map.location(i + 1).source_frame - map.location(i).source_frame);
}
}  // namespace

void LoopDetector::EndFrame(const FrameResult& result, const LocationMap& map) {
  if (!(result.decision == Decision::kLoopClosure && result.matched_location >= 0)) {
    ClearTrack();
    return;
  }
  const std::int64_t ordinal = map.ordinals()[result.matched_location];
  if (track_ordinal_ < 0 || ordinal > head_.ordinal) {
    head_ = {ordinal, result.frame, SpanOf(map, result.matched_location)};
  }
  track_ordinal_ = ordinal;
}

void LoopDetector::RestoreTrack(const LocationMap& map, int last_frame) {
  ClearTrack();
  if (last_frame < 0) return;
  for (int i = 0; i < map.size(); ++i) {
    const Location& loc = map.location(i);
    if (loc.last_seen == last_frame && loc.source_frame != last_frame) {
      track_ordinal_ = map.ordinals()[i];
      head_ = {track_ordinal_, last_frame, SpanOf(map, i)};
      return;
    }
  }
}

void LoopDetector::RejectUnlessTrackVerifies(Reason why, int n, const LocationMap& map,
                                             const ImagePoint* query_points, int frame,
                                             FrameResult* result) {
  result->reason = why;
  result->steps_reason = why;
  if (!(config_.geom_verify && config_.geom_track_verify && track_ordinal_ >= 0)) return;
  frame_ = frame;
  if (Overstayed()) return;  // a track that stopped keeping up closes nothing on its own
  // A fit that fails stays reported (score < 1); the reason stays `why`.
  if (VerifyTimed(-1, n, map, query_points, frame, result)) AcceptCandidate(result);
}

bool LoopDetector::VerifyTimed(int j, int n, const LocationMap& map,
                               const ImagePoint* query_points, int frame, FrameResult* result) {
  const auto start = std::chrono::steady_clock::now();
  const bool confirmed = VerifyNeighbourhood(j, n, map, query_points, n_query_, frame, result);
  result->time.geometry_ms +=
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
          .count();
  return confirmed;
}

void LoopDetector::AcceptCandidate(FrameResult* result) {
  result->decision = Decision::kLoopClosure;
  result->reason = Reason::kAccepted;
  result->matched_location = result->candidate_location;
  result->matched_frame = result->candidate_frame;
}

void LoopDetector::Steps24(const Step1Result& step1, const LocationMap& map,
                           const ImagePoint* query_points, int frame,
                           FrameResult* result) {
  result->n_candidates = step1.n_candidates;
  result->best_step1_score = step1.best_score;
  result->virtual_step1_score = step1.virtual_score;
  result->best_step1_matches = step1.best_matches;
  result->decision = Decision::kNewPlace;
  const int n = step1.n_candidates;
  if (n == 0) {
    result->reason = Reason::kNoCandidates;
    result->steps_reason = Reason::kNoCandidates;
    return;  // no location to verify either
  }

  // Steps 2-4 always run, for the reported candidate and score.
  SmoothNeighbours(s_, n, config_.omega, kernel_, beta_, map.ordinals());
  const Normalisation norm = Normalise(beta_, n, config_.l_n, c_, map.ordinals());
  // Re-localisation (eq. 4.8-4.9): the location a closure would report.
  const int j = Relocalise(c_, n, config_.omega, kernel_,
                           config_.relocalise_pad, c_prime_, map.ordinals());
  result->has_score = true;
  result->candidate_location = j;
  result->candidate_frame = map.location(j).source_frame;
  result->tau2_margin = beta_[norm.j] - norm.T;
  result->score = config_.geom_verify ? 0.0 : result->tau2_margin;

  const double tau1_value = config_.tau1_on_matches
                                ? static_cast<double>(step1.best_matches)
                                : step1.best_score;
  if (step1.virtual_score >= step1.best_score) {
    RejectUnlessTrackVerifies(Reason::kVirtualWon, n, map, query_points, frame, result);
    return;
  }
  if (tau1_value < config_.tau1) {
    RejectUnlessTrackVerifies(Reason::kBelowTau1, n, map, query_points, frame, result);
    return;
  }
  result->in_sweep = !config_.geom_verify;
  if (!(result->tau2_margin > config_.tau2)) {
    RejectUnlessTrackVerifies(Reason::kRejectedByTau2, n, map, query_points, frame, result);
    return;
  }
  result->steps_reason = Reason::kAccepted;
  if (config_.geom_verify && !VerifyTimed(j, n, map, query_points, frame, result)) {
    result->reason = Reason::kRejectedByGeometry;
    return;
  }
  AcceptCandidate(result);
}

}  // namespace pirfnav
