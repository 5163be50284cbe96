// Stone shapes: mesh mass properties against closed forms (cube, box, icosahedron, a moved box),
// mesh validation, STL import (ASCII and binary files written here by hand) and its errors, convex
// hulls, the synthetic stone generator (class rules, sphericity window, angularity, determinism),
// sphere filling (volume against the mesh, convergence with the sphere count) and template files
// (bit-exact round trip, errors with file and line, scaling laws). No MPI, no PETSc.
#include "../scratch_dir.hpp"
#include "dem/shapes/convex_hull.hpp"
#include "dem/shapes/mesh.hpp"
#include "dem/shapes/sphere_fill.hpp"
#include "dem/shapes/stl.hpp"
#include "dem/shapes/stone_generator.hpp"
#include "dem/shapes/stone_template.hpp"

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

using namespace dem;
using namespace dem::shapes;

namespace {

const double kPhi = 0.5 * (1.0 + std::sqrt(5.0));

using dem::test::TmpDir;

/// Box [0,a] x [0,b] x [0,c], 12 triangles wound counter-clockwise seen from outside.
TriangleMesh box_mesh(double a, double b, double c) {
  TriangleMesh m;
  for (int k = 0; k < 8; ++k) m.vertices.push_back(Vec3(k & 1 ? a : 0.0, k & 2 ? b : 0.0, k & 4 ? c : 0.0));
  // Each face as a quad (p, q, r, s) counter-clockwise from outside -> (p,q,r), (p,r,s).
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {
    m.triangles.push_back({q[0], q[1], q[2]});
    m.triangles.push_back({q[0], q[2], q[3]});
  }
  return m;
}

/// Regular icosahedron with circumradius R centred at the origin. Faces are found by brute force
/// (triples of vertices at mutual distance = edge) and oriented by their normal against the centre,
/// so the mesh does not depend on the hull code under test.
TriangleMesh icosahedron(double R) {
  TriangleMesh m;
  const double s = R / std::sqrt(1.0 + kPhi * kPhi);
  for (int s1 : {1, -1})
    for (int s2 : {1, -1}) {
      m.vertices.push_back(s * Vec3(0, s1, s2 * kPhi));
      m.vertices.push_back(s * Vec3(s1, s2 * kPhi, 0));
      m.vertices.push_back(s * Vec3(s2 * kPhi, 0, s1));
    }
  const double edge = 2.0 * s;
  for (int i = 0; i < 12; ++i)
    for (int j = i + 1; j < 12; ++j)
      for (int k = j + 1; k < 12; ++k) {
        auto is_edge = [&](int p, int q) { return std::abs((m.vertices[p] - m.vertices[q]).norm() - edge) < 1e-9 * R; };
        if (!is_edge(i, j) || !is_edge(j, k) || !is_edge(i, k)) continue;
        const Vec3 n = (m.vertices[j] - m.vertices[i]).cross(m.vertices[k] - m.vertices[i]);
        if (n.dot(m.vertices[i]) > 0.0) m.triangles.push_back({i, j, k});
        else m.triangles.push_back({i, k, j});
      }
  return m;
}

TriangleMesh moved(const TriangleMesh& m, const Quat& q, const Vec3& t) {
  TriangleMesh out = m;
  for (Vec3& v : out.vertices) v = q * v + t;
  return out;
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

std::string g17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// ASCII STL text of a mesh, written here (not by the library).
std::string ascii_stl(const TriangleMesh& m, const std::string& name) {
  std::ostringstream o;
  o << "solid " << name << "\n";
  for (const auto& t : m.triangles) {
    const Vec3 n = (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).normalized();
    o << "  facet normal " << g17(n[0]) << ' ' << g17(n[1]) << ' ' << g17(n[2]) << "\n    outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const Vec3& v = m.vertices[t[k]];
      o << "      vertex " << g17(v[0]) << ' ' << g17(v[1]) << ' ' << g17(v[2]) << "\n";
    }
    o << "    endloop\n  endfacet\n";
  }
  o << "endsolid " << name << "\n";
  return o.str();
}

/// Binary STL bytes of a mesh, packed here by hand (little-endian float32, zero normals).
std::string binary_stl(const TriangleMesh& m, const std::string& header) {
  std::string out = header;
  out.resize(80, '\0');
  auto u32 = [&](std::uint32_t u) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((u >> (8 * i)) & 0xff));
  };
  auto f32 = [&](double x) {
    const float f = static_cast<float>(x);
    std::uint32_t u;
    std::memcpy(&u, &f, 4);
    u32(u);
  };
  u32(static_cast<std::uint32_t>(m.triangles.size()));
  for (const auto& t : m.triangles) {
    for (int i = 0; i < 3; ++i) f32(0.0);
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) f32(m.vertices[t[k]][i]);
    out.push_back('\0');
    out.push_back('\0');
  }
  return out;
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

