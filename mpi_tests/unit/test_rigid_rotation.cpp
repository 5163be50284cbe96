// Torque-free rigid-body rotation (rigid_rotation.hpp): conservation over a long asymmetric run,
// the exact implicit-midpoint relation (which fixes the Cayley sign), second-order convergence,
// the symmetric-top closed form (which fixes the precession direction) and the isotropic limit.
#include <gtest/gtest.h>

#include "dem/physics/rigid_rotation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

using namespace dem;
using namespace dem::phys;

namespace {

// Body-frame state of a test run; L_world is what the engine stores, q is advanced by rotate_free.
struct Body {
  Quat q;
  Vec3 inertia, L_world;
};

Body make_body(const Vec3& inertia, const Vec3& w0_body, const Quat& q0) {
  return Body{q0, inertia, q0 * w0_body.cwiseProduct(inertia)};
}

Quat some_orientation() { return Quat(Eigen::AngleAxisd(0.7, Vec3(1, 2, -1).normalized())); }

Quat random_orientation(std::mt19937& g) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Quat(n(g), n(g), n(g), n(g)).normalized();
}

Vec3 random_vec(std::mt19937& g) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Vec3(n(g), n(g), n(g));
}

}  // namespace

// a. 1e5 steps of an asymmetric body, dt|w| = 0.01. The body-frame momentum is carried separately
// by euler_midpoint so that |L| and "q L_body == L_world" are real checks (L_world itself is const
// in rotate_free); the energy is evaluated from the engine state (q, L_world). Two inertia scales.
TEST(RigidRotation, TorqueFreeAsymmetricConserves) {
  const Vec3 w0 = Vec3(1.0, 0.3, 2.0);
  const double dt = 0.01 / w0.norm();
  const int steps = 100000;
  Quat q_final[2];
  int k = 0;
  for (double scale : {1e-4, 1.0}) {
    Body b = make_body(scale * Vec3(1, 2, 3), w0, some_orientation());
    const Vec3 Lw0 = b.L_world;
    const double L0 = Lw0.norm(), E0 = rotational_energy(b.q, b.inertia, b.L_world);
    Vec3 Lb = b.q.conjugate() * b.L_world;
    double dL = 0, dLcomp = 0, dE = 0, dEb = 0, dq = 0;
    long iters = 0;
    int iters_max = 0;
    for (int s = 0; s < steps; ++s) {
      rotate_free(b.q, b.L_world, b.inertia, dt);
      const EulerMidpointStep m = euler_midpoint(Lb, b.inertia, dt);
      Lb = m.L1;
      iters += m.iterations;
      iters_max = std::max(iters_max, m.iterations);
      dL = std::max(dL, std::abs(Lb.norm() - L0) / L0);
      dLcomp = std::max(dLcomp, (b.q * Lb - Lw0).cwiseAbs().maxCoeff() / L0);
      dE = std::max(dE, std::abs(rotational_energy(b.q, b.inertia, b.L_world) - E0) / E0);
      dEb = std::max(dEb, std::abs(0.5 * Lb.dot(body_spin_from_momentum(Lb, b.inertia)) - E0) / E0);
      dq = std::max(dq, std::abs(b.q.norm() - 1.0));
    }
    std::printf("[ rigid    ] scale %g: max |dL|/L %.2e, max |q L_b - L_w|/L %.2e, max dE/E %.2e "
                "(body chain %.2e), max |q|-1 %.2e, iterations mean %.2f max %d\n",
                scale, dL, dLcomp, dE, dEb, dq, double(iters) / steps, iters_max);
    EXPECT_LE(dL, 1e-10);
    EXPECT_LE(dLcomp, 1e-10);
    EXPECT_LE(dE, 1e-6);
    EXPECT_LE(dEb, 1e-6);
    EXPECT_LE(dq, 1e-12);
    EXPECT_LE(iters_max, 20);
    // The body really tumbles: the body-frame momentum moved (otherwise the checks are vacuous).
    EXPECT_GT((Lb - b.q.conjugate() * Lw0).norm(), 0.0);
    EXPECT_GT((b.q.conjugate() * Lw0 - some_orientation().conjugate() * Lw0).norm(), 0.1 * L0);
    q_final[k++] = b.q;
  }
  const double dqs = q_final[0].angularDistance(q_final[1]);
  std::printf("[ rigid    ] orientation difference between inertia scales after %d steps: %.2e rad\n",
              steps, dqs);
  EXPECT_LE(dqs, 1e-8);
}

