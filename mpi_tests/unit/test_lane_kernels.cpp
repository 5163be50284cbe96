// The SIMD kernels against the scalar code they replace in the engine: the bond kernel
// (physics/bond_batch.hpp) against bond_law.hpp's update_bond with FrameRotation and the carried
// pair dashpot, the contact kernel (physics/contact_batch.hpp) against evaluate_touching for the
// spec's and the benchmark's law, the wall-bond kernel (the sleeper's sub-bonds) against the scalar
// step it replaced. Every output of every lane must be bit for bit the scalar
// result, whichever lane an entry lands in: that keeps engine results identical to the
// one-at-a-time loops and rank-count invariant. The same holds for the stones' free rotation
// (physics/rigid_rotation_lanes.hpp against rotate_free), and for the fixed-point conversion's
// 64-bit fast path against the 128-bit conversion (util/fixed_point.hpp), and for the breakage test
// and the strain energy in lanes against bond_failure and bond_strain_energy. And a BondList's split
// of a bond into its hot lane block, flags and record loses nothing.
#include <gtest/gtest.h>

#include "dem/neighbor/bond_list.hpp"
#include "dem/physics/bond_batch.hpp"
#include "dem/physics/bond_law.hpp"
#include "dem/physics/contact_batch.hpp"
#include "dem/physics/rigid_rotation.hpp"
#include "dem/physics/rigid_rotation_lanes.hpp"
#include "dem/util/fixed_point.hpp"

#include <cstddef>
#include <cstring>
#include <random>

using namespace dem;
using namespace dem::phys;

namespace {

struct Ends {
  Vec3 xa, xb, ca, cb, va, vb, wa, wb;
  double ra, rb, meff;
};

// The scalar step exactly as Simulation::bond_forces evaluated a sphere-sphere bond before the
// lanes existed (kept here as the reference).
struct ScalarOut {
  BondState s;
  Vec3 force, torque_a, torque_b, v_rel, damp;
  double power;
  bool touching;
};
ScalarOut scalar_step(const Ends& e, BondState s, double dt, const ContactLaw& law) {
  ScalarOut o{};
  const Vec3 d = e.xb - e.xa;
  const double reach = e.ra + e.rb;
  const double dist2 = d.squaredNorm();
  const double dist = std::sqrt(dist2);
  const Vec3 n = d * (1.0 / dist);
  const Vec3 xc = e.xa + (e.ra + 0.5 * (dist - reach)) * n;
  const Vec3 arm_a = xc - e.ca, arm_b = xc - e.cb;
  const Vec3 v_rel = (e.vb + e.wb.cross(arm_b)) - (e.va + e.wa.cross(arm_a));
  const FrameRotation rot(Vec3(s.normal_old[0], s.normal_old[1], s.normal_old[2]), n, (0.5 * dt * (e.wa + e.wb).dot(n)) * n);
  BondLoad load = update_bond(s, rot, n, v_rel * dt, (e.wb - e.wa) * dt);
  o.touching = dist2 < reach * reach;
  o.damp = Vec3::Zero();
  o.power = 0.0;
  if (!o.touching && (s.flags & kBondCarriesDashpot)) {
    double cn, cs;
    if (law.dashpot == DashpotForm::Ratio) {
      cn = 2.0 * law.beta_n * std::sqrt(e.meff * law.kn);
      cs = 2.0 * law.beta_s * std::sqrt(e.meff * law.ks);
    } else {
      cn = e.meff * law.gamma_n;
      cs = e.meff * law.gamma_s;
    }
    const double vn = v_rel.dot(n);
    const Vec3 vt = v_rel - vn * n;
    const Vec3 fd = -cn * vn * n - cs * vt;
    load.force_on_b += fd;
    o.damp = fd;
    o.power = cn * vn * vn + cs * vt.squaredNorm();
  }
  o.s = s;
  o.force = load.force_on_b;
  o.torque_a = arm_a.cross(load.force_on_b) + load.moment_on_b;
  o.torque_b = arm_b.cross(load.force_on_b) + load.moment_on_b;
  o.v_rel = v_rel;
  return o;
}

// Bits of a double, so that EXPECT_EQ compares representations (-0 against 0 aside, see below).
void same_bits(double got, double want, const char* what, int lane) {
  // The lanes add a +0 dashpot where the scalar code adds none: -0 may come out as +0. Any other
  // difference is a failure.
  if (got == 0.0 && want == 0.0) return;
  std::uint64_t g, w;
  std::memcpy(&g, &got, 8);
  std::memcpy(&w, &want, 8);
  EXPECT_EQ(g, w) << what << " lane " << lane << ": " << got << " vs " << want;
}
Vec3 vec3(const double* v) { return Vec3(v[0], v[1], v[2]); }
void same_bits3(const double (&got)[3][kBondLanes], int l, const Vec3& want, const char* what) {
  for (int d = 0; d < 3; ++d) same_bits(got[d][l], want[d], what, l);
}

// A bond state with random loads and stiffnesses whose stored normal is turned from n by a frame
// rotation of each kind the kernels branch on: tilt_case 0 flipped (the projection), 1 a large tilt
// (the division), 2-3 a small one (the series).
BondState random_bond_state(std::mt19937_64& rng, const Vec3& n, int tilt_case) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rv = [&](double s) { return Vec3(s * u(rng), s * u(rng), s * u(rng)); };
  BondState s{};
  const Vec3 n_old = tilt_case == 0 ? Vec3(-n + rv(0.2)).normalized()
                     : tilt_case == 1 ? Vec3(n + rv(0.05)).normalized()
                                      : Vec3(n + rv(1e-5)).normalized();
  for (int d = 0; d < 3; ++d) s.normal_old[d] = n_old[d];
  Vec3 fs = rv(10.0), mb = rv(0.1);
  fs -= fs.dot(n_old) * n_old;
  mb -= mb.dot(n_old) * n_old;
  s.fn = 5.0 * u(rng);
  s.mt = 0.01 * u(rng);
  for (int d = 0; d < 3; ++d) {
    s.fs[d] = fs[d];
    s.mb[d] = mb[d];
  }
  s.k_normal = 1e6 * (1.0 + u(rng));
  s.k_shear = 7e5 * (1.0 + u(rng));
  s.k_bend = 3.0 * (1.0 + u(rng));
  s.k_twist = 2.0 * (1.0 + u(rng));
  return s;
}

