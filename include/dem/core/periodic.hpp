#pragma once
/*
 * Periodic boundaries (docs/ARCHITECTURE.md, "Periodic axes"). A ghost that stands for a body
 * across a periodic face is an *image*: it stores the body's true position, bit for bit the
 * owner's, and an image code saying by how many periods (-1, 0, +1 per axis) it is seen shifted.
 * Geometry adds the shift where two ends meet: a pair (a, b), a the lower id, is evaluated at
 * (x_a, x_b + shift(code_b - code_a)). Both ranks of a pair across a periodic face, and one rank
 * holding both ends with their self-images, then feed the contact law the same bits, so results
 * stay bitwise identical on any rank count without a canonical wrap of positions.
 *
 * Code: balanced ternary of the per-axis shifts, c = sx + 3 sy + 9 sz in [-13, 13]; 0 = no shift.
 * The negation of a code is the code of the negated shifts, so code_b - code_a is a code whenever
 * one end is not an image (every pair has an owned end, and owned rows have code 0).
 */
#include "dem/core/types.hpp"

#include <array>
#include <cstdint>

namespace dem {

inline std::int8_t image_code(int sx, int sy, int sz) { return (std::int8_t)(sx + 3 * sy + 9 * sz); }

/// Per-axis shifts (-1, 0, +1) of a code.
inline std::array<int, 3> image_digits(int code) {
  std::array<int, 3> s{};
  for (int d = 0; d < 3; ++d) {
    int r = ((code % 3) + 3) % 3;
    s[d] = r == 2 ? -1 : r;
    code = (code - s[d]) / 3;
  }
  return s;
}

struct Periodicity {
  std::array<bool, 3> axis{{false, false, false}};  ///< periodic axes
  Vec3 length = Vec3::Zero();                        ///< period along each periodic axis [m]

  bool any() const { return axis[0] || axis[1] || axis[2]; }
  /// The translation of a code [m] (exact: multiples of the period by -1, 0 or 1).
  Vec3 shift(int code) const {
    const std::array<int, 3> s = image_digits(code);
    return Vec3(s[0] * length[0], s[1] * length[1], s[2] * length[2]);
  }
};

/// Position x of a pair's b end as its a end sees it (periodic may be nullptr: no periodic axis).
inline Vec3 seen_from_a(const Periodicity* periodic, int code, const Vec3& x) {
  return code && periodic ? Vec3(x + periodic->shift(code)) : x;
}

/// End b of a pair as end a sees it: its position and centroid moved by the pair's image code
/// (nothing to do for code 0, every pair that does not cross a periodic face).
inline void apply_image(const Periodicity& p, int code, Vec3& x, Vec3& centroid) {
  if (!code) return;
  const Vec3 s = p.shift(code);
  x += s;
  centroid += s;
}

}  // namespace dem
