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
#include <gtest/gtest.h>

#include "dem/core/pebble_store.hpp"
#include "dem/physics/bond_batch.hpp"
#include "dem/physics/bond_geometry.hpp"
#include "dem/physics/bond_law.hpp"
#include "dem/physics/contact_law.hpp"
#include "dem/physics/rigid_rotation.hpp"
#include "dem/physics/timestep.hpp"
#include "dem/physics/wall_geometry.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#ifndef DEM_GOLDEN_DIR
#error "DEM_GOLDEN_DIR (the directory of the golden files) must be defined by the build"
#endif

using namespace dem;
using namespace dem::phys;

namespace {

// ---------------------------------------------------------------------------------------------
// Golden files: "key = value" lines and '#' comments. A value is printed with %.17g, which reads
// back as the same double. A key is "<group>.<record...>.<quantity>", plus ".x", ".y", ".z" for the
// components of a vector. The group is a law variant, a bond type or the clump pair; the quantity
// name (the last part before a component) is the value's kind.

// Tolerance: |got - expected| <= kRelativeTolerance |expected| + kFloorFraction m, both 1e-11, where
// m is the largest |expected| of the same kind in the same group.
// On one machine and build the values come out bit for bit (serial, fixed operation order), and an
// -O0 build of this file gives the same bits as -O3: without contraction or fast-math the compiler
// may not reorder. What can move a result is rounding done differently: another libm (sin, cos of
// the BS-N layout), or fused multiply-adds. Built with -ffp-contract=fast (every a*b+c fused), this
// file's values moved by up to 1.7e-12 (|expected| + m), 99 % of them by less than 1e-12 (the
// largest: energies of the sleeper-edge contact, whose overlap R - distance is a difference of
// lengths 1000 times larger). 1e-11 is above that, and still 100 times below what a change of the
// physics does: a stiffness changed by 1e-9 relative moves dozens to hundreds of values by ~1e-9.
// A mere reordering of operations passes (the bitwise rank-count tests guard the bits).
// The floor: a component that is zero up to rounding (the twisting moment of a pure shear, the
// shear force of a pure opening) carries rounding relative to the size of its quantity, not to
// itself; the group keeps the benchmark law's small forces from being measured against the spec
// law's larger ones.
constexpr double kRelativeTolerance = 1e-11;
constexpr double kFloorFraction = 1e-11;

/// Regeneration is asked for by the environment, so that the test runs unchanged under ctest and
/// mpiexec otherwise.
bool regenerating() {
  const char* v = std::getenv("DEM_GOLDEN_REGENERATE");
  return v && std::string(v) == "1";
}

/// The values of one family, in file order (a line with an empty key is a comment).
struct Golden {
  struct Line {
    std::string key;
    double value;
    std::string comment;
  };
  std::string file;
  std::vector<std::string> header;
  std::vector<Line> lines;

  void put(const std::string& key, double v) { lines.push_back({key, v, ""}); }
  void comment(const std::string& text) { lines.push_back({"", 0.0, text}); }
  std::size_t values() const {
    return (std::size_t)std::count_if(lines.begin(), lines.end(), [](const Line& l) { return !l.key.empty(); });
  }
};

/// The keys of one record: r("force", F) files "<prefix>.force.x", ".y", ".z".
struct Record {
  Golden& golden;
  std::string prefix;
  void operator()(const std::string& name, double v) const { golden.put(prefix + "." + name, v); }
  void operator()(const std::string& name, const Vec3& v) const {
    for (int d = 0; d < 3; ++d) golden.put(prefix + "." + name + "." + "xyz"[d], v[d]);
  }
  Record operator[](const std::string& name) const { return {golden, prefix + "." + name}; }
};

Vec3 vec(const double* v) { return Vec3(v[0], v[1], v[2]); }

/// "<group>:<kind>" of a key: the values whose size sets its tolerance floor.
std::string floor_class(const std::string& key) {
  std::string k = key;
  if (k.size() > 2 && k[k.size() - 2] == '.' && (k.back() == 'x' || k.back() == 'y' || k.back() == 'z'))
    k.resize(k.size() - 2);
  return k.substr(0, k.find('.')) + ":" + k.substr(k.rfind('.') + 1);
}

void write_golden(const std::string& path, const Golden& g) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr) << "cannot write " << path;
  for (const std::string& h : g.header) std::fprintf(f, "# %s\n", h.c_str());
  std::fprintf(f, "#\n# Compared with relative tolerance %g plus %g x the largest |value| of the same quantity in the same\n"
                  "# group (first part of the key); see mpi_tests/golden/README.md.\n"
                  "# Regenerate: DEM_GOLDEN_REGENERATE=1 build/mpi_tests/test_golden\n",
               kRelativeTolerance, kFloorFraction);
  for (const Golden::Line& l : g.lines) {
    if (l.key.empty()) std::fprintf(f, "\n# %s\n", l.comment.c_str());
    else std::fprintf(f, "%s = %.17g\n", l.key.c_str(), l.value);
  }
  std::fclose(f);
}

