// Helpers shared by the core tests: hand-made descriptors, arena carving,
// and a synthetic "route" of frames for whole-pipeline runs.
#pragma once

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <utility>

#include "pirfnav/core/arena.h"
#include "pirfnav/core/descriptor.h"
#include "pirfnav/core/image_point.h"
#include "pirfnav/core/rng.h"

namespace pirfnav::test {

// Unit vector e_i.
inline Descriptor Axis(int i) {
  Descriptor d{};
  d.v[i] = 1.f;
  return d;
}

// sum of w * e_axis, NOT normalised (use weights with sum of squares 1, e.g.
// (0.96, 0.28) or (0.8, 0.6), for an exact unit vector).
inline Descriptor Raw(std::initializer_list<std::pair<int, float>> terms) {
  Descriptor d{};
  for (const auto& t : terms) d.v[t.first] += t.second;
  return d;
}

// normalize(sum of w * e_axis).
inline Descriptor Mix(std::initializer_list<std::pair<int, float>> terms) {
  Descriptor d = Raw(terms);
  d.Normalize();
  return d;
}

inline float Cos(const Descriptor& a, const Descriptor& b) { return a.Dot(b); }

inline float MaxAbsDiff(const Descriptor& a, const Descriptor& b) {
  float m = 0.f;
  for (int i = 0; i < kDescriptorLength; ++i) {
    const float d = std::fabs(a.v[i] - b.v[i]);
    if (d > m) m = d;
  }
  return m;
}

// Runs `init(arena)` once in sizing mode, allocates exactly the size it
// reported, and runs it again for real. Returns the second run's result.
template <typename InitFn>
bool CarveExact(Arena* arena, InitFn&& init) {
  arena->BeginSizing();
  init(arena);
  const std::size_t bytes = arena->used();
  if (!arena->Allocate(bytes).ok()) return false;
  return init(arena);
}

// Standard normal from the library's PRNG (Box-Muller), so the synthetic data
// is identical on every platform.
inline float Gaussian(Rng* rng) {
  const double u1 = (static_cast<double>(rng->Next() >> 11) + 1.0) / 9007199254740993.0;
  const double u2 = static_cast<double>(rng->Next() >> 11) / 9007199254740992.0;
  return static_cast<float>(std::sqrt(-2.0 * std::log(u1)) *
                            std::cos(6.283185307179586 * u2));
}

// A random unit direction, a pure function of `id` (the "world feature").
inline Descriptor WorldFeature(std::uint64_t id) {
  Rng rng(id * 0x9E3779B97F4A7C15ull + 12345u);
  Descriptor d{};
  for (float& x : d.v) x = Gaussian(&rng);
  d.Normalize();
  return d;
}

// One observation of a world feature: normalize(f + sigma * noise).
inline Descriptor Observe(const Descriptor& world, float sigma, Rng* noise) {
  Descriptor d = world;
  for (float& x : d.v) x += sigma * Gaussian(noise);
  d.Normalize();
  return d;
}

// A cyclic route: frame t of the route sees `per_frame` consecutive world
// features starting at (t * shift) mod pool_size, each observed with fresh
// noise. Replaying the same route position later is a revisit. Feature ids
// are offset by `world` so that two routes never share a feature.
struct Route {
  int per_frame = 60;
  int shift = 6;
  int pool_size = 360;      // features on the loop (route length = pool/shift)
  std::uint64_t world = 0;  // id offset
  float sigma = 0.02f;

  int length() const { return pool_size / shift; }
  // Fills out[0..per_frame) for route position `pos`.
  void Frame(int pos, std::uint64_t noise_seed, Descriptor* out) const {
    Rng noise(noise_seed);
    for (int i = 0; i < per_frame; ++i) {
      const int f = (pos * shift + i) % pool_size;
      out[i] = Observe(WorldFeature(world + static_cast<std::uint64_t>(f)),
                       sigma, &noise);
    }
  }
  // Keypoint positions of Frame(pos): see WallPoints.
  void Points(int pos, std::uint64_t noise_seed, ImagePoint* out) const;
};

// Keypoint positions for a frame whose feature i is world feature
// first + i (wrapping at pool): feature i at (20 + step i, 40 + 53 (f mod 7))
// px plus ~0.2 px of noise, so the frame is a picture of a wall seen square
// on, and a view moved on by d features is the same picture shifted by
// step d px (one homography between any two views; F degenerate).
inline void WallPoints(int n, int first, int pool, float step, Rng* noise, ImagePoint* out) {
  for (int i = 0; i < n; ++i) {
    const int f = (first + i) % pool;
    out[i] = ImagePoint{20.f + step * static_cast<float>(i) + 0.2f * Gaussian(noise),
                        40.f + 53.f * static_cast<float>(f % 7) + 0.2f * Gaussian(noise)};
  }
}

inline void Route::Points(int pos, std::uint64_t noise_seed, ImagePoint* out) const {
  Rng noise(noise_seed ^ 0x5bd1e995u);
  WallPoints(per_frame, pos * shift, pool_size, 10.f, &noise, out);
}

}  // namespace pirfnav::test
