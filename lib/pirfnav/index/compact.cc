#include "pirfnav/index/compact.h"


// Load-time dispatch on x86-64 (see compact.h); elsewhere one plain build.
#if defined(PIRFNAV_DISPATCH) && defined(__x86_64__) && defined(__GNUC__) && \
    !defined(__clang__)
#define PIRFNAV_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define PIRFNAV_KERNEL
#endif

namespace pirfnav {
namespace {

// The inner product every kernel is made of: 128 int16 x int16 -> int32.
// GCC -O3 vectorises it as a dot-product reduction (pmaddwd / vpmaddwd /
// smlal); inline so each dispatched clone gets its own copy.
inline std::int32_t Dot128(const std::int16_t* __restrict a,
                           const std::int16_t* __restrict b) {
  std::int32_t s = 0;
  for (int k = 0; k < kDescriptorLength; ++k) s += a[k] * b[k];
  return s;
}

inline void Widen(const std::uint8_t* __restrict in, std::int16_t* __restrict out) {
  for (int k = 0; k < kDescriptorLength; ++k) out[k] = in[k];
}

// One query against one stored descriptor, widening on the fly: for a
// reference used by a single query, cheaper than widening it first.
inline std::int32_t DotMixed(const std::int16_t* __restrict a,
                             const std::uint8_t* __restrict b) {
  std::int32_t s = 0;
  for (int k = 0; k < kDescriptorLength; ++k) s += a[k] * static_cast<std::int16_t>(b[k]);
  return s;
}

// nq queries (by index) against one reference.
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

void WidenStored(const CompactDescriptor& c, QueryDescriptor* out) {
  Widen(c.v, out->v);
}

PIRFNAV_KERNEL
void DotsQueriesRef(const QueryDescriptor* queries, int nq,
                    const CompactDescriptor& ref, std::int32_t* out) {
  alignas(64) std::int16_t wide[kDescriptorLength];
  Widen(ref.v, wide);
  for (int i = 0; i < nq; ++i) out[i] = Dot128(queries[i].v, wide);
}

PIRFNAV_KERNEL
void DotsQueriesRefs(const QueryDescriptor* queries, int nq,
                     const CompactDescriptor* refs, int nr, std::int32_t* out) {
  alignas(64) std::int16_t wide[kDescriptorLength];
  for (int j = 0; j < nr; ++j) {
    Widen(refs[j].v, wide);
    std::int32_t* row = out + static_cast<std::size_t>(j) * nq;
    for (int i = 0; i < nq; ++i) row[i] = Dot128(queries[i].v, wide);
  }
}

PIRFNAV_KERNEL
void DotsQueryGather(const QueryDescriptor& query, const CompactDescriptor* base,
                     const std::int32_t* ids, int n, std::int32_t* out) {
  alignas(64) std::int16_t wide[kDescriptorLength];
  for (int k = 0; k < n; ++k) {
    Widen(base[ids[k]].v, wide);
    out[k] = Dot128(query.v, wide);
  }
}

PIRFNAV_KERNEL
void DotsQueriesRefIndexed(const QueryDescriptor* queries,
                           const std::int32_t* qidx, int n,
                           const CompactDescriptor& ref, std::int32_t* out) {
  alignas(64) std::int16_t wide[kDescriptorLength];
  Widen(ref.v, wide);
  for (int k = 0; k < n; ++k) out[k] = Dot128(queries[qidx[k]].v, wide);
}

PIRFNAV_KERNEL
void DotsSubsetRefs(const QueryDescriptor* queries, const std::int32_t* qidx,
                    int nq, const CompactDescriptor* refs, int nr,
                    std::int32_t* out) {
  for (int j = 0; j < nr; ++j) {
    DotsSubsetOne(queries, qidx, nq, refs[j].v, out + static_cast<std::size_t>(j) * nq);
  }
}

PIRFNAV_KERNEL
void DotsSubsetGather(const QueryDescriptor* queries, const std::int32_t* qidx,
                      int nq, const CompactDescriptor* base,
                      const std::uint32_t* ids, int n, std::int32_t* out) {
  for (int j = 0; j < n; ++j) {
    DotsSubsetOne(queries, qidx, nq, base[ids[j]].v, out + static_cast<std::size_t>(j) * nq);
  }
}

}  // namespace pirfnav
