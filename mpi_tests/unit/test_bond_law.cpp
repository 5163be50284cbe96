// Parallel-bond kernel (bond_law.hpp, physics spec §2, §4.3, §9) driven by the harness of
// bond_harness.hpp. Every check is against a closed form: T1 axial, T2 axial period, T3 twist, T4
// bending, T5 cantilever chain, the BS-N sub-bond group and T9 objectivity. (T11 breakage, T8
// energy conservation and the tiny-glue limit: test_bond_breakage.)
#include "bond_harness.hpp"

using namespace dem;
using namespace dem::phys;
using namespace dem::test::bond_harness;


// ---------------------------------------------------------------------------------------------
TEST(BondLaw, T1AxialTensionAndCompression) {
  BondGeometry g;
  Harness h = touching_pair(&g);
  ASSERT_EQ(g.type, BondType::BallastBallastContact);
  const double Kn = g.kn * g.area;
  // Independent closed form of the revised BB-C bond at g = 0: S = pi rho^2(D), kbar_n = 2E/D.
  near_rel(Kn, 2 * kE / kD * M_PI * lens(kR, kR, kD).rho2, 1e-12, "K_n");
  const double m = h.sp[1].m;
  h.sp[0].fixed = true;
  h.dt = 0.1 * std::sqrt(m / Kn);
  h.c_v = h.c_w = 1.4 * std::sqrt(Kn / m);  // ~0.7 of critical for the axial mode
  const double F = 1.0;
  h.sp[1].f_app = F * kN;
  h.init();
  h.run(3000);
  near_rel(h.gap(0, 1), F / Kn, 1e-6, "tension extension");
  near_rel(h.bonds[0].s.fn, F, 1e-6, "bond tension");
  EXPECT_LT((h.sp[1].x - h.sp[0].x).normalized().cross(kN).norm(), 1e-12);  // stays on the axis

  // Compression: the bond and the linear spring act in parallel.
  Harness c = touching_pair();
  const double kn_lin = 5e7;
  c.bonds[0].contact_kn = kn_lin;
  c.sp[0].fixed = true;
  const double Ktot = kn_lin + Kn;
  c.dt = 0.1 * std::sqrt(m / Ktot);
  c.c_v = c.c_w = 1.4 * std::sqrt(Ktot / m);
  c.sp[1].f_app = -F * kN;
  c.init();
  c.run(3000);
  near_rel(-c.gap(0, 1), F / Ktot, 1e-6, "compression overlap");
  near_rel(-c.bonds[0].s.fn, F * Kn / Ktot, 1e-6, "bond share of the compression");
}

TEST(BondLaw, T2AxialOscillationPeriod) {
  // Classic PFC geometry (spec §2.1), unequal masses: T = 2 pi sqrt(m*/K_n).
  const double lambda = 0.5, Ebar = 1e8, kappa = 2.0;
  const BondGeometry g = classic_bond_geometry(kR, 15 * mm, 0.0, kD, lambda, Ebar, kappa, false);
  const double rb = lambda * 15 * mm;
  const double Kn = M_PI * rb * rb * Ebar / (kR + 15 * mm);  // r = lambda min(R), kbar_n = Ebar/(R1+R2)
  near_rel(g.Kn(), Kn, 1e-12, "classic K_n");
  near_rel(g.Ks(), Kn / kappa, 1e-12, "classic K_s");
  near_rel(g.Kbend(), Ebar / (kR + 15 * mm) * M_PI * std::pow(rb, 4) / 4, 1e-12, "classic K_bend");
  Harness h;
  const double m1 = 0.09, m2 = 0.21;
  h.add_sphere(Vec3::Zero(), kR, m1);
  h.add_sphere((kR + 15 * mm) * kN, 15 * mm, m2);
  h.add_bond(0, 1, g);
  const double mstar = m1 * m2 / (m1 + m2);
  const double omega = std::sqrt(Kn / mstar), T = 2 * M_PI / omega;
  h.dt = T / 100;
  h.sp[1].v = 1e-3 * kN;
  h.init();
  std::vector<double> t, y;
  for (int k = 0; k < 1000; ++k) {
    h.step();
    t.push_back(h.time);
    y.push_back(h.gap(0, 1));
  }
  int crossings = 0;
  const double Tm = period_from_crossings(t, y, &crossings);
  EXPECT_GE(crossings, 19);
  EXPECT_NEAR(Tm / T, 1.0, 5e-3) << "period";
  // Sharper: Verlet samples a sinusoid of 2/dt asin(omega dt/2) exactly.
  EXPECT_NEAR(Tm / verlet_period(omega, h.dt), 1.0, 2e-5) << "Verlet period";
  // Momentum is conserved (the bond acts equally on both).
  const Vec3 p = m1 * h.sp[0].v + m2 * h.sp[1].v;
  EXPECT_LT((p - m2 * 1e-3 * kN).norm(), 1e-12 * m2 * 1e-3);
}

