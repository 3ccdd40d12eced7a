// Grouped nearest and second-nearest search over a compact (uint8) store:
// the exact search of descriptor_search.h with the integer kernels of
// compact.h. Same contract: done(group, query, nearest_two) once per group
// and query, with cosines (dot / kQueryStoredScale) in NearestTwo.
#pragma once

#include <climits>
#include <cstdint>

#include "pirfnav/core/descriptor_search.h"
#include "pirfnav/index/compact.h"

namespace pirfnav {

// Block of references per kernel call; scratch holds kCompactRefBlock x nq
// int32 (nq <= kCompactMaxQueries).
inline constexpr int kCompactRefBlock = 64;
inline constexpr int kCompactMaxQueries = 160;
inline constexpr std::size_t kCompactScratchInts =
    std::size_t{kCompactRefBlock} * kCompactMaxQueries;

struct NearestTwoInt {
  std::int32_t best = INT32_MIN;
  std::int32_t second = INT32_MIN;
  int best_index = -1;

  NearestTwo ToCosine() const {
    NearestTwo n;
    n.best_index = best_index;
    if (best_index >= 0) n.best = static_cast<float>(best) / kQueryStoredScale;
    if (second != INT32_MIN) {
      n.second = static_cast<float>(second) / kQueryStoredScale;
    }
    return n;
  }
  void Add(std::int32_t d, int index) {
    if (d > best) {
      second = best;
      best = d;
      best_index = index;
    } else if (d > second) {
      second = d;
    }
  }
};

// queries: nq <= kCompactMaxQueries; state: nq entries; scratch:
// kCompactScratchInts.
template <typename OnGroupDone>
void SearchNearestTwoCompact(const QueryDescriptor* queries, int nq,
                             const CompactDescriptor* refs,
                             const std::uint32_t* group_begin, int n_groups,
                             const std::uint8_t* ref_enabled,
                             std::int32_t* scratch, NearestTwoInt* state,
                             OnGroupDone&& done) {
  if (n_groups <= 0 || nq <= 0) return;
  for (int q = 0; q < nq; ++q) state[q] = NearestTwoInt{};
  int g = 0;
  auto finish_group = [&]() {
    for (int q = 0; q < nq; ++q) {
      done(g, q, state[q].ToCosine());
      state[q] = NearestTwoInt{};
    }
    ++g;
  };
  const std::uint32_t ref_end = group_begin[n_groups];
  for (std::uint32_t r0 = group_begin[0]; r0 < ref_end; r0 += kCompactRefBlock) {
    const int rn = static_cast<int>(
        ref_end - r0 < kCompactRefBlock ? ref_end - r0 : kCompactRefBlock);
    DotsQueriesRefs(queries, nq, refs + r0, rn, scratch);
    for (int j = 0; j < rn; ++j) {
      const std::uint32_t r = r0 + static_cast<std::uint32_t>(j);
      while (g < n_groups && r >= group_begin[g + 1]) finish_group();
      if (ref_enabled != nullptr && !ref_enabled[r]) continue;
      const std::int32_t* row = scratch + static_cast<std::size_t>(j) * nq;
      for (int q = 0; q < nq; ++q) state[q].Add(row[q], static_cast<int>(r));
    }
  }
  while (g < n_groups) finish_group();
}

}  // namespace pirfnav
