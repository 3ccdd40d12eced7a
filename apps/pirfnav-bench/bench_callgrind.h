// Mode (d), --callgrind N: only N frames through the core (one search
// variant, --variant) against a 100k-PIRF distractor map, between
// CALLGRIND_START/STOP_INSTRUMENTATION, for instruction counts that do not
// depend on the machine's load (valgrind --tool=callgrind
// --instr-atstart=no). Prints how many frames to divide the Ir by.
#pragma once

#include "bench_options.h"
#include "pirfnav/core/config.h"

namespace pirfnav::bench {

// Returns the exit code.
int RunCallgrind(const Options& o, const Config& config);

}  // namespace pirfnav::bench
