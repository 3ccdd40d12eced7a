// Distractor maps (see bench_distractors.h): perturbed real descriptors.
#include "bench_distractors.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace pirfnav::bench {

double Normal(Rng* rng) {
  // Box-Muller on splitmix64 uniforms: the same numbers on every platform.
  const double u1 = (static_cast<double>(rng->Next() >> 11) + 0.5) * 0x1p-53;
  const double u2 = static_cast<double>(rng->Next() >> 11) * 0x1p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

namespace {

// A real descriptor moved by Gaussian noise, clamped to >= 0 (SIFT and
// RootSIFT are non-negative) and renormalised.
Descriptor Perturb(const Descriptor& d, double sigma, Rng* rng) {
  Descriptor o;
  for (int i = 0; i < kDescriptorLength; ++i) {
    const double x = d.v[i] + sigma * Normal(rng);
    o.v[i] = x > 0.0 ? static_cast<float>(x) : 0.f;
  }
  if (!o.Normalize()) o = d;
  return o;
}

float Angle(const Descriptor& a, const Descriptor& b) {
  const float c = a.Dot(b);
  return std::acos(c > 1.f ? 1.f : (c < -1.f ? -1.f : c));
}

}  // namespace

Places MakeDistractors(const Places& pool, int n_pirfs, int per_location,
                       double sigma, std::uint64_t seed, double* mean_angle) {
  Places out;
  Rng rng(seed);
  double angle_sum = 0.0;
  long angle_n = 0;
  std::vector<int> order;
  int remaining = n_pirfs;
  while (remaining > 0 && !pool.empty()) {
    const int want = std::min(remaining, per_location);
    std::vector<Descriptor> loc;
    std::size_t p = rng.Below(static_cast<std::uint32_t>(pool.size()));
    for (int guard = 0; static_cast<int>(loc.size()) < want && guard < 64; ++guard) {
      const std::vector<Descriptor>& place = pool[p];
      order.resize(place.size());
      for (std::size_t i = 0; i < place.size(); ++i) order[i] = static_cast<int>(i);
      for (std::size_t i = 0; i < place.size() && static_cast<int>(loc.size()) < want; ++i) {
        const std::size_t j = i + rng.Below(static_cast<std::uint32_t>(place.size() - i));
        std::swap(order[i], order[j]);
        const Descriptor& src = place[static_cast<std::size_t>(order[i])];
        loc.push_back(Perturb(src, sigma, &rng));
        angle_sum += Angle(src, loc.back());
        ++angle_n;
      }
      p = (p + 1) % pool.size();
    }
    remaining -= static_cast<int>(loc.size());
    out.push_back(std::move(loc));
  }
  if (mean_angle) *mean_angle = angle_n ? angle_sum / static_cast<double>(angle_n) * 57.29577951 : 0.0;
  return out;
}

}  // namespace pirfnav::bench