// Random bonds of every kind the kernel branches on: touching or gapped, carrying the dashpot or
// not, small and large frame rotations (the series and the division), spun fast and slowly, and
// a normal flipped by more than 120 degrees (the projection arm).
void check_random_batches(const ContactLaw& law, unsigned seed, bool spheres) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rv = [&](double s) { return Vec3(s * u(rng), s * u(rng), s * u(rng)); };
  const double dt = 2e-6;
  for (int batch = 0; batch < 200; ++batch) {
    BondLanes L{};
    BondHotLanes st{};
    Ends ends[kBondLanes];
    BondState states[kBondLanes];
    for (int l = 0; l < kBondLanes; ++l) {
      Ends& e = ends[l];
      e.ra = 0.01 + 0.02 * std::abs(u(rng));
      e.rb = 0.01 + 0.02 * std::abs(u(rng));
      const Vec3 n = rv(1.0).normalized();
      const double gap = 2e-4 * u(rng);  // overlap or gap, half the time each
      e.xa = rv(0.5);
      e.xb = e.xa + (e.ra + e.rb + gap) * n;
      // Spheres: the centroids are the centres and the kernel must not read L.ca, L.cb (left 0).
      e.ca = spheres ? e.xa : Vec3(e.xa + rv(0.003));
      e.cb = spheres ? e.xb : Vec3(e.xb + rv(0.003));
      e.va = rv(0.1);
      e.vb = rv(0.1);
      const double spin = (batch % 3 == 0) ? 2000.0 : 5.0;  // t above and below the series limit
      e.wa = rv(spin);
      e.wb = rv(spin);
      e.meff = 0.1 + std::abs(u(rng));
      BondState& s = states[l];
      s = random_bond_state(rng, n, (batch + l) % 4);
      s.flags = (l % 2) ? kBondCarriesDashpot : 0u;
      for (int d = 0; d < 3; ++d) {
        L.xa[d][l] = e.xa[d];
        L.xb[d][l] = e.xb[d];
        if (!spheres) {
          L.ca[d][l] = e.ca[d];
          L.cb[d][l] = e.cb[d];
        }
        L.va[d][l] = e.va[d];
        L.vb[d][l] = e.vb[d];
        L.wa[d][l] = e.wa[d];
        L.wb[d][l] = e.wb[d];
      }
      L.ra[l] = e.ra;
      L.rb[l] = e.rb;
      L.meff[l] = e.meff;
      st.load(l, s);
      L.carries[l] = (s.flags & kBondCarriesDashpot) ? 1.0 : 0.0;
    }
    step_bond_lanes(L, st, dt, law, spheres);
    for (int l = 0; l < kBondLanes; ++l) {
      const ScalarOut o = scalar_step(ends[l], states[l], dt, law);
      BondState got = states[l];
      st.store_advanced(l, got);
      same_bits(got.fn, o.s.fn, "fn", l);
      same_bits(got.mt, o.s.mt, "mt", l);
      for (int d = 0; d < 3; ++d) {
        same_bits(got.fs[d], o.s.fs[d], "fs", l);
        same_bits(got.mb[d], o.s.mb[d], "mb", l);
        same_bits(got.normal_old[d], o.s.normal_old[d], "normal", l);
      }
      same_bits3(L.force, l, o.force, "force");
      same_bits3(L.torque_a, l, o.torque_a, "torque_a");
      same_bits3(L.torque_b, l, o.torque_b, "torque_b");
      same_bits3(L.v_rel, l, o.v_rel, "v_rel");
      same_bits3(L.damp, l, o.damp, "damp");
      same_bits(L.damp_power[l], o.power, "damp_power", l);
      EXPECT_EQ(L.touching[l] != 0.0, o.touching) << "lane " << l;
    }
  }
}

}  // namespace

