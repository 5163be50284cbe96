// Mass properties, validation and shape descriptors of closed triangle meshes (see mesh.hpp).
#include "dem/shapes/mesh.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

namespace dem::shapes {

namespace {

Vec3 mean_vertex(const TriangleMesh& mesh) {
  Vec3 o = Vec3::Zero();
  for (const Vec3& v : mesh.vertices) o += v;
  return mesh.vertices.empty() ? o : Vec3(o / static_cast<double>(mesh.vertices.size()));
}

/// Flip an eigenvector so that its largest-magnitude component is positive (first one on a tie).
Vec3 canonical_sign(const Vec3& e) {
  int k = 0;
  for (int i = 1; i < 3; ++i)
    if (std::abs(e[i]) > std::abs(e[k])) k = i;
  return e[k] < 0.0 ? Vec3(-e) : e;
}

}  // namespace

MassProperties mass_properties(const TriangleMesh& mesh, double density) {
  MassProperties mp;
  // Tetrahedra from o, the mean vertex, to each triangle: with vertices relative to o the terms
  // stay of the size of the stone, not of its distance from the world origin.
  const Vec3 o = mean_vertex(mesh);
  double volume = 0.0, area = 0.0;
  Vec3 first = Vec3::Zero();                                // integral of x dV
  Eigen::Matrix3d second = Eigen::Matrix3d::Zero();         // integral of x x^T dV
  for (const auto& t : mesh.triangles) {
    const Vec3 a = mesh.vertices[t[0]] - o, b = mesh.vertices[t[1]] - o, c = mesh.vertices[t[2]] - o;
    const double v = a.dot(b.cross(c)) / 6.0;  // signed: positive when (a,b,c) winds outward
    const Vec3 s = a + b + c;
    volume += v;
    first += (v / 4.0) * s;
    // Covariance of a tetrahedron with one vertex at the origin (Tonon 2004):
    // integral x x^T dV = v/20 (a a^T + b b^T + c c^T + s s^T).
    second += (v / 20.0) * (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  mp.volume = volume;
  mp.area = area;
  mp.mass = density * volume;
  if (volume == 0.0) return mp;
  const Vec3 c_rel = first / volume;
  mp.centroid = o + c_rel;
  const Eigen::Matrix3d central = second - volume * (c_rel * c_rel.transpose());  // parallel axis
  mp.inertia = density * (central.trace() * Eigen::Matrix3d::Identity() - central);
  mp.inertia = 0.5 * (mp.inertia + mp.inertia.transpose());  // exactly symmetric for the solver

  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mp.inertia);
  mp.principal_moments = eig.eigenvalues();  // ascending
  const double top = std::abs(mp.principal_moments[2]);
  if (top == 0.0 || mp.principal_moments[2] - mp.principal_moments[0] <= 1e-12 * top) {
    mp.principal_axes = Quat::Identity();  // isotropic: every frame is principal, take the world's
    return mp;
  }
  const Vec3 e0 = canonical_sign(eig.eigenvectors().col(0));
  const Vec3 e1 = canonical_sign(eig.eigenvectors().col(1));
  Eigen::Matrix3d R;
  R.col(0) = e0;
  R.col(1) = e1;
  R.col(2) = e0.cross(e1).normalized();
  Quat q(R);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() *= -1.0;
  mp.principal_axes = q;
  return mp;
}

bool validate_mesh(const TriangleMesh& mesh, std::string& why) {
  char buf[256];
  const int nv = static_cast<int>(mesh.vertices.size());
  if (mesh.triangles.size() < 4) {
    std::snprintf(buf, sizeof buf, "mesh has %zu triangles; a closed solid needs at least 4", mesh.triangles.size());
    why = buf;
    return false;
  }
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (int i = 0; i < nv; ++i) {
    if (!mesh.vertices[i].allFinite()) {
      std::snprintf(buf, sizeof buf, "vertex %d is not finite", i);
      why = buf;
      return false;
    }
    lo = lo.cwiseMin(mesh.vertices[i]);
    hi = hi.cwiseMax(mesh.vertices[i]);
  }
  const double diag2 = nv > 0 ? (hi - lo).squaredNorm() : 0.0;
  std::vector<std::pair<std::pair<int, int>, int>> edges;  // (directed edge, triangle)
  edges.reserve(3 * mesh.triangles.size());
  for (std::size_t k = 0; k < mesh.triangles.size(); ++k) {
    const auto& t = mesh.triangles[k];
    for (int i = 0; i < 3; ++i) {
      if (t[i] < 0 || t[i] >= nv) {
        std::snprintf(buf, sizeof buf, "triangle %zu: vertex index %d out of range (mesh has %d vertices)", k, t[i], nv);
        why = buf;
        return false;
      }
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      std::snprintf(buf, sizeof buf, "triangle %zu is degenerate: repeated vertex (%d,%d,%d)", k, t[0], t[1], t[2]);
      why = buf;
      return false;
    }
    const Vec3& a = mesh.vertices[t[0]];
    const double twice_area = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
    if (!(0.5 * twice_area > 1e-14 * diag2)) {
      std::snprintf(buf, sizeof buf, "triangle %zu is degenerate: area %.3g (vertices %d,%d,%d)", k, 0.5 * twice_area,
                    t[0], t[1], t[2]);
      why = buf;
      return false;
    }
    for (int i = 0; i < 3; ++i) edges.push_back({{t[i], t[(i + 1) % 3]}, static_cast<int>(k)});
  }
  // Group the directed edges by undirected edge (lo,hi): a closed, consistently oriented surface
  // has each undirected edge exactly twice, once as (lo,hi) and once as (hi,lo).
  auto key = [](const std::pair<int, int>& e) {
    return std::make_pair(std::min(e.first, e.second), std::max(e.first, e.second));
  };
  std::sort(edges.begin(), edges.end(), [&](const auto& x, const auto& y) {
    const auto kx = key(x.first), ky = key(y.first);
    if (kx != ky) return kx < ky;
    return x.first < y.first;
  });
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    const auto k = key(edges[i].first);
    int forward = 0, backward = 0;
    while (j < edges.size() && key(edges[j].first) == k) {
      (edges[j].first.first == k.first ? forward : backward) += 1;
      ++j;
    }
    const int n = static_cast<int>(j - i);
    if (n != 2) {
      std::snprintf(buf, sizeof buf, "mesh is not closed: edge (%d,%d) has %d triangle%s", k.first, k.second, n,
                    n == 1 ? "" : "s");
      why = buf;
      return false;
    }
    if (forward != 1 || backward != 1) {
      std::snprintf(buf, sizeof buf,
                    "mesh is not consistently oriented: edge (%d,%d) runs the same way in triangles %d and %d",
                    k.first, k.second, edges[i].second, edges[i + 1].second);
      why = buf;
      return false;
    }
    i = j;
  }
  const MassProperties mp = mass_properties(mesh, 1.0);
  if (!(mp.volume > 0.0)) {
    std::snprintf(buf, sizeof buf, "mesh is inside out: volume %.6g <= 0 (triangles must wind counter-clockwise "
                  "seen from outside)", mp.volume);
    why = buf;
    return false;
  }
  why.clear();
  return true;
}

PrincipalDimensions principal_dimensions(const TriangleMesh& mesh, const MassProperties& mp) {
  PrincipalDimensions d;
  if (mesh.vertices.empty()) return d;
  const Eigen::Matrix3d Rt = mp.principal_axes.toRotationMatrix().transpose();
  d.box_min = Vec3::Constant(INFINITY);
  d.box_max = Vec3::Constant(-INFINITY);
  for (const Vec3& v : mesh.vertices) {
    const Vec3 p = Rt * (v - mp.centroid);
    d.box_min = d.box_min.cwiseMin(p);
    d.box_max = d.box_max.cwiseMax(p);
  }
  std::array<double, 3> e = {d.box_max[0] - d.box_min[0], d.box_max[1] - d.box_min[1], d.box_max[2] - d.box_min[2]};
  std::sort(e.begin(), e.end());
  d.L = e[2];
  d.I = e[1];
  d.S = e[0];
  return d;
}

double sphericity(double volume, double area) {
  return std::cbrt(M_PI) * std::pow(6.0 * volume, 2.0 / 3.0) / area;
}

const char* stone_class_name(StoneClass c) {
  switch (c) {
    case StoneClass::Cubic: return "cubic";
    case StoneClass::Long: return "long";
    case StoneClass::Flat: return "flat";
  }
  return "?";
}

bool parse_stone_class(const std::string& text, StoneClass& c) {
  for (StoneClass k : {StoneClass::Cubic, StoneClass::Long, StoneClass::Flat}) {
    if (text == stone_class_name(k)) {
      c = k;
      return true;
    }
  }
  return false;
}

StoneClass classify_stone(double L, double S, double d_m) {
  if (L > 1.8 * d_m) return StoneClass::Long;
  if (S < 0.6 * d_m) return StoneClass::Flat;
  return StoneClass::Cubic;
}

TriangleMesh to_principal_frame(const TriangleMesh& mesh, const MassProperties& mp) {
  TriangleMesh out;
  out.triangles = mesh.triangles;
  out.vertices.reserve(mesh.vertices.size());
  const Eigen::Matrix3d Rt = mp.principal_axes.toRotationMatrix().transpose();
  for (const Vec3& v : mesh.vertices) out.vertices.push_back(Rt * (v - mp.centroid));
  return out;
}

}  // namespace dem::shapes
