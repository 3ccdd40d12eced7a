#include "pirfnav/index/pirf_index.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace pirfnav {
namespace {

constexpr int kC = kIndexLeafCapacity;
constexpr int kF = kIndexFanout;

int LeafSlots(int capacity) {
  // 1.75 x capacity ids in leaves of kC, plus the root's first leaf.
  return static_cast<int>((static_cast<long long>(capacity) * 7 + 4 * kC - 1) /
                          (4 * kC)) + 2;
}
int InternalSlots(int leaves) { return leaves / 8 + kIndexMaxDepth + 2; }

// Keeps the k largest (dot, id) pairs, largest first; returns the new size.
int KeepBest(std::int32_t* ids, std::int32_t* dots, int size, int k,
             std::int32_t id, std::int32_t dot) {
  if (size == k && dot <= dots[size - 1]) return size;
  int i = size < k ? size++ : size - 1;
  while (i > 0 && dots[i - 1] < dot) {
    ids[i] = ids[i - 1];
    dots[i] = dots[i - 1];
    --i;
  }
  ids[i] = id;
  dots[i] = dot;
  return size;
}

// Mean of the selected widened vectors, normalised and quantised.
void MeanOf(const QueryDescriptor* x, const std::uint8_t* side, int n,
            std::uint8_t which, CompactDescriptor* out) {
  std::int32_t sum[kDescriptorLength] = {};
  for (int i = 0; i < n; ++i) {
    if (side[i] != which) continue;
    for (int k = 0; k < kDescriptorLength; ++k) sum[k] += x[i].v[k];
  }
  Descriptor d;
  for (int k = 0; k < kDescriptorLength; ++k) d.v[k] = static_cast<float>(sum[k]);
  if (!d.Normalize()) {
    std::memset(out->v, 0, sizeof out->v);
    return;
  }
  Quantise(d, out);
}

}  // namespace

bool IndexScratch::Init(Arena* arena, int queries, int max_leaves, int beam_,
                        int probes_) {
  max_queries = queries;
  beam = beam_;
  probes = probes_;
  const auto q = static_cast<std::size_t>(queries);
  const auto keep = static_cast<std::size_t>(std::max(beam_, probes_));
  frontier = arena->Take<std::int32_t>(static_cast<std::size_t>(beam_));
  best = arena->Take<std::int32_t>(keep);
  best_dot = arena->Take<std::int32_t>(keep);
  children = arena->Take<std::int32_t>(static_cast<std::size_t>(beam_) * kF);
  child_dots = arena->Take<std::int32_t>(static_cast<std::size_t>(beam_) * kF);
  leaf_head = arena->Take<std::int32_t>(static_cast<std::size_t>(max_leaves));
  pair_next = arena->Take<std::int32_t>(q * static_cast<std::size_t>(probes_));
  pair_query = arena->Take<std::int32_t>(q * static_cast<std::size_t>(probes_));
  touched = arena->Take<std::int32_t>(q * static_cast<std::size_t>(probes_));
  leaf_queries = arena->Take<std::int32_t>(q);
  dots = arena->Take<std::int32_t>(q * kC);
  if (leaf_head != nullptr) std::fill(leaf_head, leaf_head + max_leaves, -1);
  return frontier && best && best_dot && children && child_dots && leaf_head &&
         pair_next && pair_query && touched && leaf_queries && dots;
}

std::size_t PirfIndex::Bytes(int capacity) {
  Arena sizing;
  sizing.BeginSizing();
  PirfIndex index;
  index.Init(&sizing, capacity, nullptr);
  return sizing.used();
}

