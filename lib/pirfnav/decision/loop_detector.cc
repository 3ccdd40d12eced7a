#include "pirfnav/decision/loop_detector.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace pirfnav {

bool LoopDetector::Init(Arena* arena, const Config& config) {
  config_ = config;
  const auto n = static_cast<std::size_t>(config.max_locations);
  matched_ = arena->Take<std::uint64_t>(n * kWords);
  match_count_ = arena->Take<int>(n);
  s_ = arena->Take<double>(n);
  beta_ = arena->Take<double>(n);
  c_ = arena->Take<double>(n);
  c_prime_ = arena->Take<double>(n);
  GaussianKernel(config.omega, config.gaussian_sigma,
                 config.gaussian_normalised, kernel_);
  lone_angle_ =
      static_cast<float>(config.lone_second_angle_deg * 3.14159265358979 / 180.0);
  bool ok = true;
  queries_ = nullptr;
  int_dots_ = nullptr;
  int_state_ = nullptr;
  virtual_compact_ = nullptr;
  virtual_frames_ = nullptr;
  if (config.compact_store) {
    const auto v = static_cast<std::size_t>(config.virtual_capacity);
    queries_ = arena->Take<QueryDescriptor>(kMaxPirfsPerImageCap);
    int_dots_ = arena->Take<std::int32_t>(kCompactScratchInts);
    int_state_ = arena->Take<NearestTwoInt>(kCompactMaxQueries);
    virtual_compact_ = arena->Take<CompactDescriptor>(v);
    virtual_frames_ = arena->Take<int>(v);
    ok = queries_ && int_dots_ && int_state_ && virtual_compact_ && virtual_frames_;
  }
  InvalidateVirtualCache();
  return scratch_.Init(arena) && matched_ && match_count_ && s_ && beta_ &&
         c_ && c_prime_ && ok;
}

void LoopDetector::InvalidateVirtualCache() {
  virtual_cached_size_ = 0;
  virtual_cached_rebuilds_ = ~std::uint64_t{0};
}

void LoopDetector::SyncVirtual(const VirtualLocation& v) {
  // Slots change by appending (size grows), by replacement (the slot's
  // source frame changes: a model never replaces its own samples) and by
  // rebuild or reset (everything).
  const bool all = v.rebuilds() != virtual_cached_rebuilds_ ||
                   v.size() < virtual_cached_size_;
  const int* frames = v.source_frames();
  for (int i = 0; i < v.size(); ++i) {
    if (all || i >= virtual_cached_size_ || frames[i] != virtual_frames_[i]) {
      Quantise(v.pirfs()[i], virtual_compact_ + i);
      virtual_frames_[i] = frames[i];
    }
  }
  virtual_cached_size_ = v.size();
  virtual_cached_rebuilds_ = v.rebuilds();
}

void LoopDetector::GaussianKernel(int omega, double sigma, bool normalised,
                                  double* kernel) {
  double sum = 0.0;
  for (int d = 0; d <= omega; ++d) {
    kernel[d] = std::exp(-static_cast<double>(d) * d / (2.0 * sigma * sigma));
    sum += d == 0 ? kernel[d] : 2.0 * kernel[d];
  }
  if (normalised) {
    for (int d = 0; d <= omega; ++d) kernel[d] /= sum;
  }
}

void LoopDetector::RecordMatch(int g, int q) {
  matched_[static_cast<std::size_t>(g) * kWords + q / 64] |= std::uint64_t{1}
                                                             << (q % 64);
  ++match_count_[g];
  ++n_wk_[q];
}

void LoopDetector::RecordVirtualMatch(int q) {
  virtual_matched_[q] = true;
  ++n_wk_[q];
}

