// T10: the revised bond-type kernel against the worked example of physics spec §5 (1e-4), its
// continuity at g = 0, the R2 -> infinity limit, symmetry R1 <-> R2, the BS-N sub-bond layout and
// group bending stiffness, the tiny-glue limit (spec §4.2) and the glue layer (spec §6).
#include <gtest/gtest.h>

#include "dem/physics/bond_geometry.hpp"

#include <cmath>

using namespace dem;
using namespace dem::phys;

namespace {
const double mm = 1e-3;
const double R1 = 20 * mm, R2 = 15 * mm, D = 0.9 * mm, E = 39e6, eta = 1.5;
void near_rel(double got, double want, double tol, const char* what) {
  EXPECT_NEAR(got / want, 1.0, tol) << what << ": got " << got << ", want " << want;
}
}  // namespace

TEST(BondGeometry, LensCapsAndOverlapCircle) {
  const LensGeometry g = lens(R1, R2, 0.2 * mm);
  near_rel(g.a1, 0.085632 * mm, 1e-5, "a1");
  near_rel(g.a2, 0.114368 * mm, 1e-5, "a2");
  EXPECT_NEAR(g.a1 + g.a2, 0.2 * mm, 1e-18);
  near_rel(std::sqrt(g.rho2), 1.848771 * mm, 1e-6, "h");
  EXPECT_NEAR(g.rho2, 2 * R2 * g.a2 - g.a2 * g.a2, 1e-9 * g.rho2);  // the same circle from sphere 2
  near_rel(M_PI * g.rho2, 10.7378 * mm * mm, 1e-5, "S_overlap");
  // Regression guard: eq 25 as printed (h = sqrt(R1^2 - (R1 - d4)^2)) gives 2.135798 mm.
  const double h_printed = std::sqrt(R1 * R1 - (R1 - g.a2) * (R1 - g.a2));
  EXPECT_NEAR(h_printed, 2.135798 * mm, 1e-9);
  EXPECT_GT(std::abs(h_printed - std::sqrt(g.rho2)), 0.2 * mm);  // and the kernel does not use it
  const LensGeometry v = lens(R1, R2, 1.1 * mm);
  near_rel(v.a1, 0.468879 * mm, 1e-5, "H1");
  near_rel(v.a2, 0.631121 * mm, 1e-5, "H2");
  near_rel(std::sqrt(v.rho2), 4.305266 * mm, 1e-6, "R1 sin alpha");
}

TEST(BondGeometry, WorkedExampleTable) {
  struct Row { const char* name; double gap; bool plane; double S, r, L, kn, ks, Kn, Ks, I, J, Kb, Kt; };
  const Row rows[] = {
      {"BB-C", -0.2 * mm, false, 47.4926, 3.8881, 0.45, 8.66667e10, 5.77778e10, 4.11602e6, 2.74402e6, 1.79491e-10, 3.58981e-10, 15.5559, 20.7411},
      {"BB-N", 0.2 * mm, false, 37.2901, 3.4453, 0.55, 7.09091e10, 4.72727e10, 2.64420e6, 1.76280e6, 1.10656e-10, 2.21313e-10, 7.84654, 10.4621},
      {"BS-C", -0.2 * mm, true, 109.4217, 5.9017, 0.45, 8.66667e10, 5.77778e10, 9.48321e6, 6.32214e6, 9.52789e-10, 1.90558e-09, 82.5751, 110.100},
      {"BS-N", 0.2 * mm, true, 9.6028, 1.748333, 0.55, 7.09091e10, 4.72727e10, 6.80926e5, 4.53951e5, 7.33814e-12, 1.46763e-11, 0.520341, 0.693788},
  };
  for (const Row& w : rows) {
    const BondGeometry b = bond_geometry(R1, R2, w.gap, D, E, eta, w.plane);
    near_rel(b.area, w.S * mm * mm, 1e-4, w.name);
    near_rel(b.radius, w.r * mm, 1e-4, w.name);
    near_rel(b.length, w.L * mm, 1e-9, w.name);
    near_rel(b.kn, w.kn, 1e-5, w.name);
    near_rel(b.ks, w.ks, 1e-5, w.name);
    near_rel(b.Kn(), w.Kn, 1e-4, w.name);
    near_rel(b.Ks(), w.Ks, 1e-4, w.name);
    near_rel(b.inertia, w.I, 1e-4, w.name);
    near_rel(b.polar, w.J, 1e-4, w.name);
    near_rel(b.Kbend(), w.Kb, 1e-4, w.name);
    near_rel(b.Ktwist(), w.Kt, 1e-4, w.name);
  }
  const BondGeometry bsn = bond_geometry(R1, R2, 0.2 * mm, D, E, eta, true);
  EXPECT_EQ(bsn.sub_bonds, 7);
  EXPECT_EQ(bsn.type, BondType::BallastSleeperNoncontact);
  near_rel(7 * bsn.area, 67.2196 * mm * mm, 1e-4, "BS-N total area");
  near_rel(7 * bsn.Kn(), 4.76648e6, 1e-4, "BS-N total K_n");
  near_rel(bsn.sub_offset, 3.496665 * mm, 1e-6, "outer sub-bond centres");
  // The unrefined BS-N disk would have 86.4252 mm^2: the refinement keeps 7/9 of it (A10).
  near_rel(M_PI * plane_rho2(R1, D - 0.2 * mm), 86.4252 * mm * mm, 1e-5, "unrefined disk");
}

