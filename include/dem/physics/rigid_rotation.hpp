#pragma once
/*
 * Torque-free rotation of an asymmetric rigid body (multi-sphere clump). Pure: no MPI, no PETSc.
 *
 * State: orientation q (body -> world) and world-frame angular momentum L_world; `inertia` holds
 * the principal moments on the body axes. The caller's leapfrog is
 *     L_world += h * T;  w_half = rotate_free(q, L_world, inertia, dt);  L_world += h * T;
 * (or one full kick per step), so torques never enter rotate_free.
 *
 * Why this scheme: the body-frame Euler equation dL/dt = L x w, w = I^-1 L, is advanced by the
 * implicit midpoint rule, which conserves every quadratic invariant exactly, here |L|^2 and the
 * kinetic energy L.I^-1 L; it is symmetric, hence second order. It is solved in its Cayley form
 * L1 = cay(wm) L0, so every fixed-point iterate keeps |L| to round-off. The orientation is advanced
 * by the same Cayley rotation (the inverse one, in the body frame), so q_new L1 == q L0: L_world
 * is untouched, and the energy evaluated from (q, L_world) is the midpoint-conserved one.
 * Explicit schemes (e.g. w = I^-1 L then a plain rotation) drift in energy for asymmetric bodies.
 *
 * Sign convention: a body-frame vector fixed in the world turns by -w, so
 *     L1 = rotation of L0 about wm by -2 atan(dt |wm| / 2),
 *     q_new = q * rotation about wm (body frame) by +2 atan(dt |wm| / 2).
 *
 * Spheres (isotropic inertia) do not need this: w = L/I is constant through the drift, and the
 * update reduces to a plain rotation about w (the iteration exits after one pass).
 */
#include "dem/core/types.hpp"

#include <algorithm>
#include <cmath>

namespace dem::phys {

/// w_body = I^-1 L_body (principal axes).
inline Vec3 body_spin_from_momentum(const Vec3& L_body, const Vec3& inertia) {
  return L_body.cwiseQuotient(inertia);
}

/// World-frame spin of a body with orientation q and world-frame momentum L_world.
inline Vec3 world_spin(const Quat& q, const Vec3& inertia, const Vec3& L_world) {
  return q * body_spin_from_momentum(q.conjugate() * L_world, inertia);
}

/// World-frame momentum of a body spinning at w_world (the inverse of world_spin).
inline Vec3 world_momentum(const Quat& q, const Vec3& inertia, const Vec3& w_world) {
  return q * (q.conjugate() * w_world).cwiseProduct(inertia);
}

/// 0.5 L_b . I^-1 L_b with L_b = q^-1 L_world.
inline double rotational_energy(const Quat& q, const Vec3& inertia, const Vec3& L_world) {
  const Vec3 Lb = q.conjugate() * L_world;
  return 0.5 * Lb.dot(body_spin_from_momentum(Lb, inertia));
}

/// One implicit-midpoint step of the body-frame Euler equation.
struct EulerMidpointStep {
  Vec3 L1;         ///< body-frame momentum at the end of the step
  Vec3 wm;         ///< midpoint body-frame spin I^-1 (L0 + L1) / 2
  int iterations;  ///< fixed-point passes used
};

/// Solves L1 = L0 + dt (Lm x wm) by fixed-point iteration on the Cayley form, from L1 = L0, until
/// the max-abs change is <= 1e-15 |L0| (cap 50 passes; the contraction factor is ~dt |w| I_max/I_min).
/// The Cayley form with a = dt wm / 2: L1 = (1 + [a]x)^-1 (1 - [a]x) L0, a rotation of L0 about a by
/// -2 atan(|a|). Written in scalars (every stone runs it every step): the operations and their order are those
/// of the Eigen expressions v - 2 / (1 + |a|^2) (a x v - a x (a x v)), wm = (L0 + L1) / 2 ./ I,
/// so the bits are the same, without Eigen's half-vector spills through the stack.
inline EulerMidpointStep euler_midpoint(const Vec3& L0, const Vec3& inertia, double dt) {
  const double l0x = L0.x(), l0y = L0.y(), l0z = L0.z();
  const double ix = inertia.x(), iy = inertia.y(), iz = inertia.z();
  const double tol = 1e-15 * std::sqrt((l0x * l0x + l0y * l0y) + l0z * l0z);
  const double h = 0.5 * dt;
  double l1x = l0x, l1y = l0y, l1z = l0z;
  double wx = l0x / ix, wy = l0y / iy, wz = l0z / iz;
  int iterations = 0;
  while (iterations < 50) {
    ++iterations;
    const double ax = h * wx, ay = h * wy, az = h * wz;
    // cayley_midpoint_apply(a, L0)
    const double cx = ay * l0z - az * l0y, cy = az * l0x - ax * l0z, cz = ax * l0y - ay * l0x;
    const double ccx = ay * cz - az * cy, ccy = az * cx - ax * cz, ccz = ax * cy - ay * cx;
    const double c = 2.0 / (1.0 + ((ax * ax + ay * ay) + az * az));
    const double nx = l0x - c * (cx - ccx), ny = l0y - c * (cy - ccy), nz = l0z - c * (cz - ccz);
    const double dx = std::abs(nx - l1x), dy = std::abs(ny - l1y), dz = std::abs(nz - l1z);
    const double change = std::max(std::max(dx, dy), dz);
    l1x = nx;
    l1y = ny;
    l1z = nz;
    wx = (0.5 * (l0x + l1x)) / ix;
    wy = (0.5 * (l0y + l1y)) / iy;
    wz = (0.5 * (l0z + l1z)) / iz;
    if (change <= tol) break;
  }
  return EulerMidpointStep{Vec3(l1x, l1y, l1z), Vec3(wx, wy, wz), iterations};
}

/// Torque-free drift over dt: advances q (renormalised), leaves L_world unchanged, and returns the
/// world-frame spin of the rotation performed over the step (the half-step spin for contact
/// kinematics; its axis is the same in the q and q_new frames).
inline Vec3 rotate_free(Quat& q, const Vec3& L_world, const Vec3& inertia, double dt) {
  const EulerMidpointStep s = euler_midpoint(rotate_vector(q.conjugate(), L_world), inertia, dt);
  const Vec3 a = 0.5 * dt * s.wm;
  q = (q * Quat(1.0, a.x(), a.y(), a.z()).normalized()).normalized();
  return rotate_vector(q, s.wm);
}

/// A sphere's orientation over dt: the first-order update dq/dt = w q / 2, renormalised; a
/// still sphere keeps its q. A sphere's orientation feeds back only into the offsets of BS-N
/// sub-bonds (a small rotation per step), so no trigonometry is spent on it. The integrator runs
/// eight spheres at once (advance_sphere_orientation_lanes, bit for bit this function).
inline void advance_sphere_orientation(Quat& q, const Vec3& w, double dt) {
  if (w.x() == 0.0 && w.y() == 0.0 && w.z() == 0.0) return;
  const double h = 0.5 * dt;
  const Quat dq = Quat(0.0, h * w.x(), h * w.y(), h * w.z()) * q;
  q.coeffs() += dq.coeffs();
  q.normalize();
}

}  // namespace dem::phys
