// A tree index over the compact PIRF store, grown online in fixed memory.
//
// What step 1 needs from an index. A PIRF k of M_t matches location i when
// its nearest PIRF in M_i passes the angle ratio test against the second
// nearest in M_i. Measured on rtabmap-samples against 100k stored PIRFs,
// every such nearest neighbour is within 26 degrees of k and among the 11
// nearest PIRFs of the whole map (median: the nearest). So the locations
// worth testing are the few that hold one of k's nearest neighbours, and
// the test itself (nearest and second nearest within M_i) can then be done
// exactly on M_i's PIRFs, which are contiguous in the store. The index only
// has to find near neighbours; it never decides a match.
//
// The structure: a balanced tree of centroids (a vocabulary tree whose
// vocabulary is grown from the data as it arrives, as PIRF-Nav has none
// trained in advance), kept like a B-tree:
//  - leaves hold up to kIndexLeafCapacity PIRF ids and a centroid; internal
//    nodes up to kIndexFanout children and a centroid; all leaves are at
//    the same depth;
//  - Insert descends greedily to the leaf with the nearest centroid; a full
//    leaf splits in two halves by a balanced 2-means (both halves get
//    (C+1)/2 ids, so leaves are at least half full when made), the new leaf
//    joins the parent, a full parent splits the same way, and a full root
//    makes a new root;
//  - Search runs a beam over the levels (the `beam` nearest nodes per level
//    per query), scans the `probes` nearest leaves and keeps the query's
//    `max_hits` nearest PIRFs above a cosine floor;
//  - RemoveRange drops ids (and can renumber the ids above them), Remap
//    drops or renumbers any ids (the store compacting after forgetting,
//    pirfnav/map/forgetting.h), ShiftIds makes room for a model that grows
//    (model update); empty leaves and internal nodes go back to their pools.
//    Leaves emptied only in part are not merged: their centroids stay,
//    later inserts refill them.
// Centroids are set when a node is made and not moved by later inserts, so
// a search never depends on insertion order more than through the shape.
//
// Memory is fixed at Init from the capacity: leaves for 1.75 x capacity / C
// ids (leaves fill from C/2 to C, about 3/4 on average as they split), a
// pool of internal nodes and per-split scratch. If the leaf pool runs out
// (ids inserted and removed many times), a full leaf does not split and the
// id goes to the nearest leaf with room instead (counted in
// fallback_inserts()): the index stays correct, only less sharp.
//
// Search is const and takes the caller's IndexScratch, so one index can be
// searched by several detectors; nothing allocates after Init.
#pragma once

#include <cstddef>
#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/index/compact.h"

namespace pirfnav {

namespace persist {
class IndexSection;  // saves and restores the tree (persist/index_section.h)
}

#ifndef PIRFNAV_INDEX_LEAF_CAPACITY
#define PIRFNAV_INDEX_LEAF_CAPACITY 128
#endif
inline constexpr int kIndexLeafCapacity = PIRFNAV_INDEX_LEAF_CAPACITY;
#ifndef PIRFNAV_INDEX_INSERT_BEAM
#define PIRFNAV_INDEX_INSERT_BEAM 4
#endif
inline constexpr int kIndexInsertBeam = PIRFNAV_INDEX_INSERT_BEAM;  // beam of Insert's descent
inline constexpr int kIndexFanout = 32;
inline constexpr int kIndexMaxDepth = 16;  // levels of internal nodes
inline constexpr int kIndexMaxBeam = 32;
inline constexpr int kIndexMaxProbes = 128;
inline constexpr int kIndexMaxHits = 64;

inline constexpr std::uint32_t kIndexRemovedId = 0xffffffffu;  // see Remap

struct IndexSearchParams {
  int beam = 4;              // internal nodes kept per level, per query
  int probes = 8;            // leaves scanned per query
  int max_hits = 16;         // nearest hits kept per query
  std::int32_t min_dot = 0;  // hits need query . stored >= min_dot
  std::uint32_t id_end = 0xffffffffu;  // hits need id < id_end
};

struct IndexHit {
  std::int32_t dot = 0;
  std::uint32_t id = 0;
};

// Per-search working memory for up to max_queries queries and the given
// beam and probes. Carve one per searching thread.
struct IndexScratch {
  bool Init(Arena* arena, int max_queries, int max_leaves, int beam, int probes);

  int max_queries = 0;
  int beam = 0;
  int probes = 0;
  // The descent of one query.
  std::int32_t* frontier = nullptr;    // beam
  std::int32_t* best = nullptr;        // max(beam, probes)
  std::int32_t* best_dot = nullptr;
  std::int32_t* children = nullptr;    // beam x kIndexFanout
  std::int32_t* child_dots = nullptr;
  // Queries per probed leaf, as singly linked lists.
  std::int32_t* leaf_head = nullptr;   // max_leaves, -1 when untouched
  std::int32_t* pair_next = nullptr;   // max_queries x probes
  std::int32_t* pair_query = nullptr;
  std::int32_t* touched = nullptr;     // leaves with a list
  std::int32_t* leaf_queries = nullptr;  // max_queries
  std::int32_t* dots = nullptr;          // kIndexLeafCapacity x max_queries
};

class PirfIndex {
 public:
  // Room for `capacity` ids of `store` (the compact store the ids index).
  bool Init(Arena* arena, int capacity, const CompactDescriptor* store);
  // Bytes Init takes for `capacity` (sizing pass).
  static std::size_t Bytes(int capacity);
  void Clear();