TEST(BondLanes, MatchScalarStepBitForBitMassProportionalDashpot) {
  ContactLaw law;
  law.dashpot = DashpotForm::MassProportional;
  law.gamma_n = 3000.0;
  law.gamma_s = 1500.0;
  check_random_batches(law, 7, false);
  check_random_batches(law, 8, true);
}

TEST(BondLanes, MatchScalarStepBitForBitRatioDashpot) {
  ContactLaw law;
  law.dashpot = DashpotForm::Ratio;
  law.beta_n = 0.3;
  law.beta_s = 0.2;
  law.kn = 1e6;
  law.ks = 7e5;
  check_random_batches(law, 11, false);
  check_random_batches(law, 12, true);
}

namespace {

// The wall-bond kernel against the scalar step GlueBonds::bond_forces took for a sphere-wall bond
// before it (update_bond with the FrameRotation from the stored normal, and the pair dashpot from
// phys::dashpot_coefficients), on random states: small, large and flipped frame rotations, slow and
// fast spins.
void check_wall_bond_batches(const ContactLaw& law, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rv = [&](double s) { return Vec3(s * u(rng), s * u(rng), s * u(rng)); };
  const double dt = 2e-6;
  for (int batch = 0; batch < 200; ++batch) {
    WallBondLanes L{};
    BondHotLanes st{};
    BondState states[kBondLanes];
    Vec3 ns[kBondLanes], vrs[kBondLanes], dths[kBondLanes], spins[kBondLanes];
    double meffs[kBondLanes];
    for (int l = 0; l < kBondLanes; ++l) {
      const Vec3 n = rv(1.0).normalized();
      const double spin = (batch % 3 == 0) ? 2000.0 : 5.0;  // t above and below the series limit
      const Vec3 w_sphere = rv(spin), w_wall = rv(0.1 * spin);
      ns[l] = n;
      vrs[l] = rv(0.1);
      dths[l] = (w_wall - w_sphere) * dt;
      spins[l] = (0.5 * dt * (w_sphere + w_wall).dot(n)) * n;
      meffs[l] = 0.1 + std::abs(u(rng));
      BondState& s = states[l];
      s = random_bond_state(rng, n, (batch + l) % 4);
      for (int d = 0; d < 3; ++d) {
        L.n[d][l] = n[d];
        L.v_rel[d][l] = vrs[l][d];
        L.dtheta[d][l] = dths[l][d];
        L.spin[d][l] = spins[l][d];
      }
      L.meff[l] = meffs[l];
      st.load(l, s);
    }
    step_wall_bond_lanes(L, st, dt, law);
    for (int l = 0; l < kBondLanes; ++l) {
      BondState want = states[l];
      const FrameRotation rot(Vec3(want.normal_old[0], want.normal_old[1], want.normal_old[2]), ns[l], spins[l]);
      const BondLoad load = update_bond(want, rot, ns[l], vrs[l] * dt, dths[l]);
      double cn, cs;
      dashpot_coefficients(law.dashpot, law, meffs[l], cn, cs);
      const double vn = vrs[l].dot(ns[l]);
      const Vec3 vt = vrs[l] - vn * ns[l];
      const Vec3 fd = -cn * vn * ns[l] - cs * vt;
      BondState got = states[l];
      st.store_advanced(l, got);
      same_bits(got.fn, want.fn, "fn", l);
      same_bits(got.mt, want.mt, "mt", l);
      for (int d = 0; d < 3; ++d) {
        same_bits(got.fs[d], want.fs[d], "fs", l);
        same_bits(got.mb[d], want.mb[d], "mb", l);
        same_bits(got.normal_old[d], want.normal_old[d], "normal", l);
      }
      same_bits3(L.force, l, load.force_on_b, "force");
      same_bits3(L.moment, l, load.moment_on_b, "moment");
      same_bits3(L.damp, l, fd, "damp");
      same_bits(L.damp_power[l], cn * vn * vn + cs * vt.squaredNorm(), "damp_power", l);
    }
  }
}

}  // namespace

