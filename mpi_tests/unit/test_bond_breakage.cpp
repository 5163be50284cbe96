// Parallel-bond kernel (bond_law.hpp, physics spec §2, §4.3, §9), driven by the harness of
// bond_harness.hpp: T11 breakage, the breakage criterion's algebra, T8 energy conservation of a
// bonded tetrahedron and the tiny-glue limit, each against a closed form.
#include "bond_harness.hpp"

using namespace dem;
using namespace dem::phys;
using namespace dem::test::bond_harness;

// T11: breakage under monotonic pull, pure bending and pure twist.
namespace {
struct BreakRun {
  double value_at_break = 0.0, increment = 0.0, energy_before = 0.0, released = 0.0;
  BondFailure mode = BondFailure::None;
  int step = -1;
};
// A fixed, B kinematic with velocity/spin set by `motion`; `measure` returns the loaded quantity.
BreakRun run_to_break(const BondGeometry& g, const BondStrength& st, const std::function<void(Harness&)>& motion,
                      const std::function<double(const BondState&)>& measure, BondState* state_after = nullptr) {
  Harness h;
  h.add_sphere(Vec3::Zero(), kR);
  h.add_sphere(2 * kR * kN, kR);
  h.add_bond(0, 1, g);
  h.sp[0].fixed = true;
  h.sp[1].kinematic = true;
  h.dt = 1e-6;
  h.prescribe = motion;
  h.init();
  BreakRun out;
  double prev = 0.0;
  for (int k = 0; k < 100000; ++k) {
    h.step();
    BondState& s = h.bonds[0].s;
    const BondFailure f = bond_failure(s, st);
    if (f != BondFailure::None) {
      out.mode = f;
      out.step = k;
      out.value_at_break = measure(s);
      out.increment = out.value_at_break - prev;
      out.energy_before = bond_strain_energy(s);
      out.released = break_bond(s);
      if (state_after) *state_after = s;
      return out;
    }
    prev = measure(s);
  }
  return out;
}
}  // namespace

TEST(BondLaw, T11Breakage) {
  // Classic geometry here (r = lambda R, kbar_n = Ebar/2R) so the limits are simple closed forms.
  // Low strengths against a stiff glue keep the angles at break ~1e-5 rad, so the pure-bending
  // run stays free of geometric second-order normal and shear forces.
  const double lambda = 0.3, Ebar = 1e11;
  const BondGeometry g = classic_bond_geometry(kR, kR, 0.0, kD, lambda, Ebar, 1.5, false);
  const double rb = lambda * kR, A = M_PI * rb * rb, I = M_PI * std::pow(rb, 4) / 4, J = 2 * I;
  BondStrength st;
  st.tensile = 1.0e5;
  st.cohesion = 0.8e5;
  st.friction_angle = 0.0;
  ASSERT_TRUE(st.breakable());
  const Vec3 e = perp(kN);
  const double steps_to_break = 500.5;  // not an integer: no tie at the threshold
  const double dt = 1e-6;

  {  // Monotonic pull at constant opening velocity: break at F_n = sigma_c A.
    const double Fc = st.tensile * A;
    const double v = Fc / g.Kn() / (steps_to_break * dt);
    BondState after;
    const BreakRun r = run_to_break(
        g, st, [&](Harness& h) { h.sp[1].v = v * kN; }, [](const BondState& s) { return s.fn; }, &after);
    ASSERT_EQ(r.mode, BondFailure::Tension);
    EXPECT_GE(r.value_at_break, Fc);
    EXPECT_LT(r.value_at_break - r.increment, Fc);
    near_rel(r.increment, g.Kn() * v * dt, 1e-6, "tension increment");
    EXPECT_EQ(r.step, 500);  // the 501st step (F_n = 501/500.5 sigma_c A)
    // Energy: 1/2 F_n^2/(kbar_n A) for a pure axial state; break_bond releases it and zeroes the state.
    near_rel(r.energy_before, 0.5 * r.value_at_break * r.value_at_break / (g.kn * A), 1e-9, "axial strain energy");
    EXPECT_DOUBLE_EQ(r.released, r.energy_before);
    EXPECT_TRUE(after.broken());
    EXPECT_EQ(after.fn, 0.0);
    EXPECT_EQ(after.mt, 0.0);
    EXPECT_EQ(vec(after.fs).norm(), 0.0);
    EXPECT_EQ(vec(after.mb).norm(), 0.0);
    EXPECT_EQ(bond_strain_energy(after), 0.0);
    EXPECT_TRUE(bond_failure(after, st) == BondFailure::None);
  }
  {  // Pure bending: B turns about x_c (no shear), break at |M_b| = sigma_c I / r.
    const double Mc = st.tensile * I / rb;
    const double w = Mc / g.Kbend() / (steps_to_break * dt);
    const Vec3 xc = kR * kN;
    BondState after;
    const BreakRun r = run_to_break(
        g, st,
        [&](Harness& h) {
          h.sp[1].w = w * e;
          h.sp[1].v = (w * e).cross(h.sp[1].x - xc);
        },
        [](const BondState& s) { return vec(s.mb).norm(); }, &after);
    ASSERT_EQ(r.mode, BondFailure::Tension);
    EXPECT_GE(r.value_at_break, Mc);
    EXPECT_LT(r.value_at_break - r.increment, Mc);
    near_rel(r.increment, g.Kbend() * w * dt, 1e-6, "bending increment");
    near_rel(r.released, 0.5 * r.value_at_break * r.value_at_break / g.Kbend(), 1e-6, "bending energy");
    EXPECT_TRUE(after.broken());
    EXPECT_EQ(vec(after.mb).norm(), 0.0);
    EXPECT_EQ(vec(after.fs).norm(), 0.0);
    EXPECT_EQ(after.fn, 0.0);
    EXPECT_EQ(bond_load(after).moment_on_b.norm(), 0.0);
  }
  {  // Pure twist: break in shear at |M_t| = tau_c J / r (c = tau_c, phi = 0).
    const double Mc = st.cohesion * J / rb;
    const double w = Mc / g.Ktwist() / (steps_to_break * dt);
    BondState after;
    const BreakRun r = run_to_break(
        g, st, [&](Harness& h) { h.sp[1].w = w * kN; }, [](const BondState& s) { return std::abs(s.mt); }, &after);
    ASSERT_EQ(r.mode, BondFailure::Shear);
    EXPECT_GE(r.value_at_break, Mc);
    EXPECT_LT(r.value_at_break - r.increment, Mc);
    near_rel(r.increment, g.Ktwist() * w * dt, 1e-6, "twist increment");
    near_rel(r.released, 0.5 * r.value_at_break * r.value_at_break / g.Ktwist(), 1e-6, "twist energy");
    EXPECT_TRUE(after.broken());
    EXPECT_EQ(after.mt, 0.0);
    EXPECT_EQ(bond_strain_energy(after), 0.0);
  }
  // Unbreakable by default (A19).
  EXPECT_FALSE(BondStrength{}.breakable());
}