// b. One step from random states, dt|w| in [0.02, 0.3]: L1 - L0 == dt (Lm x wm) in the body frame
// (this fixes the sign of the Cayley rotation; the wrong sign leaves a residual 2 dt |Lm x wm|).
// The solver's own L1 is checked relative to dt |Lm| |wm|; the L1 recovered from the engine state
// (q_new^-1 L_world) carries two quaternion rotations' round-off, so relative to |L|. Also: the
// returned spin is q_new wm, and world_spin/world_momentum invert each other.
TEST(RigidRotation, MidpointRelationExact) {
  std::mt19937 g(12345);
  std::uniform_real_distribution<double> u(0.5, 3.0), h(0.02, 0.3);
  double res_solver = 0, res_state = 0, err_w = 0, err_rt = 0;
  int iters_max = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3 inertia = 1e-4 * Vec3(u(g), u(g), u(g));
    const Quat q0 = random_orientation(g);
    const Vec3 Lw = 1e-3 * random_vec(g);
    const double dt = h(g) / world_spin(q0, inertia, Lw).norm();
    const Vec3 L0 = q0.conjugate() * Lw;

    const EulerMidpointStep m = euler_midpoint(L0, inertia, dt);
    const Vec3 Lm = 0.5 * (L0 + m.L1), wm = body_spin_from_momentum(Lm, inertia);
    res_solver = std::max(res_solver, (m.L1 - L0 - dt * Lm.cross(wm)).norm() / (dt * Lm.norm() * wm.norm()));
    iters_max = std::max(iters_max, m.iterations);

    Quat q1 = q0;
    const Vec3 w = rotate_free(q1, Lw, inertia, dt);
    const Vec3 L1 = q1.conjugate() * Lw;
    const Vec3 Lm1 = 0.5 * (L0 + L1), wm1 = body_spin_from_momentum(Lm1, inertia);
    res_state = std::max(res_state, (L1 - L0 - dt * Lm1.cross(wm1)).norm() / L0.norm());
    err_w = std::max(err_w, (w - q1 * wm1).norm() / wm1.norm());
    err_rt = std::max(err_rt, (world_momentum(q0, inertia, world_spin(q0, inertia, Lw)) - Lw).norm() / Lw.norm());
  }
  std::printf("[ rigid    ] midpoint residual: solver %.2e (of dt|Lm||wm|), engine state %.2e (of |L|); "
              "returned-spin error %.2e, spin/momentum round trip %.2e; iterations max %d\n",
              res_solver, res_state, err_w, err_rt, iters_max);
  EXPECT_LE(res_solver, 1e-14);
  EXPECT_LE(res_state, 1e-14);
  EXPECT_LE(err_w, 1e-14);
  EXPECT_LE(err_rt, 1e-14);
  EXPECT_LT(iters_max, 50);
}

// c. Orientation error at t = 1 s against a dt/64 reference: ratio ~4 per halving.
TEST(RigidRotation, SecondOrder) {
  const Vec3 inertia = 1e-4 * Vec3(1, 2, 3), w0(1.0, 0.3, 2.0), u = Vec3(0.3, -0.5, 0.8).normalized();
  auto run = [&](int n) {
    Body b = make_body(inertia, w0, some_orientation());
    for (int s = 0; s < n; ++s) rotate_free(b.q, b.L_world, b.inertia, 1.0 / n);
    return Vec3(b.q * u);
  };
  const int n0 = 100;  // dt |w| = 0.023
  const Vec3 ref = run(64 * n0);
  const double e1 = (run(n0) - ref).norm(), e2 = (run(2 * n0) - ref).norm(),
               e4 = (run(4 * n0) - ref).norm();
  std::printf("[ rigid    ] orientation error dt %.2e, dt/2 %.2e, dt/4 %.2e; ratios %.4f %.4f\n", e1, e2,
              e4, e1 / e2, e2 / e4);
  EXPECT_GT(e1 / e2, 3.5);
  EXPECT_LT(e1 / e2, 4.5);
  EXPECT_GT(e2 / e4, 3.5);
  EXPECT_LT(e2 / e4, 4.5);
}

