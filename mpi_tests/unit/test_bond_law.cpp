// Parallel-bond kernel (bond_law.hpp, physics spec §2, §4.3, §9) driven by a tiny rigid-sphere
// velocity-Verlet integrator that has the engine's form: half kick, drift, forces from the
// half-step velocities and the post-drift geometry (spec §0), half kick. Every check is against a
// closed form: T1 axial, T2 axial period, T3 twist, T4 bending, T5 cantilever chain, the BS-N
// sub-bond group, T9 objectivity, T11 breakage, T8 energy conservation, and the tiny-glue limit.
#include <gtest/gtest.h>

#include "dem/physics/bond_geometry.hpp"
#include "dem/physics/bond_law.hpp"

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

using namespace dem;
using namespace dem::phys;

namespace {

const double mm = 1e-3;
const double kR = 20 * mm;      // sphere radius
const double kRho = 2650.0;     // ballast density
const double kD = 0.9 * mm;     // critical bonding size
const double kE = 39e6;         // E*
const double kEta = 1.5;        // kbar_n / kbar_s
double sphere_mass(double r) { return 4.0 / 3.0 * M_PI * r * r * r * kRho; }

void near_rel(double got, double want, double tol, const std::string& what) {
  EXPECT_NEAR(got / want, 1.0, tol) << what << ": got " << got << ", want " << want;
}
bool finite3(const double* v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }
Vec3 vec(const double* v) { return Vec3(v[0], v[1], v[2]); }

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
Vec3 perp(const Vec3& n) {
  Vec3 e = Vec3::UnitZ() - Vec3::UnitZ().dot(n) * n;
  if (e.norm() < 1e-3) e = Vec3::UnitX() - Vec3::UnitX().dot(n) * n;
  return e.normalized();
}

/// Period from upward and downward zero crossings of a sampled signal (linear interpolation).
double period_from_crossings(const std::vector<double>& t, const std::vector<double>& y, int* count = nullptr) {
  std::vector<double> tc;
  for (std::size_t k = 1; k < y.size(); ++k)
    if ((y[k - 1] < 0.0) != (y[k] < 0.0)) tc.push_back(t[k - 1] + (t[k] - t[k - 1]) * y[k - 1] / (y[k - 1] - y[k]));
  if (count) *count = (int)tc.size();
  if (tc.size() < 3) return 0.0;
  return 2.0 * (tc.back() - tc.front()) / double(tc.size() - 1);
}

/// Velocity Verlet's own period of a linear oscillator at omega dt (it samples a sinusoid exactly).
double verlet_period(double omega, double dt) { return 2.0 * M_PI / ((2.0 / dt) * std::asin(0.5 * omega * dt)); }

const Vec3 kN = Vec3(1.0, 2.0, 2.0) / 3.0;  // a generic bond direction

/// Two equal spheres touching along kN (g = 0) with the revised BB-C bond of spec §4.
Harness touching_pair(BondGeometry* geo_out = nullptr) {
  Harness h;
  h.add_sphere(Vec3(0.01, -0.02, 0.03), kR);
  h.add_sphere(Vec3(0.01, -0.02, 0.03) + 2 * kR * kN, kR);
  const BondGeometry g = bond_geometry(kR, kR, 0.0, kD, kE, kEta, false);
  h.add_bond(0, 1, g);
  if (geo_out) *geo_out = g;
  return h;
}

}  // namespace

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