TEST(WallBondLanes, MatchScalarStepBitForBitRatioDashpot) {
  ContactLaw law;
  law.dashpot = DashpotForm::Ratio;
  law.beta_n = 0.15;
  law.beta_s = 0.15;
  law.kn = 5e7;
  law.ks = 3.3e7;
  check_wall_bond_batches(law, 21);
}

TEST(WallBondLanes, MatchScalarStepBitForBitMassProportionalDashpot) {
  ContactLaw law;
  law.dashpot = DashpotForm::MassProportional;
  law.gamma_n = 3000.0;
  law.gamma_s = 1500.0;
  check_wall_bond_batches(law, 22);
}

namespace {

// Random touching pairs of every kind the contact kernel branches on: new and persisting contacts,
// slipping and sticking, small and large frame rotations, a flipped normal, slow and fast spins.
template <class Variant>
void check_contact_batches(const ContactLaw& law, unsigned seed, bool spheres) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rv = [&](double s) { return Vec3(s * u(rng), s * u(rng), s * u(rng)); };
  const double dt = 2e-6;
  int slipped = 0, stuck = 0;
  for (int batch = 0; batch < 200; ++batch) {
    ContactLanes L{};
    ContactEnd ea[kContactLanes], eb[kContactLanes];
    ContactHistory hist[kContactLanes];
    double mc[kContactLanes], dist2[kContactLanes];
    Vec3 dvec[kContactLanes];
    for (int l = 0; l < kContactLanes; ++l) {
      ContactEnd& a = ea[l];
      ContactEnd& b = eb[l];
      a.radius = 0.01 + 0.02 * std::abs(u(rng));
      b.radius = 0.01 + 0.02 * std::abs(u(rng));
      a.mass = b.mass = 1.0;
      const Vec3 n = rv(1.0).normalized();
      a.x = rv(0.5);
      b.x = a.x + (a.radius + b.radius - 1e-4 * (0.01 + std::abs(u(rng)))) * n;  // overlapping
      a.centroid = spheres ? a.x : Vec3(a.x + rv(0.003));
      b.centroid = spheres ? b.x : Vec3(b.x + rv(0.003));
      a.v = rv(0.1);
      b.v = rv(0.1);
      const double spin = (batch % 3 == 0) ? 2000.0 : 5.0;
      a.w = rv(spin);
      b.w = rv(spin);
      mc[l] = 0.1 + std::abs(u(rng));
      ContactHistory& h = hist[l];
      h = ContactHistory{};
      h.active = (l % 4 != 0) ? 1u : 0u;
      const int tilt_case = (batch + l) % 4;
      const Vec3 n_old = tilt_case == 0 ? Vec3(-n + rv(0.2)).normalized()
                         : tilt_case == 1 ? Vec3(n + rv(0.05)).normalized()
                                          : Vec3(n + rv(1e-5)).normalized();
      Vec3 fs = rv((batch % 2) ? 100.0 : 0.01);  // slips under the large shear, sticks under the small
      fs -= fs.dot(n_old) * n_old;
      const Vec3 fd = rv(0.5);
      for (int d = 0; d < 3; ++d) {
        h.shear[d] = fs[d];
        h.normal_old[d] = n_old[d];
        h.damp_force[d] = fd[d];
      }
      h.slip_energy = 1e-3;
      h.dashpot_energy = 2e-3;
      dvec[l] = b.x - a.x;
      dist2[l] = dvec[l].squaredNorm();
      for (int d = 0; d < 3; ++d) {
        L.d[d][l] = dvec[l][d];
        L.xa[d][l] = a.x[d];
        if (!spheres) L.ca[d][l] = a.centroid[d];
        L.cb[d][l] = b.centroid[d];
        L.va[d][l] = a.v[d];
        L.vb[d][l] = b.v[d];
        L.wa[d][l] = a.w[d];
        L.wb[d][l] = b.w[d];
        L.shear[d][l] = h.shear[d];
        L.n_old[d][l] = h.normal_old[d];
        L.damp[d][l] = h.damp_force[d];
      }
      L.dist2[l] = dist2[l];
      L.ra[l] = a.radius;
      L.rb[l] = b.radius;
      L.meff[l] = mc[l];
      L.active[l] = h.active ? 1.0 : 0.0;
    }
    step_contact_lanes<true, Variant>(L, law, dt, 1.0 / law.ks, spheres);
    for (int l = 0; l < kContactLanes; ++l) {
      ContactHistory h = hist[l];
      const double dist = std::sqrt(dist2[l]);
      const ContactResult res = evaluate_touching<true, Variant>(law, ea[l], eb[l], dvec[l] * (1.0 / dist),
                                                                 (ea[l].radius + eb[l].radius) - dist, mc[l], dt, h);
      same_bits3(L.force, l, res.force_on_b, "force");
      same_bits3(L.torque_a, l, res.torque_on_a, "torque_a");
      same_bits3(L.torque_b, l, res.torque_on_b, "torque_b");
      same_bits3(L.shear, l, vec3(h.shear), "shear");
      same_bits3(L.n_old, l, vec3(h.normal_old), "normal");
      same_bits3(L.damp, l, vec3(h.damp_force), "damp_force");
      same_bits(L.fn[l], h.fn, "fn", l);
      same_bits(L.d_slip[l], res.d_slip, "d_slip", l);
      same_bits(L.d_dashpot[l], res.d_dashpot, "d_dashpot", l);
      (res.d_slip != 0.0 ? slipped : stuck)++;
    }
  }
  // Both sides of the Coulomb branch were exercised.
  EXPECT_GT(slipped, 100);
  EXPECT_GT(stuck, 100);
}

