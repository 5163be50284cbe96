#pragma once
/*
 * Eight doubles as one value, for the SIMD kernels (bond_batch.hpp, contact_batch.hpp): a GCC/Clang
 * vector extension type, so a kernel stays vectorised whatever the auto-vectoriser decides (AVX-512
 * registers where the build has them, pairs or quartets of narrower ones otherwise), plus the 3-vector
 * algebra the kernels use, each operation in the operand order of Eigen's fixed-size 3-vectors
 * (dot = (x + y) + z), so a lane rounds as the scalar Eigen code does.
 */
#include <cmath>
#include <cstddef>
#include <cstring>
#include <type_traits>

namespace dem::phys {

namespace lanes {
inline constexpr int kLanes = 8;
typedef double Vd __attribute__((vector_size(kLanes * sizeof(double))));
struct V3 {
  Vd x, y, z;
};
__attribute__((always_inline)) inline Vd load(const double* p) {
  Vd v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
__attribute__((always_inline)) inline void store(double* p, Vd v) { std::memcpy(p, &v, sizeof v); }
__attribute__((always_inline)) inline V3 load3(const double (&p)[3][kLanes]) { return {load(p[0]), load(p[1]), load(p[2])}; }
__attribute__((always_inline)) inline void store3(double (&p)[3][kLanes], const V3& v) {
  store(p[0], v.x);
  store(p[1], v.y);
  store(p[2], v.z);
}
__attribute__((always_inline)) inline Vd splat(double a) { return Vd{} + a; }
__attribute__((always_inline)) inline Vd sqrt(Vd a) {
  Vd r;
  for (int l = 0; l < kLanes; ++l) r[l] = std::sqrt(a[l]);  // one vsqrtpd
  return r;
}
/// |a| lane-wise (the sign bit cleared, as std::abs).
__attribute__((always_inline)) inline Vd abs(Vd a) {
  typedef long long Vi __attribute__((vector_size(kLanes * sizeof(long long))));
  Vi i;
  std::memcpy(&i, &a, sizeof i);
  i &= (Vi{} + 0x7fffffffffffffffLL);
  std::memcpy(&a, &i, sizeof a);
  return a;
}
__attribute__((always_inline)) inline Vd dot(const V3& a, const V3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
__attribute__((always_inline)) inline V3 cross(const V3& a, const V3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
__attribute__((always_inline)) inline V3 operator+(const V3& a, const V3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
__attribute__((always_inline)) inline V3 operator-(const V3& a, const V3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
__attribute__((always_inline)) inline V3 operator*(Vd s, const V3& a) { return {s * a.x, s * a.y, s * a.z}; }
__attribute__((always_inline)) inline V3 operator*(const V3& a, Vd s) { return {a.x * s, a.y * s, a.z * s}; }
/// Lane-wise m ? a : b (m from a comparison: all bits set where true).
template <class M>
__attribute__((always_inline)) inline V3 select(M m, const V3& a, const V3& b) {
  return {m ? a.x : b.x, m ? a.y : b.y, m ? a.z : b.z};
}
/// Lane `to` of dst takes every field of lane `from` of src. A batch (ContactLanes, BondLanes,
/// BondHotLanes) is rows of kLanes doubles.
template <class Batch>
void copy_lane(Batch& dst, int to, const Batch& src, int from) {
  static_assert(std::is_standard_layout_v<Batch> && sizeof(Batch) % (sizeof(double) * kLanes) == 0,
                "a lane batch holds rows of kLanes doubles only");
  const double* in = reinterpret_cast<const double*>(&src);
  double* out = reinterpret_cast<double*>(&dst);
  for (std::size_t row = 0; row < sizeof(Batch) / sizeof(double) / kLanes; ++row) out[row * kLanes + to] = in[row * kLanes + from];
}
/// Fill lanes [used, kLanes) of a batch with lane 0's values: a short batch is evaluated in full
/// and its extra lanes never scattered.
template <class Batch>
void pad_from_first(Batch& batch, int used) {
  for (int l = used; l < kLanes; ++l) copy_lane(batch, l, batch, 0);
}
}  // namespace lanes

}  // namespace dem::phys
