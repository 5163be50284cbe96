#pragma once
/// Basic value types shared by every module: SI units throughout.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <limits>

namespace dem {

using Vec3 = Eigen::Vector3d;
using Quat = Eigen::Quaterniond;
/// Global body id: stable for the whole run, independent of rank count (the input line number,
/// 1-based, or the id column of the input file).
using GlobalId = std::int64_t;

inline Vec3 zero3() { return Vec3::Zero(); }

/// q * v (q a unit quaternion) written out in scalars, for hot loops: the same operations in the
/// same order as Eigen's `q * v` (QuaternionBase::_transformVector: uv = 2 (q.vec x v);
/// v + q.w uv + q.vec x uv), so the bits are the same (-ffp-contract=off; test_rigid_rotation
/// checks it), without the half-vector spills through the stack that Eigen's Vector3d code makes
/// there (a store-forwarding stall per rotation).
inline void rotate_components(const Quat& q, double vx, double vy, double vz, double& ox, double& oy, double& oz) {
  const double qx = q.x(), qy = q.y(), qz = q.z(), qw = q.w();
  double ux = qy * vz - qz * vy, uy = qz * vx - qx * vz, uz = qx * vy - qy * vx;
  ux += ux;
  uy += uy;
  uz += uz;
  ox = vx + qw * ux + (qy * uz - qz * uy);
  oy = vy + qw * uy + (qz * ux - qx * uz);
  oz = vz + qw * uz + (qx * uy - qy * ux);
}
inline Vec3 rotate_vector(const Quat& q, const Vec3& v) {
  Vec3 out;
  rotate_components(q, v.x(), v.y(), v.z(), out.x(), out.y(), out.z());
  return out;
}

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace dem
