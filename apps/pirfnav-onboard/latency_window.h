// Milliseconds per frame over the last kCapacity frames, and their
// percentiles, in fixed storage (no allocation, ever): the health line's
// p50/p99.
#pragma once

#include <algorithm>
#include <cmath>

namespace pirfnav {

class LatencyWindow {
 public:
  static constexpr int kCapacity = 1024;

  void Add(double ms) {
    samples_[next_] = static_cast<float>(ms);
    next_ = (next_ + 1) % kCapacity;
    if (count_ < kCapacity) ++count_;
  }
  void Clear() { next_ = count_ = 0; }
  int count() const { return count_; }

  // Nearest-rank percentile, p in (0, 100], over the samples in the
  // window; 0 when it is empty. O(n) (nth_element on a scratch copy).
  double Percentile(double p) {
    if (count_ == 0) return 0.0;
    const int n = count_;
    std::copy(samples_, samples_ + n, scratch_);
    int rank = static_cast<int>(std::ceil(p / 100.0 * n));  // 1-based
    rank = std::clamp(rank, 1, n);
    std::nth_element(scratch_, scratch_ + (rank - 1), scratch_ + n);
    return scratch_[rank - 1];
  }

 private:
  float samples_[kCapacity] = {};
  float scratch_[kCapacity] = {};
  int next_ = 0;
  int count_ = 0;
};

}  // namespace pirfnav