/// x rounded to float32. Through a volatile: GCC 12 at -O2 drops the rounding in
/// `v[i] = static_cast<float>(v[i])` for an Eigen vector v (SLP vectoriser), leaving v unchanged.
double to_float32(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

/// Uniform [0,1) from mt19937_64 (whose output the standard fixes), not from a library distribution.
double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

/// Icosahedron of circumradius 1: edge a = 4 / sqrt(10 + 2 sqrt 5).
const double kIcoEdge = 4.0 / std::sqrt(10.0 + 2.0 * std::sqrt(5.0));
const double kIcoVolume = 5.0 / 12.0 * (3.0 + std::sqrt(5.0)) * kIcoEdge * kIcoEdge * kIcoEdge;
const double kIcoArea = 5.0 * std::sqrt(3.0) * kIcoEdge * kIcoEdge;
/// Solid regular icosahedron, any axis through the centre: I = m a^2 (3 + sqrt 5) / 20 = m a^2 phi^2 / 10
/// (isotropic, as for every regular polyhedron).
double ico_inertia(double mass) { return mass * kIcoEdge * kIcoEdge * (3.0 + std::sqrt(5.0)) / 20.0; }

/// Angularity of a convex solid, computed here independently of the library: with the solid in its
/// principal frame, scale each axis by the semi-axis of its equivalent ellipsoid of inertia
/// (a_k = sqrt(5 C_kk / V)); the ratio of the largest vertex radius to the smallest face-plane
/// distance is 1 for an ellipsoid and R/r = 1.2584 for a regular icosahedron.
double angularity(const TriangleMesh& m) {
  double V = 0.0;
  Vec3 first = Vec3::Zero();
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const double v = a.dot(b.cross(c)) / 6.0;
    const Vec3 s = a + b + c;
    V += v;
    first += v / 4.0 * s;
    C += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  const Vec3 g = first / V;
  C -= V * g * g.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  const Eigen::Matrix3d R = eig.eigenvectors();
  Vec3 semi;
  for (int k = 0; k < 3; ++k) semi[k] = std::sqrt(5.0 * eig.eigenvalues()[k] / V);
  auto scaled = [&](const Vec3& x) { return Vec3((R.transpose() * (x - g)).cwiseQuotient(semi)); };
  double outer = 0.0, inner = INFINITY;
  for (const Vec3& v : m.vertices) outer = std::max(outer, scaled(v).norm());
  for (const auto& t : m.triangles) {
    const Vec3 a = scaled(m.vertices[t[0]]), b = scaled(m.vertices[t[1]]), c = scaled(m.vertices[t[2]]);
    inner = std::min(inner, std::abs((b - a).cross(c - a).normalized().dot(a)));  // R may be a reflection
  }
  return outer / inner;
}

/// Signed distance of x from a convex closed mesh (negative inside), from its face planes.
double convex_distance(const TriangleMesh& m, const Vec3& x) {
  double d = -INFINITY;
  for (const auto& t : m.triangles) {
    const Vec3& a = m.vertices[t[0]];
    const Vec3 n = (m.vertices[t[1]] - a).cross(m.vertices[t[2]] - a).normalized();
    d = std::max(d, n.dot(x - a));
  }
  return d;
}

/// Monte Carlo volume of a sphere union (fixed seed, independent of the library's row quadrature).
double monte_carlo_union_volume(const std::vector<Sphere>& spheres, int samples, std::uint64_t seed) {
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (const Sphere& s : spheres) {
    lo = lo.cwiseMin(s.centre - Vec3::Constant(s.radius));
    hi = hi.cwiseMax(s.centre + Vec3::Constant(s.radius));
  }
  std::mt19937_64 g(seed);
  long hits = 0;
  for (int n = 0; n < samples; ++n) {
    const Vec3 x(lo[0] + (hi[0] - lo[0]) * uniform01(g), lo[1] + (hi[1] - lo[1]) * uniform01(g),
                 lo[2] + (hi[2] - lo[2]) * uniform01(g));
    for (const Sphere& s : spheres)
      if ((x - s.centre).squaredNorm() < s.radius * s.radius) {
        ++hits;
        break;
      }
  }
  return (hi - lo).prod() * static_cast<double>(hits) / samples;
}

}  // namespace

// ---- mesh mass properties ---------------------------------------------------------------------

TEST(MeshMassProperties, UnitCube) {
  const TriangleMesh cube = box_mesh(1, 1, 1);
  ASSERT_EQ(cube.triangles.size(), 12u);
  std::string why;
  ASSERT_TRUE(validate_mesh(cube, why)) << why;
  const double rho = 2650.0;
  const MassProperties mp = mass_properties(cube, rho);
  EXPECT_NEAR(mp.volume, 1.0, 1e-12);
  EXPECT_NEAR(mp.area, 6.0, 1e-12);
  EXPECT_NEAR(mp.mass, rho, 1e-12 * rho);
  EXPECT_NEAR((mp.centroid - Vec3(0.5, 0.5, 0.5)).norm(), 0.0, 1e-12);
  // Cube of side 1 and mass m about a centroidal axis: m (1 + 1) / 12 = rho / 6; no products.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(mp.inertia(i, j), i == j ? rho / 6.0 : 0.0, 1e-12 * rho) << i << j;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mp.principal_moments[k], rho / 6.0, 1e-12 * rho);
  EXPECT_EQ(mp.principal_axes.coeffs(), Quat::Identity().coeffs());  // isotropic: identity by convention
  const PrincipalDimensions d = principal_dimensions(cube, mp);
  EXPECT_NEAR(d.L, 1.0, 1e-12);
  EXPECT_NEAR(d.S, 1.0, 1e-12);
  // Wadell sphericity of a cube: pi^(1/3) 6^(2/3) / 6; of a sphere: 1.
  EXPECT_NEAR(sphericity(mp.volume, mp.area), std::cbrt(M_PI) * std::pow(6.0, 2.0 / 3.0) / 6.0, 1e-12);
  EXPECT_NEAR(sphericity(4.0 / 3.0 * M_PI * 8.0, 4.0 * M_PI * 4.0), 1.0, 1e-14);
}

TEST(MeshMassProperties, BoxClosedForms) {
  const double a = 0.3, b = 0.5, c = 0.7, rho = 2.5;
  const MassProperties mp = mass_properties(box_mesh(a, b, c), rho);
  const double m = rho * a * b * c;
  EXPECT_NEAR(mp.volume, a * b * c, 1e-12 * a * b * c);
  EXPECT_NEAR(mp.area, 2.0 * (a * b + b * c + a * c), 1e-12);
  EXPECT_NEAR((mp.centroid - Vec3(a / 2, b / 2, c / 2)).norm(), 0.0, 1e-12);
  const Vec3 closed(m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE(rel(mp.inertia(i, i), closed[i]), 1e-12) << i;
    for (int j = 0; j < 3; ++j)
      if (i != j) {
        EXPECT_NEAR(mp.inertia(i, j), 0.0, 1e-12 * closed.maxCoeff());
      }
  }
  // Ascending moments: the long edge (z, smallest moment) first.
  EXPECT_LE(rel(mp.principal_moments[0], closed[2]), 1e-12);
  EXPECT_LE(rel(mp.principal_moments[1], closed[1]), 1e-12);
  EXPECT_LE(rel(mp.principal_moments[2], closed[0]), 1e-12);
}

