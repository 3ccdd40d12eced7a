// Long-term operation in fixed memory: PIRF usefulness scores (thesis
// 3.3.4.1) and the policy that frees room when the store is full (3.3.4.1
// "reducing PIRFs", 3.3.4.2 "forgetting places").
//
// Scores. The thesis scores a PIRF +1 for every match in the winning
// dictionary and -1 for every match in another one, online "once the
// system is sure the recognition is correct". In PIRF-Nav's step 1 a PIRF
// k of M_t matches location i when its nearest PIRF in M_i passes the angle
// ratio test; the stored PIRF that "matches" is that nearest one (one per
// (i, k) pair). We decide:
//  - only frames with an accepted loop closure update scores: they are the
//    recognitions steps 2-4 confirmed with their neighbours' evidence (the
//    thesis's "confirm with the next images"). A rejected frame may be a
//    missed revisit (recall is well below 1 at precision 1), so scoring it
//    would punish the PIRFs of the very places the detector was unsure of;
//  - the winner is the matched location j after re-localisation together
//    with its step-2 neighbourhood (creation ordinals within omega of j):
//    consecutive locations of one place share PIRFs and step 2 counts their
//    matches as evidence for j, so they get +1 too; matches in every other
//    candidate get -1;
//  - matches in M_0 are not scored (its samples are copies of stored PIRFs;
//    M_0 is not a place);
//  - scores are int16 and saturate; a merged or new PIRF starts at 0.
//
// Policies (Config::forget_policy) when Add() would not fit:
//  0 none       today's behaviour: the frame is reported kStoreFull;
//  1 pirfs      PIRF store full: drop the lowest-scored PIRFs but never a
//               location's best one, so no place is lost; ties go to the
//               PIRFs later in their model (M_t lists PIRFs in keypoint
//               order, strongest SIFT response first), then the oldest: an
//               unscored store is thinned evenly over all places rather
//               than emptying the oldest ones. If that cannot free enough,
//               locations are forgotten for the rest;
//  2 locations  forget the least useful locations (below);
//  3 both       PIRF store full: drop PIRFs as policy 1 but keep at least
//               n_pirf_min per place (the smallest model a frame may make;
//               a place thinned below it can hardly reach tau1), then
//               forget locations for what that left short: the thesis's
//               two remedies in its order, reduction first, forgetting
//               when reduction has done what it can.
// A full location store can only be relieved by forgetting locations, so
// all three policies forget locations then.
//
// Each event frees at least forget_fraction of the full store's capacity
// (not just the frame's need): compaction is one pass over the store, and
// doing it once per forget_fraction x capacity new PIRFs keeps its cost per
// frame small. The thesis's R = 0.5/0.75 is a one-off batch reduction; this
// is the same cut done in slices.
//
// Least useful location: lowest last_seen + forget_hit_frames x hits, ties
// by the oldest. last_seen alone (least recently seen) would forget a place
// the robot revisits all the time as soon as it is out of sight for long;
// hits alone would forget the newest places first, which had no time to be
// revisited. Each loop closure buys a place forget_hit_frames more frames.
//
// Everything runs in the memory taken at Init (masks, an id map and a sort
// buffer sized by the capacities), in place, and is deterministic: the
// same map, scores and PRNG state give the same result. The map compacts
// in place (LocationMap::Compact, the index follows), M_0 replaces the
// samples of what was removed (VirtualLocation::Remap).
#pragma once

#include <cstddef>
#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/bits.h"
#include "pirfnav/core/config.h"
#include "pirfnav/map/location_map.h"
#include "pirfnav/map/virtual_location.h"

namespace pirfnav {

// Less useful PIRF: lower score; ties to the one later in its model, then
// the older. Negative scores (matched in wrong places more than in right
// ones: the thesis's "Tokyo Tower" PIRFs) go first.
enum class ForgetPolicy : int { kNone = 0, kPirfs = 1, kLocations = 2, kBoth = 3 };

// Thesis 3.3.4.1 for one accepted loop closure to location `winner`: +1 to
// each matched stored PIRF (ids, n of them) of a location within
// `neighbourhood` ordinals of the winner, -1 to the others.
void UpdatePirfScores(LocationMap* map, const std::uint32_t* ids, int n,
                      int winner, int neighbourhood);

// What one MakeRoom() freed.
struct ForgetOutcome {
  int locations = 0;          // locations forgotten
  std::uint32_t pirfs = 0;    // PIRFs removed (with those locations' own)
  int virtual_replaced = 0;   // M_0 samples replaced
};

class Forgetting {
 public:
  // Takes the scratch only when a policy is configured.
  bool Init(Arena* arena, const Config& config);
  // Of what Init takes, the part that grows with the PIRF capacity (a mark
  // bit and a 4 B id each; the rest is 5 B per location): what forgetting
  // adds to the bytes per stored PIRF.
  static std::size_t PirfCapacityBytes(std::size_t max_stored_pirfs) {
    return BitWords(max_stored_pirfs) * sizeof(std::uint64_t) +
           max_stored_pirfs * sizeof(std::uint32_t);
  }
  bool enabled() const { return policy_ != ForgetPolicy::kNone; }

  // Frees room for one location of n_pirf PIRFs (n_pirf <= pirf capacity)
  // following the policy; afterwards map->Fits(n_pirf). M_0 follows.
  ForgetOutcome MakeRoom(int n_pirf, LocationMap* map, VirtualLocation* v);

  std::uint64_t events() const { return events_; }
  std::uint64_t forgotten_locations() const { return forgotten_locations_; }
  std::uint64_t removed_pirfs() const { return removed_pirfs_; }
  void ResetCounters() { events_ = forgotten_locations_ = removed_pirfs_ = 0; }
  // Persistence hook (lib/pirfnav/persist).
  void RestoreCounters(std::uint64_t events, std::uint64_t locations, std::uint64_t pirfs) {
    events_ = events;
    forgotten_locations_ = locations;
    removed_pirfs_ = pirfs;
  }

 private:
  // Marks up to `target` PIRFs to drop (least useful first), each location
  // keeping its `keep` most useful ones.
  std::uint32_t MarkPirfs(const LocationMap& map, std::uint32_t target, int keep);
  // Marks least useful locations until at least min_locations are marked
  // and at least min_pirfs PIRFs not already marked are freed.
  int MarkLocations(const LocationMap& map, int min_locations,
                    std::uint32_t min_pirfs);

  ForgetPolicy policy_ = ForgetPolicy::kNone;
  double fraction_ = 0.0;
  std::int64_t hit_frames_ = 0;
  int keep_floor_ = 1;  // policy both: PIRFs a place keeps (n_pirf_min)
  std::uint64_t* drop_pirf_ = nullptr;     // pirf capacity bits (BitWords)
  std::uint8_t* drop_location_ = nullptr;  // location capacity
  std::uint32_t* ids_ = nullptr;           // pirf capacity: sort buffer, then new ids
  std::int32_t* order_ = nullptr;          // location capacity
  std::uint64_t events_ = 0;
  std::uint64_t forgotten_locations_ = 0;
  std::uint64_t removed_pirfs_ = 0;
};

}  // namespace pirfnav
