// Table (c): fixed memory and bytes per stored PIRF (see bench_memory.h).
#include "bench_memory.h"

#include <cstdio>

#include "pirfnav/map/forgetting.h"

namespace pirfnav::bench {

void MemoryTable(const std::vector<Step1Row>& rows, Headline* headline) {
  Headline& h = *headline;
  std::printf("\n(c) memory\n");
  {
    Config c;
    kVariants[kIndexVariant].apply(&c);
    Result<MemoryBudget> b = PirfNav::Budget(c);
    if (b.ok()) {
      std::printf("  default capacities (%d PIRFs, %d locations), variant %s:\n  ",
                  c.max_stored_pirfs, c.max_locations, kVariants[kIndexVariant].name);
      b.value().Print(stdout);
      // Forgetting's per-PIRF part (mark bit, id map) counts; its 5 B per
      // location go with the location records.
      const std::size_t forgetting_pirfs =
          b.value().forgetting > 0
              ? Forgetting::PirfCapacityBytes(static_cast<std::size_t>(c.max_stored_pirfs))
              : 0;
      const std::size_t per_pirf_parts =
          b.value().pirf_store + b.value().index + forgetting_pirfs;
      h.bytes_per_pirf = static_cast<double>(per_pirf_parts) / c.max_stored_pirfs;
      std::printf("  bytes per stored PIRF (store + index + index scratch + "
                  "forgetting's marks and id map, at capacity): %.1f; with the "
                  "location records and forgetting's rest: %.1f\n",
                  h.bytes_per_pirf,
                  static_cast<double>(b.value().pirf_store + b.value().index +
                                      b.value().forgetting + b.value().locations) /
                      c.max_stored_pirfs);
    }
    if (!rows.empty()) {
      std::printf("  step-1 table, %d PIRFs: fixed memory per variant:",
                  rows.back().n_pirfs);
      for (int v = 0; v < kNumVariants; ++v) {
        std::printf(" %s %.1f MiB", kVariants[v].name,
                    static_cast<double>(rows.back().bytes[v]) / (1024.0 * 1024.0));
      }
      std::printf("\n");
    }
  }
}

}  // namespace pirfnav::bench