/// key -> value of a golden file; `error` says why it could not be read.
std::map<std::string, double> read_golden(const std::string& path, std::string& error) {
  std::map<std::string, double> out;
  std::ifstream in(path);
  if (!in) {
    error = "cannot open " + path;
    return out;
  }
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || line[0] == '#') continue;
    const std::size_t eq = line.find(" = ");
    char* end = nullptr;
    const double v = eq == std::string::npos ? 0.0 : std::strtod(line.c_str() + eq + 3, &end);
    if (eq == std::string::npos || end == line.c_str() + eq + 3 || *end != '\0' ||
        !out.emplace(line.substr(0, eq), v).second) {
      error = path + ":" + std::to_string(number) + ": not a new 'key = value' line: " + line;
      return out;
    }
  }
  return out;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// Every disagreement between a file and the recomputed values, one message each.
std::vector<std::string> differences(const std::string& path, const std::map<std::string, double>& expected,
                                     const Golden& got) {
  std::map<std::string, double> floor;
  for (const auto& [key, v] : expected) {
    double& f = floor[floor_class(key)];
    f = std::max(f, kFloorFraction * std::abs(v));
  }
  std::vector<std::string> out;
  std::map<std::string, bool> computed;
  for (const Golden::Line& l : got.lines) {
    if (l.key.empty()) continue;
    computed[l.key] = true;
    const auto it = expected.find(l.key);
    if (it == expected.end()) {
      out.push_back(path + ": key " + l.key + " is computed (" + num(l.value) + ") but not in the file");
      continue;
    }
    const double tol = kRelativeTolerance * std::abs(it->second) + floor[floor_class(l.key)];
    const double diff = std::abs(l.value - it->second);
    if (!(diff <= tol))  // NaN fails too
      out.push_back(path + ": key " + l.key + ": expected " + num(it->second) + ", got " + num(l.value) +
                    " (difference " + num(diff) + ", tolerance " + num(tol) + ")");
  }
  for (const auto& [key, v] : expected)
    if (!computed.count(key)) out.push_back(path + ": key " + key + " is in the file but no longer computed");
  return out;
}

std::string golden_path(const Golden& g) { return std::string(DEM_GOLDEN_DIR) + "/" + g.file; }

/// Compare a family with its file, or rewrite the file (DEM_GOLDEN_REGENERATE=1) and check that
/// it reads back to the same bits.
void check_golden(const Golden& got) {
  const std::string path = golden_path(got);
  if (regenerating()) {
    write_golden(path, got);
    std::string error;
    const auto back = read_golden(path, error);
    ASSERT_TRUE(error.empty()) << error;
    for (const Golden::Line& l : got.lines) {
      if (l.key.empty()) continue;
      ASSERT_EQ(back.at(l.key), l.value) << path << ": " << l.key << " does not round-trip";
    }
    std::printf("[ golden   ] rewrote %s (%zu values)\n", path.c_str(), got.values());
    return;
  }
  std::string error;
  const auto expected = read_golden(path, error);
  ASSERT_TRUE(error.empty()) << error << " (regenerate: DEM_GOLDEN_REGENERATE=1 build/mpi_tests/test_golden)";
  const std::vector<std::string> diffs = differences(path, expected, got);
  constexpr std::size_t kShown = 25;
  for (std::size_t k = 0; k < std::min(kShown, diffs.size()); ++k) ADD_FAILURE() << diffs[k];
  if (diffs.size() > kShown) ADD_FAILURE() << "... and " << diffs.size() - kShown << " more differences in " << path;
  EXPECT_TRUE(diffs.empty()) << diffs.size() << " of " << got.values() << " values differ from " << path;
}

// ---------------------------------------------------------------------------------------------
// Shared inputs (SI units): ballast-sized spheres (spec §7) and the production step size (T12).

constexpr double kDensity = 2650.0;
constexpr double kDt = 1e-6;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The spec's law (§1, Table 2) with the damping of the 48 kg/m^3 glue runs; PFC switches.
ContactLaw spec_law() {
  ContactLaw law;
  law.kn = 5.0e7;
  law.ks = 3.3e7;
  law.friction = 0.5;
  law.beta_n = law.beta_s = 0.15;
  return law;
}