TEST(BondLaw, T3Twist) {
  BondGeometry g;
  Harness h = touching_pair(&g);
  const double Kt = g.ks * g.polar;
  near_rel(Kt, g.kn / kEta * M_PI * std::pow(g.radius, 4) / 2, 1e-12, "k_s J");
  const double IB = h.sp[1].I;
  h.sp[0].fixed = true;
  const double omega = std::sqrt(Kt / IB);
  // The stiffest mode (shear-rotation, ~sqrt(3.5 K_s/m)) sets the step for the static part.
  const double wmax = std::sqrt(3.5 * g.Ks() / h.sp[1].m) + std::sqrt(g.Kn() / h.sp[1].m);
  h.dt = 0.2 / wmax;
  h.c_v = h.c_w = 1.4 * omega;
  const double theta = 1e-6, Tz = theta * Kt;
  h.sp[1].t_app = Tz * kN;
  h.init();
  h.run(long(40.0 / omega / h.dt));
  near_rel(h.sp[1].rot.dot(kN), Tz / Kt, 1e-6, "twist angle");
  near_rel(h.bonds[0].s.mt, -Tz, 1e-6, "twisting moment on B");
  EXPECT_LT((h.sp[1].rot - h.sp[1].rot.dot(kN) * kN).norm(), 1e-9 * theta);  // no bending
  EXPECT_LT(h.bonds[0].load.force_on_b.norm(), 1e-9 * Tz / kR);             // no force

  // Free oscillation: period 2 pi sqrt(I_B/(k_s J)) at dt = T/100.
  Harness f = touching_pair();
  f.sp[0].fixed = true;
  const double T = 2 * M_PI / omega;
  f.dt = T / 100;
  f.sp[1].w = 1e-3 * kN;
  f.init();
  std::vector<double> t, y;
  for (int k = 0; k < 1000; ++k) {
    f.step();
    t.push_back(f.time);
    y.push_back(f.sp[1].rot.dot(kN));
  }
  int crossings = 0;
  const double Tm = period_from_crossings(t, y, &crossings);
  EXPECT_GE(crossings, 19);
  EXPECT_NEAR(Tm / T, 1.0, 5e-3) << "twist period";
  EXPECT_NEAR(Tm / verlet_period(omega, f.dt), 1.0, 2e-5) << "twist Verlet period";
}

TEST(BondLaw, T4Bending) {
  BondGeometry g;
  Harness h = touching_pair(&g);
  const double Kb = g.kn * g.inertia;
  near_rel(Kb, g.kn * M_PI * std::pow(g.radius, 4) / 4, 1e-12, "k_n I");
  Sphere& B = h.sp[1];
  h.sp[0].fixed = true;
  const Vec3 e = perp(kN);  // in-plane bending axis
  const double theta = 1e-7, M = theta * Kb;
  B.t_app = M * e;
  // Slowest mode: B rocking about x_c, inertia I_B + m R^2; mass-proportional damping at twice
  // its frequency damps every mode at least at that rate.
  const double w_low = std::sqrt(Kb / (B.I + B.m * kR * kR));
  const double wmax = std::sqrt(3.5 * g.Ks() / B.m) + std::sqrt(g.Kn() / B.m);
  h.dt = 0.2 / wmax;
  h.c_v = h.c_w = 2.0 * w_low;
  const Vec3 xb0 = B.x, xc0 = h.sp[0].x + kR * kN;
  h.init();
  h.run(long(40.0 / w_low / h.dt));
  near_rel(B.rot.dot(e), M / Kb, 1e-6, "bending angle");
  EXPECT_LT((B.rot - B.rot.dot(e) * e).norm(), 1e-6 * theta);
  // B rotates about x_c: its centre moves by theta e x (x_B - x_c), |.| = theta R_B.
  const Vec3 dx_want = theta * e.cross(xb0 - xc0);
  near_rel(dx_want.norm(), theta * kR, 1e-12, "theta R_B");
  EXPECT_LT((B.x - xb0 - dx_want).norm(), 1e-6 * theta * kR) << "centre displacement " << (B.x - xb0).transpose();
  const BondState& s = h.bonds[0].s;
  EXPECT_LT(vec(s.fs).norm(), 1e-6 * M / kR) << "shear force";
  EXPECT_LT(std::abs(s.fn), 1e-6 * M / kR) << "normal force";
  near_rel(vec(s.mb).dot(e), -M, 1e-6, "bending moment on B");
}

