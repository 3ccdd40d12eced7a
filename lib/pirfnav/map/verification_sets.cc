#include "pirfnav/map/verification_sets.h"

#include <algorithm>
#include <cstring>

#include "pirfnav/map/location_map.h"

namespace pirfnav {

bool VerificationSets::Init(Arena* arena, int max_locations, std::uint32_t capacity,
                            int hold_cap) {
  max_locations_ = max_locations;
  capacity_ = capacity;
  const auto n_loc = static_cast<std::size_t>(max_locations);
  begin_ = nullptr;
  descriptors_ = nullptr;
  points_ = nullptr;
  order_ = nullptr;
  second_ = nullptr;
  second_frame_ = nullptr;
  held_codes_ = nullptr;
  held_points_ = nullptr;
  hold_cap_ = 0;
  size_ = 0;
  DropHeld();
  if (capacity == 0) return true;
  begin_ = arena->Take<std::uint32_t>(n_loc + 1);
  descriptors_ = arena->Take<CompactDescriptor>(capacity);
  points_ = arena->Take<StoredPoint>(capacity);
  order_ = arena->Take<int>(n_loc);
  second_ = arena->Take<std::uint16_t>(n_loc);
  second_frame_ = arena->Take<std::int32_t>(n_loc);
  bool held = true;
  if (hold_cap > 0) {
    hold_cap_ = hold_cap;
    held_codes_ = arena->Take<CompactDescriptor>(static_cast<std::size_t>(hold_cap));
    held_points_ = arena->Take<StoredPoint>(static_cast<std::size_t>(hold_cap));
    held = held_codes_ && held_points_;
  }
  if (begin_ != nullptr) begin_[0] = 0;
  return begin_ && descriptors_ && points_ && order_ && second_ && second_frame_ && held;
}

void VerificationSets::Clear() {
  size_ = 0;
  if (begin_ != nullptr) begin_[0] = 0;
  DropHeld();
}

void VerificationSets::AppendEmpty() {
  if (begin_ != nullptr) {
    begin_[size_ + 1] = begin_[size_];
    second_[size_] = 0;
    second_frame_[size_] = -1;
  }
  ++size_;
}

int EncodeSet(const Descriptor* descriptors, const ImagePoint* points, int n, int cap,
              CompactDescriptor* codes, StoredPoint* stored) {
  int m = 0;
  for (int k = 0; k < n && m < cap; ++k) {
    const StoredPoint p = StoredPoint::From(points[k]);
    if (!p.known()) continue;  // a set is for fitting
    Quantise(descriptors[k], codes + m);
    stored[m++] = p;
  }
  return m;
}

int VerificationSets::Fill(const Descriptor* descriptors, const ImagePoint* points, int n) {
  if (size_ == 0 || capacity_ == 0 || descriptors == nullptr || points == nullptr) return 0;
  const std::uint32_t at = begin_[size_ - 1];
  const int kept = EncodeSet(descriptors, points, n, static_cast<int>(capacity_ - at),
                             descriptors_ + at, points_ + at);
  std::uint32_t end = at + static_cast<std::uint32_t>(kept);
  // The held view follows, whole or not at all (a cut view would be the
  // weakest part of the frame). Without an own view it is dropped too: a
  // set is first its location's frame.
  int second = 0;
  if (kept > 0 && held_count_ > 0 && capacity_ - end >= static_cast<std::uint32_t>(held_count_)) {
    second = held_count_;
    std::memcpy(static_cast<void*>(descriptors_ + end), held_codes_,
                static_cast<std::size_t>(second) * sizeof(CompactDescriptor));
    std::memcpy(points_ + end, held_points_, static_cast<std::size_t>(second) * sizeof(StoredPoint));
    second_[size_ - 1] = static_cast<std::uint16_t>(second);
    second_frame_[size_ - 1] = held_frame_;
    end += static_cast<std::uint32_t>(second);
  }
  DropHeld();
  begin_[size_] = end;
  return kept + second;
}

int VerificationSets::Hold(const Descriptor* descriptors, const ImagePoint* points, int n,
                           int frame) {
  DropHeld();
  if (hold_cap_ == 0 || descriptors == nullptr || points == nullptr) return 0;
  held_count_ = EncodeSet(descriptors, points, n, hold_cap_, held_codes_, held_points_);
  held_frame_ = held_count_ > 0 ? frame : -1;
  return held_count_;
}

int VerificationSets::MakeRoom(std::uint32_t need, std::uint32_t slice,
                               const Location* locations, int hit_frames) {
  if (capacity_ == 0 || size_ < 2) return 0;
  const std::uint32_t free_now = capacity_ - stored();
  if (free_now >= need) return 0;
  const std::uint32_t goal = std::max(need - free_now, slice);
  // Older sets only: the last location is the one being filled.
  int m = 0;
  for (int i = 0; i + 1 < size_; ++i) {
    if (count(i) > 0) order_[m++] = i;
  }
  auto utility = [&](int i) {
    return static_cast<std::int64_t>(locations[i].last_seen) +
           static_cast<std::int64_t>(hit_frames) * locations[i].hits;
  };
  std::sort(order_, order_ + m, [&](int a, int b) {
    const std::int64_t ua = utility(a), ub = utility(b);
    return ua != ub ? ua < ub : a < b;
  });
  // The head of order_ is emptied; sorted back into location order, it
  // drives one compaction pass over the pool.
  std::uint32_t freed = 0;
  int emptied = 0;
  while (emptied < m && freed < goal) freed += static_cast<std::uint32_t>(count(order_[emptied++]));
  std::sort(order_, order_ + emptied);
  std::uint32_t write = 0;
  int next = 0;
  const std::uint32_t last_end = begin_[size_];
  for (int i = 0; i < size_; ++i) {
    const std::uint32_t b = begin_[i];
    const std::uint32_t e = i + 1 < size_ ? begin_[i + 1] : last_end;
    begin_[i] = write;
    if (next < emptied && order_[next] == i) {
      ++next;
      second_[i] = 0;
      continue;
    }
    MoveKeypoints(write, b, e - b);
    write += e - b;
  }
  begin_[size_] = write;
  return emptied;
}

void VerificationSets::MoveKeypoints(std::uint32_t to, std::uint32_t from, std::uint32_t n) {
  if (to == from || n == 0) return;
  std::memmove(static_cast<void*>(descriptors_ + to), descriptors_ + from,
               n * sizeof(CompactDescriptor));
  std::memmove(points_ + to, points_ + from, n * sizeof(StoredPoint));
}

void VerificationSets::MoveSet(int from, int to) {
  if (begin_ == nullptr) return;
  if (to == 0) write_ = 0;
  const std::uint32_t b = begin_[from];
  const std::uint32_t n = begin_[from + 1] - b;
  begin_[to] = write_;
  second_[to] = second_[from];
  second_frame_[to] = second_frame_[from];
  MoveKeypoints(write_, b, n);
  write_ += n;
}

void VerificationSets::Truncate(int n) {
  size_ = n;
  if (begin_ == nullptr) return;
  if (n == 0) write_ = 0;
  begin_[n] = write_;
}

void VerificationSets::RestoreSet(int n, int second, int second_frame) {
  // The loader has checked n against capacity() (0 without sets).
  if (begin_ != nullptr) {
    begin_[size_ + 1] = begin_[size_] + static_cast<std::uint32_t>(n);
    second_[size_] = static_cast<std::uint16_t>(second);
    second_frame_[size_] = second > 0 ? second_frame : -1;
  }
  ++size_;
}

}  // namespace pirfnav