TEST(MeshMassProperties, RegularIcosahedron) {
  const TriangleMesh ico = icosahedron(1.0);
  ASSERT_EQ(ico.vertices.size(), 12u);
  ASSERT_EQ(ico.triangles.size(), 20u);
  std::string why;
  ASSERT_TRUE(validate_mesh(ico, why)) << why;
  const double rho = 3.0;
  const MassProperties mp = mass_properties(ico, rho);
  EXPECT_LE(rel(mp.volume, kIcoVolume), 1e-12);
  EXPECT_LE(rel(mp.area, kIcoArea), 1e-12);
  EXPECT_NEAR(mp.centroid.norm(), 0.0, 1e-14);
  const double I = ico_inertia(rho * kIcoVolume);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], I), 1e-12) << k;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(mp.inertia(i, j), i == j ? I : 0.0, 1e-12 * I);
  // The angularity measure used for the generator: circumradius over inradius for an isotropic solid.
  const double inradius = kPhi * kPhi * kIcoEdge / (2.0 * std::sqrt(3.0));
  EXPECT_NEAR(angularity(ico), 1.0 / inradius, 1e-12);
  EXPECT_NEAR(ellipsoid_deviation(ico, mp), 1.0 / inradius, 1e-12);
}

TEST(MeshMassProperties, RotatedTranslatedBoxKeepsMomentsAndAxesFollowEdges) {
  const double a = 0.3, b = 0.5, c = 0.7;
  const TriangleMesh box = box_mesh(a, b, c);
  const Quat q = Quat(Eigen::AngleAxisd(0.9, Vec3(1.0, -2.0, 0.5).normalized())).normalized();
  const Vec3 t(12.5, -3.25, 40.0);
  const MassProperties ref = mass_properties(box, 1.0);
  const MassProperties mp = mass_properties(moved(box, q, t), 1.0);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], ref.principal_moments[k]), 1e-12) << k;
  EXPECT_NEAR((mp.centroid - (q * Vec3(a / 2, b / 2, c / 2) + t)).norm(), 0.0, 1e-12);
  // Principal axis k (ascending moments) is the box edge of the k-th smallest moment: z, y, x.
  const Eigen::Matrix3d R = mp.principal_axes.toRotationMatrix();
  const Vec3 edges[3] = {q * Vec3::UnitZ(), q * Vec3::UnitY(), q * Vec3::UnitX()};
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::abs(R.col(k).dot(edges[k])), 1.0, 1e-12) << k;
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);  // right-handed
  const PrincipalDimensions d = principal_dimensions(moved(box, q, t), mp);
  EXPECT_NEAR(d.L, c, 1e-12);
  EXPECT_NEAR(d.I, b, 1e-12);
  EXPECT_NEAR(d.S, a, 1e-12);
  // In the principal frame the tensor is diagonal.
  const MassProperties body = mass_properties(to_principal_frame(moved(box, q, t), mp), 1.0);
  EXPECT_NEAR(body.centroid.norm(), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(body.inertia(0, 1)) + std::abs(body.inertia(0, 2)) + std::abs(body.inertia(1, 2)), 0.0,
              1e-12 * ref.principal_moments[2]);
}

TEST(MeshValidation, ReportsOpenMisorientedInsideOutAndDegenerate) {
  std::string why;
  TriangleMesh open = box_mesh(1, 1, 1);
  open.triangles.pop_back();
  EXPECT_FALSE(validate_mesh(open, why));
  EXPECT_NE(why.find("mesh is not closed: edge ("), std::string::npos) << why;
  EXPECT_NE(why.find("has 1 triangle"), std::string::npos) << why;

  TriangleMesh flipped = box_mesh(1, 1, 1);
  std::swap(flipped.triangles[3][1], flipped.triangles[3][2]);
  EXPECT_FALSE(validate_mesh(flipped, why));
  EXPECT_NE(why.find("not consistently oriented"), std::string::npos) << why;

  TriangleMesh inside_out = box_mesh(1, 1, 1);
  for (auto& t : inside_out.triangles) std::swap(t[1], t[2]);
  EXPECT_FALSE(validate_mesh(inside_out, why));
  EXPECT_NE(why.find("inside out"), std::string::npos) << why;

  TriangleMesh degenerate = box_mesh(1, 1, 1);
  degenerate.triangles[0][1] = degenerate.triangles[0][0];
  EXPECT_FALSE(validate_mesh(degenerate, why));
  EXPECT_NE(why.find("degenerate"), std::string::npos) << why;

  TriangleMesh bad_index = box_mesh(1, 1, 1);
  bad_index.triangles[5][2] = 8;
  EXPECT_FALSE(validate_mesh(bad_index, why));
  EXPECT_NE(why.find("out of range"), std::string::npos) << why;
}

TEST(ShapeClass, RulesOfSpec7) {
  EXPECT_EQ(classify_stone(1.81, 0.9, 1.0), StoneClass::Long);
  EXPECT_EQ(classify_stone(1.80, 0.9, 1.0), StoneClass::Cubic);  // strict inequalities
  EXPECT_EQ(classify_stone(1.5, 0.59, 1.0), StoneClass::Flat);
  EXPECT_EQ(classify_stone(1.5, 0.60, 1.0), StoneClass::Cubic);
  EXPECT_EQ(classify_stone(2.0, 0.5, 1.0), StoneClass::Long);  // both: long, the first rule
  // With a sieve fraction 31.5-40 mm (d_m = 35.75 mm): L = 65 mm is long.
  EXPECT_EQ(classify_stone(0.065, 0.025, 0.03575), StoneClass::Long);
  StoneClass c;
  EXPECT_TRUE(parse_stone_class("flat", c));
  EXPECT_EQ(c, StoneClass::Flat);
  EXPECT_FALSE(parse_stone_class("round", c));
}

