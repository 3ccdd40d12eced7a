// The INDX section of a map file: the PIRF index's tree as it is (pools,
// free stacks, root, counters), so that a load resumes with the very tree
// the uninterrupted run has, forgetting and model update included (a
// rebuild by re-insertion gives another tree after Remap/ShiftIds).
// Layout and checks: persist/FORMAT.md.
//
// Parse reads the payload once to check it (commit false: nothing of the
// index is written) and once more to fill the index (commit true). The
// check proves the tree well formed with the bit sets it keeps in the
// index's split scratch (per-insert working memory, not state), so it
// needs no memory of its own; Fits() says whether that scratch is large
// enough for the index's capacity (Save omits INDX when it is not, and the
// load then rebuilds the index as for older files).
#pragma once

#include <cstdint>

#include "pirfnav/core/status.h"
#include "pirfnav/index/pirf_index.h"
#include "pirfnav/persist/byte_io.h"

namespace pirfnav::persist {

class IndexSection {
 public:
  static bool Fits(const PirfIndex& index);
  static void Write(const PirfIndex& index, FileWriter* w);
  // `ids` is the store's PIRF count: the index must hold each of [0, ids)
  // exactly once. An error is DataLoss (malformed) or FailedPrecondition
  // (saved by a build with other index constants); a short payload returns
  // Ok with r->failed() set.
  static Status Parse(RangeReader* r, std::uint32_t ids, bool commit, PirfIndex* index);
};

}  // namespace pirfnav::persist
