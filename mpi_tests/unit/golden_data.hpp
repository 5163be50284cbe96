#pragma once
// The golden-data files and the fixtures the golden tests share (test_golden, test_golden_bonds):
// reading, writing and comparing the key = value files of mpi_tests/golden with their tolerance,
// the two contact laws, kinematic balls and walls, and the stiffness sums of the time step.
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

namespace dem::test::golden {


#ifndef DEM_GOLDEN_DIR
#error "DEM_GOLDEN_DIR (the directory of the golden files) must be defined by the build"
#endif

using namespace dem;
using namespace dem::phys;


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
inline bool regenerating() {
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

inline Vec3 vec(const double* v) { return Vec3(v[0], v[1], v[2]); }

/// "<group>:<kind>" of a key: the values whose size sets its tolerance floor.
inline std::string floor_class(const std::string& key) {
  std::string k = key;
  if (k.size() > 2 && k[k.size() - 2] == '.' && (k.back() == 'x' || k.back() == 'y' || k.back() == 'z'))
    k.resize(k.size() - 2);
  return k.substr(0, k.find('.')) + ":" + k.substr(k.rfind('.') + 1);
}

inline void write_golden(const std::string& path, const Golden& g) {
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
inline std::map<std::string, double> read_golden(const std::string& path, std::string& error) {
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

inline std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// Every disagreement between a file and the recomputed values, one message each.
inline std::vector<std::string> differences(const std::string& path, const std::map<std::string, double>& expected,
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

inline std::string golden_path(const Golden& g) { return std::string(DEM_GOLDEN_DIR) + "/" + g.file; }

/// Compare a family with its file, or rewrite the file (DEM_GOLDEN_REGENERATE=1) and check that
/// it reads back to the same bits.
inline void check_golden(const Golden& got) {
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

/// The spec's law (§1, Table 2) with the damping of the 48 kg/m^3 glue runs; PFC switches.
inline ContactLaw spec_law() {
  ContactLaw law;
  law.kn = 5.0e7;
  law.ks = 3.3e7;
  law.friction = 0.5;
  law.beta_n = law.beta_s = 0.15;
  return law;
}

/// The benchmark law of inputs/bench/s1_settle.opts (LAMMPS gran/hooke/history, LIGGGHTS
/// hooke/stiffness).
inline ContactLaw bench_law() {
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
inline FixedWall tilted_floor() {
  FixedWall w{WallShape::Plane, Vec3(0.01, -0.02, 0.005)};
  w.inward = Vec3(0.1, -0.2, 1.0).normalized();
  return w;
}

/// A sleeper (0.26 x 2.6 x 0.2 m) turned about a generic axis.
inline FixedWall sleeper() {
  FixedWall w{WallShape::Box, Vec3(0.3, 0.1, 0.25)};
  w.q = Quat(Eigen::AngleAxisd(0.4, Vec3(0.2, 0.3, 1.0).normalized()));
  w.half = Vec3(0.13, 1.3, 0.1);
  return w;
}

/// The unit vector along the part of `hint` perpendicular to n.
inline Vec3 perpendicular(const Vec3& n, const Vec3& hint) { return (hint - hint.dot(n) * n).normalized(); }

// Time-step stiffness sums (spec T12), per contact and bond point as Simulation::estimate_time_step
// adds them. A contact: k_n, and k_s |r_c|^2.
inline void add_contact_stiffness(BodyStiffness& s, const ContactLaw& law, double arm) {
  s.k_tran += law.kn;
  s.k_rot += law.ks * arm * arm;
}
// A bond point: K_n, and K_s |r_c|^2 + max(K_bend, K_twist); a bond that carries its pair's
// dashpot while the spheres do not touch also counts the contact it stands for.
inline void add_bond_stiffness(BodyStiffness& s, const ContactLaw& law, const BondState& b, double arm2, bool touching) {
  s.k_tran += b.Kn();
  s.k_rot += b.Ks() * arm2 + std::max(b.Kbend(), b.Ktwist());
  if (!touching && (b.flags & kBondCarriesDashpot)) add_contact_stiffness(s, law, std::sqrt(arm2));
}
inline void record_stiffness(const Record& r, const ContactLaw& law, const BodyStiffness& s, double mass, double inertia_min,
                      double radius) {
  r("k_tran", s.k_tran);
  r("k_rot", s.k_rot);
  r("dt_estimate", body_step_estimate(mass, inertia_min, s, law.kn, law.ks, radius));
}


}  // namespace dem::test::golden