TEST(BondLaw, BreakageCriterionAlgebra) {
  // Direct states: sigma = F_n/A + beta |M_b| r/I, tau = |F_s|/A + beta |M_t| r/J, shear strength
  // c - (F_n/A) tan(phi) (spec §2.4).
  const BondGeometry g = classic_bond_geometry(kR, kR, 0.0, kD, 0.5, 1e8, 1.5, false);
  BondState s = make_bond(g, kN, 0.0, Vec3::Zero());
  const double A = g.area, r = g.radius, I = g.inertia, J = g.polar;
  s.fn = 1e6 * A;
  s.mb[0] = 2e6 * I / r;  // any in-plane orientation: only |M_b| enters
  s.fs[1] = 0.5e6 * A;
  s.mt = 0.25e6 * J / r;
  BondStress x = bond_stress(s, 1.0);
  near_rel(x.sigma, 3e6, 1e-12, "sigma");
  near_rel(x.tau, 0.75e6, 1e-12, "tau");
  x = bond_stress(s, 0.5);
  near_rel(x.sigma, 2e6, 1e-12, "sigma, beta 0.5");
  near_rel(x.tau, 0.625e6, 1e-12, "tau, beta 0.5");
  BondStrength st;
  st.tensile = 3.0001e6;
  st.cohesion = 1.0e6;
  st.friction_angle = 0.0;
  EXPECT_EQ(bond_failure(s, st), BondFailure::None);
  st.tensile = 2.9999e6;
  EXPECT_EQ(bond_failure(s, st), BondFailure::Tension);
  // Tension lowers the shear strength: c - sigma_0 tan(phi) with sigma_0 = +1 MPa, phi = 30 deg.
  st.tensile = 1e9;
  st.friction_angle = M_PI / 6;
  const double t30 = std::tan(M_PI / 6);
  st.cohesion = 0.75e6 + 1e6 * t30 - 1.0;  // strength just below tau = 0.75 MPa
  EXPECT_EQ(bond_failure(s, st), BondFailure::Shear);
  st.cohesion = 0.75e6 + 1e6 * t30 + 1.0;  // just above: holds
  EXPECT_EQ(bond_failure(s, st), BondFailure::None);
  // In compression (sigma_0 = -1 MPa) the shear strength rises: c = 0.5 MPa < tau holds with phi,
  // fails without it.
  s.fn = -1e6 * A;
  st.cohesion = 0.5e6;
  EXPECT_EQ(bond_failure(s, st), BondFailure::None);
  st.friction_angle = 0.0;
  EXPECT_EQ(bond_failure(s, st), BondFailure::Shear);
}

