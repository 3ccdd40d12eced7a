// Table (c): memory. The fixed memory of the default capacities (index
// variant) by part, bytes per stored PIRF (store + index + index scratch,
// at capacity; and with the location records), and the fixed memory each
// search variant needed at the largest map of table (b). The library
// allocates once, up front: these are the bytes a target must have.
#pragma once

#include <vector>

#include "bench_common.h"
#include "bench_index.h"

namespace pirfnav::bench {

// Prints table (c); rows: table (b)'s (the last one is reported).
void MemoryTable(const std::vector<Step1Row>& rows, Headline* headline);

}  // namespace pirfnav::bench
