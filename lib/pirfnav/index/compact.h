// Compact PIRFs: 128 bytes per descriptor instead of 128 floats (512 bytes).
//
// Stored side, uint8 = round(512 v) clamped to 255. Unit-length SIFT and
// RootSIFT descriptors are non-negative and SIFT's own 0.2 clamp keeps their
// components small: on rtabmap-samples the largest component of any PIRF is
// 0.31 and of any RootSIFT descriptor 0.39 (pirfnav-bench prints both). So a
// scale of 512 loses nothing to clamping in practice (it clamps above 0.498)
// and resolves 1/1024 of a unit, twice as fine as the obvious 255, which
// would leave the top half of the byte range unused. Negative components
// (not produced by SIFT) clamp to 0.
//
// Query side: the few query descriptors of a frame (M_t, at most 150) are
// widened once per frame to int16 at a finer scale, 4096, so that the
// quantisation error is almost all on the stored side. Products are summed
// in int32: 128 * 255 * 4096 < 2^27, no overflow for any input.
//
// Kernels: plain loops over int16 that GCC -O3 turns into pmaddwd (SSE2,
// the x86-64 baseline), vpmaddwd (AVX2) and smlal/sadalp (AArch64 NEON);
// the uint8 side is widened once per stored descriptor and reused for every
// query. On x86-64, PIRFNAV_DISPATCH (CMake option, default ON) adds an AVX2
// and an AVX-512 (x86-64-v4: vpmaddwd on 512 bits) clone of each kernel,
// chosen at load time (GCC target_clones), never -march=native. Integer
// sums: every clone gives the same values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "pirfnav/core/descriptor.h"

namespace pirfnav {

inline constexpr float kCompactScale = 512.f;  // stored: uint8 = 512 v
inline constexpr float kQueryScale = 4096.f;   // queries: int16 = 4096 v
// cos(query, stored) = dot / kQueryStoredScale; cos(stored, stored) = dot /
// kStoredStoredScale.
inline constexpr float kQueryStoredScale = kCompactScale * kQueryScale;
inline constexpr float kStoredStoredScale = kCompactScale * kCompactScale;

struct alignas(64) CompactDescriptor {
  std::uint8_t v[kDescriptorLength];
};
static_assert(sizeof(CompactDescriptor) == kDescriptorLength,
              "CompactDescriptor must be exactly 128 bytes");
static_assert(std::is_trivially_copyable_v<CompactDescriptor>);

// A query widened for the kernels.
struct alignas(64) QueryDescriptor {
  std::int16_t v[kDescriptorLength];
};

void Quantise(const Descriptor& d, CompactDescriptor* out);
// The float the stored byte stands for, v / 512: unit length to within the
// quantisation (not renormalised, so that Quantise(Dequantise(c)) == c and a
// dequantised PIRF stored again - M_0 rebuilt from a compact map - is the
// same bytes).
void Dequantise(const CompactDescriptor& c, Descriptor* out);
void WidenQuery(const Descriptor& d, QueryDescriptor* out);
// A stored descriptor as a query (same int16 layout, scale 512).
void WidenStored(const CompactDescriptor& c, QueryDescriptor* out);

// out[i] = queries[i] . ref, i < nq (queries contiguous).
void DotsQueriesRef(const QueryDescriptor* queries, int nq,
                    const CompactDescriptor& ref, std::int32_t* out);
// out[j * nq + i] = queries[i] . refs[j].
void DotsQueriesRefs(const QueryDescriptor* queries, int nq,
                     const CompactDescriptor* refs, int nr, std::int32_t* out);
// out[k] = query . base[ids[k]], k < n (gathered references).
void DotsQueryGather(const QueryDescriptor& query, const CompactDescriptor* base,
                     const std::int32_t* ids, int n, std::int32_t* out);
// out[k] = queries[qidx[k]] . ref, k < n (a subset of the queries).
void DotsQueriesRefIndexed(const QueryDescriptor* queries,
                           const std::int32_t* qidx, int n,
                           const CompactDescriptor& ref, std::int32_t* out);
// out[j * nq + k] = queries[qidx[k]] . refs[j], j < nr: a subset of the
// queries against contiguous references, in one call.
void DotsSubsetRefs(const QueryDescriptor* queries, const std::int32_t* qidx,
                    int nq, const CompactDescriptor* refs, int nr,
                    std::int32_t* out);
// out[j * nq + k] = queries[qidx[k]] . base[ids[j]], j < n: a subset of the
// queries against gathered references, in one call.
void DotsSubsetGather(const QueryDescriptor* queries, const std::int32_t* qidx,
                      int nq, const CompactDescriptor* base,
                      const std::uint32_t* ids, int n, std::int32_t* out);

// Nearest-two bookkeeping of a block of dots laid out as DotsQueriesRefs
// writes them (dots[j * nq + i], references first .. first + nb - 1): per
// query i, its largest and second largest dot so far and the reference of
// the largest (ties keep the earlier reference); per reference j, its
// largest dot and the first query that has it. A kernel like the others so
// that it gets the same vector clones: it is a third of a verification
// set's matching time at the baseline ISA.
void UpdateNearestTwo(const std::int32_t* dots, int nq, int nb, std::int32_t first,
                      std::int32_t* best, std::int32_t* second, std::int32_t* index,
                      std::int32_t* col_best, std::int32_t* col_index);

}  // namespace pirfnav