// T5: the exact discrete cantilever of spec §9.
static void cantilever(int N) {
  SCOPED_TRACE("N = " + std::to_string(N));
  const BondGeometry g = bond_geometry(kR, kR, 0.0, kD, kE, kEta, false);
  Harness h;
  const Vec3 ex = Vec3(2.0, -1.0, 2.0) / 3.0;  // chain axis
  const Vec3 ey = perp(ex);                    // load direction
  for (int i = 0; i <= N; ++i) h.add_sphere(2 * kR * i * ex, kR);
  for (int i = 0; i < N; ++i) h.add_bond(i, i + 1, g);
  h.sp[0].fixed = true;
  const double kth = g.kn * g.inertia, Ks = g.ks * g.area, m = h.sp[1].m;
  const double sum_a2 = kR * kR * N * (4.0 * N * N - 1) / 3.0;
  const double L = 2 * N * kR;
  const double delta_b = 1e-6 * L;  // deflection << R
  const double F = delta_b * kth / sum_a2;
  const double delta_want = F / kth * sum_a2 + N * F / Ks;
  const double rot_want = F * kR * N * N / kth;
  // Lowest mode: Rayleigh estimate with the tip stiffness and a quarter of the chain mass;
  // mass-proportional damping at about twice that frequency.
  const double w1 = std::sqrt((F / delta_want) / (0.25 * N * m));
  // Highest mode: the shear-rotation mode of an interior sphere, below 2 sqrt(3.5 K_s/m) (the
  // chain's spectrum from the kernel's stiffness matrix: w_max = 18.9e3 rad/s against this bound
  // of 22.6e3, w_min = 45.5 / 12.4 rad/s for N = 5 / 10 against the estimates 54 / 13.5).
  // omega_max dt < 0.3, below 0.2 of the stability limit 2.
  const double wmax = 2.0 * std::sqrt(3.5 * g.Ks() / m);
  h.dt = 0.3 / wmax;
  h.c_v = h.c_w = 2.0 * w1;
  h.sp[N].f_app = F * ey;
  const Vec3 x_tip0 = h.sp[N].x;
  h.init();
  double last = 0.0;
  long steps = 0;
  const long chunk = long(2.0 / w1 / h.dt) + 1;
  for (; steps < 60 * chunk; steps += chunk) {
    h.run(chunk);
    const double now = (h.sp[N].x - x_tip0).dot(ey);
    if (steps > 10 * chunk && std::abs(now - last) < 1e-9 * delta_want) break;
    last = now;
  }
  const double delta = (h.sp[N].x - x_tip0).dot(ey);
  near_rel(delta, delta_want, 1e-4, "tip deflection");
  near_rel(h.sp[N].rot.dot(ex.cross(ey)), rot_want, 1e-4, "tip rotation");
  // Euler-Bernoulli: EI = k_theta 2R; the bending part is (1 - 1/(4N^2)) F L^3/(3EI), the
  // rotation exactly F L^2/(2EI).
  const double EI = kth * 2 * kR;
  near_rel((delta - N * F / Ks) / (F * L * L * L / (3 * EI)), 1.0 - 1.0 / (4.0 * N * N), 1e-4, "EB ratio");
  near_rel(h.sp[N].rot.dot(ex.cross(ey)), F * L * L / (2 * EI), 1e-4, "EB tip rotation");
  // Every bond carries the shear F and the moment F a_i.
  for (int i = 1; i <= N; ++i) {
    const BondState& s = h.bonds[i - 1].s;
    near_rel(vec(s.mb).norm(), F * (2 * N - 2 * i + 1) * kR, 1e-4, "bond moment " + std::to_string(i));
    near_rel(vec(s.fs).norm(), F, 1e-4, "bond shear " + std::to_string(i));
  }
}
TEST(BondLaw, T5CantileverChain) {
  cantilever(5);
  cantilever(10);
}

