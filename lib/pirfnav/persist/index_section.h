// The INDX section of a map file: the PIRF index's tree as it is (pools,
// free stacks, root, counters), so that a load resumes with the very tree
// the uninterrupted run has, forgetting and model update included (a
// rebuild by re-insertion gives another tree after Remap/ShiftIds).
// Layout and checks: persist/FORMAT.md.
//
// Parse reads the payload to check it (commit false: nothing of the index
// is written) and once more to fill the index (commit true). The check
// proves the tree well formed with bit sets it keeps in the index's split
// scratch (per-insert working memory, not state), so it needs no memory
// of its own: the node bits and, per pass, a window of the ids (about
// 260,000 with the default leaf capacity; a larger capacity takes
// Passes() passes, each reading the payload again and finding duplicates
// in its window). Fits() is false only when the node bits alone do not
// fit (capacities of millions): Save then omits INDX and the load
// rebuilds the index as for older files.
#pragma once

#include <cstdint>

#include "pirfnav/core/status.h"
#include "pirfnav/index/pirf_index.h"
#include "pirfnav/persist/byte_io.h"

namespace pirfnav::persist {

class IndexSection {
 public:
  static bool Fits(const PirfIndex& index);
  // Check passes a load makes (0: does not fit).
  static int Passes(const PirfIndex& index);
  static void Write(const PirfIndex& index, FileWriter* w);
  // `ids` is the store's PIRF count: the index must hold each of [0, ids)
  // exactly once. Every pass checks everything but finds duplicate ids
  // only in its own window; a load passes 0 .. Passes() - 1 checking, then
  // 0 committing. An error is DataLoss (malformed) or FailedPrecondition
  // (saved by a build with other index constants); a short payload
  // returns Ok with r->failed() set.
  static Status Parse(RangeReader* r, std::uint32_t ids, bool commit, int pass,
                      PirfIndex* index);
};

}  // namespace pirfnav::persist
