#pragma once
// The test harness of the parallel-bond tests (test_bond_law, test_bond_breakage): a tiny rigid-sphere
// velocity-Verlet integrator with the engine's form (half kick, drift, forces from the half-step
// velocities and the post-drift geometry, spec §0, half kick), the spec's glue constants and
// closed-form helpers.
#include <gtest/gtest.h>

#include "dem/physics/bond_geometry.hpp"
#include "dem/physics/bond_law.hpp"

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

namespace dem::test::bond_harness {

using namespace dem;
using namespace dem::phys;


inline const double mm = 1e-3;
inline const double kR = 20 * mm;      // sphere radius
inline const double kRho = 2650.0;     // ballast density
inline const double kD = 0.9 * mm;     // critical bonding size
inline const double kE = 39e6;         // E*
inline const double kEta = 1.5;        // kbar_n / kbar_s
inline double sphere_mass(double r) { return 4.0 / 3.0 * M_PI * r * r * r * kRho; }

inline void near_rel(double got, double want, double tol, const std::string& what) {
  EXPECT_NEAR(got / want, 1.0, tol) << what << ": got " << got << ", want " << want;
}
inline bool finite3(const double* v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }
inline Vec3 vec(const double* v) { return Vec3(v[0], v[1], v[2]); }

// ---------------------------------------------------------------------------------------------
// The harness.
struct Sphere {
  Vec3 x = Vec3::Zero(), v = Vec3::Zero(), w = Vec3::Zero();
  double m = 1.0, I = 1.0, R = kR;
  bool fixed = false;      // never moves
  bool kinematic = false;  // v, w set by Harness::prescribe, not by forces
  Vec3 f_app = Vec3::Zero(), t_app = Vec3::Zero();
  Vec3 f = Vec3::Zero(), t = Vec3::Zero();  // total force / torque of the last evaluation
  Vec3 rot = Vec3::Zero();                  // integrated rotation sum(w dt) (small-angle measure)
};

struct Bond {
  int a, b;
  BondState s;
  double contact_kn = 0.0;  // optional linear normal spring k_n * overlap (compression only)
  Vec3 n = Vec3::Zero(), xc = Vec3::Zero();
  BondLoad load{Vec3::Zero(), Vec3::Zero()};
};

struct Harness {
  std::vector<Sphere> sp;
  std::vector<Bond> bonds;
  double dt = 1e-6;
  double c_v = 0.0, c_w = 0.0;  // dynamic-relaxation damping rates [1/s]: force -c_v m v, torque -c_w I w
  double time = 0.0;
  std::function<void(Harness&)> prescribe;  // sets v, w of kinematic spheres (mid-step, pre-drift)
  std::function<void(Harness&)> post_drift; // optional: overrides kinematic positions and v, w after the drift

  int add_sphere(const Vec3& x, double R, double m = -1.0) {
    Sphere s;
    s.x = x;
    s.R = R;
    s.m = m > 0 ? m : sphere_mass(R);
    s.I = 0.4 * s.m * R * R;
    sp.push_back(s);
    return (int)sp.size() - 1;
  }
  double gap(int a, int b) const { return (sp[b].x - sp[a].x).norm() - sp[a].R - sp[b].R; }
  Vec3 normal(int a, int b) const { return (sp[b].x - sp[a].x).normalized(); }
  /// Bond (a, b) at rest with the present geometry.
  Bond& add_bond(int a, int b, const BondGeometry& g) {
    Bond bd;
    bd.a = a;
    bd.b = b;
    bd.n = normal(a, b);
    bd.s = make_bond(g, bd.n, gap(a, b), Vec3::Zero());
    bonds.push_back(bd);
    return bonds.back();
  }
  bool moves(const Sphere& s) const { return !s.fixed && !s.kinematic; }