TEST(BondLaw, BsnSubBondGroupBending) {
  // BS-N: 7 sub-bonds between a sphere A and a fixed sleeper face B (spec §4.3). A is rotated
  // kinematically about an in-plane axis through the contact point x_c.
  const double gap = 0.2 * mm;
  const BondGeometry g = bond_geometry(kR, 15 * mm, gap, kD, kE, kEta, true);
  ASSERT_EQ(g.sub_bonds, 7);
  const double r = g.radius;
  const double K_group = g.kn * 13.75 * M_PI * std::pow(r, 4);
  near_rel(K_group, 28.6187, 1e-4, "group bending stiffness");
  const Vec3 n = Vec3(0.3, -0.2, 0.93).normalized();  // plane normal, from A to the face
  const auto offs = sub_bond_offsets(n, g.sub_offset);
  const Vec3 xa0(0.1, 0.2, -0.05);
  const Vec3 P = xa0 + (kR + 0.5 * gap) * n;  // x_c at creation: the rotation centre
  const Vec3 e = n.cross(Vec3(1, 1, 0)).normalized();
  std::vector<BondState> sub;
  for (int k = 0; k < 7; ++k) sub.push_back(make_bond(g, n, gap, offs[k]));
  const int steps = 100;
  const double dt = 1e-5, theta = 1e-6, wmag = theta / (steps * dt);
  const Vec3 w_a = wmag * e;
  Vec3 xa = xa0;
  std::vector<BondLoad> load(7);
  for (int it = 0; it < steps; ++it) {
    const Eigen::AngleAxisd Rmid((it + 0.5) * dt * wmag, e), Rend((it + 1) * dt * wmag, e);
    const Vec3 v_a = w_a.cross((P + Rmid * (xa0 - P)) - P);  // rigid rotation about P
    xa = P + Rend * (xa0 - P);                              // drift (exact)
    const double g_now = (P - xa).dot(n) + 0.5 * gap - kR;  // distance to the face minus R
    const Vec3 xc = xa + (kR + 0.5 * g_now) * n;
    for (int k = 0; k < 7; ++k) {
      const Vec3 xk = xc + Rend * offs[k];  // body-frame offset turns with A
      const Vec3 vrel = Vec3::Zero() - (v_a + w_a.cross(xk - xa));
      const Vec3 wbar_dt = (dt * 0.5 * w_a.dot(n)) * n;
      load[k] = update_bond(sub[k], n, vrel * dt, (Vec3::Zero() - w_a) * dt, wbar_dt);
    }
  }
  Vec3 M_tot = Vec3::Zero(), F_tot = Vec3::Zero();
  for (int k = 0; k < 7; ++k) {
    M_tot += offs[k].cross(load[k].force_on_b) + load[k].moment_on_b;
    F_tot += load[k].force_on_b;
  }
  near_rel(M_tot.dot(e) / theta, K_group, 1e-4, "sum moment / angle");
  EXPECT_LT((M_tot - K_group * theta * e).norm(), 1e-4 * K_group * theta);
  EXPECT_LT(F_tot.norm(), 1e-4 * g.Kn() * theta * g.sub_offset);  // the group carries no net force
  // Each sub-bond has its own state: F_n,k = -kbar_n A theta (e x rho_k).n; the centre one only a moment.
  const double f_scale = g.kn * g.area * theta * g.sub_offset;
  // The centre sub-bond carries only a moment, up to the second-order term of the rolling contact
  // point (x_c slides by theta R along the face): kbar_n A theta^2 R/2, i.e. theta R/(4 r) = 3e-6
  // of f_scale here.
  EXPECT_LT(std::abs(sub[0].fn), 1e-5 * f_scale) << "centre sub-bond normal force";
  near_rel(std::abs(sub[0].fn), 0.5 * g.kn * g.area * theta * theta * kR, 0.05, "centre second-order term");
  for (int k = 0; k < 7; ++k) {
    const double fn_want = -g.kn * g.area * theta * e.cross(offs[k]).dot(n);
    EXPECT_NEAR(sub[k].fn, fn_want, 1e-4 * f_scale) << "sub-bond " << k;
    EXPECT_LT(vec(sub[k].fs).norm(), 1e-4 * f_scale) << "sub-bond " << k;
    near_rel(vec(sub[k].mb).dot(e), g.kn * g.inertia * theta, 1e-4, "sub-bond moment " + std::to_string(k));
    EXPECT_NEAR(sub[k].mt, 0.0, 1e-12);
  }
  EXPECT_GT(std::abs(sub[1].fn), 0.5 * f_scale);  // outer sub-bonds really carry force
  EXPECT_NE(sub[1].fn, sub[2].fn);
}

