#pragma once
/*
 * Exact, order-independent sums for quantities that feed the dynamics across ranks (the total
 * contact force on the sleeper): each contribution is converted to a 128-bit fixed-point integer
 * (2^-40 resolution) and integers are added, so the result does not depend on the order or on how
 * contributions are spread over ranks. Converting x * 2^40 is exact scaling followed by truncation.
 */
#include "dem/core/types.hpp"

#include <mpi.h>

#include <vector>

namespace dem {

__extension__ typedef __int128 Fixed128;

constexpr double kFixedScale = 1099511627776.0;  // 2^40

/// (Fixed128)y, truncated toward zero. Within +-2^63 the 64-bit conversion (one instruction) gives
/// the same integer as the 128-bit one (a libgcc call, ~1 % of a glued box step through the sleeper's
/// sums); beyond it, and for NaN, the 128-bit conversion as before.
inline Fixed128 truncate_to_fixed(double y) {
  return (y > -0x1p63 && y < 0x1p63) ? (Fixed128)(long long)y : (Fixed128)y;
}
inline Fixed128 to_fixed(double x) { return truncate_to_fixed(x * kFixedScale); }
inline double from_fixed(Fixed128 v) { return (double)v / kFixedScale; }

struct FixedVec3 {
  Fixed128 c[3] = {0, 0, 0};
  void add(const Vec3& v) {
    c[0] += to_fixed(v.x());
    c[1] += to_fixed(v.y());
    c[2] += to_fixed(v.z());
  }
  Vec3 value() const { return Vec3(from_fixed(c[0]), from_fixed(c[1]), from_fixed(c[2])); }
};

/// Sum `n` Fixed128 values over all ranks of comm, in place (exact). Collective.
int allreduce_fixed(MPI_Comm comm, Fixed128* values, int n);

/// Fixed point with a resolution chosen for the quantity: 2^-60 m^2 for surface areas keeps 1e-16
/// relative on a 1 mm grain and still holds 1e20 m^2 in total.
constexpr double kAreaFixedScale = 1152921504606846976.0;  // 2^60
inline Fixed128 to_fixed(double x, double scale) { return truncate_to_fixed(x * scale); }
/// 2^-60 J (or m^3, or m) for reported totals whose bits must not depend on the rank count (the
/// energies that decide -time_stop_at_rest, the bed's volumes): 1e-18 J per term, 1e20 J in total.
constexpr double kReportFixedScale = kAreaFixedScale;

/// The sum over all ranks of per-rank Fixed128 accumulators (made with to_fixed(x, scale)), as a
/// double: the same bits on any rank count and partition (for sums that decide the physics, e.g.
/// the stones' area that sets the glue layer). Collective; returns an MPI error code.
inline int allreduce_exact(MPI_Comm comm, Fixed128 local, double scale, double& sum) {
  const int err = allreduce_fixed(comm, &local, 1);
  sum = (double)local / scale;
  return err;
}

/// allreduce_exact for n accumulators at once.
inline int allreduce_exact(MPI_Comm comm, const Fixed128* local, int n, double scale, double* sum) {
  std::vector<Fixed128> v(local, local + n);
  const int err = allreduce_fixed(comm, v.data(), n);
  for (int k = 0; k < n; ++k) sum[k] = (double)v[(std::size_t)k] / scale;
  return err;
}

}  // namespace dem
