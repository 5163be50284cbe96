// Golden reference data (issue 17, item 7, in the manner of LAMMPS unittest/force-styles): fixed
// configurations of the contact law (spec and benchmark variants; sphere-sphere, sphere-plane and
// sphere-sleeper; sticking and sliding), of the four revised bond types under normal, shear, twist,
// bending and combined motion, and of a pair of clumps, recomputed with the MPI-free physics code
// and compared with the text files in mpi_tests/golden (its README.md describes each file).
//
// Why: the closed-form tests (test_contact_law, test_bond_law, ...) hold the physics within their
// tolerances; these files pin every recorded number, so any change of a result shows up here and
// has to be accepted on purpose, by regenerating the files and reviewing their diff:
//   DEM_GOLDEN_REGENERATE=1 build/mpi_tests/test_golden
//
// Every configuration drives its bodies kinematically (prescribed velocities and spins, no force
// acts back), so a value depends on the law and the geometry code only. Each step follows the
// engine's order: drift the positions, then evaluate with the step's velocities (spec §0).

#include "golden_data.hpp"

using namespace dem;
using namespace dem::phys;
using namespace dem::test::golden;

namespace {

// ---------------------------------------------------------------------------------------------
// (a) The contact law.

enum class Partner { Sphere, Plane, Sleeper };
const char* partner_name(Partner p) { return p == Partner::Sphere ? "sphere" : p == Partner::Plane ? "plane" : "sleeper"; }

constexpr int kContactSteps = 10;
constexpr double kStickSpeed = 0.2, kSlideSpeed = 5.0;  // tangential [m/s]

/// Sphere A (R 20 mm) against sphere B (R 15 mm), a tilted floor, or a sleeper's bottom edge, at
/// 20 um overlap, approaching at 0.02 m/s and sliding by `tangential` m/s; the spheres spin.
struct ContactScene {
  Partner partner;
  Ball a{Vec3(0.11, 0.23, 0.31), 0.02}, b{Vec3::Zero(), 0.015};
  FixedWall wall{WallShape::Plane, Vec3::Zero()};

