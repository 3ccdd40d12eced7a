#include "pirfnav/index/compact.h"

#include <climits>

#include "pirfnav/core/checked_range.h"


// Load-time dispatch on x86-64 (see compact.h); elsewhere one plain build.
#if defined(PIRFNAV_DISPATCH) && defined(__x86_64__) && defined(__GNUC__) && \
    !defined(__clang__)
#define PIRFNAV_KERNEL __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define PIRFNAV_KERNEL
#endif

// The kernels and their inner loops are PIRFNAV_UNSANITIZED: left out of
// the sanitizer build's per-element instrumentation so that they stay
// vectorised there, each kernel checking the whole ranges it touches on
// entry instead (core/checked_range.h). The one per-element check that does
// not become a range check, UBSan's signed overflow of the sums, cannot
// fire: the static_assert below proves it for every input.

namespace pirfnav {
namespace {

constexpr std::int64_t kQueryLimit = static_cast<std::int64_t>(kQueryScale);  // WidenQuery clamps
constexpr std::int64_t kStoredLimit = 255;                                    // uint8
static_assert(kDescriptorLength * kQueryLimit * kStoredLimit < INT32_MAX,
              "the int32 sums of the kernels must not be able to overflow");

// The inner product every kernel is made of: 128 int16 x int16 -> int32,
// a (query, clamped to +-4096) against b (a widened uint8, 0..255).
// GCC -O3 vectorises it as a dot-product reduction (pmaddwd / vpmaddwd /
// smlal); inline so each dispatched clone gets its own copy.
PIRFNAV_UNSANITIZED
inline std::int32_t Dot128(const std::int16_t* __restrict a,
                           const std::int16_t* __restrict b) {
  std::int32_t s = 0;
  for (int k = 0; k < kDescriptorLength; ++k) s += a[k] * b[k];
  return s;
}

// One query against four widened references at once (the query loaded
// once); GCC vectorises the four sums side by side.
PIRFNAV_UNSANITIZED
inline void Dot128x4(const std::int16_t* __restrict a, const std::int16_t* __restrict b0,
                     const std::int16_t* __restrict b1, const std::int16_t* __restrict b2,
                     const std::int16_t* __restrict b3, std::int32_t* out) {
  std::int32_t s0 = 0, s1 = 0, s2 = 0, s3 = 0;
  for (int k = 0; k < kDescriptorLength; ++k) {
    const std::int32_t q = a[k];
    s0 += q * b0[k];
    s1 += q * b1[k];
    s2 += q * b2[k];
    s3 += q * b3[k];
  }
  out[0] = s0;
  out[1] = s1;
  out[2] = s2;
  out[3] = s3;
}

PIRFNAV_UNSANITIZED
inline void Widen(const std::uint8_t* __restrict in, std::int16_t* __restrict out) {
  for (int k = 0; k < kDescriptorLength; ++k) out[k] = in[k];
}

// One query against one stored descriptor, widening on the fly: for a
// reference used by a single query, cheaper than widening it first.
PIRFNAV_UNSANITIZED
inline std::int32_t DotMixed(const std::int16_t* __restrict a,
                             const std::uint8_t* __restrict b) {
  std::int32_t s = 0;
  for (int k = 0; k < kDescriptorLength; ++k) s += a[k] * static_cast<std::int16_t>(b[k]);
  return s;
}

// nq queries (by index) against one reference.
PIRFNAV_UNSANITIZED
inline void DotsSubsetOne(const QueryDescriptor* queries,
                          const std::int32_t* qidx, int nq,
                          const std::uint8_t* ref, std::int32_t* out) {
  if (nq == 1) {
    out[0] = DotMixed(queries[qidx[0]].v, ref);
    return;
  }
  alignas(64) std::int16_t wide[kDescriptorLength];
  Widen(ref, wide);
  for (int k = 0; k < nq; ++k) out[k] = Dot128(queries[qidx[k]].v, wide);
}

// The subset kernels' queries, one range check per query they read.
inline void CheckSubset(const QueryDescriptor* queries, const std::int32_t* qidx, int nq) {
  PIRFNAV_CHECK_RANGE(qidx, nq);
  for (int k = 0; k < nq; ++k) PIRFNAV_CHECK_RANGE(queries + qidx[k], 1);
}

}  // namespace

// Rounding and clamping in integers after one truncating conversion: GCC
// vectorises these loops (float selects it would not, under the default
// trapping-math). Inputs are unit length, so |v| * scale is far from the
// int range. Halves round up.
void Quantise(const Descriptor& d, CompactDescriptor* out) {
  for (int k = 0; k < kDescriptorLength; ++k) {
    int r = static_cast<int>(d.v[k] * kCompactScale + 0.5f);  // < 0 clamps anyway
    r = r < 0 ? 0 : r;
    r = r > 255 ? 255 : r;
    out->v[k] = static_cast<std::uint8_t>(r);
  }
}

void Dequantise(const CompactDescriptor& c, Descriptor* out) {
  for (int k = 0; k < kDescriptorLength; ++k) {
    out->v[k] = static_cast<float>(c.v[k]) / kCompactScale;
  }
}

void WidenQuery(const Descriptor& d, QueryDescriptor* out) {
  constexpr int kLimit = static_cast<int>(kQueryScale);
  for (int k = 0; k < kDescriptorLength; ++k) {
    // The offset keeps the sum positive for |v| <= 1, so truncation rounds.
    int r = static_cast<int>(d.v[k] * kQueryScale + (2.f * kQueryScale + 0.5f)) -
            2 * kLimit;
    r = r < -kLimit ? -kLimit : r;
    r = r > kLimit ? kLimit : r;
    out->v[k] = static_cast<std::int16_t>(r);
  }
}

PIRFNAV_UNSANITIZED
void WidenStored(const CompactDescriptor& c, QueryDescriptor* out) {
  PIRFNAV_CHECK_RANGE(&c, 1);
  PIRFNAV_CHECK_RANGE(out, 1);
  Widen(c.v, out->v);
}

PIRFNAV_KERNEL PIRFNAV_UNSANITIZED
void DotsQueriesRef(const QueryDescriptor* queries, int nq,
                    const CompactDescriptor& ref, std::int32_t* out) {
  PIRFNAV_CHECK_RANGE(queries, nq);
  PIRFNAV_CHECK_RANGE(&ref, 1);
  PIRFNAV_CHECK_RANGE(out, nq);
  alignas(64) std::int16_t wide[kDescriptorLength];
  Widen(ref.v, wide);
  for (int i = 0; i < nq; ++i) out[i] = Dot128(queries[i].v, wide);
}

PIRFNAV_KERNEL PIRFNAV_UNSANITIZED
void DotsQueriesRefs(const QueryDescriptor* queries, int nq,
                     const CompactDescriptor* refs, int nr, std::int32_t* out) {
  PIRFNAV_CHECK_RANGE(queries, nq);
  PIRFNAV_CHECK_RANGE(refs, nr);
  PIRFNAV_CHECK_RANGE(out, static_cast<std::size_t>(nr) * nq);
  // Four references at a time: each query is loaded once for four dot
  // products (the query side, nq x 256 bytes, is what streams from cache
  // when nq is large: a frame's keypoints against a verification set).
  // Integer sums: the same values as one reference at a time.
  alignas(64) std::int16_t wide[4][kDescriptorLength];
  int j = 0;
  for (; j + 4 <= nr; j += 4) {
    for (int r = 0; r < 4; ++r) Widen(refs[j + r].v, wide[r]);
    std::int32_t* row0 = out + static_cast<std::size_t>(j) * nq;
    for (int i = 0; i < nq; ++i) {
      std::int32_t d[4];
      Dot128x4(queries[i].v, wide[0], wide[1], wide[2], wide[3], d);
      row0[i] = d[0];
      row0[nq + i] = d[1];
      row0[2 * nq + i] = d[2];
      row0[3 * nq + i] = d[3];
    }
  }
  for (; j < nr; ++j) {
    Widen(refs[j].v, wide[0]);
    std::int32_t* row = out + static_cast<std::size_t>(j) * nq;
    for (int i = 0; i < nq; ++i) row[i] = Dot128(queries[i].v, wide[0]);
  }
}

PIRFNAV_KERNEL PIRFNAV_UNSANITIZED
void DotsQueryGather(const QueryDescriptor& query, const CompactDescriptor* base,
                     const std::int32_t* ids, int n, std::int32_t* out) {
  PIRFNAV_CHECK_RANGE(&query, 1);
  PIRFNAV_CHECK_RANGE(ids, n);
  PIRFNAV_CHECK_RANGE(out, n);
  alignas(64) std::int16_t wide[kDescriptorLength];
  for (int k = 0; k < n; ++k) {
    PIRFNAV_CHECK_RANGE(base + ids[k], 1);
    Widen(base[ids[k]].v, wide);
    out[k] = Dot128(query.v, wide);
  }
}

PIRFNAV_KERNEL PIRFNAV_UNSANITIZED
void DotsQueriesRefIndexed(const QueryDescriptor* queries,
                           const std::int32_t* qidx, int n,
                           const CompactDescriptor& ref, std::int32_t* out) {
  CheckSubset(queries, qidx, n);
  PIRFNAV_CHECK_RANGE(&ref, 1);
  PIRFNAV_CHECK_RANGE(out, n);
  alignas(64) std::int16_t wide[kDescriptorLength];
  Widen(ref.v, wide);
  for (int k = 0; k < n; ++k) out[k] = Dot128(queries[qidx[k]].v, wide);
}

PIRFNAV_KERNEL PIRFNAV_UNSANITIZED
void DotsSubsetRefs(const QueryDescriptor* queries, const std::int32_t* qidx,
                    int nq, const CompactDescriptor* refs, int nr,
                    std::int32_t* out) {
  CheckSubset(queries, qidx, nq);
  PIRFNAV_CHECK_RANGE(refs, nr);
  PIRFNAV_CHECK_RANGE(out, static_cast<std::size_t>(nr) * nq);
  for (int j = 0; j < nr; ++j) {
    DotsSubsetOne(queries, qidx, nq, refs[j].v, out + static_cast<std::size_t>(j) * nq);
  }
}

PIRFNAV_KERNEL PIRFNAV_UNSANITIZED
void DotsSubsetGather(const QueryDescriptor* queries, const std::int32_t* qidx,
                      int nq, const CompactDescriptor* base,
                      const std::uint32_t* ids, int n, std::int32_t* out) {
  CheckSubset(queries, qidx, nq);
  PIRFNAV_CHECK_RANGE(ids, n);
  PIRFNAV_CHECK_RANGE(out, static_cast<std::size_t>(n) * nq);
  for (int j = 0; j < n; ++j) {
    PIRFNAV_CHECK_RANGE(base + ids[j], 1);
    DotsSubsetOne(queries, qidx, nq, base[ids[j]].v, out + static_cast<std::size_t>(j) * nq);
  }
}

PIRFNAV_KERNEL PIRFNAV_UNSANITIZED
void UpdateNearestTwo(const std::int32_t* dots, int nq, int nb, std::int32_t first,
                      std::int32_t* best, std::int32_t* second, std::int32_t* index,
                      std::int32_t* col_best, std::int32_t* col_index) {
  PIRFNAV_CHECK_RANGE(dots, static_cast<std::size_t>(nb) * nq);
  PIRFNAV_CHECK_RANGE(best, nq);
  PIRFNAV_CHECK_RANGE(second, nq);
  PIRFNAV_CHECK_RANGE(index, nq);
  PIRFNAV_CHECK_RANGE(col_best + first, nb);
  PIRFNAV_CHECK_RANGE(col_index + first, nb);
  for (int j = 0; j < nb; ++j) {
    const std::int32_t* row = dots + static_cast<std::size_t>(j) * nq;
    const std::int32_t id = first + j;
    // Branch-free, so that it vectorises over the queries: the same values
    // as "if d > best: second = best, best = d; else if d > second: second
    // = d".
    for (int i = 0; i < nq; ++i) {
      const std::int32_t d = row[i];
      const std::int32_t b = best[i];
      const std::int32_t s = second[i];
      const bool better = d > b;
      second[i] = better ? b : (d > s ? d : s);
      best[i] = better ? d : b;
      index[i] = better ? id : index[i];
    }
    // The reference's nearest query: the largest dot, then the first query
    // that has it (ties go to the first, as a scan with ">").
    std::int32_t col = INT32_MIN;
    for (int i = 0; i < nq; ++i) col = row[i] > col ? row[i] : col;
    int at = 0;
    while (at < nq && row[at] != col) ++at;
    col_best[id] = col;
    col_index[id] = at;
  }
}

}  // namespace pirfnav
