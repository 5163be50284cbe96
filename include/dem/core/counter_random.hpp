#pragma once
/// Counter-based random numbers: a pure function of (seed, stream, index), so draw k of a stream is
/// the same on any rank count and platform, whichever rank or order asks for it.
#include <cstdint>

namespace dem {

/// Uniform in [0, 1) with 53 random bits: splitmix64 (Steele, Lea & Flood 2014) over a counter
/// mixed from the seed, the stream and the index.
inline double counter_uniform(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull ^ (stream + 0x632BE59BD9B4E019ull) * 0xBF58476D1CE4E5B9ull ^ index;
  for (int k = 0; k < 2; ++k) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
  }
  return (double)(z >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace dem