ContactLaw test_law() {
  ContactLaw law;
  law.kn = 1e6;
  law.ks = 7e5;
  law.friction = 0.6;
  law.beta_n = 0.3;
  law.beta_s = 0.2;
  law.gamma_n = 3000.0;
  law.gamma_s = 1500.0;
  return law;
}

}  // namespace

TEST(ContactLanes, MatchEvaluateTouchingBitForBitSpecLaw) {
  check_contact_batches<SpecVariant>(test_law(), 3, false);
  check_contact_batches<SpecVariant>(test_law(), 4, true);
}

TEST(ContactLanes, MatchEvaluateTouchingBitForBitBenchmarkLaw) {
  check_contact_batches<BenchVariant>(test_law(), 5, false);
  check_contact_batches<BenchVariant>(test_law(), 6, true);
}

TEST(BreakageLanes, MatchScalarStrainEnergyAndFailureTestBitForBit) {
  // The bond loop books a failing bond's strain energy from before the step and tests breakage in
  // lanes (strain_energy_lanes, failing_lanes), then lets only the lanes that fail take the scalar
  // bond_failure: a lane must give bond_strain_energy's bits, and fail exactly where bond_failure
  // does. Loads are scaled so that about half the bonds fail, by tension or by shear, with sections
  // of zero inertia and polar moment (D -> 0) and zero stiffness terms included.
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.0, 1.0);
  BondStrength strength;
  strength.tensile = 2e5;
  strength.cohesion = 1.5e5;
  strength.friction_angle = 0.4;
  strength.moment_factor = 0.8;
  const double tan_phi = std::tan(strength.friction_angle);
  int fails_tension = 0, fails_shear = 0, holds = 0;
  for (int batch = 0; batch < 2000; ++batch) {
    BondHotLanes st{};
    BondState want[kBondLanes];
    for (int l = 0; l < kBondLanes; ++l) {
      BondState& s = want[l];
      s = random_bond_state(rng, Vec3(0.0, 0.0, 1.0), (batch + l) % 4);
      s.radius = 1e-3 * (1.0 + pos(rng));
      s.area = M_PI * s.radius * s.radius;
      s.inertia = (batch + l) % 7 == 0 ? 0.0 : 0.25 * M_PI * std::pow(s.radius, 4);
      s.polar = (batch + l) % 5 == 0 ? 0.0 : 2.0 * s.inertia;
      if ((batch + l) % 11 == 0) s.k_bend = 0.0;
      if ((batch + l) % 13 == 0) s.k_twist = 0.0;
      const double scale = std::pow(10.0, 2.0 * u(rng));  // stresses from 1/100 to 100x the strengths' scale
      s.fn = scale * 0.5 * strength.tensile * s.area * u(rng);
      for (int d = 0; d < 3; ++d) s.fs[d] *= scale * 0.05 * strength.cohesion * s.area;
      for (int d = 0; d < 3; ++d) s.mb[d] *= scale * 1e-4;
      s.mt *= scale * 1e-2;
      st.load(l, s);
    }
    double energy[kBondLanes];
    lanes::store(energy, strain_energy_lanes(st));
    const auto fails = failing_lanes(st, strength, tan_phi);
    for (int l = 0; l < kBondLanes; ++l) {
      const double e = bond_strain_energy(want[l]);
      EXPECT_EQ(std::memcmp(&energy[l], &e, sizeof e), 0) << "batch " << batch << " lane " << l << ": " << energy[l] << " vs " << e;
      const BondFailure f = bond_failure(want[l], strength);
      EXPECT_EQ(fails[l] != 0, f != BondFailure::None) << "batch " << batch << " lane " << l;
      (f == BondFailure::Tension ? fails_tension : f == BondFailure::Shear ? fails_shear : holds)++;
    }
  }
  // The cases are all there: a test that never fails a bond, or fails them all, proves nothing.
  EXPECT_GT(fails_tension, 1000);
  EXPECT_GT(fails_shear, 1000);
  EXPECT_GT(holds, 1000);
}

