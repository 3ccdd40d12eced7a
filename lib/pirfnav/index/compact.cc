#include "pirfnav/index/compact.h"

#include <cmath>

// Load-time dispatch on x86-64 (see compact.h); elsewhere one plain build.
#if defined(PIRFNAV_DISPATCH) && defined(__x86_64__) && defined(__GNUC__) && \
    !defined(__clang__)
#define PIRFNAV_KERNEL __attribute__((target_clones("avx2", "default")))
#else
#define PIRFNAV_KERNEL
#endif

namespace pirfnav {
namespace {

template <typename T>
T ClampRound(float x, float lo, float hi) {
  const float r = std::nearbyint(x);
  return static_cast<T>(r < lo ? lo : (r > hi ? hi : r));
}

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

}  // namespace

void Quantise(const Descriptor& d, CompactDescriptor* out) {
  for (int k = 0; k < kDescriptorLength; ++k) {
    out->v[k] = ClampRound<std::uint8_t>(d.v[k] * kCompactScale, 0.f, 255.f);
  }
}

void Dequantise(const CompactDescriptor& c, Descriptor* out) {
  for (int k = 0; k < kDescriptorLength; ++k) {
    out->v[k] = static_cast<float>(c.v[k]) / kCompactScale;
  }
}

void WidenQuery(const Descriptor& d, QueryDescriptor* out) {
  for (int k = 0; k < kDescriptorLength; ++k) {
    out->v[k] = ClampRound<std::int16_t>(d.v[k] * kQueryScale, -kQueryScale,
                                         kQueryScale);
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

}  // namespace pirfnav