// ---- STL --------------------------------------------------------------------------------------

TEST(Stl, AsciiCubeAndIcosahedronExact) {
  const TmpDir tmp("shapes_stl_ascii");
  const std::string& dir = tmp.path;
  const double rho = 2650.0;
  struct Case {
    std::string name;
    TriangleMesh mesh;
    double V, A, I;  // closed forms; I about the centroid, for density rho
    std::size_t vertices;
  };
  const std::vector<Case> cases = {
      {"cube", box_mesh(1, 1, 1), 1.0, 6.0, rho / 6.0, 8},
      {"icosahedron", icosahedron(1.0), kIcoVolume, kIcoArea, ico_inertia(rho * kIcoVolume), 12}};
  for (const Case& c : cases) {
    const std::string path = dir + "/" + c.name + ".stl";
    write_file(path, ascii_stl(c.mesh, c.name));
    TriangleMesh m;
    std::string error;
    StlReadInfo info;
    ASSERT_TRUE(read_stl(path, m, error, {}, &info)) << error;
    EXPECT_FALSE(info.binary);
    EXPECT_EQ(info.header, c.name);
    EXPECT_EQ(m.vertices.size(), c.vertices) << c.name;  // welded
    EXPECT_EQ(m.triangles.size(), c.mesh.triangles.size());
    const MassProperties mp = mass_properties(m, rho);
    EXPECT_LE(rel(mp.volume, c.V), 1e-12) << c.name;
    EXPECT_LE(rel(mp.area, c.A), 1e-12) << c.name;
    for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], c.I), 1e-12) << c.name << k;
  }
}

TEST(Stl, BinaryCubeAndIcosahedron) {
  const TmpDir tmp("shapes_stl_binary");
  const std::string& dir = tmp.path;
  // The cube, packed by hand, with a header that begins with "solid" as some exporters write:
  // the size (84 + 50 n) still marks it as binary. Its coordinates are exact in float32.
  const std::string cube_path = dir + "/cube.stl";
  write_file(cube_path, binary_stl(box_mesh(1, 1, 1), "solid cube exported by a CAD tool"));
  TriangleMesh m;
  std::string error;
  StlReadInfo info;
  ASSERT_TRUE(read_stl(cube_path, m, error, {}, &info)) << error;
  EXPECT_TRUE(info.binary);
  EXPECT_EQ(m.vertices.size(), 8u);
  MassProperties mp = mass_properties(m, 6.0);
  EXPECT_NEAR(mp.volume, 1.0, 1e-12);
  EXPECT_NEAR(mp.area, 6.0, 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(mp.principal_moments[k], 1.0, 1e-12);

  // The icosahedron through the library's writer: float32 coordinates, so the exact reference is
  // the icosahedron with float-rounded vertices, and the closed forms hold to float precision.
  const TriangleMesh ico = icosahedron(1.0);
  const std::string ico_path = dir + "/ico.stl";
  ASSERT_TRUE(write_stl_binary(ico_path, ico, error)) << error;
  EXPECT_EQ(read_file(ico_path).size(), 84u + 50u * 20u);
  ASSERT_TRUE(read_stl(ico_path, m, error, {}, &info)) << error;
  EXPECT_TRUE(info.binary);
  EXPECT_EQ(m.vertices.size(), 12u);
  TriangleMesh rounded = ico;
  for (Vec3& v : rounded.vertices)
    for (int i = 0; i < 3; ++i) v[i] = to_float32(v[i]);
  const MassProperties exact = mass_properties(rounded, 1.0);
  mp = mass_properties(m, 1.0);
  EXPECT_LE(rel(mp.volume, exact.volume), 1e-12);
  EXPECT_LE(rel(mp.area, exact.area), 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], exact.principal_moments[k]), 1e-12);
  EXPECT_LE(rel(mp.volume, kIcoVolume), 1e-6);
  EXPECT_LE(rel(mp.area, kIcoArea), 1e-6);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(mp.principal_moments[k], ico_inertia(kIcoVolume)), 1e-6);
}

TEST(Stl, ErrorsNameTheFileAndTheReason) {
  const TmpDir tmp("shapes_stl_errors");
  const std::string& dir = tmp.path;
  TriangleMesh m;
  std::string error;

  // Truncated binary: 12 triangles announced, 7 and a half present.
  const std::string cube_bin = binary_stl(box_mesh(1, 1, 1), "cube");
  const std::string trunc = dir + "/truncated.stl";
  write_file(trunc, cube_bin.substr(0, 84 + 50 * 7 + 20));
  EXPECT_FALSE(read_stl(trunc, m, error));
  EXPECT_NE(error.find(trunc + ": binary STL truncated: header says 12 triangles, file holds 7"), std::string::npos)
      << error;

  // ASCII with a misspelt keyword: line 1 "solid", then 7 lines per facet; break the second vertex
  // of the second facet, which is line 1 + 7 + 4 = 12.
  std::string text = ascii_stl(box_mesh(1, 1, 1), "cube");
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  ASSERT_NE(lines[11].find("vertex"), std::string::npos);
  lines[11].replace(lines[11].find("vertex"), 6, "vertx");
  std::string bad;
  for (const auto& l : lines) bad += l + "\n";
  const std::string bad_path = dir + "/bad_line.stl";
  write_file(bad_path, bad);
  EXPECT_FALSE(read_stl(bad_path, m, error));
  EXPECT_NE(error.find(bad_path + ": line 12: expected 'vertex x y z', found 'vertx"), std::string::npos) << error;

  // A number that is not one.
  lines[11] = "      vertex 1 0 zero";
  bad.clear();
  for (const auto& l : lines) bad += l + "\n";
  write_file(bad_path, bad);
  EXPECT_FALSE(read_stl(bad_path, m, error));
  EXPECT_NE(error.find(bad_path + ": line 12: expected 'vertex x y z'"), std::string::npos) << error;

  // Open mesh: one triangle removed (ASCII and binary).
  TriangleMesh open = box_mesh(1, 1, 1);
  open.triangles.erase(open.triangles.begin() + 4);
  const std::string open_path = dir + "/open.stl";
  write_file(open_path, ascii_stl(open, "open"));
  EXPECT_FALSE(read_stl(open_path, m, error));
  EXPECT_NE(error.find(open_path + ": mesh is not closed: edge ("), std::string::npos) << error;
  EXPECT_NE(error.find(") has 1 triangle"), std::string::npos) << error;
  write_file(open_path, binary_stl(open, "open"));
  EXPECT_FALSE(read_stl(open_path, m, error));
  EXPECT_NE(error.find(open_path + ": mesh is not closed"), std::string::npos) << error;

  // ASCII that stops in the middle of a facet; a missing file; an empty file.
  write_file(bad_path, text.substr(0, text.find("endloop")));
  EXPECT_FALSE(read_stl(bad_path, m, error));
  EXPECT_NE(error.find(bad_path + ": line "), std::string::npos) << error;
  EXPECT_NE(error.find("file ends early; expected 'endloop'"), std::string::npos) << error;
  EXPECT_FALSE(read_stl(dir + "/missing.stl", m, error));
  EXPECT_NE(error.find(dir + "/missing.stl: cannot open file"), std::string::npos) << error;
  write_file(bad_path, "");
  EXPECT_FALSE(read_stl(bad_path, m, error));
  EXPECT_NE(error.find(bad_path + ": not an STL file"), std::string::npos) << error;
}