TEST(BondList, KeepsEveryFieldOfEveryBondAcrossItsParts) {
  // A BondList splits a bond into a hot lane block, a flags word and a record (bond_list.hpp):
  // bond(k) must give back, bit for bit, every field set_bond(k) was given, and a short last block
  // must be padded with its first lane (the loop evaluates whole blocks).
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::size_t n = 2 * kBondLanes + 5;  // two full blocks and a short one
  nbr::BondList list;
  list.resize(n);
  EXPECT_EQ(list.blocks(), 3u);
  std::vector<BondState> want(n);
  for (std::size_t k = 0; k < n; ++k) {
    BondState& s = want[k];
    s.type = (int)(k % 4);
    s.flags = (std::uint32_t)(rng() & 7u);
    double* first = &s.fn;
    double* last = &s.dashpot_energy;
    for (double* p = first; p <= last; ++p) *p = u(rng);  // every double field, hot and cold
    list.set_bond(k, s);
  }
  list.pad_last_block();
  const std::size_t bytes = offsetof(BondState, dashpot_energy) + sizeof(double);  // no padding before
  for (std::size_t k = 0; k < n; ++k) {
    const BondState got = list.bond(k);
    EXPECT_EQ(std::memcmp(&got, &want[k], bytes), 0) << "bond " << k;
    EXPECT_EQ(list.broken(k), (want[k].flags & kBondBroken) != 0) << "bond " << k;
  }
  const BondHotLanes& tail = list.hot_blocks()[2];
  for (int l = (int)(n % kBondLanes); l < kBondLanes; ++l) {
    EXPECT_EQ(tail.fn[l], tail.fn[0]) << "padding lane " << l;
    EXPECT_EQ(tail.k_twist[l], tail.k_twist[0]) << "padding lane " << l;
    EXPECT_EQ(tail.dashpot_energy[l], tail.dashpot_energy[0]) << "padding lane " << l;
  }
}

