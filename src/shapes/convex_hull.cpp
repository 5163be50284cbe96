// Incremental 3D convex hull (see convex_hull.hpp).
#include "dem/shapes/convex_hull.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <unordered_map>

namespace dem::shapes {

namespace {

struct Face {
  std::array<int, 3> v;  // counter-clockwise seen from outside
  Vec3 n;                // unit outward normal
  double d;              // plane: n . x = d
  bool alive;
};

std::uint64_t edge_key(int a, int b) { return std::uint64_t(std::uint32_t(a)) << 32 | std::uint32_t(b); }

class Hull {
 public:
  Hull(const std::vector<Vec3>& p, double eps) : p_(p), eps_(eps) {}

  double distance(const Face& f, int i) const { return f.n.dot(p_[i]) - f.d; }

  void add_face(int a, int b, int c) {
    Face f;
    f.v = {a, b, c};
    f.n = (p_[b] - p_[a]).cross(p_[c] - p_[a]).normalized();
    f.d = f.n.dot(p_[a]);
    f.alive = true;
    const int id = static_cast<int>(faces_.size());
    faces_.push_back(f);
    for (int k = 0; k < 3; ++k) edge_face_[edge_key(f.v[k], f.v[(k + 1) % 3])] = id;
  }

  int face_on(int a, int b) const {
    const auto it = edge_face_.find(edge_key(a, b));
    return it == edge_face_.end() ? -1 : it->second;
  }

  /// True once an edge lost its partner face (cannot happen for a closed surface; checked so that
  /// a broken invariant ends in an error message, not an exception or a crash).
  bool broken() const { return broken_; }

  /// Insert point i; returns false if it is inside (or within eps of) the hull.
  bool insert(int i) {
    if (broken_) return false;
    int start = -1;
    double best = eps_;
    for (std::size_t f = 0; f < faces_.size(); ++f) {
      if (!faces_[f].alive) continue;
      const double d = distance(faces_[f], i);
      if (d > best) {
        best = d;
        start = static_cast<int>(f);
      }
    }
    if (start < 0) return false;
    // Visible region, grown by adjacency from the face the point is farthest in front of.
    std::vector<int> visible{start};
    std::vector<char> is_visible(faces_.size(), 0);
    is_visible[start] = 1;
    for (std::size_t q = 0; q < visible.size(); ++q) {
      const Face& f = faces_[visible[q]];
      for (int k = 0; k < 3; ++k) {
        const int g = face_on(f.v[(k + 1) % 3], f.v[k]);
        if (g < 0) {
          broken_ = true;
          return false;
        }
        if (!is_visible[g] && distance(faces_[g], i) > eps_) {
          is_visible[g] = 1;
          visible.push_back(g);
        }
      }
    }
    // Horizon: edges of visible faces whose neighbour is not visible, kept in the visible face's
    // direction so the new triangle (a, b, i) continues the outward orientation.
    std::vector<std::pair<int, int>> horizon;
    for (int fid : visible) {
      const Face& f = faces_[fid];
      for (int k = 0; k < 3; ++k) {
        const int a = f.v[k], b = f.v[(k + 1) % 3];
        if (!is_visible[face_on(b, a)]) horizon.emplace_back(a, b);
      }
    }
    for (int fid : visible) {
      Face& f = faces_[fid];
      f.alive = false;
      for (int k = 0; k < 3; ++k) edge_face_.erase(edge_key(f.v[k], f.v[(k + 1) % 3]));
    }
    for (const auto& e : horizon) add_face(e.first, e.second, i);
    return true;
  }

  const std::vector<Face>& faces() const { return faces_; }