  ContactScene(Partner p, double tangential) : partner(p) {
    const double overlap = 2e-5, approach = 0.02;
    Vec3 n;  // A to B
    if (p == Partner::Sphere) {
      n = Vec3(2.0, -1.0, 2.0) / 3.0;
      b.x = a.x + (a.radius + b.radius - overlap) * n;
    } else if (p == Partner::Plane) {
      wall = tilted_floor();
      n = -wall.inward;
      a.x = wall.x + perpendicular(wall.inward, Vec3(0.3, 0.1, 0.0)) * 0.05 + (a.radius - overlap) * wall.inward;
    } else {
      wall = sleeper();  // the edge of its -z and +x faces, approached at 45 deg
      const Vec3 out = Vec3(1.0, 0.0, -1.0).normalized();
      a.x = wall.x + wall.q * (Vec3(wall.half.x(), 0.2, -wall.half.z()) + (a.radius - overlap) * out);
      n = -(wall.q * out);
    }
    const Vec3 v_rel = -approach * n + tangential * perpendicular(n, Vec3(0.3, 1.0, -0.2));  // B relative to A
    a.w = Vec3(3.0, -5.0, 2.0);
    if (p == Partner::Sphere) {
      a.v = Vec3(0.01, 0.02, -0.03);
      b.v = a.v + v_rel;
      b.w = Vec3(-4.0, 1.0, 6.0);
    } else {
      a.v = -v_rel;
    }
  }
  void drift() {
    a.drift(kDt);
    if (partner == Partner::Sphere) b.drift(kDt);
  }
  /// This step's unit normal (A to B), overlap and contact end B, as the pair and wall loops find them.
  void geometry(Vec3& n, double& overlap, ContactEnd& eb) const {
    if (partner == Partner::Sphere) {
      const Vec3 d = b.x - a.x;
      const double dist = d.norm();
      n = d * (1.0 / dist);
      overlap = a.radius + b.radius - dist;
      eb = b.end();
    } else {
      const ClosestFeature cf = wall.closest(a.x);
      n = cf.normal;
      overlap = a.radius - cf.distance;
      eb = wall.end(cf);
    }
  }
};

void record_contact(const Record& r, const ContactLaw& law, const ContactResult& res, const ContactHistory& h,
                    const Vec3& n, double overlap) {
  r("overlap", overlap);
  r("normal", n);
  r("point", res.point);
  r("force_on_b", res.force_on_b);
  r("torque_on_a", res.torque_on_a);
  r("torque_on_b", res.torque_on_b);
  r("d_slip", res.d_slip);
  r("d_dashpot", res.d_dashpot);
  r("shear", vec(h.shear));
  r("fn", h.fn);
  r("damp_force", vec(h.damp_force));
  r("slip_energy", h.slip_energy);
  r("dashpot_energy", h.dashpot_energy);
  r("strain_energy", strain_energy(law, h, overlap));
}

/// One configuration: kContactSteps steps (records after the first and the last), the time-step
/// stiffness at the last geometry, then the contact opens (released energy, dashpot tail).
/// Sphere pairs run the compile-time Variant as Simulation::pair_forces does, walls the run-time
/// switches as Simulation::wall_forces does.
template <class Variant>
void contact_case(Golden& g, const std::string& name, const ContactLaw& law, ContactScene s, bool slides) {
  ASSERT_TRUE(Variant::matches(law)) << name;
  g.comment(name + ": " + partner_name(s.partner) + ", " + (slides ? "sliding" : "sticking"));
  const Record r{g, name};
  ContactHistory h{};
  Vec3 n;
  double overlap = 0.0;
  ContactEnd eb{};
  for (int step = 1; step <= kContactSteps; ++step) {
    s.drift();
    s.geometry(n, overlap, eb);
    const ContactEnd ea = s.a.end();
    const ContactResult res =
        s.partner == Partner::Sphere
            ? evaluate_touching<true, Variant>(law, ea, eb, n, overlap, effective_mass(ea.mass, eb.mass), kDt, h)
            : evaluate_touching<true, RuntimeVariant>(law, ea, eb, n, overlap, effective_mass(ea.mass, eb.mass), kDt, h);
    if (step == 1 || step == kContactSteps) record_contact(r["step" + std::to_string(step)], law, res, h, n, overlap);
  }
  EXPECT_EQ(h.slip_energy > 0.0, slides) << name << ": the configuration no longer " << (slides ? "slides" : "sticks");
  // Lever arms of a sphere's contact: R - delta/2 (estimate_time_step, spheres).
  BodyStiffness sa, sb;
  add_contact_stiffness(sa, law, s.a.radius - 0.5 * overlap);
  record_stiffness(r["stiffness.a"], law, sa, s.a.mass, s.a.inertia(), s.a.radius);
  if (s.partner == Partner::Sphere) {
    add_contact_stiffness(sb, law, s.b.radius - 0.5 * overlap);
    record_stiffness(r["stiffness.b"], law, sb, s.b.mass, s.b.inertia(), s.b.radius);
  }
  // The contact opens: A steps back 1 um clear; the loops book what the shear spring still holds
  // and the second half of the last dashpot work.
  s.a.x -= (overlap + 1e-6) * n;
  s.geometry(n, overlap, eb);
  double tail = 0.0;
  const double released = open_contact(law, h, opening_velocity(s.a.end(), eb, h), kDt, tail);
  r("open.released", released);
  r("open.dashpot_tail", tail);
}

Golden contact_family(const ContactLaw& spec, const ContactLaw& bench) {
  Golden g{"contact_law.txt",
           {"Golden data (a): the linear contact law (include/dem/physics/contact_law.hpp), both compiled variants:",
            "spec = SpecVariant (kn 5e7, ks 3.3e7, mu 0.5, beta 0.15), bench = BenchVariant (inputs/bench/s1_settle.opts).",
            "Sphere A (R 0.02, rho 2650) against sphere B (R 0.015), a tilted plane, or a sleeper edge (oriented box),",
            "20 um initial overlap, approach 0.02 m/s, tangential 0.2 (stick) or 5 m/s (slide), spins; dt 1e-6 s, 10 steps.",
            "Records: step1 and step10 (force on B, torques on A and B about their centroids, history, energies),",
            "stiffness.a/.b = the time-step stiffness sums (BodyStiffness) and body_step_estimate, open = opening.",
            "SI units."},
           {}};
  for (Partner p : {Partner::Sphere, Partner::Plane, Partner::Sleeper})
    for (bool slides : {false, true}) {
      const std::string what = std::string(".") + partner_name(p) + (slides ? ".slide" : ".stick");
      const ContactScene scene(p, slides ? kSlideSpeed : kStickSpeed);
      contact_case<SpecVariant>(g, "spec" + what, spec, scene, slides);
      contact_case<BenchVariant>(g, "bench" + what, bench, scene, slides);
    }
  return g;
}


// ---------------------------------------------------------------------------------------------
// (c) A pair of clumps.

constexpr int kClumpSteps = 6;

/// Two stones of three and four pebbles (body frames, origin at the centroid) that touch through
/// two pebble pairs when clump 1 sits 26.47 mm along clump 0's x axis, turned by 0.04 rad.
ShapeTable clump_templates() {
  ClumpShape three, four;
  three.center = {Vec3(-0.011, 0.0, 0.004), Vec3(0.006, -0.009, -0.002), Vec3(0.006, 0.010, -0.001)};
  three.radius = {0.009, 0.008, 0.00705};
  four.center = {Vec3(0.010, 0.001, 0.003), Vec3(-0.005, 0.0095, 0.0), Vec3(-0.005, -0.0095, -0.001), Vec3(0.004, 0.0, -0.009)};
  four.radius = {0.008, 0.0082, 0.0079, 0.006};
  return {three, four};
}

void clump_family_into(Golden& g, const ContactLaw& law) {
  const ShapeTable shapes = clump_templates();
  BodyStore bodies;
  bodies.resize(2);
  bodies.n_owned = 2;
  const Quat frame(Eigen::AngleAxisd(0.6, Vec3(1.0, -2.0, 0.5).normalized()));  // the pair's generic orientation
  const Quat tilt(Eigen::AngleAxisd(0.04, Vec3(0.3, 0.2, 1.0).normalized()));
  const Vec3 x0(0.2, 0.1, 0.05);
  const Vec3 positions[2] = {x0, x0 + frame * Vec3(0.02647, 0.0, 0.0)};
  const Quat orientations[2] = {frame, frame * tilt};
  const double masses[2] = {0.04, 0.045};
  const Vec3 inertias[2] = {Vec3(2.5e-6, 3.5e-6, 4.2e-6), Vec3(3.0e-6, 3.8e-6, 5.0e-6)};
  const Vec3 velocities[2] = {Vec3(0.02, 0.01, -0.01), Vec3(-0.03, 0.12, 0.04)};
  const Vec3 spins[2] = {Vec3(4.0, -6.0, 3.0), Vec3(-5.0, 2.0, 7.0)};
  for (std::size_t i = 0; i < 2; ++i) {
    bodies.gid[i] = (GlobalId)i + 1;
    bodies.x[i] = bodies.x_ref[i] = positions[i];
    bodies.q[i] = bodies.q_ref[i] = orientations[i];
    bodies.shape[i] = (std::int64_t)i;
    bodies.scale[i] = 1.0;
    bodies.radius[i] = shapes[i].bounding_radius();
    bodies.mass[i] = masses[i];
    bodies.inertia[i] = inertias[i];
    bodies.v[i] = velocities[i];
    bodies.angmom[i] = world_momentum(orientations[i], inertias[i], spins[i]);
    bodies.image[i] = 0;
  }
  PebbleStore pebbles;
  pebbles.build(bodies, shapes);
  const BodyStore& rows = pebbles.rows;
  const double meff = effective_mass(masses[0], masses[1]);
  // Candidate pairs in the pair loop's order: pebbles of clump 0 against those of clump 1.
  struct Pair {
    int a, b;
    ContactHistory h{};
  };
  std::vector<Pair> pairs;
  for (int a = pebbles.first[0]; a < pebbles.first[1]; ++a)
    for (int b = pebbles.first[1]; b < pebbles.first[2]; ++b) pairs.push_back({a, b});
  std::vector<BodyStiffness> stiffness(rows.size());
  for (int step = 1; step <= kClumpSteps; ++step) {
    // The clumps' drift (Simulation::kick_drift without the kicks): torque-free rotation, which
    // gives the half-step spin.
    for (std::size_t i = 0; i < 2; ++i) {
      bodies.x[i] += kDt * bodies.v[i];
      bodies.w[i] = rotate_free(bodies.q[i], bodies.angmom[i], bodies.inertia[i], kDt);
    }
    pebbles.update(bodies, 0, 2);
    pebbles.clear_forces();
    std::fill(stiffness.begin(), stiffness.end(), BodyStiffness{});
    const Record rs = Record{g, "clumps"}["step" + std::to_string(step)];
    const bool recorded = step == 1 || step == kClumpSteps;
    if (recorded) g.comment("clumps: step " + std::to_string(step));
    int touching = 0;
    double strain = 0.0, slip = 0.0, dashpot = 0.0;
    for (Pair& p : pairs) {
      const Vec3 d = rows.x[p.b] - rows.x[p.a];
      const double reach = rows.radius[p.a] + rows.radius[p.b], dist = d.norm();
      if (dist >= reach) continue;  // the touching pairs of this configuration never open
      // A pebble's centroid, velocity and spin are its stone's (PebbleStore keeps no copies).
      const int sa = pebbles.body[p.a], sb = pebbles.body[p.b];
      const ContactEnd ea{rows.x[p.a], bodies.x[sa], bodies.v[sa], bodies.w[sa], rows.radius[p.a], rows.mass[p.a]};
      const ContactEnd eb{rows.x[p.b], bodies.x[sb], bodies.v[sb], bodies.w[sb], rows.radius[p.b], rows.mass[p.b]};
      const ContactResult res = evaluate_touching<true, SpecVariant>(law, ea, eb, d * (1.0 / dist), reach - dist, meff, kDt, p.h);
      pebbles.rows.force[p.b] += res.force_on_b;
      pebbles.rows.force[p.a] -= res.force_on_b;
      pebbles.rows.torque[p.a] += res.torque_on_a;
      pebbles.rows.torque[p.b] += res.torque_on_b;
      ++touching;
      strain += strain_energy(law, p.h, reach - dist);
      slip += p.h.slip_energy;
      dashpot += p.h.dashpot_energy;
      // A pebble's lever arm reaches from its clump's centroid (estimate_time_step, clumps).
      const double delta = reach - dist;
      const Vec3 xc = rows.x[p.a] + (rows.radius[p.a] - 0.5 * delta) / dist * d;
      for (int e : {p.a, p.b}) add_contact_stiffness(stiffness[e], law, (xc - bodies.x[pebbles.body[e]]).norm());
      if (recorded) {
        const Record rp = rs["pebbles_" + std::to_string(p.a) + "_" + std::to_string(p.b)];
        rp("overlap", reach - dist);
        rp("force_on_b", res.force_on_b);
        rp("torque_on_a", res.torque_on_a);
        rp("torque_on_b", res.torque_on_b);
        rp("shear", vec(p.h.shear));
        rp("fn", p.h.fn);
      }
    }
    ASSERT_GE(touching, 2) << "the clumps must touch through two pebble pairs";
    for (std::size_t i = 0; i < 2; ++i) bodies.force[i] = bodies.torque[i] = Vec3::Zero();
    pebbles.reduce(bodies);
    // Newton's third law for forces and for torques about the origin (no contact moments).
    const Vec3 net_force = bodies.force[0] + bodies.force[1];
    const Vec3 net_torque = bodies.torque[0] + bodies.torque[1] + bodies.x[0].cross(bodies.force[0]) +
                            bodies.x[1].cross(bodies.force[1]);
    EXPECT_LT(net_force.norm(), 1e-12 * bodies.force[0].norm()) << "step " << step;
    EXPECT_LT(net_torque.norm(), 1e-12 * bodies.force[0].norm() * x0.norm()) << "step " << step;
    if (!recorded) continue;
    rs("touching_pairs", (double)touching);
    rs("strain_energy", strain);
    rs("slip_energy", slip);
    rs("dashpot_energy", dashpot);
    for (std::size_t i = 0; i < 2; ++i) {
      const Record rb = rs["clump" + std::to_string(i)];
      rb("position", bodies.x[i]);
      rb("spin", bodies.w[i]);
      rb("force", bodies.force[i]);
      rb("torque", bodies.torque[i]);
    }
  }
  g.comment("clumps: time-step stiffness at the last step");
  for (std::size_t i = 0; i < 2; ++i) {
    BodyStiffness s;
    for (int k = pebbles.first[i]; k < pebbles.first[i + 1]; ++k) {
      s.k_tran += stiffness[(std::size_t)k].k_tran;
      s.k_rot += stiffness[(std::size_t)k].k_rot;
    }
    record_stiffness(Record{g, "clumps.stiffness"}["clump" + std::to_string(i)], law, s, bodies.mass[i],
                     bodies.inertia[i].minCoeff(), bodies.radius[i]);
  }
}

Golden clump_family(const ContactLaw& law) {
  Golden g{"clump_pair.txt",
           {"Golden data (c): two rigid clumps (3 and 4 pebbles, core/clump_shapes.hpp, core/pebble_store.hpp) touching",
            "through two pebble pairs; the spec law (SpecVariant, beta 0.15; the engine refuses the radius lever arm with",
            "clumps). Each clump drifts with its velocity and torque-free rotation (rigid_rotation.hpp), dt 1e-6 s, 6 steps.",
            "Per clump: total force and torque about its centroid from its pebbles' contacts (PebbleStore::reduce);",
            "per touching pebble pair (row indices, clump 0's pebbles first): force, torques, shear; sums of the contact",
            "energies; stiffness = the clumps' time-step stiffness sums (pebble lever arms from the centroid). SI units."},
           {}};
  clump_family_into(g, law);
  return g;
}

}  // namespace


TEST(Golden, ContactLaw) { check_golden(contact_family(spec_law(), bench_law())); }


TEST(Golden, ClumpPair) { check_golden(clump_family(spec_law())); }

TEST(Golden, ComparisonFlagsAStiffnessChangedByOnePartInABillion) {
  // The files must catch a small change of the physics: the spec law with k_n scaled by 1 + 1e-9
  // differs from contact_law.txt in many values, and only in the spec cases.
  if (regenerating()) GTEST_SKIP() << "the files are being rewritten";
  ContactLaw stiffer = spec_law();
  stiffer.kn *= 1.0 + 1e-9;
  const Golden got = contact_family(stiffer, bench_law());
  std::string error;
  const auto expected = read_golden(golden_path(got), error);
  ASSERT_TRUE(error.empty()) << error;
  const std::vector<std::string> diffs = differences(golden_path(got), expected, got);
  EXPECT_GT(diffs.size(), 50u);
  for (const std::string& d : diffs) EXPECT_EQ(d.find("key bench."), std::string::npos) << d;
}