// Eight random stones per batch, spins from still to fast enough that the lanes need different
// numbers of fixed-point passes, inertia ratios up to 10, zero momentum (a fixed stone) included:
// every lane's orientation and spin must be rotate_free's bits.
TEST(RotationLanes, MatchRotateFreeBitForBit) {
  std::mt19937_64 rng(20261223);
  std::uniform_real_distribution<double> u(-1.0, 1.0), lg(-9.0, 1.0), ratio(1.0, 10.0), step(-7.0, -4.0);
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  long long lanes_checked = 0, passes_differ = 0;
  for (int batch = 0; batch < 20000; ++batch) {
    const double dt = std::pow(10.0, step(rng));
    RotationLanes B{};
    Quat q[kRotationLanes];
    Vec3 L[kRotationLanes], I[kRotationLanes];
    int passes_min = 99, passes_max = 0;
    for (int l = 0; l < kRotationLanes; ++l) {
      q[l] = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
      const double i0 = std::pow(10.0, lg(rng)) * 1e-3;
      I[l] = Vec3(i0, i0 * ratio(rng), i0 * ratio(rng));
      // |w| up to ~1e4 rad/s at the largest dt: up to dozens of passes; one lane in 16 at rest.
      const double spin = (rng() % 16 == 0) ? 0.0 : std::pow(10.0, 6.0 * (u(rng) + 1.0) - 8.0) / dt;
      L[l] = (spin * I[l].x()) * Vec3(u(rng), u(rng), u(rng));
      for (int d = 0; d < 4; ++d) B.q[d][l] = q[l].coeffs()[d];
      for (int d = 0; d < 3; ++d) {
        B.L[d][l] = L[l][d];
        B.inertia[d][l] = I[l][d];
      }
      const int passes = euler_midpoint(rotate_vector(q[l].conjugate(), L[l]), I[l], dt).iterations;
      passes_min = std::min(passes_min, passes);
      passes_max = std::max(passes_max, passes);
    }
    passes_differ += passes_min != passes_max;
    rotate_free_lanes(B, dt);
    for (int l = 0; l < kRotationLanes; ++l) {
      Quat qs = q[l];
      const Vec3 w = rotate_free(qs, L[l], I[l], dt);
      for (int d = 0; d < 4; ++d) ASSERT_TRUE(same(B.q[d][l], qs.coeffs()[d])) << "batch " << batch << " lane " << l << " q[" << d << "]";
      for (int d = 0; d < 3; ++d) ASSERT_TRUE(same(B.w[d][l], w[d])) << "batch " << batch << " lane " << l << " w[" << d << "]";
      ++lanes_checked;
    }
  }
  EXPECT_EQ(lanes_checked, 20000LL * kRotationLanes);
  EXPECT_GT(passes_differ, 1000) << "the batches must mix lanes that converge at different passes";
}