bool PirfIndex::Init(Arena* arena, int capacity, const CompactDescriptor* store) {
  store_ = store;
  capacity_ = capacity;
  max_leaves_ = LeafSlots(capacity);
  max_internal_ = InternalSlots(max_leaves_);
  const auto L = static_cast<std::size_t>(max_leaves_);
  const auto I = static_cast<std::size_t>(max_internal_);
  leaf_centroid_ = arena->Take<CompactDescriptor>(L);
  leaf_items_ = arena->Take<std::uint32_t>(L * kC);
  leaf_count_ = arena->Take<std::int32_t>(L);
  leaf_parent_ = arena->Take<std::int32_t>(L);
  leaf_free_ = arena->Take<std::int32_t>(L);
  centroid_ = arena->Take<CompactDescriptor>(I);
  children_ = arena->Take<std::int32_t>(I * kF);
  child_count_ = arena->Take<std::int32_t>(I);
  parent_ = arena->Take<std::int32_t>(I);
  level_ = arena->Take<std::int32_t>(I);
  internal_free_ = arena->Take<std::int32_t>(I);
  split_x_ = arena->Take<QueryDescriptor>(kC + 1);
  split_side_ = arena->Take<std::uint8_t>(kC + 1);
  split_margin_ = arena->Take<std::int32_t>(kC + 1);
  split_ids_ = arena->Take<std::uint32_t>(kC + 1);
  const bool ok = leaf_centroid_ && leaf_items_ && leaf_count_ && leaf_parent_ &&
                  leaf_free_ && centroid_ && children_ && child_count_ &&
                  parent_ && level_ && internal_free_ && split_x_ &&
                  split_side_ && split_margin_ && split_ids_;
  if (ok) Clear();
  return ok;
}

void PirfIndex::Clear() {
  size_ = 0;
  fallback_inserts_ = 0;
  leaf_free_top_ = 0;
  for (int i = max_leaves_ - 1; i >= 0; --i) {
    leaf_parent_[i] = -1;
    leaf_count_[i] = 0;
    leaf_free_[leaf_free_top_++] = i;
  }
  internal_free_top_ = 0;
  for (int i = max_internal_ - 1; i >= 0; --i) {
    level_[i] = 0;
    parent_[i] = -1;
    child_count_[i] = 0;
    internal_free_[internal_free_top_++] = i;
  }
  leaves_in_use_ = 0;
  internal_in_use_ = 0;
  root_ = NewInternal(1);
  AddChild(root_, NewLeaf());
}

int PirfIndex::NewLeaf() {
  const int leaf = leaf_free_[--leaf_free_top_];
  leaf_count_[leaf] = 0;
  std::memset(leaf_centroid_[leaf].v, 0, sizeof leaf_centroid_[leaf].v);
  ++leaves_in_use_;
  return leaf;
}

int PirfIndex::NewInternal(int level) {
  const int node = internal_free_[--internal_free_top_];
  level_[node] = level;
  parent_[node] = -1;
  child_count_[node] = 0;
  std::memset(centroid_[node].v, 0, sizeof centroid_[node].v);
  ++internal_in_use_;
  return node;
}

void PirfIndex::FreeLeaf(int leaf) {
  leaf_parent_[leaf] = -1;
  leaf_count_[leaf] = 0;
  leaf_free_[leaf_free_top_++] = leaf;
  --leaves_in_use_;
}

void PirfIndex::FreeInternal(int node) {
  level_[node] = 0;
  parent_[node] = -1;
  child_count_[node] = 0;
  internal_free_[internal_free_top_++] = node;
  --internal_in_use_;
}

int PirfIndex::NearestChild(int node, const QueryDescriptor& x) const {
  std::int32_t dots[kF];
  const int n = child_count_[node];
  const std::int32_t* kids = children_ + static_cast<std::size_t>(node) * kF;
  DotsQueryGather(x, level_[node] == 1 ? leaf_centroid_ : centroid_, kids, n, dots);
  int best = 0;
  for (int i = 1; i < n; ++i) {
    if (dots[i] > dots[best]) best = i;
  }
  return kids[best];
}