  // Adds id (its descriptor is store[id]). False only when the index holds
  // `capacity` ids already.
  bool Insert(std::uint32_t id);
  // Removes the ids in [begin, end); with renumber, ids >= end become
  // id - (end - begin), as after compacting the store.
  void RemoveRange(std::uint32_t begin, std::uint32_t end, bool renumber);
  // Every id < n_ids becomes new_id[id]; kIndexRemovedId removes it (the
  // forgetting compaction, which drops ids anywhere in the store).
  void Remap(const std::uint32_t* new_id, std::uint32_t n_ids);
  // Ids >= from become id + delta (a model grown in the middle of the
  // store). The caller keeps ids below capacity.
  void ShiftIds(std::uint32_t from, std::uint32_t delta);

  // For query q: hits[q * params.max_hits + k], k < counts[q], nearest
  // first. nq <= scratch->max_queries; params within the scratch's limits.
  void Search(const QueryDescriptor* queries, int nq,
              const IndexSearchParams& params, IndexScratch* scratch,
              IndexHit* hits, int* counts) const;

  int size() const { return size_; }
  int capacity() const { return capacity_; }
  int max_leaves() const { return max_leaves_; }
  int leaves() const { return leaves_in_use_; }
  int internal_nodes() const { return internal_in_use_; }
  int depth() const { return level_[root_]; }  // internal levels
  std::uint64_t fallback_inserts() const { return fallback_inserts_; }
  // Checks the structure (ids unique, counts, parents, levels): tests.
  bool Verify() const;

 private:
  // The map file writes the pools as they are and, after checking them in
  // the split scratch (not state), fills them back.
  friend class persist::IndexSection;

  // Node ids: leaves and internal nodes have separate pools.
  int NewLeaf();
  int NewInternal(int level);
  void FreeLeaf(int leaf);
  void FreeInternal(int node);
  // Nearest child of internal node `node` for the widened descriptor.
  int NearestChild(int node, const QueryDescriptor& x) const;
  int NearestLeaf(const QueryDescriptor& x) const;
  bool CanSplit() const;
  void SplitLeaf(int leaf, std::uint32_t extra_id);
  // Adds `child` (leaf if parent's level is 1) to `parent`, splitting up the
  // tree as needed.
  void AddChild(int parent, int child);
  void RemoveChild(int parent, int child);
  // Balanced 2-means over n widened vectors: side[i] in {0, 1}, n/2 (rounded
  // up) on side 0; centroids of both sides quantised into c0, c1.
  void TwoMeans(const QueryDescriptor* x, int n, std::uint8_t* side,
                CompactDescriptor* c0, CompactDescriptor* c1);
  bool InsertFallback(std::uint32_t id, const QueryDescriptor& x, int leaf);
  // Keeps each id as new_id(id), drops it where that is kIndexRemovedId;
  // frees emptied leaves and nodes.
  template <typename NewId>
  void FilterIds(NewId new_id);

  const CompactDescriptor* store_ = nullptr;
  int capacity_ = 0;
  int size_ = 0;

  // Leaves.
  int max_leaves_ = 0;
  CompactDescriptor* leaf_centroid_ = nullptr;
  std::uint32_t* leaf_items_ = nullptr;  // max_leaves x kIndexLeafCapacity
  std::int32_t* leaf_count_ = nullptr;
  std::int32_t* leaf_parent_ = nullptr;  // -1: free
  std::int32_t* leaf_free_ = nullptr;    // stack
  int leaf_free_top_ = 0;
  int leaves_in_use_ = 0;

  // Internal nodes; level 1 = children are leaves.
  int max_internal_ = 0;
  CompactDescriptor* centroid_ = nullptr;
  std::int32_t* children_ = nullptr;  // max_internal x kIndexFanout
  std::int32_t* child_count_ = nullptr;
  std::int32_t* parent_ = nullptr;    // -1: root or free
  std::int32_t* level_ = nullptr;     // 0: free
  std::int32_t* internal_free_ = nullptr;
  int internal_free_top_ = 0;
  int internal_in_use_ = 0;
  int root_ = 0;

  // Split scratch: the members of one full node, widened.
  QueryDescriptor* split_x_ = nullptr;   // kIndexLeafCapacity + 1
  std::uint8_t* split_side_ = nullptr;
  std::int32_t* split_margin_ = nullptr;
  std::uint32_t* split_ids_ = nullptr;

  std::uint64_t fallback_inserts_ = 0;
};

}  // namespace pirfnav