 private:
  const std::vector<Vec3>& p_;
  double eps_;
  std::vector<Face> faces_;
  std::unordered_map<std::uint64_t, int> edge_face_;  // directed edge -> face holding it
  bool broken_ = false;
};

}  // namespace

bool convex_hull(const std::vector<Vec3>& points, TriangleMesh& hull, std::string& why, std::vector<int>* used) {
  const int n = static_cast<int>(points.size());
  if (n < 4) {
    why = "convex hull needs at least 4 points, got " + std::to_string(n);
    return false;
  }
  Vec3 lo = Vec3::Constant(INFINITY), hi = Vec3::Constant(-INFINITY);
  for (int i = 0; i < n; ++i) {
    if (!points[i].allFinite()) {
      why = "convex hull: point " + std::to_string(i) + " is not finite";
      return false;
    }
    lo = lo.cwiseMin(points[i]);
    hi = hi.cwiseMax(points[i]);
  }
  const double eps = 1e-11 * (hi - lo).norm();
  // Initial tetrahedron: the farthest pair among the six axis-extreme points, then the point
  // farthest from their line, then the point farthest from the plane of those three.
  std::array<int, 6> ext{0, 0, 0, 0, 0, 0};
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      if (points[i][c] < points[ext[2 * c]][c]) ext[2 * c] = i;
      if (points[i][c] > points[ext[2 * c + 1]][c]) ext[2 * c + 1] = i;
    }
  int i0 = ext[0], i1 = ext[1];
  for (int a = 0; a < 6; ++a)
    for (int b = a + 1; b < 6; ++b)
      if ((points[ext[a]] - points[ext[b]]).squaredNorm() > (points[i0] - points[i1]).squaredNorm()) {
        i0 = ext[a];
        i1 = ext[b];
      }
  const Vec3 axis = (points[i1] - points[i0]).normalized();
  int i2 = -1;
  double best = eps;
  for (int i = 0; i < n; ++i) {
    const double d = (points[i] - points[i0]).cross(axis).norm();
    if (d > best) {
      best = d;
      i2 = i;
    }
  }
  if (!(i0 != i1) || i2 < 0) {
    why = "convex hull: all points lie on one line";
    return false;
  }
  const Vec3 normal = (points[i1] - points[i0]).cross(points[i2] - points[i0]).normalized();
  int i3 = -1;
  best = eps;
  for (int i = 0; i < n; ++i) {
    const double d = std::abs(normal.dot(points[i] - points[i0]));
    if (d > best) {
      best = d;
      i3 = i;
    }
  }
  if (i3 < 0) {
    why = "convex hull: all points lie in one plane";
    return false;
  }
  Hull h(points, eps);
  if (normal.dot(points[i3] - points[i0]) > 0.0) std::swap(i1, i2);  // i3 must be behind face (i0,i1,i2)
  h.add_face(i0, i1, i2);
  h.add_face(i0, i3, i1);
  h.add_face(i1, i3, i2);
  h.add_face(i2, i3, i0);
  for (int i = 0; i < n; ++i)
    if (i != i0 && i != i1 && i != i2 && i != i3) h.insert(i);
  if (h.broken()) {
    why = "convex hull: the surface lost its closure (numerically degenerate input)";
    return false;
  }

  std::vector<int> remap(n, -1);
  for (const Face& f : h.faces())
    if (f.alive)
      for (int v : f.v) remap[v] = 0;
  hull.vertices.clear();
  hull.triangles.clear();
  if (used) used->clear();
  for (int i = 0; i < n; ++i) {
    if (remap[i] < 0) continue;
    remap[i] = static_cast<int>(hull.vertices.size());
    hull.vertices.push_back(points[i]);
    if (used) used->push_back(i);
  }
  for (const Face& f : h.faces())
    if (f.alive) hull.triangles.push_back({remap[f.v[0]], remap[f.v[1]], remap[f.v[2]]});
  return true;
}

int count_facets(const TriangleMesh& mesh, double normal_tolerance) {
  const int nt = static_cast<int>(mesh.triangles.size());
  std::vector<Vec3> normal(nt);
  for (int t = 0; t < nt; ++t) {
    const auto& v = mesh.triangles[t];
    const Vec3& a = mesh.vertices[v[0]];
    normal[t] = (mesh.vertices[v[1]] - a).cross(mesh.vertices[v[2]] - a).normalized();
  }
  std::vector<int> parent(nt);
  std::iota(parent.begin(), parent.end(), 0);
  auto root = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::unordered_map<std::uint64_t, int> edge_tri;
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) edge_tri[edge_key(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3])] = t;
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      auto it = edge_tri.find(edge_key(mesh.triangles[t][(k + 1) % 3], mesh.triangles[t][k]));
      if (it != edge_tri.end() && (normal[t] - normal[it->second]).norm() < normal_tolerance)
        parent[root(t)] = root(it->second);
    }
  int facets = 0;
  for (int t = 0; t < nt; ++t) facets += root(t) == t;
  return facets;
}

double max_convexity_violation(const TriangleMesh& mesh) {
  double worst = 0.0;
  for (const auto& t : mesh.triangles) {
    const Vec3& a = mesh.vertices[t[0]];
    const Vec3 n = (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).normalized();
    for (const Vec3& v : mesh.vertices) worst = std::max(worst, n.dot(v - a));
  }
  return worst;
}

}  // namespace dem::shapes