void LoopDetector::MatchFloat(int frame, const Descriptor* m_t, int n_pirf,
                              int n, const LocationMap& map,
                              VirtualLocation* virtual_location) {
  const float theta = static_cast<float>(config_.match_theta);
  SearchNearestTwo(m_t, n_pirf, map.pirfs(), map.group_begin(), n, nullptr,
                   scratch_.dots, scratch_.state,
                   [&](int g, int q, const NearestTwo& nt) {
                     if (PassesAngleRatio(nt, theta, lone_angle_)) RecordMatch(g, q);
                   });

  // M_0 is one model: one group over its samples.
  if (virtual_location->size() > 0) {
    const std::uint8_t* mask =
        config_.virtual_skip_recent
            ? virtual_location->EnabledMask(frame, config_.exclusion_window)
            : nullptr;
    const std::uint32_t groups[2] = {
        0u, static_cast<std::uint32_t>(virtual_location->size())};
    SearchNearestTwo(m_t, n_pirf, virtual_location->pirfs(), groups, 1, mask,
                     scratch_.dots, scratch_.state,
                     [&](int, int q, const NearestTwo& nt) {
                       if (PassesAngleRatio(nt, theta, lone_angle_)) RecordVirtualMatch(q);
                     });
  }
}

void LoopDetector::MatchCompact(int frame, const Descriptor* m_t, int n_pirf,
                                int n, const LocationMap& map,
                                VirtualLocation* virtual_location) {
  const float theta = static_cast<float>(config_.match_theta);
  for (int q = 0; q < n_pirf; ++q) WidenQuery(m_t[q], queries_ + q);
  SearchNearestTwoCompact(queries_, n_pirf, map.compact_pirfs(),
                          map.group_begin(), n, nullptr, int_dots_, int_state_,
                          [&](int g, int q, const NearestTwo& nt) {
                            if (PassesAngleRatio(nt, theta, lone_angle_)) RecordMatch(g, q);
                          });
  SyncVirtual(*virtual_location);
  if (virtual_location->size() > 0) {
    const std::uint8_t* mask =
        config_.virtual_skip_recent
            ? virtual_location->EnabledMask(frame, config_.exclusion_window)
            : nullptr;
    const std::uint32_t groups[2] = {
        0u, static_cast<std::uint32_t>(virtual_location->size())};
    SearchNearestTwoCompact(queries_, n_pirf, virtual_compact_, groups, 1, mask,
                            int_dots_, int_state_,
                            [&](int, int q, const NearestTwo& nt) {
                              if (PassesAngleRatio(nt, theta, lone_angle_)) RecordVirtualMatch(q);
                            });
  }
}

Step1Result LoopDetector::Step1(int frame, const Descriptor* m_t, int n_pirf,
                                const LocationMap& map,
                                VirtualLocation* virtual_location) {
  Step1Result r;
  r.n_candidates = map.CandidateCount(frame, config_.exclusion_window);
  const int n = r.n_candidates;
  if (n == 0) return r;

  std::memset(matched_, 0, static_cast<std::size_t>(n) * kWords * sizeof(std::uint64_t));
  std::fill(match_count_, match_count_ + n, 0);
  std::fill(n_wk_, n_wk_ + n_pirf, 0);
  std::fill(virtual_matched_, virtual_matched_ + n_pirf, false);

  if (map.compact() && queries_ != nullptr) {
    MatchCompact(frame, m_t, n_pirf, n, map, virtual_location);
  } else if (!map.compact()) {
    MatchFloat(frame, m_t, n_pirf, n, map, virtual_location);
  }

  // idf weights of eq. 4.3, once per PIRF of M_t.
  double weight[kMaxPirfsPerImageCap];
  const double models = static_cast<double>(n) + 1.0;
  for (int q = 0; q < n_pirf; ++q) {
    weight[q] = n_wk_[q] > 0 ? std::log(models / n_wk_[q]) : 0.0;
    if (virtual_matched_[q]) {
      r.virtual_score += weight[q];
      ++r.virtual_matches;
    }
  }
  for (int g = 0; g < n; ++g) {
    double s = 0.0;
    if (match_count_[g] > 0) {
      const std::uint64_t* bits = matched_ + static_cast<std::size_t>(g) * kWords;
      for (int w = 0; w < kWords; ++w) {
        for (std::uint64_t b = bits[w]; b != 0; b &= b - 1) {
          s += weight[w * 64 + __builtin_ctzll(b)];
        }
      }
    }
    s_[g] = s;
    if (r.best < 0 || s > r.best_score) {
      r.best = g;
      r.best_score = s;
      r.best_matches = match_count_[g];
    }
  }
  return r;
}

