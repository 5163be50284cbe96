#pragma once
/// Prefetch of the body rows that the pair and bond loops read and add to.
#include "dem/core/types.hpp"

#include <cstddef>

namespace dem {

/// Ask for body j's rows that the pair and bond loops read (x, v, w) and add to (force, torque):
/// end b of an entry some entries ahead (its rows are scattered, end a's follow the list order).
__attribute__((always_inline)) inline void prefetch_body_rows(const Vec3* x, const Vec3* v, const Vec3* w, Vec3* f, Vec3* t,
                                                              std::size_t j) {
  __builtin_prefetch(&x[j]);
  __builtin_prefetch(&v[j]);
  __builtin_prefetch(&w[j]);
  __builtin_prefetch(&f[j], 1);
  __builtin_prefetch(&t[j], 1);
}

}  // namespace dem
