#pragma once
/// Prefetch of the body rows that the pair and bond loops read and add to.
#include "dem/core/pebble_store.hpp"

#include <cstddef>
#include <cstdint>

namespace dem {

/// Ask for the rows that the pair and bond loops read (x; v and w at the row's body) and add to
/// (force, torque) of row j: end b of an entry some entries ahead (its rows are scattered, end a's
/// follow the list order). `body`: row -> body index, nullptr where the rows are the bodies.
__attribute__((always_inline)) inline void prefetch_body_rows(const Vec3* x, Vec3* f, Vec3* t, std::int32_t j, const Vec3* v,
                                                              const Vec3* w, const std::int32_t* body) {
  __builtin_prefetch(&x[j]);
  __builtin_prefetch(&f[j], 1);
  __builtin_prefetch(&t[j], 1);
  const int jb = body_of_row(body, j);
  __builtin_prefetch(&v[jb]);
  __builtin_prefetch(&w[jb]);
}

}  // namespace dem