int PirfIndex::NearestLeaf(const QueryDescriptor& x) const {
  // Beam descent, as Search does, so that an id goes where a query near it
  // will look (a greedy descent strands ids in subtrees that a query's
  // beam does not enter).
  std::int32_t front[kIndexInsertBeam], best[kIndexInsertBeam], best_dot[kIndexInsertBeam];
  std::int32_t kids[kIndexInsertBeam * kF], dots[kIndexInsertBeam * kF];
  int n_front = 1;
  front[0] = root_;
  for (int level = level_[root_]; level >= 1; --level) {
    int n_kids = 0;
    for (int f = 0; f < n_front; ++f) {
      const std::int32_t* c = children_ + static_cast<std::size_t>(front[f]) * kF;
      for (int i = 0; i < child_count_[front[f]]; ++i) kids[n_kids++] = c[i];
    }
    DotsQueryGather(x, level == 1 ? leaf_centroid_ : centroid_, kids, n_kids, dots);
    const int keep = level == 1 ? 1 : kIndexInsertBeam;
    int n_best = 0;
    for (int i = 0; i < n_kids; ++i) {
      n_best = KeepBest(best, best_dot, n_best, keep, kids[i], dots[i]);
    }
    n_front = n_best;
    for (int i = 0; i < n_best; ++i) front[i] = best[i];
  }
  return front[0];
}

bool PirfIndex::CanSplit() const {
  // A leaf split may split every internal node up to the root and add a
  // new root: one leaf and depth + 1 internal nodes.
  return leaf_free_top_ >= 1 && internal_free_top_ >= level_[root_] + 1;
}

bool PirfIndex::Insert(std::uint32_t id) {
  if (size_ >= capacity_) return false;
  QueryDescriptor x;
  WidenStored(store_[id], &x);
  const int leaf = NearestLeaf(x);
  if (leaf_count_[leaf] < kC) {
    leaf_items_[static_cast<std::size_t>(leaf) * kC + leaf_count_[leaf]++] = id;
  } else if (CanSplit()) {
    SplitLeaf(leaf, id);
  } else {
    InsertFallback(id, x, leaf);
  }
  ++size_;
  return true;
}

bool PirfIndex::InsertFallback(std::uint32_t id, const QueryDescriptor& x,
                               int leaf) {
  ++fallback_inserts_;
  // The nearest sibling with room, else the nearest leaf anywhere with room
  // (one exists: the leaves hold 1.75 x capacity ids).
  int best = -1;
  std::int32_t best_dot = INT32_MIN;
  auto consider = [&](int l) {
    if (leaf_count_[l] >= kC) return;
    std::int32_t d;
    const std::int32_t one = l;
    DotsQueryGather(x, leaf_centroid_, &one, 1, &d);
    if (d > best_dot) {
      best_dot = d;
      best = l;
    }
  };
  const int parent = leaf_parent_[leaf];
  for (int i = 0; i < child_count_[parent]; ++i) {
    consider(children_[static_cast<std::size_t>(parent) * kF + i]);
  }
  if (best < 0) {
    for (int l = 0; l < max_leaves_; ++l) {
      if (leaf_parent_[l] >= 0) consider(l);
    }
  }
  if (best < 0) return false;  // unreachable while size_ < capacity_
  leaf_items_[static_cast<std::size_t>(best) * kC + leaf_count_[best]++] = id;
  return true;
}

