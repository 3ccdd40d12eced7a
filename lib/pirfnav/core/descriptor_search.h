// Nearest and second-nearest descriptor search, grouped.
//
// Both the sequential matching (I_t against I_{t-1}: one group) and step 1
// (M_t against every model M_i: one group per location) ask the same
// question: for each query, which reference in a group is nearest, and how
// near is the second nearest? We answer it with dot products computed as
// small Eigen GEMM blocks over preallocated scratch (descriptors are unit
// length, so the dot product is the cosine), then one pass over each block.
// References of a group are contiguous, which is how the stores keep them.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "pirfnav/core/descriptor.h"

namespace pirfnav {

// Block sizes of the dot-product GEMM. They bound the scratch and keep
// Eigen's own packing buffers on the stack (see EIGEN_STACK_ALLOCATION_LIMIT
// in lib/CMakeLists.txt), so a search never touches the heap.
inline constexpr int kSearchQueryBlock = 160;
inline constexpr int kSearchRefBlock = 256;
inline constexpr std::size_t kSearchScratchFloats =
    std::size_t{kSearchQueryBlock} * kSearchRefBlock;

struct NearestTwo {
  float best = -2.f;    // cosine to the nearest reference (-2: none)
  float second = -2.f;  // cosine to the second nearest (-2: none)
  int best_index = -1;  // absolute reference index
};

// Lowe's test in angle form (thesis 4.2): accept the nearest when
// acos(d.d1) < theta * acos(d.d2). Written as a product so that a perfect
// second match (angle 0) rejects instead of dividing by zero. A group with a
// single reference has no second nearest; `lone_second_angle` stands in for
// it (see Config::lone_second_angle_deg).
inline bool PassesAngleRatio(const NearestTwo& n, float theta,
                             float lone_second_angle) {
  if (n.best_index < 0) return false;
  auto angle = [](float c) {
    return std::acos(c > 1.f ? 1.f : (c < -1.f ? -1.f : c));
  };
  const float second = n.second < -1.5f ? lone_second_angle : angle(n.second);
  return angle(n.best) < theta * second;
}

// out (column-major, nq x nr) = queries (nq x 128) * refs (nr x 128)^T.
// nq <= kSearchQueryBlock, nr <= kSearchRefBlock.
void DotBlock(const Descriptor* queries, int nq, const Descriptor* refs,
              int nr, float* out);

// For each query block, walks all references once and calls
// done(group, query, nearest_two) when a group has been fully seen.
// group_begin has n_groups + 1 entries; ref_enabled (optional) masks refs.
// scratch: kSearchScratchFloats floats; state: kSearchQueryBlock entries.
template <typename OnGroupDone>
void SearchNearestTwo(const Descriptor* queries, int nq,
                      const Descriptor* refs, const std::uint32_t* group_begin,
                      int n_groups, const std::uint8_t* ref_enabled,
                      float* scratch, NearestTwo* state, OnGroupDone&& done) {
  if (n_groups <= 0) return;
  const std::uint32_t ref_end = group_begin[n_groups];
  for (int q0 = 0; q0 < nq; q0 += kSearchQueryBlock) {
    const int qn = nq - q0 < kSearchQueryBlock ? nq - q0 : kSearchQueryBlock;
    for (int q = 0; q < qn; ++q) state[q] = NearestTwo{};
    int g = 0;
    auto finish_group = [&]() {
      for (int q = 0; q < qn; ++q) {
        done(g, q0 + q, state[q]);
        state[q] = NearestTwo{};
      }
      ++g;
    };
    for (std::uint32_t r0 = group_begin[0]; r0 < ref_end;
         r0 += kSearchRefBlock) {
      const int rn = static_cast<int>(
          ref_end - r0 < kSearchRefBlock ? ref_end - r0 : kSearchRefBlock);
      DotBlock(queries + q0, qn, refs + r0, rn, scratch);
      for (int j = 0; j < rn; ++j) {
        const std::uint32_t r = r0 + static_cast<std::uint32_t>(j);
        while (g < n_groups && r >= group_begin[g + 1]) finish_group();
        if (ref_enabled != nullptr && !ref_enabled[r]) continue;
        const float* column = scratch + static_cast<std::size_t>(j) * qn;
        for (int q = 0; q < qn; ++q) {
          const float d = column[q];
          NearestTwo& s = state[q];
          if (d > s.best) {
            s.second = s.best;
            s.best = d;
            s.best_index = static_cast<int>(r);
          } else if (d > s.second) {
            s.second = d;
          }
        }
      }
    }
    while (g < n_groups) finish_group();
  }
}

}  // namespace pirfnav
