// Golden reference data of the four revised bond types (BB-C, BB-N, BS-C, BS-N and its sub-bonds)
// under normal, shear, twist, bending and combined motion: see test_golden.cpp and
// mpi_tests/golden/README.md. Regenerate with DEM_GOLDEN_REGENERATE=1 build/mpi_tests/test_golden_bonds.

#include "golden_data.hpp"

using namespace dem;
using namespace dem::phys;
using namespace dem::test::golden;

namespace {

// ---------------------------------------------------------------------------------------------
// (b) The revised parallel bond, its four types.

/// The glue of the 48 kg/m^3 runs (spec §6, Table 2) on a 0.6 x 0.35 x 0.3 m bed of 121 m^2 of
/// stone surface per m^3: the layer it makes sets the critical bonding size D (about 0.72 mm).
GlueLayer golden_glue() { return glue_layer(48.0, 0.063, 1100.0, 121.0 * 0.063); }
constexpr double kBondModulus = 39e6, kBondStiffnessRatio = 1.5;  // E*, eta (Table 2)
constexpr int kBondSteps = 5;

enum class Motion { Normal, Shear, Twist, Bend, Combined };
constexpr Motion kMotions[] = {Motion::Normal, Motion::Shear, Motion::Twist, Motion::Bend, Motion::Combined};
const char* motion_name(Motion m) {
  const char* names[] = {"normal", "shear", "twist", "bend", "combined"};
  return names[(int)m];
}

/// Velocity and spin of B relative to A: opening at 0.05 m/s, shear at 0.05 m/s along t, 5 rad/s
/// about n or about n x t, or all four at once.
void relative_motion(Motion m, const Vec3& n, const Vec3& t, Vec3& v, Vec3& w) {
  const double speed = 0.05, spin = 5.0;
  auto on = [m](Motion part) { return m == part || m == Motion::Combined ? 1.0 : 0.0; };
  v = speed * (on(Motion::Normal) * n + on(Motion::Shear) * t);
  w = spin * (on(Motion::Twist) * n + on(Motion::Bend) * n.cross(t));
}

/// A bond made as create_bond_records makes it: revised model, disk section, BS-N refined.
BondGeometry golden_bond_geometry(double r1, double r2, double gap, double D, bool plane) {
  BondType type;
  EXPECT_TRUE(bond_type(gap, D, plane, type)) << "gap " << gap << " does not bond at D " << D;
  return bond_geometry(r1, r2, gap, D, kBondModulus, kBondStiffnessRatio, plane, BondSection::Disk);
}

void record_geometry(const Record& r, const BondGeometry& geo) {
  r("type", (double)geo.type);
  r("sub_bonds", (double)geo.sub_bonds);
  r("area", geo.area);
  r("radius", geo.radius);
  r("length", geo.length);
  r("kn", geo.kn);
  r("ks", geo.ks);
  r("inertia", geo.inertia);
  r("polar", geo.polar);
  r("sub_offset", geo.sub_offset);
  r("Kn", geo.Kn());
  r("Ks", geo.Ks());
  r("Kbend", geo.Kbend());
  r("Ktwist", geo.Ktwist());
}

void record_bond_state(const Record& r, const BondState& s) {
  r("fn", s.fn);
  r("fs", vec(s.fs));
  r("mt", s.mt);
  r("mb", vec(s.mb));
  r("normal", vec(s.normal_old));
  r("bond_strain_energy", bond_strain_energy(s));
  const BondStress stress = bond_stress(s, 1.0);
  r("sigma", stress.sigma);
  r("tau", stress.tau);
}

/// One step of a sphere-sphere bond through the engine's bond kernel (step_bond_lanes, one lane
/// used and padded as Simulation::bond_forces pads a short block); the pair dashpot the bond carries
/// is booked as bond_forces books it. (The spheres of a case never change between touching and
/// apart, so the booking of a dashpot that stops is not needed.) The step's force and torques go to
/// the out-parameters.
void step_pair_bond(const Ball& a, const Ball& b, const ContactLaw& law, BondState& s, Vec3& force_on_b,
                    Vec3& torque_on_a, Vec3& torque_on_b) {
  BondLanes L{};
  BondHotLanes st{};
  st.load(0, s);
  for (int d = 0; d < 3; ++d) {
    L.xa[d][0] = a.x[d];
    L.xb[d][0] = b.x[d];
    L.va[d][0] = a.v[d];
    L.vb[d][0] = b.v[d];
    L.wa[d][0] = a.w[d];
    L.wb[d][0] = b.w[d];
  }
  L.ra[0] = a.radius;
  L.rb[0] = b.radius;
  L.meff[0] = effective_mass(a.mass, b.mass);
  L.carries[0] = (s.flags & kBondCarriesDashpot) ? 1.0 : 0.0;
  lanes::pad_from_first(L, 1);
  lanes::pad_from_first(st, 1);
  step_bond_lanes(L, st, kDt, law, true);
  st.store_advanced(0, s);
  if (L.carries[0] != 0.0 && L.touching[0] == 0.0) {
    const Vec3 v_rel(L.v_rel[0][0], L.v_rel[1][0], L.v_rel[2][0]);
    s.dashpot_energy += 0.5 * kDt * (L.damp_power[0] - vec(s.damp_force).dot(v_rel));
    for (int d = 0; d < 3; ++d) s.damp_force[d] = L.damp[d][0];
  }
  force_on_b = Vec3(L.force[0][0], L.force[1][0], L.force[2][0]);
  torque_on_a = -Vec3(L.torque_a[0][0], L.torque_a[1][0], L.torque_a[2][0]);
  torque_on_b = Vec3(L.torque_b[0][0], L.torque_b[1][0], L.torque_b[2][0]);
}

/// BB-C / BB-N: sphere A (R 20 mm) and B (R 15 mm) at gap `gap`, B moving relative to A.
void pair_bond_case(Golden& g, const std::string& name, const ContactLaw& law, double D, double gap, Motion m) {
  Ball a(Vec3(0.12, -0.05, 0.2), 0.02);
  const Vec3 n0 = Vec3(1.0, 2.0, -2.0) / 3.0;
  Ball b(a.x + (a.radius + 0.015 + gap) * n0, 0.015);
  a.v = Vec3(0.01, -0.02, 0.005);  // a common drift, which the bond must not feel
  relative_motion(m, n0, perpendicular(n0, Vec3(2.0, 1.0, 2.0)), b.v, b.w);
  b.v += a.v;
  // Creation (create_bond_records): the gap and normal of the present positions.
  const Vec3 d = b.x - a.x;
  const double dist = d.norm(), gap0 = dist - a.radius - b.radius;
  const BondGeometry geo = golden_bond_geometry(a.radius, b.radius, gap0, D, false);
  BondState s = make_bond(geo, d / dist, gap0, Vec3::Zero());
  s.flags |= kBondCarriesDashpot;
  const Record r{g, name};
  if (m == Motion::Normal) {  // what does not depend on the motion, once per type
    g.comment(name + ": creation");
    record_geometry(r["geometry"], geo);
    for (const Ball* e : {&a, &b}) {
      BodyStiffness st;
      if (gap0 < 0.0) add_contact_stiffness(st, law, e->radius + 0.5 * gap0);
      add_bond_stiffness(st, law, s, std::pow(e->radius + 0.5 * gap0, 2), gap0 < 0.0);
      record_stiffness(r[e == &a ? "stiffness.a" : "stiffness.b"], law, st, e->mass, e->inertia(), e->radius);
    }
  }
  g.comment(name + ": " + motion_name(m) + ", " + std::to_string(kBondSteps) + " steps");
  Vec3 force_on_b, torque_on_a, torque_on_b;
  for (int step = 0; step < kBondSteps; ++step) {
    a.drift(kDt);
    b.drift(kDt);
    step_pair_bond(a, b, law, s, force_on_b, torque_on_a, torque_on_b);
  }
  const Record rm = r[motion_name(m)];
  record_bond_state(rm, s);
  rm("force_on_b", force_on_b);
  rm("torque_on_a", torque_on_a);
  rm("torque_on_b", torque_on_b);
  rm("damp_force", vec(s.damp_force));
  rm("dashpot_energy", s.dashpot_energy);
}

/// BS-C / BS-N: sphere A (R 20 mm, turned) under the bottom face of the sleeper at gap `gap`,
/// moving against it. Created as create_bond_records creates wall bonds (BS-N: seven sub-bonds whose
/// offsets are fixed in the sphere's frame, the centre one carrying the dashpot) and advanced as
/// Simulation::bond_forces advances them. Only the bond loads are recorded: the pair dashpot of a
/// BS-N group is computed inside bond_forces itself, not by a physics function.
void sleeper_bond_case(Golden& g, const std::string& name, const ContactLaw& law, double D, double gap, Motion m) {
  const FixedWall wall = sleeper();
  Ball a(wall.x + wall.q * Vec3(0.02, 0.3, -wall.half.z() - 0.02 - gap), 0.02);
  a.q = Quat(Eigen::AngleAxisd(0.7, Vec3(1.0, 1.0, 0.0).normalized()));
  const ClosestFeature cf0 = wall.closest(a.x);
  Vec3 v_rel, w_rel;  // of the sleeper relative to the sphere
  relative_motion(m, cf0.normal, perpendicular(cf0.normal, Vec3(2.0, 1.0, 2.0)), v_rel, w_rel);
  a.v = -v_rel;
  a.w = -w_rel;
  const double gap0 = cf0.distance - a.radius;
  const BondGeometry geo = golden_bond_geometry(a.radius, 0.0, gap0, D, true);
  std::vector<BondState> bonds;
  if (geo.sub_bonds == 7) {
    for (const Vec3& off : sub_bond_offsets(cf0.normal, geo.sub_offset))
      bonds.push_back(make_bond(geo, cf0.normal, gap0, a.q.conjugate() * off));
  } else {
    bonds.push_back(make_bond(geo, cf0.normal, gap0, Vec3::Zero()));
  }
  bonds[0].flags |= kBondCarriesDashpot;
  const Record r{g, name};
  if (m == Motion::Normal) {
    g.comment(name + ": creation");
    record_geometry(r["geometry"], geo);
    BodyStiffness st;
    if (gap0 < 0.0) add_contact_stiffness(st, law, a.radius - 0.5 * (a.radius - cf0.distance));
    for (std::size_t k = 0; k < bonds.size(); ++k) {
      const double off2 = vec(bonds[k].offset_body).squaredNorm();
      add_bond_stiffness(st, law, bonds[k], std::pow(a.radius + 0.5 * gap0, 2) + off2, gap0 < 0.0);
      if (bonds.size() > 1) r["geometry.sub" + std::to_string(k)]("offset_body", vec(bonds[k].offset_body));
    }
    record_stiffness(r["stiffness.a"], law, st, a.mass, a.inertia(), a.radius);
  }
  g.comment(name + ": " + motion_name(m) + ", " + std::to_string(kBondSteps) + " steps");
  Vec3 force_on_a, torque_on_a, force_on_wall, torque_on_wall;
  for (int step = 0; step < kBondSteps; ++step) {
    a.drift(kDt);
    force_on_a = torque_on_a = force_on_wall = torque_on_wall = Vec3::Zero();
    const ClosestFeature cf = wall.closest(a.x);
    const Vec3& n = cf.normal;
    const Vec3 xc = a.x + (a.radius + 0.5 * (cf.distance - a.radius)) * n;
    for (BondState& s : bonds) {
      Vec3 off = a.q * vec(s.offset_body);
      off -= off.dot(n) * n;
      const Vec3 arm_a = xc + off - a.x, arm_b = xc + off - wall.x;
      const Vec3 v = -(a.v + a.w.cross(arm_a));  // the sleeper is at rest
      const FrameRotation rot(vec(s.normal_old), n, (0.5 * kDt * a.w.dot(n)) * n);
      const BondLoad load = update_bond(s, rot, n, v * kDt, -a.w * kDt);
      force_on_a -= load.force_on_b;
      torque_on_a -= arm_a.cross(load.force_on_b) + load.moment_on_b;
      force_on_wall += load.force_on_b;
      torque_on_wall += arm_b.cross(load.force_on_b) + load.moment_on_b;
    }
  }
  const Record rm = r[motion_name(m)];
  double energy = 0.0;
  for (std::size_t k = 0; k < bonds.size(); ++k) {
    record_bond_state(bonds.size() > 1 ? rm["sub" + std::to_string(k)] : rm, bonds[k]);
    energy += bond_strain_energy(bonds[k]);
  }
  if (bonds.size() > 1) rm("group_strain_energy", energy);
  rm("force_on_a", force_on_a);
  rm("torque_on_a", torque_on_a);
  rm("force_on_sleeper", force_on_wall);
  rm("torque_on_sleeper", torque_on_wall);
}

Golden bond_family(const ContactLaw& law) {
  const GlueLayer glue = golden_glue();
  Golden g{"bonds.txt",
           {"Golden data (b): the four bond types of the revised parallel bond (bond_geometry.hpp, bond_law.hpp).",
            "Glue 48 kg/m^3, rho_g 1100, V_bed 0.063 m^3, sum S_i 7.623 m^2 (glue_layer -> D); E* 39 MPa, eta 1.5, disk",
            "section, BS-N refined into 7 sub-bonds. BB: spheres R 0.02 and 0.015, gap -0.2 mm (C) or +0.2 mm (N);",
            "BS: sphere R 0.02 under a sleeper face, same gaps. Motion of B relative to A: normal (0.05 m/s opening),",
            "shear (0.05 m/s), twist and bend (5 rad/s), combined (all four); dt 1e-6 s, 5 steps.",
            "BB bonds run the engine's lane kernel (bond_batch.hpp) with the pair dashpot they carry while apart;",
            "BS bonds are advanced as Simulation::bond_forces advances wall bonds (bond loads only).",
            "geometry = creation values, stiffness = time-step stiffness sums with body_step_estimate. SI units."},
           {}};
  g.comment("glue layer");
  const Record r{g, "glue"};
  r("mass", glue.mass);
  r("thickness", glue.thickness);
  r("critical", glue.critical);
  const double D = glue.critical, gap = 2e-4;
  for (Motion m : kMotions) pair_bond_case(g, "bb_contact", law, D, -gap, m);
  for (Motion m : kMotions) pair_bond_case(g, "bb_noncontact", law, D, gap, m);
  for (Motion m : kMotions) sleeper_bond_case(g, "bs_contact", law, D, -gap, m);
  for (Motion m : kMotions) sleeper_bond_case(g, "bs_noncontact", law, D, gap, m);
  return g;
}

}  // namespace

TEST(Golden, Bonds) { check_golden(bond_family(spec_law())); }
