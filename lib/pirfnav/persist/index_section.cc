#include "pirfnav/persist/index_section.h"

#include <cstring>

namespace pirfnav::persist {
namespace {

constexpr int kC = kIndexLeafCapacity;
constexpr int kF = kIndexFanout;
static_assert(kC <= 0xffff, "INDX stores a leaf's count as u16");
static_assert(kF <= 0xff, "INDX stores a node's child count as u8");

// One bit per slot or id, in the borrowed scratch.
struct BitSet {
  std::uint8_t* bits = nullptr;
  bool Get(std::uint32_t i) const { return (bits[i >> 3] >> (i & 7)) & 1; }
  void Set(std::uint32_t i) { bits[i >> 3] = static_cast<std::uint8_t>(bits[i >> 3] | 1u << (i & 7)); }
};

std::size_t BitBytes(std::size_t n) { return (n + 7) / 8; }

// The check's working set: free and claimed bits of both pools and each
// internal slot's level, then one bit per id of the pass's id window.
std::size_t NodeBytes(int max_leaves, int max_internal) {
  const auto L = static_cast<std::size_t>(max_leaves);
  const auto I = static_cast<std::size_t>(max_internal);
  return 2 * BitBytes(L) + 2 * BitBytes(I) + I;
}

constexpr std::size_t kScratchBytes = sizeof(QueryDescriptor) * (kC + 1);  // split_x_

#define Malformed(...) Status::Error(StatusCode::kDataLoss, __VA_ARGS__)

// Ids one pass checks for duplicates (0: the node bits alone do not fit).
std::uint32_t IdWindow(int max_leaves, int max_internal) {
  const std::size_t nodes = NodeBytes(max_leaves, max_internal);
  return nodes >= kScratchBytes ? 0 : static_cast<std::uint32_t>((kScratchBytes - nodes) * 8);
}

}  // namespace

int IndexSection::Passes(const PirfIndex& index) {
  const std::uint32_t window = IdWindow(index.max_leaves_, index.max_internal_);
  if (window == 0) return 0;
  return static_cast<int>((static_cast<std::uint32_t>(index.capacity_) + window - 1) / window);
}

bool IndexSection::Fits(const PirfIndex& index) {
  return Passes(index) > 0 &&
         index.level_[index.root_] <= 0xff;  // levels are u8 (the depth is ~log_16 leaves)
}

void IndexSection::Write(const PirfIndex& x, FileWriter* w) {
  w->U32(static_cast<std::uint32_t>(x.capacity_));
  w->U32(static_cast<std::uint32_t>(kC));
  w->U32(static_cast<std::uint32_t>(kF));
  w->U32(static_cast<std::uint32_t>(x.max_leaves_));
  w->U32(static_cast<std::uint32_t>(x.max_internal_));
  w->U32(static_cast<std::uint32_t>(x.size_));
  w->U32(static_cast<std::uint32_t>(x.root_));
  w->U32(static_cast<std::uint32_t>(x.leaves_in_use_));
  w->U32(static_cast<std::uint32_t>(x.internal_in_use_));
  w->U64(x.fallback_inserts_);
  // The free stacks in full: their order decides which slot the next
  // split takes, and slot order is the order FilterIds visits leaves in.
  for (int k = 0; k < x.leaf_free_top_; ++k) w->U32(static_cast<std::uint32_t>(x.leaf_free_[k]));
  for (int k = 0; k < x.internal_free_top_; ++k) {
    w->U32(static_cast<std::uint32_t>(x.internal_free_[k]));
  }
  for (int n = 0; n < x.max_internal_; ++n) w->U8(static_cast<std::uint8_t>(x.level_[n]));
  for (int leaf = 0; leaf < x.max_leaves_; ++leaf) {
    if (x.leaf_parent_[leaf] < 0) continue;
    const int count = x.leaf_count_[leaf];
    w->U16(static_cast<std::uint16_t>(count));
    w->Put(x.leaf_centroid_[leaf].v, sizeof x.leaf_centroid_[leaf].v);
    const std::uint32_t* items = x.leaf_items_ + static_cast<std::size_t>(leaf) * kC;
    for (int i = 0; i < count; ++i) w->U32(items[i]);
  }
  for (int n = 0; n < x.max_internal_; ++n) {
    if (x.level_[n] == 0) continue;
    const int count = x.child_count_[n];
    w->U8(static_cast<std::uint8_t>(count));
    w->Put(x.centroid_[n].v, sizeof x.centroid_[n].v);
    const std::int32_t* kids = x.children_ + static_cast<std::size_t>(n) * kF;
    for (int i = 0; i < count; ++i) w->U32(static_cast<std::uint32_t>(kids[i]));
  }
}

Status IndexSection::Parse(RangeReader* r, std::uint32_t ids, bool commit, int pass,
                           PirfIndex* x) {
  std::uint32_t capacity = 0, c = 0, f = 0, L = 0, I = 0, size = 0, root = 0, nl = 0, ni = 0;
  std::uint64_t fallback = 0;
  if (!r->U32(&capacity) || !r->U32(&c) || !r->U32(&f) || !r->U32(&L) || !r->U32(&I) ||
      !r->U32(&size) || !r->U32(&root) || !r->U32(&nl) || !r->U32(&ni) || !r->U64(&fallback)) {
    return Status::Ok();
  }
  if (c != static_cast<std::uint32_t>(kC) || f != static_cast<std::uint32_t>(kF)) {
    return Status::Error(StatusCode::kFailedPrecondition,
                         "index leaf capacity %u and fanout %u in the map, %d and %d in this build",
                         c, f, kC, kF);
  }
  if (capacity != static_cast<std::uint32_t>(x->capacity_) ||
      L != static_cast<std::uint32_t>(x->max_leaves_) ||
      I != static_cast<std::uint32_t>(x->max_internal_)) {
    return Malformed("index for %u PIRFs in %u leaf slots, not this index's", capacity, L);
  }
  const std::uint32_t window = IdWindow(x->max_leaves_, x->max_internal_);
  if (window == 0) return Malformed("index of %u PIRFs too large to check in place", capacity);
  // This pass finds duplicates among ids [id_begin, id_begin + window).
  const std::uint64_t id_begin = static_cast<std::uint64_t>(pass) * window;
  const std::uint64_t id_end = id_begin + window;
  if (size != ids) return Malformed("index holds %u ids, the store %u PIRFs", size, ids);
  if (nl < 1 || nl > L) return Malformed("%u leaves in use of %u", nl, L);
  if (ni < 1 || ni > I) return Malformed("%u internal nodes in use of %u", ni, I);
  if (root >= I) return Malformed("root %u of %u internal slots", root, I);

  // The working set, in the split scratch (only Insert uses it, and only
  // within one call).
  auto* scratch = reinterpret_cast<std::uint8_t*>(x->split_x_);
  std::memset(scratch, 0, kScratchBytes);
  BitSet leaf_free{scratch};
  BitSet leaf_claimed{leaf_free.bits + BitBytes(L)};
  BitSet node_free{leaf_claimed.bits + BitBytes(L)};
  BitSet node_claimed{node_free.bits + BitBytes(I)};
  std::uint8_t* levels = node_claimed.bits + BitBytes(I);
  BitSet id_seen{levels + I};

  if (commit) {
    // Free slots as FreeLeaf / FreeInternal leave them; used ones below.
    for (std::uint32_t l = 0; l < L; ++l) {
      x->leaf_parent_[l] = -1;
      x->leaf_count_[l] = 0;
    }
    for (std::uint32_t n = 0; n < I; ++n) {
      x->level_[n] = 0;
      x->parent_[n] = -1;
      x->child_count_[n] = 0;
    }
  }
  // Free stacks: distinct slots; whatever they do not hold is in use.
  for (std::uint32_t k = 0; k < L - nl; ++k) {
    std::uint32_t e = 0;
    if (!r->U32(&e)) return Status::Ok();
    if (e >= L || leaf_free.Get(e)) return Malformed("leaf free stack entry %u: slot %u", k, e);
    leaf_free.Set(e);
    if (commit) x->leaf_free_[k] = static_cast<std::int32_t>(e);
  }
  for (std::uint32_t k = 0; k < I - ni; ++k) {
    std::uint32_t e = 0;
    if (!r->U32(&e)) return Status::Ok();
    if (e >= I || node_free.Get(e)) return Malformed("node free stack entry %u: slot %u", k, e);
    node_free.Set(e);
    if (commit) x->internal_free_[k] = static_cast<std::int32_t>(e);
  }
  // Levels: 0 exactly for the free internal slots.
  for (std::uint32_t n = 0; n < I; ++n) {
    if (!r->U8(&levels[n])) return Status::Ok();
    if ((levels[n] == 0) != node_free.Get(n)) {
      return Malformed("internal slot %u: level %u against the free stack", n, levels[n]);
    }
    if (commit) x->level_[n] = levels[n];
  }
  if (levels[root] == 0) return Malformed("root %u is a free slot", root);

  // Leaves: each id of [0, ids) exactly once (size ids, none twice, all
  // below ids).
  std::uint64_t held = 0;
  for (std::uint32_t leaf = 0; leaf < L; ++leaf) {
    if (leaf_free.Get(leaf)) continue;
    std::uint16_t count = 0;
    CompactDescriptor centroid;
    if (!r->U16(&count)) return Status::Ok();
    if (count > kC) return Malformed("leaf %u holds %u ids", leaf, count);
    if (!r->Read(commit ? x->leaf_centroid_[leaf].v : centroid.v, sizeof centroid.v)) {
      return Status::Ok();
    }
    std::uint32_t* items = x->leaf_items_ + static_cast<std::size_t>(leaf) * kC;
    for (std::uint32_t i = 0; i < count; ++i) {
      std::uint32_t id = 0;
      if (!r->U32(&id)) return Status::Ok();
      if (id >= ids) return Malformed("leaf %u: id %u of %u", leaf, id, ids);
      if (id >= id_begin && id < id_end) {
        const auto bit = static_cast<std::uint32_t>(id - id_begin);
        if (id_seen.Get(bit)) return Malformed("leaf %u: id %u twice", leaf, id);
        id_seen.Set(bit);
      }
      if (commit) items[i] = id;
    }
    held += count;
    if (commit) x->leaf_count_[leaf] = count;
  }
  if (held != size) return Malformed("leaves hold %u ids, the index %u", static_cast<std::uint32_t>(held), size);

  // Internal nodes: children in use, one level down (so links never
  // cycle), each claimed by one parent; the root by none.
  std::uint32_t leaf_claims = 0, node_claims = 0;
  for (std::uint32_t n = 0; n < I; ++n) {
    if (levels[n] == 0) continue;
    std::uint8_t count = 0;
    CompactDescriptor centroid;
    if (!r->U8(&count)) return Status::Ok();
    if (count < 1 || count > kF) return Malformed("node %u has %u children", n, count);
    if (!r->Read(commit ? x->centroid_[n].v : centroid.v, sizeof centroid.v)) return Status::Ok();
    for (std::uint32_t i = 0; i < count; ++i) {
      std::uint32_t child = 0;
      if (!r->U32(&child)) return Status::Ok();
      if (levels[n] == 1) {
        if (child >= L || leaf_free.Get(child) || leaf_claimed.Get(child)) {
          return Malformed("node %u: leaf child %u free, out of range or claimed twice", n, child);
        }
        leaf_claimed.Set(child);
        ++leaf_claims;
        if (commit) x->leaf_parent_[child] = static_cast<std::int32_t>(n);
      } else {
        if (child >= I || levels[child] + 1 != levels[n] || node_claimed.Get(child)) {
          return Malformed("node %u: child %u not one level down or claimed twice", n, child);
        }
        node_claimed.Set(child);
        ++node_claims;
        if (commit) x->parent_[child] = static_cast<std::int32_t>(n);
      }
      if (commit) x->children_[static_cast<std::size_t>(n) * kF + i] = static_cast<std::int32_t>(child);
    }
    if (commit) x->child_count_[n] = count;
  }
  // Every used slot but the root has exactly one parent; with levels
  // rising along parent links, every one reaches the root.
  if (leaf_claims != nl) return Malformed("%u of %u leaves in the tree", leaf_claims, nl);
  if (node_claims + 1 != ni || node_claimed.Get(root)) {
    return Malformed("%u of %u internal nodes below the root", node_claims, ni - 1);
  }
  if (commit) {
    x->size_ = static_cast<int>(size);
    x->root_ = static_cast<int>(root);
    x->leaves_in_use_ = static_cast<int>(nl);
    x->internal_in_use_ = static_cast<int>(ni);
    x->leaf_free_top_ = static_cast<int>(L - nl);
    x->internal_free_top_ = static_cast<int>(I - ni);
    x->fallback_inserts_ = fallback;
  }
  return Status::Ok();
}

#undef Malformed

}  // namespace pirfnav::persist