// ---- convex hull ------------------------------------------------------------------------------

TEST(ConvexHull, RandomPointsInCubePlusCornersGiveTheCube) {
  std::mt19937_64 g(7);
  std::vector<Vec3> pts;
  for (int i = 0; i < 600; ++i) pts.push_back(Vec3(uniform01(g), uniform01(g), uniform01(g)));
  // Corners spread through the list, so that earlier hulls of interior points get replaced.
  for (int k = 0; k < 8; ++k) pts.insert(pts.begin() + 75 * k, Vec3(k & 1, (k >> 1) & 1, (k >> 2) & 1));
  TriangleMesh hull;
  std::string why;
  std::vector<int> used;
  ASSERT_TRUE(convex_hull(pts, hull, why, &used)) << why;
  ASSERT_TRUE(validate_mesh(hull, why)) << why;
  EXPECT_EQ(hull.vertices.size(), 8u);
  const MassProperties mp = mass_properties(hull, 1.0);
  EXPECT_NEAR(mp.volume, 1.0, 1e-12);
  EXPECT_NEAR(mp.area, 6.0, 1e-12);
  EXPECT_EQ(count_facets(hull), 6);
  EXPECT_LE(max_convexity_violation(hull), 1e-12);
}

TEST(ConvexHull, PointsOnSphereAreAllOnOrInsideTheHull) {
  std::mt19937_64 g(11);
  std::vector<Vec3> pts;
  for (int i = 0; i < 400; ++i) {
    const double z = 2.0 * uniform01(g) - 1.0, phi = 2.0 * M_PI * uniform01(g), s = std::sqrt(1.0 - z * z);
    pts.push_back(Vec3(3.0 + s * std::cos(phi), -1.0 + s * std::sin(phi), 2.0 + z));
  }
  TriangleMesh hull;
  std::string why;
  std::vector<int> used;
  ASSERT_TRUE(convex_hull(pts, hull, why, &used)) << why;
  ASSERT_TRUE(validate_mesh(hull, why)) << why;
  EXPECT_EQ(used.size(), pts.size());  // every point of a sphere is extreme
  double worst = -INFINITY;
  for (const Vec3& p : pts) worst = std::max(worst, convex_distance(hull, p));
  EXPECT_LE(worst, 1e-12);
  EXPECT_LE(max_convexity_violation(hull), 1e-12);
  const MassProperties mp = mass_properties(hull, 1.0);
  EXPECT_LT(mp.volume, 4.0 / 3.0 * M_PI);  // inscribed in the unit sphere
  EXPECT_GT(mp.volume, 0.95 * 4.0 / 3.0 * M_PI);
}

TEST(ConvexHull, DegenerateInputIsReported) {
  std::vector<Vec3> flat = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(1, 1, 0), Vec3(0.5, 0.2, 0)};
  TriangleMesh hull;
  std::string why;
  EXPECT_FALSE(convex_hull(flat, hull, why));
  EXPECT_NE(why.find("one plane"), std::string::npos) << why;
  EXPECT_FALSE(convex_hull({Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)}, hull, why));
  EXPECT_NE(why.find("at least 4 points"), std::string::npos) << why;
}

// ---- stone generator --------------------------------------------------------------------------

TEST(StoneGenerator, TwentySeedsPerClassMeetTheClassRuleSphericityAndAngularity) {
  for (StoneClass cls : {StoneClass::Cubic, StoneClass::Long, StoneClass::Flat}) {
    for (std::uint64_t seed = 1; seed <= 20; ++seed) {
      GeneratedStone st;
      std::string why;
      ASSERT_TRUE(generate_stone(cls, seed, st, why)) << why;
      const TriangleMesh& m = st.mesh;
      SCOPED_TRACE(std::string(stone_class_name(cls)) + " seed " + std::to_string(seed));
      ASSERT_TRUE(validate_mesh(m, why)) << why;
      const MassProperties mp = mass_properties(m, 1.0);
      const PrincipalDimensions d = principal_dimensions(m, mp);
      EXPECT_LE(max_convexity_violation(m), 1e-12 * d.L);
      // Principal frame, centroid at the origin, intermediate dimension 1.
      EXPECT_NEAR(mp.centroid.norm(), 0.0, 1e-12);
      EXPECT_NEAR(d.I, 1.0, 1e-12);
      // Class rules of spec §7 with d_m = I, written out here.
      const double long_ratio = d.L / d.I, short_ratio = d.S / d.I;
      if (cls == StoneClass::Long) {
        EXPECT_GT(long_ratio, 1.8);
      } else {
        EXPECT_LE(long_ratio, 1.8);
      }
      if (cls == StoneClass::Flat) {
        EXPECT_LT(short_ratio, 0.6);
      } else {
        EXPECT_GE(short_ratio, 0.6);
      }
      const double psi = std::cbrt(M_PI) * std::pow(6.0 * mp.volume, 2.0 / 3.0) / mp.area;
      EXPECT_GE(psi, 0.67);
      EXPECT_LE(psi, 0.81);
      // Not an ellipsoid: at least 12 planar facets, and more angular than a regular icosahedron,
      // the roundest regular solid (angularity 1.258); an ellipsoid has 1.
      EXPECT_GE(count_facets(m), 12);
      EXPECT_GE(angularity(m), 1.3);
      EXPECT_EQ(st.shape_class, cls);
      EXPECT_NEAR(st.sphericity, psi, 1e-12);
    }
  }
}

