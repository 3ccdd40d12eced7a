// The virtual location M_0: the hypothesis "no loop closure" (thesis
// 4.3.2.1), scored like any model in step 1.
//
//  - Each location added to the map contributes samples_per_model (5) of its
//    PIRFs, drawn without replacement (all of them if it has fewer), and no
//    more than sample_fraction of them (at least 1). The thesis's 5 came
//    from models of 50-150 PIRFs (3-10 %); with fewer PIRFs per image (a
//    low-texture camera) 5 would make M_0 a copy of every place, so that it
//    beats true revisits. A fraction of 0.1 leaves the thesis's 5 wherever a
//    model has >= 45 PIRFs.
//  - Until M_0 holds capacity (3000) PIRFs they are appended; after that each
//    new sample replaces a distinct, uniformly chosen old one.
//  - Rebuild() empties M_0 and refills it evenly from all current models:
//    capacity / n each, the remainder given to randomly chosen models; a
//    model with fewer PIRFs than its share gives all it has (the shortfall
//    is not redistributed, so M_0 may hold fewer than capacity). A model
//    gives no more than sample_fraction of its PIRFs (at least 1), as when
//    it was added: in the thesis's regime (thousands of models) the share
//    is ~1 and the cap never bites, but a small map (early on, or kept
//    small by forgetting) would otherwise be copied into M_0 whole, and an
//    M_0 that holds every place wins every revisit.
//  - Every sample remembers its source frame, so step 1 can ignore samples
//    of locations inside the exclusion window (Config::virtual_skip_recent):
//    those share tracked features with M_t and would make M_0 a "seen a
//    moment ago" detector that wins true revisits.
//  - Every sample also remembers which stored PIRF it copies (its store
//    id), so forgetting can keep M_0 consistent with the map (Remap): a
//    sample of a dropped PIRF is replaced by a uniformly chosen remaining
//    PIRF of the same location (the PRNG's next draw); the samples of a
//    forgotten location are removed (M_0 shrinks, the order of the rest is
//    kept, and new locations append again). Replacing them instead would
//    refill M_0 from the few places a small store keeps until it copies
//    them whole and wins every revisit. M_0 never holds a PIRF the map no
//    longer has.
// The PRNG is seeded from the config, so runs are reproducible.
#pragma once

#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/rng.h"
#include "pirfnav/map/location_map.h"

namespace pirfnav {

class VirtualLocation {
 public:
  bool Init(Arena* arena, int capacity, int samples_per_model,
            std::uint64_t seed);

  // The model's PIRFs are stored at ids first_id.. of the map ...
  void AddModelSamples(int source_frame, std::uint32_t first_id,
                       const Descriptor* pirfs, int n_pirf);
  // ... or not in a map this M_0 follows (tools and tests).
  void AddModelSamples(int source_frame, const Descriptor* pirfs, int n_pirf) {
    AddModelSamples(source_frame, kNoStoreId, pirfs, n_pirf);
  }
  // After map->Compact(): follows new_id (old_ids entries), replacing the
  // samples whose PIRF is gone and removing those whose location is gone
  // (see above). Returns the samples replaced or removed.
  int Remap(const LocationMap& map, const std::uint32_t* new_id,
            std::uint32_t old_ids);
  // After map.MergeInto(): store ids >= from move up by delta.
  void ShiftStoreIds(std::uint32_t from, std::uint32_t delta);
  // Store id each sample copies (kNoStoreId: unknown).
  const std::uint32_t* store_ids() const { return store_id_; }
  static constexpr std::uint32_t kNoStoreId = 0xffffffffu;
  // 0 disables the cap (always samples_per_model).
  void set_sample_fraction(double fraction) { sample_fraction_ = fraction; }
  // Samples a model of n_pirf PIRFs contributes.
  int SamplesFor(int n_pirf) const;
  void Rebuild(const LocationMap& map);
  // Empties M_0 and restarts the PRNG from `seed`.
  void Reset(std::uint64_t seed);

  int size() const { return size_; }
  int capacity() const { return capacity_; }
  const Descriptor* pirfs() const { return pirfs_; }
  const int* source_frames() const { return source_frame_; }
  // Per-sample mask for step 1: 1 where the sample's location was created
  // more than exclusion_window frames before `frame`. Returns the mask.
  const std::uint8_t* EnabledMask(int frame, int exclusion_window);

  std::uint64_t replacements() const { return replacements_; }
  std::uint64_t rebuilds() const { return rebuilds_; }
  const Rng& rng() const { return rng_; }

  // Persistence hooks (lib/pirfnav/persist): the loader writes size
  // validated samples into the storage, then restores the counters and the
  // PRNG state.
  Descriptor* mutable_pirfs() { return pirfs_; }
  int* mutable_source_frames() { return source_frame_; }
  std::uint32_t* mutable_store_ids() { return store_id_; }
  void Restore(int size, std::uint64_t replacements, std::uint64_t rebuilds,
               std::uint64_t rng_state) {
    size_ = size;
    replacements_ = replacements;
    rebuilds_ = rebuilds;
    rng_.set_state(rng_state);
  }

 private:
  // Draws k distinct indices of [0, n) into picks_ (k <= n <= 150 here).
  int SampleWithoutReplacement(int n, int k);
  void Put(int slot, int source_frame, std::uint32_t store_id,
           const Descriptor& pirf);
  // Replaces slot with a uniformly chosen PIRF of map location `loc`.
  void Resample(int slot, const LocationMap& map, int loc);

  Descriptor* pirfs_ = nullptr;
  std::uint32_t* store_id_ = nullptr;
  int* source_frame_ = nullptr;
  std::uint8_t* enabled_ = nullptr;
  int picks_[256] = {};
  int capacity_ = 0;
  int samples_per_model_ = 0;
  double sample_fraction_ = 0.0;
  int size_ = 0;
  std::uint64_t replacements_ = 0;
  std::uint64_t rebuilds_ = 0;
  Rng rng_;
};

}  // namespace pirfnav