// Spheres' orientations: spins from still (one lane in eight, one component at a time zero too)
// to a quarter turn per step, unnormalised and tiny q as round-off leaves them, time steps over three
// decades: every lane must be advance_sphere_orientation's bits (the integrator's spheres go
// through the lanes only).
TEST(SphereOrientationLanes, MatchAdvanceSphereOrientationBitForBit) {
  std::mt19937_64 rng(20261224);
  std::uniform_real_distribution<double> u(-1.0, 1.0), lg(-6.0, 4.0), step(-7.0, -4.0);
  auto same = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  long long lanes_checked = 0, still = 0, changed = 0;
  for (int batch = 0; batch < 20000; ++batch) {
    const double dt = std::pow(10.0, step(rng));
    SphereOrientationLanes B{};
    Quat q[kRotationLanes];
    Vec3 w[kRotationLanes];
    for (int l = 0; l < kRotationLanes; ++l) {
      const double scale = (rng() % 16 == 0) ? 1e-200 : 1.0 + 1e-9 * u(rng);
      q[l] = Quat(u(rng), u(rng), u(rng), u(rng)).normalized();
      q[l].coeffs() *= scale;
      const double spin = std::pow(10.0, lg(rng));
      w[l] = spin * Vec3(u(rng), u(rng), u(rng));
      if (rng() % 8 == 0) w[l] = Vec3::Zero();
      if (rng() % 8 == 0) w[l][rng() % 3] = 0.0;
      for (int d = 0; d < 4; ++d) B.q[d][l] = q[l].coeffs()[d];
      for (int d = 0; d < 3; ++d) B.w[d][l] = w[l][d];
    }
    advance_sphere_orientation_lanes(B, dt);
    for (int l = 0; l < kRotationLanes; ++l) {
      Quat qs = q[l];
      advance_sphere_orientation(qs, w[l], dt);
      for (int d = 0; d < 4; ++d) ASSERT_TRUE(same(B.q[d][l], qs.coeffs()[d])) << "batch " << batch << " lane " << l << " q[" << d << "]";
      still += w[l].squaredNorm() == 0.0;
      changed += !same(qs.coeffs()[0], q[l].coeffs()[0]);
      ++lanes_checked;
    }
  }
  EXPECT_EQ(lanes_checked, 20000LL * kRotationLanes);
  EXPECT_GT(still, 10000) << "still spheres must be exercised";
  EXPECT_GT(changed, 100000) << "the orientations must change";
}

// Forces, torques, energies and areas of every magnitude, both signs, and the edges of the fast
// path (+-2^63 and the doubles next to them): the same integer as the 128-bit conversion.
TEST(FixedPoint, FastTruncationIsThe128BitConversion) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mant(-1.0, 1.0), expo(-30.0, 30.0);
  std::vector<double> ys = {0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 0x1p62, -0x1p62, std::nextafter(0x1p63, 0.0),
                            std::nextafter(-0x1p63, 0.0), 0x1p63, -0x1p63, 0x1p64, -0x1p100, 0x1p126};
  for (int k = 0; k < 1000000; ++k) ys.push_back(mant(rng) * std::pow(10.0, expo(rng)) * kFixedScale);
  long long wide = 0;
  for (double y : ys) {
    ASSERT_TRUE(truncate_to_fixed(y) == (Fixed128)y) << "y = " << y;
    wide += !(y > -0x1p63 && y < 0x1p63);
  }
  EXPECT_GT(wide, 1000) << "the 128-bit branch must be exercised too";
}
