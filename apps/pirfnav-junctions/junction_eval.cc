#include "junction_eval.h"

#include <algorithm>

namespace pirfnav {

std::vector<std::pair<int, int>> TrueRuns(const std::vector<bool>& flags) {
  std::vector<std::pair<int, int>> runs;
  const int n = static_cast<int>(flags.size());
  for (int i = 0; i < n;) {
    if (!flags[static_cast<std::size_t>(i)]) {
      ++i;
      continue;
    }
    int j = i;
    while (j < n && flags[static_cast<std::size_t>(j)]) ++j;
    runs.emplace_back(i, j);
    i = j;
  }
  return runs;
}

namespace {

// Any flag set in [begin, end) clipped to the sequence.
bool AnyIn(const std::vector<bool>& flags, int begin, int end) {
  begin = std::max(begin, 0);
  end = std::min(end, static_cast<int>(flags.size()));
  for (int i = begin; i < end; ++i) {
    if (flags[static_cast<std::size_t>(i)]) return true;
  }
  return false;
}

}  // namespace

JunctionScore ScoreJunctions(const std::vector<bool>& truth_in,
                             const std::vector<bool>& detected_in, int k) {
  const std::size_t n = std::min(truth_in.size(), detected_in.size());
  const std::vector<bool> truth(truth_in.begin(), truth_in.begin() + static_cast<long>(n));
  const std::vector<bool> detected(detected_in.begin(), detected_in.begin() + static_cast<long>(n));
  JunctionScore s;
  s.frames = static_cast<int>(n);
  for (const auto& [b, e] : TrueRuns(truth)) {
    ++s.passages;
    if (AnyIn(detected, b - k, e + k)) ++s.found;
  }
  for (const auto& [b, e] : TrueRuns(detected)) {
    ++s.detections;
    if (!AnyIn(truth, b - k, e + k)) ++s.false_detections;
  }
  return s;
}

}  // namespace pirfnav