void PirfIndex::TwoMeans(const QueryDescriptor* x, int n, std::uint8_t* side,
                         CompactDescriptor* c0, CompactDescriptor* c1) {
  // Seeds: the member farthest from the mean, then the one farthest from it.
  std::memset(side, 0, static_cast<std::size_t>(n));
  CompactDescriptor mean;
  MeanOf(x, side, n, 0, &mean);
  std::int32_t* d = split_margin_;
  DotsQueriesRef(x, n, mean, d);
  const int a = static_cast<int>(std::min_element(d, d + n) - d);
  // Widened stored vectors are the bytes themselves (0..255).
  for (int k = 0; k < kDescriptorLength; ++k) {
    c0->v[k] = static_cast<std::uint8_t>(x[a].v[k]);
  }
  DotsQueriesRef(x, n, *c0, d);
  const int b = static_cast<int>(std::min_element(d, d + n) - d);
  for (int k = 0; k < kDescriptorLength; ++k) {
    c1->v[k] = static_cast<std::uint8_t>(x[b].v[k]);
  }
  // Balanced Lloyd iterations: the ceil(n/2) members with the largest
  // margin dot(x, c0) - dot(x, c1) go to side 0.
  int order[kC + 1];
  std::int32_t d1[kC + 1];
  const int half = (n + 1) / 2;
  for (int iter = 0; iter < 4; ++iter) {
    DotsQueriesRef(x, n, *c0, d);
    DotsQueriesRef(x, n, *c1, d1);
    for (int i = 0; i < n; ++i) {
      d[i] -= d1[i];
      order[i] = i;
    }
    std::nth_element(order, order + half, order + n,
                     [&](int p, int q) { return d[p] > d[q] || (d[p] == d[q] && p < q); });
    for (int i = 0; i < n; ++i) side[order[i]] = i < half ? 0 : 1;
    MeanOf(x, side, n, 0, c0);
    MeanOf(x, side, n, 1, c1);
  }
}

void PirfIndex::SplitLeaf(int leaf, std::uint32_t extra_id) {
  std::uint32_t* items = leaf_items_ + static_cast<std::size_t>(leaf) * kC;
  const int n = kC + 1;
  for (int i = 0; i < kC; ++i) split_ids_[i] = items[i];
  split_ids_[kC] = extra_id;
  for (int i = 0; i < n; ++i) WidenStored(store_[split_ids_[i]], split_x_ + i);
  CompactDescriptor c0, c1;
  TwoMeans(split_x_, n, split_side_, &c0, &c1);
  const int other = NewLeaf();
  std::uint32_t* other_items = leaf_items_ + static_cast<std::size_t>(other) * kC;
  int n0 = 0, n1 = 0;
  for (int i = 0; i < n; ++i) {
    if (split_side_[i] == 0) {
      items[n0++] = split_ids_[i];
    } else {
      other_items[n1++] = split_ids_[i];
    }
  }
  leaf_count_[leaf] = n0;
  leaf_count_[other] = n1;
  leaf_centroid_[leaf] = c0;
  leaf_centroid_[other] = c1;
  AddChild(leaf_parent_[leaf], other);
}

void PirfIndex::AddChild(int parent, int child) {
  const bool leaves = level_[parent] == 1;
  std::int32_t* kids = children_ + static_cast<std::size_t>(parent) * kF;
  if (child_count_[parent] < kF) {
    kids[child_count_[parent]++] = child;
    (leaves ? leaf_parent_ : parent_)[child] = parent;
    return;
  }
  // Full: split `parent` over its kF + 1 children.
  std::int32_t all[kF + 1];
  for (int i = 0; i < kF; ++i) all[i] = kids[i];
  all[kF] = child;
  const CompactDescriptor* centroids = leaves ? leaf_centroid_ : centroid_;
  for (int i = 0; i <= kF; ++i) WidenStored(centroids[all[i]], split_x_ + i);
  CompactDescriptor c0, c1;
  TwoMeans(split_x_, kF + 1, split_side_, &c0, &c1);
  const int other = NewInternal(level_[parent]);
  std::int32_t* other_kids = children_ + static_cast<std::size_t>(other) * kF;
  int n0 = 0, n1 = 0;
  for (int i = 0; i <= kF; ++i) {
    if (split_side_[i] == 0) {
      kids[n0++] = all[i];
      (leaves ? leaf_parent_ : parent_)[all[i]] = parent;
    } else {
      other_kids[n1++] = all[i];
      (leaves ? leaf_parent_ : parent_)[all[i]] = other;
    }
  }
  child_count_[parent] = n0;
  child_count_[other] = n1;
  centroid_[parent] = c0;
  centroid_[other] = c1;
  if (parent == root_) {
    const int root = NewInternal(level_[parent] + 1);
    children_[static_cast<std::size_t>(root) * kF] = parent;
    children_[static_cast<std::size_t>(root) * kF + 1] = other;
    child_count_[root] = 2;
    parent_[parent] = root;
    parent_[other] = root;
    root_ = root;
  } else {
    AddChild(parent_[parent], other);
  }
}

