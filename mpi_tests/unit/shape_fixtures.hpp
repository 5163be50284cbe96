#pragma once
// Shared fixtures of the shape tests (test_shapes, test_stone_templates): hand-built meshes, STL
// writers, file helpers and shape measures used as references.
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

namespace dem::test::shape_fixtures {

using namespace dem;
using namespace dem::shapes;

inline const double kPhi = 0.5 * (1.0 + std::sqrt(5.0));


/// Box [0,a] x [0,b] x [0,c], 12 triangles wound counter-clockwise seen from outside.
inline TriangleMesh box_mesh(double a, double b, double c) {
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
inline TriangleMesh icosahedron(double R) {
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

inline TriangleMesh moved(const TriangleMesh& m, const Quat& q, const Vec3& t) {
  TriangleMesh out = m;
  for (Vec3& v : out.vertices) v = q * v + t;
  return out;
}

inline double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

inline std::string g17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// ASCII STL text of a mesh, written here (not by the library).
inline std::string ascii_stl(const TriangleMesh& m, const std::string& name) {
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
inline std::string binary_stl(const TriangleMesh& m, const std::string& header) {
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

inline void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

inline std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

/// x rounded to float32. Through a volatile: GCC 12 at -O2 drops the rounding in
/// `v[i] = static_cast<float>(v[i])` for an Eigen vector v (SLP vectoriser), leaving v unchanged.
inline double to_float32(double x) {
  volatile float f = static_cast<float>(x);
  return f;
}

/// Uniform [0,1) from mt19937_64 (whose output the standard fixes), not from a library distribution.
inline double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

/// Icosahedron of circumradius 1: edge a = 4 / sqrt(10 + 2 sqrt 5).
inline const double kIcoEdge = 4.0 / std::sqrt(10.0 + 2.0 * std::sqrt(5.0));
inline const double kIcoVolume = 5.0 / 12.0 * (3.0 + std::sqrt(5.0)) * kIcoEdge * kIcoEdge * kIcoEdge;
inline const double kIcoArea = 5.0 * std::sqrt(3.0) * kIcoEdge * kIcoEdge;
/// Solid regular icosahedron, any axis through the centre: I = m a^2 (3 + sqrt 5) / 20 = m a^2 phi^2 / 10
/// (isotropic, as for every regular polyhedron).
inline double ico_inertia(double mass) { return mass * kIcoEdge * kIcoEdge * (3.0 + std::sqrt(5.0)) / 20.0; }

/// Angularity of a convex solid, computed here independently of the library: with the solid in its
/// principal frame, scale each axis by the semi-axis of its equivalent ellipsoid of inertia
/// (a_k = sqrt(5 C_kk / V)); the ratio of the largest vertex radius to the smallest face-plane
/// distance is 1 for an ellipsoid and R/r = 1.2584 for a regular icosahedron.
inline double angularity(const TriangleMesh& m) {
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
inline double convex_distance(const TriangleMesh& m, const Vec3& x) {
  double d = -INFINITY;
  for (const auto& t : m.triangles) {
    const Vec3& a = m.vertices[t[0]];
    const Vec3 n = (m.vertices[t[1]] - a).cross(m.vertices[t[2]] - a).normalized();
    d = std::max(d, n.dot(x - a));
  }
  return d;
}

/// Monte Carlo volume of a sphere union (fixed seed, independent of the library's row quadrature).
inline double monte_carlo_union_volume(const std::vector<Sphere>& spheres, int samples, std::uint64_t seed) {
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


}  // namespace dem::test::shape_fixtures