TEST(BondGeometry, BsnGroupBendingStiffness) {
  // Seven sub-bond disks bent together about an in-plane axis: sum of own I plus parallel-axis terms.
  const BondGeometry b = bond_geometry(R1, R2, 0.2 * mm, D, E, eta, true);
  const Vec3 n = Vec3(0.3, -0.2, 0.93).normalized();
  const auto offs = sub_bond_offsets(n, b.sub_offset);
  const Vec3 axis = n.cross(Vec3::UnitZ()).normalized();
  double I_group = 0.0;
  for (const Vec3& o : offs) {
    EXPECT_NEAR(o.dot(n), 0.0, 1e-15);
    const double d = (o - o.dot(axis) * axis).norm();  // distance from the bending axis
    I_group += b.inertia + b.area * d * d;
  }
  const double r = b.radius;
  near_rel(I_group, 13.75 * M_PI * r * r * r * r, 1e-9, "13.75 pi r^4");
  near_rel(b.kn * I_group, 28.6187, 1e-4, "group bending stiffness");
  for (int k = 1; k <= 6; ++k) near_rel(offs[k].norm(), 2 * r, 1e-12, "hexagon radius");
}

TEST(BondGeometry, ContinuityAtZeroGapAndSymmetry) {
  const double eps = 1e-12;
  const BondGeometry c = bond_geometry(R1, R2, -eps, D, E, eta, false);
  const BondGeometry nc = bond_geometry(R1, R2, eps, D, E, eta, false);
  near_rel(c.area, 47.7938 * mm * mm, 1e-5, "BB-C at g -> 0");
  near_rel(nc.area, 47.7938 * mm * mm, 1e-5, "BB-N at g -> 0");
  near_rel(c.Kn(), nc.Kn(), 1e-8, "K_n continuity");
  // R1 <-> R2: the same circle, the caps swap.
  for (double lam : {0.2 * mm, 1.1 * mm, 0.7 * mm}) {
    const LensGeometry a = lens(R1, R2, lam), b = lens(R2, R1, lam);
    EXPECT_NEAR(a.rho2, b.rho2, 1e-12 * a.rho2);
    EXPECT_NEAR(a.a1, b.a2, 1e-15);
    EXPECT_NEAR(a.a2, b.a1, 1e-15);
    const BondGeometry x = bond_geometry(R1, R2, -0.2 * mm, D, E, eta, false), y = bond_geometry(R2, R1, -0.2 * mm, D, E, eta, false);
    EXPECT_NEAR(x.area, y.area, 1e-12 * x.area);
  }
  // The 7/9 jump between BS-C at g = 0- and BS-N at g = 0+ (accepted in the paper, A10).
  const BondGeometry bsc = bond_geometry(R1, R2, -eps, D, E, eta, true), bsn = bond_geometry(R1, R2, eps, D, E, eta, true);
  near_rel(7 * bsn.Kn(), 7.0 / 9.0 * bsc.Kn(), 1e-6, "7/9 jump");
}