// d. Symmetric top I = (I1, I1, I3), w0 = (wx, 0, wz): in the body frame the spin turns about +z at
// Omega = (I3 - I1)/I1 wz, i.e. w_body = (wx cos(Omega t), wx sin(Omega t), wz) (counter-clockwise
// seen from +z for an oblate top with wz > 0, clockwise for a prolate one). Errors relative to wx.
TEST(RigidRotation, SymmetricTopClosedForm) {
  const double I1 = 1e-4, wx = 0.5, wz = 2.0, T = 2.0;
  for (double I3 : {1.5 * I1, 0.6 * I1}) {
    const Vec3 inertia(I1, I1, I3);
    const double Omega = (I3 - I1) / I1 * wz;
    const int n = int(std::ceil(T * std::hypot(wx, wz) / 0.001));
    const double dt = T / n;
    Body b = make_body(inertia, Vec3(wx, 0, wz), some_orientation());
    double err = 0;
    for (int s = 1; s <= n; ++s) {
      rotate_free(b.q, b.L_world, b.inertia, dt);
      const Vec3 w = b.q.conjugate() * world_spin(b.q, b.inertia, b.L_world);
      const double t = s * dt;
      err = std::max({err, std::abs(w.x() - wx * std::cos(Omega * t)) / wx,
                      std::abs(w.y() - wx * std::sin(Omega * t)) / wx, std::abs(w.z() - wz) / wx});
    }
    std::printf("[ rigid    ] symmetric top I3/I1 = %.1f, Omega t = %.2f rad, %d steps: max error %.2e\n",
                I3 / I1, Omega * T, n, err);
    EXPECT_LE(err, 1e-6);
  }
}

// e. Isotropic inertia: each step is the rotation about the constant w by 2 atan(dt |w| / 2).
TEST(RigidRotation, IsotropicIsPlainRotation) {
  std::mt19937 g(7);
  const Vec3 inertia = Vec3::Constant(2e-4);
  Quat q = random_orientation(g);
  const Vec3 Lw = 1e-3 * random_vec(g), w = Lw / inertia.x();
  const double dt = 0.05 / w.norm();
  const Quat R(Eigen::AngleAxisd(2.0 * std::atan(0.5 * dt * w.norm()), w.normalized()));
  Quat q_ref = q;
  double dq = 0, dw = 0;
  int iters_max = 0;
  for (int s = 0; s < 1000; ++s) {
    iters_max = std::max(iters_max, euler_midpoint(q.conjugate() * Lw, inertia, dt).iterations);
    const Vec3 wr = rotate_free(q, Lw, inertia, dt);
    q_ref = (R * q_ref).normalized();
    dq = std::max(dq, q.angularDistance(q_ref));
    dw = std::max(dw, (wr - w).norm() / w.norm());
  }
  std::printf("[ rigid    ] isotropic: orientation error %.2e rad, spin error %.2e, iterations %d\n", dq, dw,
              iters_max);
  EXPECT_LE(dq, 1e-12);
  EXPECT_LE(dw, 1e-14);
  EXPECT_LE(iters_max, 2);
}

// The hot loops' scalar rotation (core/types.hpp) must give Eigen's q * v bit for bit: a pebble's
// position is the same whichever of the two a loop uses, so results do not depend on it.
TEST(RigidRotation, ScalarRotationIsEigensBitForBit) {
  std::mt19937_64 gen(20261222);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  long long differing = 0;
  for (int n = 0; n < 200000; ++n) {
    const dem::Quat q = dem::Quat(u(gen), u(gen), u(gen), u(gen)).normalized();
    const double scale = std::pow(10.0, 6.0 * u(gen));  // offsets from microns to metres and beyond
    const dem::Vec3 v(scale * u(gen), scale * u(gen), scale * u(gen));
    const dem::Vec3 eigen = q * v, scalar = dem::rotate_vector(q, v);
    for (int d = 0; d < 3; ++d) differing += std::memcmp(&eigen[d], &scalar[d], sizeof(double)) != 0;
  }
  EXPECT_EQ(differing, 0);
  // And it is a rotation (not a copy of the input): a quarter turn about z maps x to y.
  const dem::Vec3 y = dem::rotate_vector(dem::Quat(Eigen::AngleAxisd(M_PI / 2, dem::Vec3::UnitZ())), dem::Vec3::UnitX());
  EXPECT_NEAR(y.x(), 0.0, 1e-15);
  EXPECT_NEAR(y.y(), 1.0, 1e-15);
}