TEST(StoneGenerator, SameSeedSameBitsDifferentSeedsDiffer) {
  GeneratedStone a, b, c;
  std::string why;
  ASSERT_TRUE(generate_stone(StoneClass::Cubic, 42, a, why)) << why;
  ASSERT_TRUE(generate_stone(StoneClass::Cubic, 42, b, why)) << why;
  ASSERT_TRUE(generate_stone(StoneClass::Cubic, 43, c, why)) << why;
  ASSERT_EQ(a.mesh.vertices.size(), b.mesh.vertices.size());
  ASSERT_EQ(a.mesh.triangles, b.mesh.triangles);
  const std::size_t bytes = a.mesh.vertices.size() * sizeof(Vec3);
  EXPECT_EQ(std::memcmp(a.mesh.vertices.data(), b.mesh.vertices.data(), bytes), 0);
  const bool same = a.mesh.vertices.size() == c.mesh.vertices.size() &&
                    std::memcmp(a.mesh.vertices.data(), c.mesh.vertices.data(), bytes) == 0;
  EXPECT_FALSE(same);
  EXPECT_NE(a.mass.volume, c.mass.volume);
  // The class is part of the stream: the same seed in another class is another stone.
  GeneratedStone f;
  ASSERT_TRUE(generate_stone(StoneClass::Flat, 42, f, why)) << why;
  EXPECT_NE(a.mass.volume, f.mass.volume);
}

// ---- sphere filling ---------------------------------------------------------------------------

TEST(SphereFill, UnionVolumeClosedForms) {
  const double r = 0.7;
  const std::vector<Sphere> one = {{Vec3(1, 2, 3), r}};
  EXPECT_LE(rel(sphere_union_volume(one), 4.0 / 3.0 * M_PI * r * r * r), 1e-4);
  // Two equal spheres at distance d < 2r: 2 (4/3 pi r^3) - pi (4r + d)(2r - d)^2 / 12.
  const double d = 0.5;
  const std::vector<Sphere> two = {{Vec3(0, 0, 0), r}, {Vec3(d, 0, 0), r}};
  const double lens = M_PI * (4.0 * r + d) * (2.0 * r - d) * (2.0 * r - d) / 12.0;
  EXPECT_LE(rel(sphere_union_volume(two), 8.0 / 3.0 * M_PI * r * r * r - lens), 1e-4);
  // The library's quadrature against this file's Monte Carlo.
  EXPECT_LE(rel(sphere_union_volume(two), monte_carlo_union_volume(two, 400000, 5)), 5e-3);
}

TEST(SphereFill, OneSphereInACubeIsTheInscribedSphere) {
  SphereFillOptions o;
  o.spheres = 1;
  o.div = 40;
  o.match_volume = false;
  SphereFill f;
  std::string why;
  ASSERT_TRUE(fill_with_spheres(box_mesh(1, 1, 1), o, f, why)) << why;
  ASSERT_EQ(f.spheres.size(), 1u);
  EXPECT_EQ(f.inside_voxels, 40L * 40L * 40L);  // voxel centres (i + 1/2)/40: all inside, none on faces
  // The EDT radius is the distance to the nearest outside voxel centre. 40 voxels across: the
  // deepest centres are at 19.5 h from a face, the outside centres beyond it at -0.5 h: r = 20 h.
  const double h = 1.0 / 40.0;
  EXPECT_NEAR(f.voxel_size, h, 1e-15);
  EXPECT_NEAR(f.spheres[0].radius, 20.0 * h, 1e-12);
  EXPECT_NEAR((f.spheres[0].centre - Vec3(0.5, 0.5, 0.5)).cwiseAbs().maxCoeff(), 0.5 * h, 1e-12);
}

