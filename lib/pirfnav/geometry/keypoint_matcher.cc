#include "pirfnav/geometry/keypoint_matcher.h"

#include <climits>

namespace pirfnav {

bool KeypointMatcher::Init(Arena* arena, int max_query, int max_set) {
  max_query_ = max_query > 0 ? max_query : 0;
  max_set_ = max_set > 0 ? max_set : 0;
  const auto q = static_cast<std::size_t>(max_query_);
  const auto s = static_cast<std::size_t>(max_set_);
  queries_ = arena->Take<QueryDescriptor>(q);
  dots_ = arena->Take<std::int32_t>(q * kBlock);
  row_best_ = arena->Take<std::int32_t>(q);
  row_second_ = arena->Take<std::int32_t>(q);
  row_index_ = arena->Take<std::int32_t>(q);
  col_best_ = arena->Take<std::int32_t>(s);
  col_index_ = arena->Take<std::int32_t>(s);
  n_query_ = 0;
  return queries_ && dots_ && row_best_ && row_second_ && row_index_ && col_best_ &&
         col_index_;
}

void KeypointMatcher::SetQuery(const Descriptor* descriptors, const ImagePoint* points,
                               int n) {
  descriptors_ = descriptors;
  points_ = points;
  n_query_ = descriptors != nullptr && points != nullptr && n > 0
                 ? (n < max_query_ ? n : max_query_)
                 : 0;
  widened_ = false;
}

void KeypointMatcher::Widen() {
  for (int i = 0; i < n_query_; ++i) WidenQuery(descriptors_[i], queries_ + i);
  widened_ = true;
}

int KeypointMatcher::Match(const CompactDescriptor* set, const StoredPoint* set_points,
                           int n, double ratio, PointPair* pairs) {
  if (n > max_set_) n = max_set_;
  const int nq = n_query_;
  if (nq == 0 || n <= 0 || set == nullptr) return 0;
  if (!widened_) Widen();
  for (int i = 0; i < nq; ++i) {
    row_best_[i] = INT32_MIN;
    row_second_[i] = INT32_MIN;
    row_index_[i] = -1;
  }
  for (int b = 0; b < n; b += kBlock) {
    const int nb = n - b < kBlock ? n - b : kBlock;
    DotsQueriesRefs(queries_, nq, set + b, nb, dots_);
    UpdateNearestTwo(dots_, nq, nb, b, row_best_, row_second_, row_index_, col_best_,
                     col_index_);
  }
  // Squared distances of unit vectors: |a - b|^2 = 2 (1 - a.b), so the
  // ratio test d1 < r d2 reads (S - dot1) < r^2 (S - dot2), S the dot of
  // two identical unit codes. A set of one keypoint has no second nearest:
  // the second distance is then the largest possible (orthogonal codes).
  const double s = static_cast<double>(kQueryStoredScale);
  const double r2 = ratio * ratio;
  int m = 0;
  for (int i = 0; i < nq; ++i) {
    const int j = row_index_[i];
    if (j < 0 || col_index_[j] != i) continue;
    const double d1 = s - static_cast<double>(row_best_[i]);
    const double d2 = row_second_[i] == INT32_MIN ? s : s - static_cast<double>(row_second_[i]);
    if (!(d1 < r2 * d2)) continue;
    const ImagePoint st = set_points[j].ToImage();
    pairs[m++] = PointPair{points_[i].x, points_[i].y, st.x, st.y};
  }
  return m;
}

}  // namespace pirfnav
