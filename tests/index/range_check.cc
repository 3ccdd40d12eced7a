// Sanitizer build only: the kernels left uninstrumented to stay vectorised
// (pirfnav/core/checked_range.h) still catch what ASan and UBSan would have
// caught per element. Each mode makes one bad call and must die with the
// finding (ctest matches the message); "ok" makes the same calls in range.
//
//   range_check gather|gemm|subset|misaligned|ok
#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include "pirfnav/core/descriptor_search.h"
#include "pirfnav/index/compact.h"

using namespace pirfnav;

int main(int argc, char** argv) {
  const char* mode = argc > 1 ? argv[1] : "";
  const bool ok = std::strcmp(mode, "ok") == 0;
  std::int32_t out[16] = {};
  // Four stored descriptors on the heap: id 4 is one past the end.
  std::unique_ptr<CompactDescriptor[]> base(new CompactDescriptor[4]());
  QueryDescriptor queries[2] = {};
  if (ok || std::strcmp(mode, "gather") == 0) {
    const std::int32_t ids[2] = {0, ok ? 3 : 4};
    DotsQueryGather(queries[0], base.get(), ids, 2, out);
  }
  if (ok || std::strcmp(mode, "subset") == 0) {
    const std::int32_t qidx[2] = {0, 1};
    const std::uint32_t ids[2] = {1, ok ? 2u : 4u};
    DotsSubsetGather(queries, qidx, 2, base.get(), ids, 2, out);
  }
  if (ok || std::strcmp(mode, "gemm") == 0) {
    // Three reference descriptors; the bad call reads a fourth.
    std::vector<Descriptor> refs(3);
    Descriptor q{};
    float dots[4];
    DotBlock(&q, 1, refs.data(), ok ? 3 : 4, dots);
  }
  if (ok || std::strcmp(mode, "misaligned") == 0) {
    // A descriptor one byte off its 64-byte alignment inside a valid buffer.
    alignas(64) static unsigned char bytes[3 * sizeof(CompactDescriptor)];
    // Passed as a pointer, so that only the kernel dereferences it.
    const auto* ref = reinterpret_cast<const CompactDescriptor*>(bytes + (ok ? 64 : 65));
    DotsQueriesRefs(queries, 2, ref, 1, out);
  }
  std::printf("%s: all calls returned\n", mode);
  return ok ? 0 : 1;
}
