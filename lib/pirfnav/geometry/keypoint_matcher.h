// Correspondences between a query frame's own keypoints and a location's
// verification set (map/verification_sets.h), for the two-view fit.
//
// Matching: every query keypoint against every keypoint of the set, both
// as 8-bit codes (the query widened to int16 once per frame, the compact
// store's integer kernels, index/compact.h); a pair is kept when the set's
// keypoint is the query's nearest, passes Lowe's distance ratio against the
// query's second nearest, and the query keypoint is in turn the nearest of
// the set's keypoint (mutual). The ratio test drops ambiguous matches
// (repeated texture), the mutual check the many-to-one matches that would
// otherwise let one stored keypoint vote for several query points.
//
// Cost bound: at most max_query x max_set 128-byte dot products per set
// (the caps geom_query_keypoints and geom_keypoints), computed a block of
// kBlock set keypoints at a time into fixed scratch (kBlock x max_query
// int32); the state per query and per set keypoint is two arrays taken at
// Init. Nothing is allocated per call.
#pragma once

#include <cstdint>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/image_point.h"
#include "pirfnav/geometry/two_view.h"
#include "pirfnav/index/compact.h"

namespace pirfnav {

class KeypointMatcher {
 public:
  static constexpr int kBlock = 16;

  bool Init(Arena* arena, int max_query, int max_set);

  // The query frame's keypoints (unit descriptors and positions, strongest
  // first); the first max_query are used. The pointers must stay valid
  // until the next SetQuery; they are widened on the first Match.
  void SetQuery(const Descriptor* descriptors, const ImagePoint* points, int n);
  int query_count() const { return n_query_; }
  const ImagePoint* query_points() const { return points_; }

  // The correspondences of the query with a set of n keypoints (n <=
  // max_set): (query position, set position) pairs, at most min(query,
  // n), written to pairs. ratio: Lowe's distance ratio (< 1).
  int Match(const CompactDescriptor* set, const StoredPoint* set_points, int n,
            double ratio, PointPair* pairs);

 private:
  void Widen();

  QueryDescriptor* queries_ = nullptr;   // max_query
  std::int32_t* dots_ = nullptr;         // kBlock x max_query
  std::int32_t* row_best_ = nullptr;     // per query: nearest, second, its index
  std::int32_t* row_second_ = nullptr;
  std::int32_t* row_index_ = nullptr;
  std::int32_t* col_best_ = nullptr;     // per set keypoint: nearest query dot, its index
  std::int32_t* col_index_ = nullptr;
  const Descriptor* descriptors_ = nullptr;
  const ImagePoint* points_ = nullptr;
  int max_query_ = 0;
  int max_set_ = 0;
  int n_query_ = 0;
  bool widened_ = false;
};

}  // namespace pirfnav
