// Seeded PRNG for the virtual location's sampling and geometry's RANSAC
// samples.
//
// splitmix64: tiny state (saved with the map), identical sequence on every
// platform and compiler, unlike std:: distributions whose output is
// implementation-defined. Bounded draws use Lemire's multiply-shift with
// rejection, so they are unbiased.
#pragma once

#include <cstdint>

namespace pirfnav {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) : state_(seed) {}
  std::uint64_t Next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, bound); bound must be > 0.
  std::uint32_t Below(std::uint32_t bound) {
    std::uint64_t m = (Next() >> 32) * bound;
    std::uint32_t low = static_cast<std::uint32_t>(m);
    if (low < bound) {
      const std::uint32_t threshold = (0u - bound) % bound;
      while (low < threshold) {
        m = (Next() >> 32) * bound;
        low = static_cast<std::uint32_t>(m);
      }
    }
    return static_cast<std::uint32_t>(m >> 32);
  }
  std::uint64_t state() const { return state_; }
  void set_state(std::uint64_t s) { state_ = s; }

 private:
  std::uint64_t state_;
};

}  // namespace pirfnav
