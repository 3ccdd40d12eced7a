#include "pirfnav/pirf/pirf_extractor.h"

#include <algorithm>

namespace pirfnav {

bool PirfExtractor::Init(Arena* arena, const Config& config) {
  config_ = config;
  candidates_ =
      arena->Take<Candidate>(static_cast<std::size_t>(config.max_keypoints));
  return candidates_ != nullptr;
}

int PirfExtractor::CountTracked(const WindowFrame& newest, int w) {
  int n = 0;
  for (int i = 0; i < newest.count; ++i) n += newest.chain_len[i] >= w;
  return n;
}

PirfExtraction PirfExtractor::Extract(const FrameWindow& window,
                                      int start_window, Descriptor* out,
                                      int* features) {
  PirfExtraction result;
  const WindowFrame& newest = window.Back(0);
  // Counts per window size from one histogram of chain lengths, so each
  // "re-extraction" of the adaptive loop is a lookup.
  int at_least[33] = {};
  for (int i = 0; i < newest.count; ++i) ++at_least[newest.chain_len[i]];
  for (int w = 31; w >= 0; --w) at_least[w] += at_least[w + 1];

  const int w_max = config_.window_max;
  // The window shrinks below n_pirf_shrink, but only n_pirf_min at w = 2
  // makes a bad image: a longer window gives steadier PIRFs, yet a location
  // of a dozen cannot reach the inliers geometric verification asks of a
  // loop closure, so a short model is taken at w = 2 where that gives more.
  const int shrink_below =
      std::max(config_.n_pirf_min, std::min(config_.n_pirf_shrink, config_.n_pirf_max));
  int w = std::clamp(start_window, 2, w_max);
  if (at_least[w] < shrink_below) {
    while (w > 2 && at_least[w] < shrink_below) --w;
  } else if (at_least[w] > config_.n_pirf_max) {
    while (w < w_max && at_least[w] > config_.n_pirf_max) ++w;
    if (at_least[w] < shrink_below) --w;
  }
  result.window = w;
  result.n_candidates = at_least[w];
  if (at_least[w] < config_.n_pirf_min) {
    result.bad_image = true;
    return result;
  }

  // Stability of every chain that qualifies: mean cosine of its links.
  int n = 0;
  for (int f = 0; f < newest.count; ++f) {
    if (newest.chain_len[f] < w) continue;
    float sum_cos = 0.f;
    int feature = f;
    for (int k = 0; k < w - 1; ++k) {
      const WindowFrame& frame = window.Back(k);
      sum_cos += frame.match_cos[feature];
      feature = frame.match_prev[feature];
    }
    candidates_[n++] = Candidate{sum_cos / static_cast<float>(w - 1), f};
  }
  const int keep = std::min(n, config_.max_pirfs_per_image);
  auto more_stable = [](const Candidate& a, const Candidate& b) {
    return a.stability > b.stability ||
           (a.stability == b.stability && a.feature < b.feature);
  };
  if (keep < n) {
    std::nth_element(candidates_, candidates_ + keep, candidates_ + n,
                     more_stable);
    std::sort(candidates_, candidates_ + keep,
              [](const Candidate& a, const Candidate& b) {
                return a.feature < b.feature;
              });
  }

  for (int p = 0; p < keep; ++p) {
    Descriptor& pirf = out[p];
    int feature = candidates_[p].feature;
    if (features != nullptr) features[p] = feature;
    pirf = window.Back(0).descriptors[feature];
    for (int k = 1; k < w; ++k) {
      feature = window.Back(k - 1).match_prev[feature];
      const Descriptor& d = window.Back(k).descriptors[feature];
      for (int i = 0; i < kDescriptorLength; ++i) pirf.v[i] += d.v[i];
    }
    pirf.Normalize();
  }
  result.n_pirf = keep;
  return result;
}

}  // namespace pirfnav