TEST(BondLaw, T8EnergyConservationTetrahedron) {
  // Four spheres on a regular tetrahedron, all six pairs bonded, no dissipation.
  const BondGeometry g = bond_geometry(kR, kR, 0.0, kD, kE, kEta, false);
  Harness h;
  const double a = 2 * kR;
  const Vec3 base(0.03, -0.01, 0.02);
  const Vec3 v[4] = {Vec3(0, 0, 0), Vec3(a, 0, 0), Vec3(0.5 * a, std::sqrt(3.0) / 2 * a, 0),
                     Vec3(0.5 * a, std::sqrt(3.0) / 6 * a, std::sqrt(2.0 / 3.0) * a)};
  for (const Vec3& p : v) h.add_sphere(base + p, kR);
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      ASSERT_NEAR(h.gap(i, j), 0.0, 1e-15);
      h.add_bond(i, j, g);
    }
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (Sphere& s : h.sp) {
    s.v = 1e-3 * Vec3(U(rng), U(rng), U(rng));
    s.w = 5e-2 * Vec3(U(rng), U(rng), U(rng));
  }
  const double m = h.sp[0].m;
  h.dt = 0.1 * std::sqrt(m / std::max(g.Kn(), g.Ks()));
  h.init();
  const int N = 100000, W = N / 100;
  double first = 0.0, last = 0.0, emax = 0.0, emin = 1e300;
  for (int k = 0; k < N; ++k) {
    h.step();
    const double E = h.kinetic() + h.bond_energy();
    if (k < W) first += E / W;
    if (k >= N - W) last += E / W;
    emax = std::max(emax, E);
    emin = std::min(emin, E);
  }
  ASSERT_TRUE(std::isfinite(last));
  EXPECT_GT(h.bond_energy(), 1e-3 * last);  // the bonds really are loaded
  EXPECT_LT(std::abs(last - first) / first, 1e-4) << "first " << first << " last " << last;
  EXPECT_LT((emax - emin) / first, 0.05);  // Verlet fluctuation only
}

TEST(BondLaw, TinyGlue) {
  // Revised BB-C with D = 1 nm (spec §4.2): K_n -> 4 pi E* R*, bending and twisting vanish (they
  // scale as D: kbar_n I = (2E/D) pi (2 R* D)^2/4 = 2 pi E R*^2 D), no NaN anywhere.
  const double R1 = 20 * mm, R2 = 15 * mm, Rs = R1 * R2 / (R1 + R2), Dt = 1e-9;
  const BondGeometry ref = bond_geometry(R1, R2, 0.0, kD, kE, kEta, false);
  for (double gap : {0.0, -0.2 * mm, 0.5e-9}) {
    SCOPED_TRACE("gap = " + std::to_string(gap));
    const BondGeometry g = bond_geometry(R1, R2, gap, Dt, kE, kEta, false);
    for (double x : {g.area, g.radius, g.length, g.kn, g.ks, g.inertia, g.polar, g.sub_offset, g.Kn(), g.Ks(),
                     g.Kbend(), g.Ktwist()})
      EXPECT_TRUE(std::isfinite(x));
    EXPECT_GT(g.area, 0.0);
    EXPECT_LT(g.Kbend(), 2e-6 * ref.Kbend());  // ~D/0.9 mm = 1.1e-6 of the D = 0.9 mm value
    EXPECT_LT(g.Ktwist(), 2e-6 * ref.Ktwist());
    BondState s = make_bond(g, kN, gap, Vec3::Zero());
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    Vec3 n = kN;
    for (int k = 0; k < 100; ++k) {
      const Vec3 w = 1e-3 * Vec3(U(rng), U(rng), U(rng));
      const Vec3 n_new = (n + w.cross(n)).normalized();
      const BondLoad L = update_bond(s, n_new, 1e-10 * Vec3(U(rng), U(rng), U(rng)), 1e-4 * w, (0.5e-4 * w.dot(n_new)) * n_new);
      n = n_new;
      ASSERT_TRUE(L.force_on_b.allFinite() && L.moment_on_b.allFinite()) << "step " << k;
    }
    EXPECT_TRUE(std::isfinite(s.fn) && std::isfinite(s.mt) && finite3(s.fs) && finite3(s.mb));
    EXPECT_TRUE(std::isfinite(bond_strain_energy(s)));
    EXPECT_GT(bond_strain_energy(s), 0.0);
    const BondStress x = bond_stress(s, 1.0);
    EXPECT_TRUE(std::isfinite(x.sigma) && std::isfinite(x.tau));
  }
  const BondGeometry g = bond_geometry(R1, R2, 0.0, Dt, kE, kEta, false);
  near_rel(g.Kn(), 4 * M_PI * kE * Rs, 1e-3, "K_n -> 4 pi E* R*");
  near_rel(g.Kbend(), 2 * M_PI * kE * Rs * Rs * Dt, 1e-3, "K_bend = 2 pi E R*^2 D");
}