// T9: a pair moved as one rigid body through 90 degrees in 1000 steps.
namespace {
struct RigidTurn {
  Harness h;
  Vec3 axis, centre;
  double omega;
  RigidTurn(const BondGeometry& g, int steps) {
    h.add_sphere(Vec3(0.02, 0.01, -0.03), kR);
    h.add_sphere(Vec3(0.02, 0.01, -0.03) + (2 * kR + 0.1 * mm) * kN, kR);
    h.add_bond(0, 1, g);
    h.sp[0].kinematic = h.sp[1].kinematic = true;
    // An arbitrary axis at 60 degrees to n: both the tilt and the spin about n matter.
    const Vec3 q = Vec3(0.2, -0.7, 0.5);
    axis = (0.5 * kN + 0.5 * std::sqrt(3.0) * (q - q.dot(kN) * kN).normalized()).normalized();
    centre = Vec3(0.05, -0.01, 0.02);
    h.dt = 1e-5;
    omega = 0.5 * M_PI / (steps * h.dt);
    // Exact rigid motion: positions on the rotation, v = w x (x - c) and w at those positions, so
    // that v_rel at the bond point (the arms use the same positions) is zero up to round-off.
    // (Taking v before the drift and the arms after it would make v_rel = -dt w x (w x d), a false
    // stretch of (w dt)^2 |d| per step.)
    const Vec3 c = centre, ax = axis;
    const double om = omega;
    std::vector<Vec3> x0;
    for (const Sphere& s : h.sp) x0.push_back(s.x);
    h.post_drift = [x0, c, ax, om](Harness& hh) {
      const Eigen::AngleAxisd Q(om * (hh.time + hh.dt), ax);
      for (std::size_t i = 0; i < hh.sp.size(); ++i) {
        Sphere& s = hh.sp[i];
        s.x = c + Q * (x0[i] - c);
        s.v = (om * ax).cross(s.x - c);
        s.w = om * ax;
      }
    };
  }
};
}  // namespace

