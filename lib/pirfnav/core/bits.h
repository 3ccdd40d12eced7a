// Bit sets over uint64 words (bit i is bit i % 64 of word i / 64): the
// per-PIRF marks that must cost well under a byte a PIRF at capacity.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace pirfnav {

// Words for n bits.
constexpr std::size_t BitWords(std::size_t n) { return n / 64 + 1; }

// Clears a set of n bits (all its BitWords(n) words).
inline void BitClear(std::uint64_t* words, std::size_t n) {
  std::memset(words, 0, BitWords(n) * sizeof(std::uint64_t));
}

inline bool BitTest(const std::uint64_t* words, std::uint32_t i) {
  return ((words[i / 64] >> (i % 64)) & 1u) != 0;
}

inline void BitSet(std::uint64_t* words, std::uint32_t i) {
  words[i / 64] |= std::uint64_t{1} << (i % 64);
}

}  // namespace pirfnav