TEST(SphereFill, GeneratedCubicStoneVolumeAndConvergence) {
  GeneratedStone st;
  std::string why;
  ASSERT_TRUE(generate_stone(StoneClass::Cubic, 1, st, why)) << why;
  const double V = st.mass.volume;
  const SphereFillOptions defaults;
  ASSERT_EQ(defaults.spheres, 10);
  std::printf("  cubic stone seed 1: V = %.6f, psi = %.3f, L:I:S = %.3f:1:%.3f\n", V, st.sphericity, st.dims.L,
              st.dims.S);
  std::printf("  %8s %12s %12s %12s %12s\n", "spheres", "inscribed", "vol. error", "MC error", "shape error");
  double last_inscribed_error = INFINITY, last_shape_error = INFINITY;
  for (int n : {5, 10, 15, 20, 40}) {
    SphereFillOptions o = defaults;
    o.spheres = n;
    SphereFill f;
    ASSERT_TRUE(fill_with_spheres(st.mesh, o, f, why)) << why;
    ASSERT_EQ(static_cast<int>(f.spheres.size()), n);
    // Before dilation every sphere is inscribed, to within the voxel resolution.
    for (const Sphere& s : f.spheres)
      EXPECT_LE(s.radius - f.dilation + convex_distance(st.mesh, s.centre), 2.0 * f.voxel_size);
    const double inscribed_error = 1.0 - f.inscribed_volume / V;
    const FillComparison c = compare_fill(f.spheres, st.mesh, 400);
    const double mc_error = monte_carlo_union_volume(f.spheres, 300000, 99) / V - 1.0;
    std::printf("  %8d %11.2f%% %+11.3f%% %+11.3f%% %11.2f%%\n", n, 100.0 * (1.0 - inscribed_error),
                100.0 * (c.union_volume / V - 1.0), 100.0 * mc_error, 100.0 * c.shape_error());
    // The inscribed union grows with the sphere count (the greedy sequence only adds spheres).
    EXPECT_LE(inscribed_error, last_inscribed_error) << n;
    // Volume-matched clump: its volume is the stone's, by the row quadrature and by Monte Carlo.
    EXPECT_LT(std::abs(c.union_volume / V - 1.0), 1e-3) << n;
    EXPECT_LT(std::abs(mc_error), 0.03) << n;
    // And its shape converges: the symmetric difference with the stone shrinks.
    EXPECT_LT(c.shape_error(), last_shape_error) << n;
    last_inscribed_error = inscribed_error;
    last_shape_error = c.shape_error();
    if (n == defaults.spheres) {
      EXPECT_LT(std::abs(mc_error), 0.03);
      EXPECT_LT(c.shape_error(), 0.25);  // measured 0.19
    }
  }
  EXPECT_LT(last_shape_error, 0.16);  // 40 spheres: measured 0.13
  // Deterministic.
  SphereFill a, b;
  ASSERT_TRUE(fill_with_spheres(st.mesh, defaults, a, why));
  ASSERT_TRUE(fill_with_spheres(st.mesh, defaults, b, why));
  ASSERT_EQ(a.spheres.size(), b.spheres.size());
  for (std::size_t i = 0; i < a.spheres.size(); ++i) {
    EXPECT_EQ(a.spheres[i].centre, b.spheres[i].centre);
    EXPECT_EQ(a.spheres[i].radius, b.spheres[i].radius);
  }
}

// ---- templates --------------------------------------------------------------------------------

TEST(StoneTemplate, BoxTemplatesCarryMeshPropertiesAndClass) {
  struct Case {
    double a, b, c;
    StoneClass cls;
  };
  for (const Case& k : {Case{1.2, 1.0, 0.8, StoneClass::Cubic}, Case{2.0, 1.0, 0.8, StoneClass::Long},
                        Case{1.5, 1.0, 0.5, StoneClass::Flat}}) {
    // A box placed and turned arbitrarily: the template is in its principal frame regardless.
    const Quat q = Quat(Eigen::AngleAxisd(2.1, Vec3(0.3, 1.0, -0.4).normalized()));
    const TriangleMesh mesh = moved(box_mesh(k.a, k.b, k.c), q, Vec3(-5, 7, 1));
    SphereFillOptions o;
    o.spheres = 8;
    o.div = 24;
    StoneTemplate t;
    std::string why;
    TriangleMesh body;
    ASSERT_TRUE(build_template(mesh, o, "box", "test", t, why, &body)) << why;
    EXPECT_EQ(t.shape_class, k.cls);
    EXPECT_LE(rel(t.volume, k.a * k.b * k.c), 1e-12);
    EXPECT_LE(rel(t.area, 2.0 * (k.a * k.b + k.b * k.c + k.a * k.c)), 1e-12);
    EXPECT_NEAR(t.L, k.a, 1e-12);
    EXPECT_NEAR(t.I, k.b, 1e-12);
    EXPECT_NEAR(t.S, k.c, 1e-12);
    // Per unit mass about the body axes, ascending: (b^2 + c^2)/12, (a^2 + c^2)/12, (a^2 + b^2)/12.
    EXPECT_LE(rel(t.inertia_per_mass[0], (k.b * k.b + k.c * k.c) / 12.0), 1e-12);
    EXPECT_LE(rel(t.inertia_per_mass[1], (k.a * k.a + k.c * k.c) / 12.0), 1e-12);
    EXPECT_LE(rel(t.inertia_per_mass[2], (k.a * k.a + k.b * k.b) / 12.0), 1e-12);
    // The spheres sit in the principal frame: inside the centred box (up to the dilation).
    for (const Sphere& s : t.spheres) {
      EXPECT_LE(std::abs(s.centre[0]), k.a / 2);
      EXPECT_LE(std::abs(s.centre[1]), k.b / 2);
      EXPECT_LE(std::abs(s.centre[2]), k.c / 2);
    }
    EXPECT_NEAR(mass_properties(body, 1.0).centroid.norm(), 0.0, 1e-12);
  }
}

TEST(StoneTemplate, SaveLoadRoundTripIsBitExact) {
  const TmpDir tmp("shapes_template");
  const std::string& dir = tmp.path;
  GeneratedStone st;
  std::string why;
  ASSERT_TRUE(generate_stone(StoneClass::Flat, 3, st, why)) << why;
  SphereFillOptions o;
  o.div = 30;
  StoneTemplate t, back;
  ASSERT_TRUE(build_template(st.mesh, o, "flat stone 3", "generator flat seed 3", t, why)) << why;
  EXPECT_EQ(t.shape_class, StoneClass::Flat);
  const std::string path = dir + "/flat3.txt";
  ASSERT_TRUE(save_template(path, t, why)) << why;
  ASSERT_TRUE(load_template(path, back, why)) << why;
  EXPECT_EQ(back.name, t.name);
  EXPECT_EQ(back.source, t.source);
  EXPECT_EQ(back.shape_class, t.shape_class);
  EXPECT_EQ(back.volume, t.volume);
  EXPECT_EQ(back.area, t.area);
  EXPECT_EQ(back.sphericity, t.sphericity);
  EXPECT_EQ(back.L, t.L);
  EXPECT_EQ(back.I, t.I);
  EXPECT_EQ(back.S, t.S);
  EXPECT_EQ(back.inertia_per_mass, t.inertia_per_mass);
  EXPECT_EQ(back.fill.spheres, t.fill.spheres);
  EXPECT_EQ(back.fill.div, t.fill.div);
  EXPECT_EQ(back.fill.overlap, t.fill.overlap);
  EXPECT_EQ(back.fill.r_min_fraction, t.fill.r_min_fraction);
  EXPECT_EQ(back.fill.match_volume, t.fill.match_volume);
  EXPECT_EQ(back.dilation, t.dilation);
  EXPECT_EQ(back.inscribed_volume, t.inscribed_volume);
  ASSERT_EQ(back.spheres.size(), t.spheres.size());
  for (std::size_t i = 0; i < t.spheres.size(); ++i) {
    EXPECT_EQ(back.spheres[i].centre, t.spheres[i].centre) << i;
    EXPECT_EQ(back.spheres[i].radius, t.spheres[i].radius) << i;
  }
  // Saving the loaded template gives the same file.
  ASSERT_TRUE(save_template(dir + "/again.txt", back, why)) << why;
  EXPECT_EQ(read_file(dir + "/again.txt"), read_file(path));
}