TEST(BondLaw, T9Objectivity) {
  const BondGeometry g = bond_geometry(kR, kR, 0.1 * mm, kD, kE, kEta, false);
  RigidTurn rt(g, 1000);
  BondState& s = rt.h.bonds[0].s;
  ASSERT_NEAR(kN.dot(rt.axis), 0.5, 1e-12);  // not aligned with n
  // Preload: F_n, M_t, F_s along the tilt direction t (n moves along axis x n), M_b along n x t.
  // (For these two orientations the PFC3D 3.x tilt is exact; for the others see the next test.)
  const Vec3 t = rt.axis.cross(kN).normalized(), b = kN.cross(t);
  const Vec3 fs0 = 0.3 * t, mb0 = -3e-3 * b;
  s.fn = 0.5;
  s.mt = 2e-3;
  for (int d = 0; d < 3; ++d) {
    s.fs[d] = fs0[d];
    s.mb[d] = mb0[d];
  }
  rt.h.init();
  rt.h.run(1000);
  const Eigen::AngleAxisd Q(0.5 * M_PI, rt.axis);
  EXPECT_LT((rt.h.bonds[0].n - Q * kN).norm(), 1e-12) << "the pair turned by 90 degrees";
  near_rel(s.fn, 0.5, 1e-4, "F_n");
  near_rel(s.mt, 2e-3, 1e-4, "M_t");
  near_rel(vec(s.fs).norm(), fs0.norm(), 1e-4, "|F_s|");
  near_rel(vec(s.mb).norm(), mb0.norm(), 1e-4, "|M_b|");
  EXPECT_LT((vec(s.fs) - Q * fs0).norm(), 1e-4 * fs0.norm()) << "F_s turned with the pair";
  EXPECT_LT((vec(s.mb) - Q * mb0).norm(), 1e-4 * mb0.norm()) << "M_b turned with the pair";
  EXPECT_LT(std::abs(vec(s.fs).dot(rt.h.bonds[0].n)), 1e-9 * fs0.norm());
  EXPECT_LT(std::abs(vec(s.mb).dot(rt.h.bonds[0].n)), 1e-9 * mb0.norm());
  // The load on B turned with the pair too.
  const BondLoad L = bond_load(s);
  EXPECT_LT((L.force_on_b - Q * (-0.5 * kN + fs0)).norm(), 1e-4 * 0.6);

  // Zero preload: the motion alone creates no load.
  RigidTurn z(g, 1000);
  z.h.init();
  z.h.run(1000);
  const BondState& s0 = z.h.bonds[0].s;
  const double bound = 1e-9 * g.Kn() * kR;
  EXPECT_LT(std::abs(s0.fn), bound);
  EXPECT_LT(vec(s0.fs).norm(), bound);
  EXPECT_LT(std::abs(s0.mt), bound * kR);
  EXPECT_LT(vec(s0.mb).norm(), bound * kR);
}

// The stored vectors must turn with the pair: compare with the exact rotation of the initial ones
// (spec §9 T9, 1e-4). t = the tilt direction of the turn (n moves along axis x n): M_b is set along
// t, F_s at 45 degrees between t and n x t. The PFC3D 3.x tilt of rotate_tangential
// (v - v x (n_o x n), project, rescale) scales the t component by cos a + sin^2 a = 1 + a^2/2 per
// step of tilt a relative to the n x t component, then rescales the magnitude: a vector at 45
// degrees drifts by N a^2/4 = (pi/2)^2 sin^2(psi)/(4 N) rad in N steps (psi = angle between the
// axis and n): 4.6e-4 in 1000 steps at psi = 60 deg, above the 1e-4 of T9, and 4.6e-5 in 10^4
// steps. An exact (Rodrigues) tilt leaves ~2e-8; a wrong-sign tilt (1 - 3a^2/2) fails both.
static void generic_turn(int steps) {
  const BondGeometry g = bond_geometry(kR, kR, 0.1 * mm, kD, kE, kEta, false);
  RigidTurn rt(g, steps);
  BondState& s = rt.h.bonds[0].s;
  const Vec3 t = rt.axis.cross(kN).normalized(), b = kN.cross(t);
  const Vec3 fs0 = 0.3 * (t + b).normalized(), mb0 = 3e-3 * t;
  for (int d = 0; d < 3; ++d) {
    s.fs[d] = fs0[d];
    s.mb[d] = mb0[d];
  }
  rt.h.init();
  rt.h.run(steps);
  const Eigen::AngleAxisd Q(0.5 * M_PI, rt.axis);
  near_rel(vec(s.fs).norm(), fs0.norm(), 1e-9, "|F_s|");  // the magnitude is kept (to round-off)
  EXPECT_LT((vec(s.mb) - Q * mb0).norm(), 1e-4 * mb0.norm()) << "M_b (along the tilt direction) turned with the pair";
  EXPECT_LT((vec(s.fs) - Q * fs0).norm(), 1e-4 * fs0.norm()) << "F_s (45 deg to the tilt direction) turned with the pair";
}
TEST(BondLaw, T9ObjectivityGenericOrientation) { generic_turn(1000); }
TEST(BondLaw, T9ObjectivityGenericOrientationFineSteps) { generic_turn(10000); }