/// The benchmark law of inputs/bench/s1_settle.opts (LAMMPS gran/hooke/history, LIGGGHTS
/// hooke/stiffness).
ContactLaw bench_law() {
  ContactLaw law;
  law.kn = 2.0e6;
  law.ks = 1.32e6;
  law.friction = 0.5;
  law.dashpot = DashpotForm::MassProportional;
  law.gamma_n = 1.58e4;
  law.gamma_s = 0.0;
  law.coulomb = CoulombBase::Total;
  law.arm = TorqueArm::Radius;
  law.rotation = ShearRotation::Project;
  return law;
}

/// A sphere moved kinematically by its own velocity and spin.
struct Ball {
  Vec3 x, v = Vec3::Zero(), w = Vec3::Zero();
  double radius, mass;
  Quat q = Quat::Identity();

  Ball(const Vec3& centre, double r) : x(centre), radius(r), mass(kDensity * 4.0 / 3.0 * M_PI * r * r * r) {}
  void drift(double dt) {
    x += dt * v;
    const double angle = dt * w.norm();
    if (angle > 0.0) q = (Quat(Eigen::AngleAxisd(angle, w.normalized())) * q).normalized();
  }
  ContactEnd end() const { return {x, x, v, w, radius, mass}; }
  double inertia() const { return 0.4 * mass * radius * radius; }
};

/// A fixed wall of one of the shapes of wall_geometry.hpp (closest_on_plane, closest_on_box).
struct FixedWall {
  WallShape shape;
  Vec3 x;                   ///< a point of the plane, or the box centre (the lever-arm reference)
  Vec3 inward = Vec3::UnitZ();
  Quat q = Quat::Identity();
  Vec3 half = Vec3::Zero();
  ClosestFeature closest(const Vec3& p) const {
    return shape == WallShape::Plane ? closest_on_plane(x, inward, p) : closest_on_box(x, q, half, p);
  }
  ContactEnd end(const ClosestFeature& cf) const { return {cf.point, x, Vec3::Zero(), Vec3::Zero(), 0.0, kInf}; }
};

/// A floor tilted so that no component of its normal vanishes.
FixedWall tilted_floor() {
  FixedWall w{WallShape::Plane, Vec3(0.01, -0.02, 0.005)};
  w.inward = Vec3(0.1, -0.2, 1.0).normalized();
  return w;
}

/// A sleeper (0.26 x 2.6 x 0.2 m) turned about a generic axis.
FixedWall sleeper() {
  FixedWall w{WallShape::Box, Vec3(0.3, 0.1, 0.25)};
  w.q = Quat(Eigen::AngleAxisd(0.4, Vec3(0.2, 0.3, 1.0).normalized()));
  w.half = Vec3(0.13, 1.3, 0.1);
  return w;
}

/// The unit vector along the part of `hint` perpendicular to n.
Vec3 perpendicular(const Vec3& n, const Vec3& hint) { return (hint - hint.dot(n) * n).normalized(); }

// Time-step stiffness sums (spec T12), per contact and bond point as Simulation::estimate_time_step
// adds them. A contact: k_n, and k_s |r_c|^2.
void add_contact_stiffness(BodyStiffness& s, const ContactLaw& law, double arm) {
  s.k_tran += law.kn;
  s.k_rot += law.ks * arm * arm;
}
// A bond point: K_n, and K_s |r_c|^2 + max(K_bend, K_twist); a bond that carries its pair's
// dashpot while the spheres do not touch also counts the contact it stands for.
void add_bond_stiffness(BodyStiffness& s, const ContactLaw& law, const BondState& b, double arm2, bool touching) {
  s.k_tran += b.Kn();
  s.k_rot += b.Ks() * arm2 + std::max(b.Kbend(), b.Ktwist());
  if (!touching && (b.flags & kBondCarriesDashpot)) add_contact_stiffness(s, law, std::sqrt(arm2));
}
void record_stiffness(const Record& r, const ContactLaw& law, const BodyStiffness& s, double mass, double inertia_min,
                      double radius) {
  r("k_tran", s.k_tran);
  r("k_rot", s.k_rot);
  r("dt_estimate", body_step_estimate(mass, inertia_min, s, law.kn, law.ks, radius));
}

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
  step_bond_lanes(L, st, kDt, DashpotCoefficients(law), true);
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
      const ContactEnd ea{rows.x[p.a], pebbles.centroid[p.a], rows.v[p.a], rows.w[p.a], rows.radius[p.a], rows.mass[p.a]};
      const ContactEnd eb{rows.x[p.b], pebbles.centroid[p.b], rows.v[p.b], rows.w[p.b], rows.radius[p.b], rows.mass[p.b]};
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
      for (int e : {p.a, p.b}) add_contact_stiffness(stiffness[e], law, (xc - pebbles.centroid[e]).norm());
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

TEST(Golden, Bonds) { check_golden(bond_family(spec_law())); }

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