TEST(BondGeometry, PlaneIsTheLimitOfAHugeSphere) {
  const BondGeometry sphere = bond_geometry(R1, 1e6, -0.2 * mm, D, E, eta, false);
  const BondGeometry plane = bond_geometry(R1, 0.0, -0.2 * mm, D, E, eta, true);
  EXPECT_NEAR(sphere.area / plane.area, 1.0, 2e-8);
  EXPECT_NEAR(plane.area, M_PI * D * (2 * R1 - D - 2 * 0.2 * mm), 1e-12 * plane.area);  // closed form of BS-C
}

TEST(BondGeometry, TinyGlueKeepsAxialStiffnessAndLosesBending) {
  // K_n of a contact bond tends to 4 pi E* R* as D -> 0 (spec §4.2): 4.12e6 N/m at D = 0.9 mm and
  // 4.17e6 N/m at D = 1 um for the example pair; bending (~ r^4) vanishes. No NaN on the way.
  const double Rstar = R1 * R2 / (R1 + R2);
  near_rel(bond_geometry(R1, R2, -0.2 * mm, 0.9 * mm, E, eta, false).Kn(), 4.12e6, 2e-3, "D = 0.9 mm");
  const BondGeometry t = bond_geometry(R1, R2, -0.2 * mm, 1e-6, E, eta, false);
  near_rel(t.Kn(), 4.17e6, 2e-3, "D = 1 um");
  near_rel(t.Kn(), 4 * M_PI * E * Rstar, 2e-2, "4 pi E R*");
  // Bending: S -> 2 pi R* D, so kbar_n I = (2E/D) pi (2 R* D)^2 / 4 = 2 pi E R*^2 D -> 0 linearly.
  near_rel(t.Kbend(), 2 * M_PI * E * Rstar * Rstar * 1e-6, 2e-2, "K_bend at D = 1 um");
  EXPECT_LT(t.Kbend(), 2e-3 * bond_geometry(R1, R2, -0.2 * mm, 0.9 * mm, E, eta, false).Kbend());
  for (double d : {1e-9, 1e-12, 1e-15}) {
    const BondGeometry b = bond_geometry(R1, R2, -0.2 * mm, d, E, eta, false);
    EXPECT_TRUE(std::isfinite(b.Kn()) && std::isfinite(b.Kbend()) && b.Kn() > 0) << "D = " << d;
  }
  BondType type;
  EXPECT_FALSE(bond_type(0.5 * mm, 0.4 * mm, false, type));  // gap >= D: no bond
  EXPECT_TRUE(bond_type(0.3 * mm, 0.4 * mm, true, type));
  EXPECT_EQ(type, BondType::BallastSleeperNoncontact);
}

TEST(GlueLayer, ThicknessFromGlueAmount) {
  // Spec §6: 121 m^2 of stone surface per m^3 of bed; rho_g = 1100 kg/m^3:
  // 33 kg/m^3 -> t_g ~ 0.25 mm, D ~ 0.49 mm; 48 kg/m^3 -> t_g ~ 0.36 mm, D ~ 0.72 mm.
  const GlueLayer a = glue_layer(33, 1.0, 1100, 121.0), b = glue_layer(48, 1.0, 1100, 121.0);
  EXPECT_NEAR(a.thickness, 0.25e-3, 0.01e-3);
  EXPECT_NEAR(a.critical, 0.49e-3, 0.01e-3);
  EXPECT_NEAR(b.thickness, 0.36e-3, 0.01e-3);
  EXPECT_NEAR(b.critical, 0.72e-3, 0.01e-3);
  EXPECT_DOUBLE_EQ(glue_layer(0, 1.0, 1100, 121.0).critical, 0.0);
}