void PirfIndex::RemoveChild(int parent, int child) {
  std::int32_t* kids = children_ + static_cast<std::size_t>(parent) * kF;
  for (int i = 0; i < child_count_[parent]; ++i) {
    if (kids[i] == child) {
      kids[i] = kids[--child_count_[parent]];
      break;
    }
  }
  if (child_count_[parent] == 0 && parent != root_) {
    const int up = parent_[parent];
    FreeInternal(parent);
    RemoveChild(up, parent);
  }
}

template <typename NewId>
void PirfIndex::FilterIds(NewId new_id) {
  for (int leaf = 0; leaf < max_leaves_; ++leaf) {
    if (leaf_parent_[leaf] < 0) continue;
    std::uint32_t* items = leaf_items_ + static_cast<std::size_t>(leaf) * kC;
    int kept = 0;
    for (int i = 0; i < leaf_count_[leaf]; ++i) {
      const std::uint32_t id = new_id(items[i]);
      if (id != kIndexRemovedId) items[kept++] = id;
    }
    size_ -= leaf_count_[leaf] - kept;
    leaf_count_[leaf] = kept;
    if (kept == 0 && leaves_in_use_ > 1) {
      RemoveChild(leaf_parent_[leaf], leaf);
      FreeLeaf(leaf);
    }
  }
  // A root with one internal child hands over to it (the tree gets lower).
  while (level_[root_] > 1 && child_count_[root_] == 1) {
    const int child = children_[static_cast<std::size_t>(root_) * kF];
    FreeInternal(root_);
    root_ = child;
    parent_[root_] = -1;
  }
}

void PirfIndex::RemoveRange(std::uint32_t begin, std::uint32_t end,
                            bool renumber) {
  if (end <= begin) return;
  const std::uint32_t delta = end - begin;
  FilterIds([&](std::uint32_t id) {
    if (id >= begin && id < end) return kIndexRemovedId;
    return renumber && id >= end ? id - delta : id;
  });
}

void PirfIndex::Remap(const std::uint32_t* new_id, std::uint32_t n_ids) {
  FilterIds([&](std::uint32_t id) {
    return id < n_ids ? new_id[id] : id;
  });
}

void PirfIndex::ShiftIds(std::uint32_t from, std::uint32_t delta) {
  if (delta == 0) return;
  for (int leaf = 0; leaf < max_leaves_; ++leaf) {
    if (leaf_parent_[leaf] < 0) continue;
    std::uint32_t* items = leaf_items_ + static_cast<std::size_t>(leaf) * kC;
    for (int i = 0; i < leaf_count_[leaf]; ++i) {
      if (items[i] >= from) items[i] += delta;
    }
  }
}

