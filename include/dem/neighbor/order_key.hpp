#pragma once
/*
 * Canonical order of bodies: a Morton (Z-order) code of the Verlet reference position on a fixed
 * global grid, ties broken by global id. Every rank derives the same key for a body from the same
 * bits (ghosts carry x_ref), so summing each body's contact contributions in ascending partner key
 * is rank-count independent, while the key also follows space: bodies stored in key order and
 * pairs evaluated in key order walk memory almost sequentially. Keys change only at neighbour
 * rebuilds, whose timing depends on the state alone.
 */
#include "dem/core/types.hpp"

#include <cmath>
#include <cstdint>

namespace dem::nbr {

/// Spread the low 21 bits of v so that two zero bits separate each bit.
inline std::uint64_t spread_bits_21(std::uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

/// 63-bit Morton code of x on a grid of cell `cell` anchored at `lo`.
inline std::uint64_t morton_key(const Vec3& x, const Vec3& lo, double cell) {
  std::uint64_t c[3];
  for (int d = 0; d < 3; ++d) {
    const double q = std::floor((x[d] - lo[d]) / cell);
    c[d] = q <= 0.0 ? 0 : (q >= 2097151.0 ? 2097151u : (std::uint64_t)q);
  }
  return spread_bits_21(c[0]) | spread_bits_21(c[1]) << 1 | spread_bits_21(c[2]) << 2;
}

/// Key comparison: Morton code first, then global id.
inline bool key_less(std::uint64_t ma, GlobalId ga, std::uint64_t mb, GlobalId gb) {
  return ma != mb ? ma < mb : ga < gb;
}

}  // namespace dem::nbr
