#pragma once
/*
 * rotate_free (rigid_rotation.hpp) for eight stones at once, in SIMD lanes: the clump integrator's
 * costliest part (every stone, every step; a short fixed-point iteration whose divisions and
 * square roots are latency-bound one stone at a time). Pure: no MPI, no PETSc.
 *
 * Every lane performs rotate_free's operations in the same order, Eigen's quaternion product and
 * normalisation written out as Eigen evaluates them (the SSE product of Geometry_SIMD.h, the
 * pairwise squared norm of a packet), and a lane whose iteration has converged keeps its values
 * while the other lanes iterate on. So each lane's result is bit for bit rotate_free's, whichever
 * lane a stone lands in (test_lane_kernels checks it on random states).
 */
#include "dem/physics/simd_lanes.hpp"

namespace dem::phys {

inline constexpr int kRotationLanes = lanes::kLanes;

/// Eight stones' rotation: in, the orientation q (body -> world; rows x, y, z, w), the world
/// angular momentum after the step's kick and the principal moments; out, q advanced over the step
/// and the world spin of the rotation performed (rotate_free's return value).
struct RotationLanes {
  double q[4][kRotationLanes];
  double L[3][kRotationLanes];
  double inertia[3][kRotationLanes];
  double w[3][kRotationLanes];
};

namespace lanes {
/// q v q^-1 for unit q, in the operation order of rotate_components (core/types.hpp).
__attribute__((always_inline)) inline V3 rotate(Vd qx, Vd qy, Vd qz, Vd qw, const V3& v) {
  V3 u{qy * v.z - qz * v.y, qz * v.x - qx * v.z, qx * v.y - qy * v.x};
  u = u + u;
  return {v.x + qw * u.x + (qy * u.z - qz * u.y), v.y + qw * u.y + (qz * u.x - qx * u.z),
          v.z + qw * u.z + (qx * u.y - qy * u.x)};
}
/// std::max(a, b) lane-wise: (a < b) ? b : a.
__attribute__((always_inline)) inline Vd max(Vd a, Vd b) { return a < b ? b : a; }
}  // namespace lanes

/// Advances all eight lanes (pad a short batch with lanes::pad_from_first).
inline void rotate_free_lanes(RotationLanes& B, double dt) {
  using namespace lanes;
  typedef long long Vm __attribute__((vector_size(kLanes * sizeof(long long))));
  const Vd qx = load(B.q[0]), qy = load(B.q[1]), qz = load(B.q[2]), qw = load(B.q[3]);
  // L_body = q^-1 L_world; the conjugate's sign flips are exact.
  const V3 l0 = rotate(-qx, -qy, -qz, qw, load3(B.L));
  const V3 in = load3(B.inertia);
  // euler_midpoint: the Cayley fixed point, each lane stopping where the scalar loop would.
  const Vd tol = splat(1e-15) * sqrt((l0.x * l0.x + l0.y * l0.y) + l0.z * l0.z);
  const Vd h = splat(0.5 * dt);
  V3 l1 = l0;
  V3 wm{l0.x / in.x, l0.y / in.y, l0.z / in.z};
  Vm active = Vm{} - 1;
  for (int iterations = 0; iterations < 50; ++iterations) {
    const V3 a = h * wm;
    const V3 c = cross(a, l0);
    const V3 cc = cross(a, c);
    const Vd k = splat(2.0) / (splat(1.0) + ((a.x * a.x + a.y * a.y) + a.z * a.z));
    const V3 n{l0.x - k * (c.x - cc.x), l0.y - k * (c.y - cc.y), l0.z - k * (c.z - cc.z)};
    const Vd change = max(max(abs(n.x - l1.x), abs(n.y - l1.y)), abs(n.z - l1.z));
    const Vd half = splat(0.5);
    const V3 w_new{(half * (l0.x + n.x)) / in.x, (half * (l0.y + n.y)) / in.y, (half * (l0.z + n.z)) / in.z};
    l1 = select(active, n, l1);
    wm = select(active, w_new, wm);
    active &= ~(Vm)(change <= tol);
    bool any = false;
    for (int l = 0; l < kLanes; ++l) any |= active[l] != 0;
    if (!any) break;
  }
  // q * Quat(1, a).normalized(), then normalized, a = (dt / 2) wm.
  const V3 a = splat(0.5 * dt) * wm;
  const Vd one = splat(1.0);
  const Vd na = (a.x * a.x + a.z * a.z) + (a.y * a.y + one * one);
  const Vd sa = sqrt(na);
  const Vm a_positive = (Vm)(na > splat(0.0));  // Eigen's normalized() leaves a zero or NaN norm alone
  const Vd bx = a_positive ? a.x / sa : a.x, by = a_positive ? a.y / sa : a.y, bz = a_positive ? a.z / sa : a.z,
           bw = a_positive ? one / sa : one;
  const Vd px = (qw * bx + qy * bz) - (qz * by - qx * bw);
  const Vd py = (qw * by + qy * bw) + (qz * bx - qx * bz);
  const Vd pz = (qw * bz - qy * bx) + (qz * bw + qx * by);
  const Vd pw = (qw * bw - qy * by) - (qz * bz + qx * bx);
  const Vd n2 = (px * px + pz * pz) + (py * py + pw * pw);
  const Vd sp = sqrt(n2);
  const Vm positive = (Vm)(n2 > splat(0.0));
  const Vd ox = positive ? px / sp : px, oy = positive ? py / sp : py, oz = positive ? pz / sp : pz,
           ow = positive ? pw / sp : pw;
  store(B.q[0], ox);
  store(B.q[1], oy);
  store(B.q[2], oz);
  store(B.q[3], ow);
  store3(B.w, rotate(ox, oy, oz, ow, wm));
}

/// Eight spheres' orientations (rows x, y, z, w) and spins: q is advanced over dt in place.
struct SphereOrientationLanes {
  double q[4][kRotationLanes];
  double w[3][kRotationLanes];
};

/// advance_sphere_orientation (rigid_rotation.hpp) for eight spheres at once: the update's square
/// root and divisions are latency-bound one sphere at a time (they were ~70 % of a sphere scene's
/// integrator). Eigen's product (0, h w) * q is written out as its SSE form evaluates it
/// (Geometry_SIMD.h, the first operand's zero w multiplied as it is there), and normalize() as the
/// pairwise squared norm of a packet, then a division by its root where it is positive; a still
/// sphere's lane keeps its q. test_lane_kernels checks every lane against the scalar function.
inline void advance_sphere_orientation_lanes(SphereOrientationLanes& B, double dt) {
  using namespace lanes;
  typedef long long Vm __attribute__((vector_size(kLanes * sizeof(long long))));
  const Vd qx = load(B.q[0]), qy = load(B.q[1]), qz = load(B.q[2]), qw = load(B.q[3]);
  const Vd h = splat(0.5 * dt), zero = splat(0.0);
  const Vd wx = load(B.w[0]), wy = load(B.w[1]), wz = load(B.w[2]);
  const Vd ax = h * wx, ay = h * wy, az = h * wz, aw = zero;
  const Vd px = qx + ((aw * qx + ay * qz) - (az * qy - ax * qw));
  const Vd py = qy + ((aw * qy + ay * qw) + (az * qx - ax * qz));
  const Vd pz = qz + ((aw * qz - ay * qx) + (az * qw + ax * qy));
  const Vd pw = qw + ((aw * qw - ay * qy) - (az * qz + ax * qx));
  const Vd n2 = (px * px + pz * pz) + (py * py + pw * pw);
  const Vd sp = sqrt(n2);
  const Vm positive = (Vm)(n2 > zero);
  const Vm spinning = (Vm)(wx != zero) | (Vm)(wy != zero) | (Vm)(wz != zero);
  const Vd ox = positive ? px / sp : px, oy = positive ? py / sp : py, oz = positive ? pz / sp : pz,
           ow = positive ? pw / sp : pw;
  store(B.q[0], spinning ? ox : qx);
  store(B.q[1], spinning ? oy : qy);
  store(B.q[2], spinning ? oz : qz);
  store(B.q[3], spinning ? ow : qw);
}

}  // namespace dem::phys