void PirfIndex::Search(const QueryDescriptor* queries, int nq,
                       const IndexSearchParams& p, IndexScratch* s,
                       IndexHit* hits, int* counts) const {
  int n_pairs = 0, n_touched = 0;
  for (int q = 0; q < nq; ++q) {
    counts[q] = 0;
    // Beam descent to the `probes` nearest leaves.
    int n_front = 1;
    s->frontier[0] = root_;
    for (int level = level_[root_]; level >= 1; --level) {
      int n_kids = 0;
      for (int f = 0; f < n_front; ++f) {
        const int node = s->frontier[f];
        const std::int32_t* kids = children_ + static_cast<std::size_t>(node) * kF;
        for (int i = 0; i < child_count_[node]; ++i) {
          if (level == 1 && leaf_count_[kids[i]] == 0) continue;
          s->children[n_kids++] = kids[i];
        }
      }
      DotsQueryGather(queries[q], level == 1 ? leaf_centroid_ : centroid_,
                      s->children, n_kids, s->child_dots);
      const int keep = level == 1 ? p.probes : p.beam;
      int n_best = 0;
      for (int i = 0; i < n_kids; ++i) {
        n_best = KeepBest(s->best, s->best_dot, n_best, keep, s->children[i],
                          s->child_dots[i]);
      }
      if (level > 1) {
        n_front = n_best;
        for (int i = 0; i < n_best; ++i) s->frontier[i] = s->best[i];
        continue;
      }
      for (int i = 0; i < n_best; ++i) {
        const int leaf = s->best[i];
        if (s->leaf_head[leaf] < 0) s->touched[n_touched++] = leaf;
        s->pair_query[n_pairs] = q;
        s->pair_next[n_pairs] = s->leaf_head[leaf];
        s->leaf_head[leaf] = n_pairs++;
      }
    }
  }
  // Each probed leaf once, against all the queries that probe it.
  for (int t = 0; t < n_touched; ++t) {
    const int leaf = s->touched[t];
    int n_lq = 0;
    for (int e = s->leaf_head[leaf]; e >= 0; e = s->pair_next[e]) {
      s->leaf_queries[n_lq++] = s->pair_query[e];
    }
    s->leaf_head[leaf] = -1;
    const std::uint32_t* items = leaf_items_ + static_cast<std::size_t>(leaf) * kC;
    DotsSubsetGather(queries, s->leaf_queries, n_lq, store_, items,
                     leaf_count_[leaf], s->dots);
    for (int i = 0; i < leaf_count_[leaf]; ++i) {
      const std::uint32_t id = items[i];
      if (id >= p.id_end) continue;
      const std::int32_t* row = s->dots + static_cast<std::size_t>(i) * n_lq;
      for (int k = 0; k < n_lq; ++k) {
        const std::int32_t dot = row[k];
        if (dot < p.min_dot) continue;
        const int q = s->leaf_queries[k];
        IndexHit* h = hits + static_cast<std::size_t>(q) * p.max_hits;
        int& n = counts[q];
        if (n == p.max_hits && dot <= h[n - 1].dot) continue;
        int j = n < p.max_hits ? n++ : n - 1;
        while (j > 0 && h[j - 1].dot < dot) {
          h[j] = h[j - 1];
          --j;
        }
        h[j] = IndexHit{dot, id};
      }
    }
  }
}

bool PirfIndex::Verify() const {
  int ids = 0;
  for (int leaf = 0; leaf < max_leaves_; ++leaf) {
    if (leaf_parent_[leaf] < 0) continue;
    if (leaf_count_[leaf] < 0 || leaf_count_[leaf] > kC) return false;
    const int parent = leaf_parent_[leaf];
    if (level_[parent] != 1) return false;
    bool listed = false;
    for (int i = 0; i < child_count_[parent]; ++i) {
      listed |= children_[static_cast<std::size_t>(parent) * kF + i] == leaf;
    }
    if (!listed) return false;
    ids += leaf_count_[leaf];
  }
  if (ids != size_) return false;
  for (int node = 0; node < max_internal_; ++node) {
    if (level_[node] == 0) continue;
    if (node != root_ && (parent_[node] < 0 || level_[parent_[node]] != level_[node] + 1)) {
      return false;
    }
    if (child_count_[node] < 1 || child_count_[node] > kF) return false;
  }
  return parent_[root_] == -1;
}

}  // namespace pirfnav