void LoopDetector::SmoothNeighbours(const double* s, int n, int omega,
                                    const double* kernel, double* beta) {
  for (int i = 0; i < n; ++i) {
    double b = 0.0;
    const int lo = std::max(0, i - omega);
    const int hi = std::min(n - 1, i + omega);
    for (int k = lo; k <= hi; ++k) b += s[k] * kernel[std::abs(i - k)];
    beta[i] = b;
  }
}

Normalisation LoopDetector::Normalise(const double* beta, int n, int l_n,
                                      double* c) {
  Normalisation out;
  if (n <= 0) return out;
  const int j0 = static_cast<int>(std::max_element(beta, beta + n) - beta);
  const int lo = std::max(0, j0 - l_n);
  const int hi = std::min(n - 1, j0 + l_n);
  double sum = 0.0;
  for (int i = lo; i <= hi; ++i) sum += beta[i];
  const double count = hi - lo + 1;
  out.mean = sum / count;
  double var = 0.0;
  for (int i = lo; i <= hi; ++i) var += (beta[i] - out.mean) * (beta[i] - out.mean);
  out.deviation = std::sqrt(var / count);
  out.T = out.mean + out.deviation;

  bool any_peak = false;
  for (int i = 0; i < n; ++i) {
    if (beta[i] >= out.T && out.mean > 0.0) {
      c[i] = (beta[i] - out.deviation) / out.mean;
      any_peak = true;
    } else {
      c[i] = 1.0;
    }
  }
  out.j = any_peak ? static_cast<int>(std::max_element(c, c + n) - c) : j0;
  return out;
}

int LoopDetector::Relocalise(const double* c, int n, int omega,
                             const double* kernel, double pad,
                             double* c_prime) {
  int best = 0;
  for (int i = 0; i < n; ++i) {
    double v = 0.0;
    for (int k = i - omega; k <= i + omega; ++k) {
      const double ck = (k < 0 || k >= n) ? pad : c[k];
      v += ck * kernel[std::abs(i - k)];
    }
    c_prime[i] = v;
    if (v > c_prime[best]) best = i;
  }
  return best;
}

void LoopDetector::Steps24(const Step1Result& step1, const LocationMap& map,
                           FrameResult* result) {
  result->n_candidates = step1.n_candidates;
  result->best_step1_score = step1.best_score;
  result->virtual_step1_score = step1.virtual_score;
  result->best_step1_matches = step1.best_matches;
  result->decision = Decision::kNewPlace;
  const int n = step1.n_candidates;
  if (n == 0) {
    result->reason = Reason::kNoCandidates;
    return;
  }

  // Step 2 and 3 always run, for the reported candidate and score.
  SmoothNeighbours(s_, n, config_.omega, kernel_, beta_);
  const Normalisation norm = Normalise(beta_, n, config_.l_n, c_);
  result->has_score = true;
  result->candidate_location = norm.j;
  result->candidate_frame = map.location(norm.j).source_frame;
  result->score = beta_[norm.j] - norm.T;

  const double tau1_value = config_.tau1_on_matches
                                ? static_cast<double>(step1.best_matches)
                                : step1.best_score;
  if (step1.virtual_score >= step1.best_score) {
    result->reason = Reason::kVirtualWon;
    return;
  }
  if (tau1_value < config_.tau1) {
    result->reason = Reason::kBelowTau1;
    return;
  }
  if (!(result->score > config_.tau2)) {
    result->reason = Reason::kRejectedByTau2;
    return;
  }
  // Step 4 accepted: re-localise (eq. 4.8-4.9).
  const int j = Relocalise(c_, n, config_.omega, kernel_,
                           config_.relocalise_pad, c_prime_);
  result->decision = Decision::kLoopClosure;
  result->reason = Reason::kAccepted;
  result->matched_location = j;
  result->matched_frame = map.location(j).source_frame;
}

}  // namespace pirfnav