  /// Forces and torques. update = false only for the start (present state, no increment).
  void forces(bool update) {
    for (Sphere& s : sp) {
      s.f = s.f_app - c_v * s.m * s.v;
      s.t = s.t_app - c_w * s.I * s.w;
    }
    for (Bond& bd : bonds) {
      Sphere& A = sp[bd.a];
      Sphere& B = sp[bd.b];
      const Vec3 d = B.x - A.x;
      const double dist = d.norm();
      const Vec3 n = d / dist;
      const double g = dist - A.R - B.R;
      const Vec3 xc = A.x + (A.R + 0.5 * g) * n;
      bd.n = n;
      bd.xc = xc;
      Vec3 F = Vec3::Zero(), M = Vec3::Zero();
      if (!bd.s.broken()) {
        if (update) {
          const Vec3 vrel = (B.v + B.w.cross(xc - B.x)) - (A.v + A.w.cross(xc - A.x));
          const Vec3 du = vrel * dt;
          const Vec3 dth = (B.w - A.w) * dt;
          const Vec3 wbar_dt = (dt * 0.5 * (A.w + B.w).dot(n)) * n;
          bd.load = update_bond(bd.s, n, du, dth, wbar_dt);
        } else {
          bd.load = bond_load(bd.s);
        }
        F = bd.load.force_on_b;
        M = bd.load.moment_on_b;
      }
      if (bd.contact_kn > 0.0 && g < 0.0) F += bd.contact_kn * (-g) * n;  // pushes B away from A
      B.f += F;
      A.f -= F;
      B.t += (xc - B.x).cross(F) + M;
      A.t += (xc - A.x).cross(-F) - M;
    }
  }
  void init() { forces(false); }
  void kick() {
    for (Sphere& s : sp)
      if (moves(s)) {
        s.v += (0.5 * dt / s.m) * s.f;
        s.w += (0.5 * dt / s.I) * s.t;
      }
  }
  void step() {
    kick();
    if (prescribe) prescribe(*this);
    for (Sphere& s : sp) {
      if (s.fixed) {
        s.v.setZero();
        s.w.setZero();
        continue;
      }
      s.x += dt * s.v;
      s.rot += dt * s.w;
    }
    if (post_drift) post_drift(*this);
    forces(true);
    kick();
    time += dt;
  }
  void run(long n) {
    for (long k = 0; k < n; ++k) step();
  }
  double kinetic() const {
    double e = 0.0;
    for (const Sphere& s : sp)
      if (moves(s)) e += 0.5 * s.m * s.v.squaredNorm() + 0.5 * s.I * s.w.squaredNorm();
    return e;
  }
  double bond_energy() const {
    double e = 0.0;
    for (const Bond& bd : bonds) e += bond_strain_energy(bd.s);
    return e;
  }
};

/// Unit vector perpendicular to n.
inline Vec3 perp(const Vec3& n) {
  Vec3 e = Vec3::UnitZ() - Vec3::UnitZ().dot(n) * n;
  if (e.norm() < 1e-3) e = Vec3::UnitX() - Vec3::UnitX().dot(n) * n;
  return e.normalized();
}

/// Period from upward and downward zero crossings of a sampled signal (linear interpolation).
inline double period_from_crossings(const std::vector<double>& t, const std::vector<double>& y, int* count = nullptr) {
  std::vector<double> tc;
  for (std::size_t k = 1; k < y.size(); ++k)
    if ((y[k - 1] < 0.0) != (y[k] < 0.0)) tc.push_back(t[k - 1] + (t[k] - t[k - 1]) * y[k - 1] / (y[k - 1] - y[k]));
  if (count) *count = (int)tc.size();
  if (tc.size() < 3) return 0.0;
  return 2.0 * (tc.back() - tc.front()) / double(tc.size() - 1);
}

/// Velocity Verlet's own period of a linear oscillator at omega dt (it samples a sinusoid exactly).
inline double verlet_period(double omega, double dt) { return 2.0 * M_PI / ((2.0 / dt) * std::asin(0.5 * omega * dt)); }

inline const Vec3 kN = Vec3(1.0, 2.0, 2.0) / 3.0;  // a generic bond direction

/// Two equal spheres touching along kN (g = 0) with the revised BB-C bond of spec §4.
inline Harness touching_pair(BondGeometry* geo_out = nullptr) {
  Harness h;
  h.add_sphere(Vec3(0.01, -0.02, 0.03), kR);
  h.add_sphere(Vec3(0.01, -0.02, 0.03) + 2 * kR * kN, kR);
  const BondGeometry g = bond_geometry(kR, kR, 0.0, kD, kE, kEta, false);
  h.add_bond(0, 1, g);
  if (geo_out) *geo_out = g;
  return h;
}


}  // namespace dem::test::bond_harness
