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

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace dem