TEST(StoneTemplate, MalformedFilesNameFileAndLine) {
  const TmpDir tmp("shapes_template_errors");
  const std::string& dir = tmp.path;
  const std::string good =
      "ballastdem-stone-template 1\n"  // 1
      "# a comment\n"                  // 2
      "name t\n"                       // 3
      "source hand\n"                  // 4
      "class cubic\n"                  // 5
      "\n"                             // 6
      "volume 1\n"                     // 7
      "area 6\n"                       // 8
      "sphericity 0.806\n"             // 9
      "dimensions 1 1 1\n"             // 10
      "inertia_per_mass 0.16666666666666666 0.16666666666666666 0.16666666666666666\n"  // 11
      "fill 1 50 0.6 0 0 0 0.5\n"      // 12
      "spheres 2\n"                    // 13
      "0.5 0.5 0.5 0.5\n"              // 14
      "0.25 0.5 0.5 0.25\n"            // 15
      "end\n";                         // 16
  const std::string path = dir + "/t.txt";
  StoneTemplate t;
  std::string why;
  write_file(path, good);
  ASSERT_TRUE(load_template(path, t, why)) << why;
  EXPECT_EQ(t.spheres.size(), 2u);
  EXPECT_EQ(t.inertia_per_mass[0], 1.0 / 6.0);

  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& where) {
    std::string text = good;
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    write_file(path, text);
    EXPECT_FALSE(load_template(path, t, why)) << from << " -> " << to;
    EXPECT_NE(why.find(path + ": " + where), std::string::npos) << why;
  };
  expect_error("volume 1\n", "volume x\n", "line 7: expected 'volume <positive number>', found 'volume x'");
  expect_error("ballastdem-stone-template 1", "ballastdem-stone-template 2", "line 1: template format version 2");
  expect_error("ballastdem-stone-template 1", "stone 1", "line 1: expected 'ballastdem-stone-template <version>'");
  expect_error("class cubic", "class round", "line 5: expected 'class cubic|long|flat'");
  expect_error("area 6\n", "area 6\nvolume 2\n", "line 9: 'volume' given twice (first on line 7)");
  expect_error("dimensions 1 1 1", "dimensions 1 2 1", "line 10: expected 'dimensions <L> <I> <S>'");
  expect_error("0.25 0.5 0.5 0.25\n", "0.25 0.5 0.5\n", "line 15: expected sphere 'x y z r'");
  expect_error("0.25 0.5 0.5 0.25\nend\n", "", "line 14: file ends after 1 of 2 spheres");
  expect_error("sphericity 0.806\n", "", "line 12: 'spheres' before the required key 'sphericity'");
  expect_error("end\n", "end\nmore\n", "line 17: unexpected text after 'end'");
  expect_error("fill 1 50 0.6 0 0 0 0.5", "fill 1 50 0.6 0 2 0 0.5", "line 12: expected 'fill <N>");
  EXPECT_FALSE(load_template(dir + "/none.txt", t, why));
  EXPECT_NE(why.find(dir + "/none.txt: cannot open file"), std::string::npos) << why;
}

TEST(StoneTemplate, ScalingToSieveSize) {
  GeneratedStone st;
  std::string why;
  ASSERT_TRUE(generate_stone(StoneClass::Long, 5, st, why)) << why;
  SphereFillOptions o;
  o.spheres = 6;
  o.div = 24;
  StoneTemplate t;
  ASSERT_TRUE(build_template(st.mesh, o, "long 5", "generator", t, why)) << why;
  const double size = 0.0405, rho = 2650.0;  // a 40.5 mm stone
  const StoneTemplate s = scaled_to_sieve_size(t, size);
  const double f = size / t.I;
  EXPECT_LE(rel(s.I, size), 1e-15);
  EXPECT_LE(rel(s.L, f * t.L), 1e-15);
  EXPECT_LE(rel(s.volume, f * f * f * t.volume), 1e-12);
  EXPECT_LE(rel(s.area, f * f * t.area), 1e-12);
  EXPECT_LE(rel(s.mass(rho), f * f * f * t.mass(rho)), 1e-12);
  const Vec3 m0 = t.principal_moments(rho), m1 = s.principal_moments(rho);
  for (int k = 0; k < 3; ++k) EXPECT_LE(rel(m1[k], std::pow(f, 5) * m0[k]), 1e-12) << k;
  EXPECT_EQ(s.shape_class, t.shape_class);
  EXPECT_EQ(s.sphericity, t.sphericity);
  ASSERT_EQ(s.spheres.size(), t.spheres.size());
  for (std::size_t i = 0; i < t.spheres.size(); ++i) {
    EXPECT_LE(rel(s.spheres[i].radius, f * t.spheres[i].radius), 1e-15);
    EXPECT_LE((s.spheres[i].centre - f * t.spheres[i].centre).norm(), 1e-15 * size);
  }
  // The scaled clump's union volume scales like the stone's.
  EXPECT_LE(rel(sphere_union_volume(s.spheres), f * f * f * sphere_union_volume(t.spheres)), 1e-9);
}
