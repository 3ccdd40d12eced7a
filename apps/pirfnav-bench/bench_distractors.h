// Distractor maps for the step-1 and whole-core tables (a'), (b), (d):
// locations built from real descriptors moved by Gaussian noise, stand-ins
// for places the queries never saw, so that a stored map of 1k..200k PIRFs
// has the statistics of real ones without a data set that large.
#pragma once

#include <cstdint>

#include "bench_common.h"
#include "pirfnav/core/rng.h"

namespace pirfnav::bench {

// A standard normal number (Box-Muller), the same on every platform.
double Normal(Rng* rng);

// Locations of ~per_location PIRFs summing to n_pirfs. Each location takes
// distinct descriptors of one place (topped up from the next places when the
// place is small), each perturbed: a stand-in for a place never visited.
// mean_angle (may be nullptr): mean degrees between source and perturbed.
Places MakeDistractors(const Places& pool, int n_pirfs, int per_location,
                       double sigma, std::uint64_t seed, double* mean_angle);

}  // namespace pirfnav::bench
