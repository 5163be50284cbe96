#include "dem/physics/wall_geometry.hpp"

#include <algorithm>
#include <cmath>

namespace dem::phys {

ClosestFeature closest_on_plane(const Vec3& origin, const Vec3& inward, const Vec3& x) {
  ClosestFeature f;
  f.distance = (x - origin).dot(inward);
  f.point = x - f.distance * inward;
  f.normal = -inward;
  f.kind = FeatureKind::Face;
  f.face = 0;
  return f;
}

ClosestFeature closest_on_box(const Vec3& c, const Quat& q, const Vec3& h, const Vec3& x) {
  const Eigen::Matrix3d rot = q.toRotationMatrix();
  const Vec3 local = rot.transpose() * (x - c);
  Vec3 clamped = local;
  int clamped_axes = 0;
  int last_axis = 0;
  for (int k = 0; k < 3; ++k) {
    if (local[k] > h[k]) { clamped[k] = h[k]; ++clamped_axes; last_axis = k; }
    else if (local[k] < -h[k]) { clamped[k] = -h[k]; ++clamped_axes; last_axis = k; }
  }
  ClosestFeature f;
  if (clamped_axes == 0) {
    // Centre inside the box: the nearest face decides (deep penetration; should not happen with a
    // stable time step, but the contact must still push the sphere out along one face normal).
    int best = 0;
    double best_gap = h[0] - std::abs(local[0]);
    for (int k = 1; k < 3; ++k) {
      const double gap = h[k] - std::abs(local[k]);
      if (gap < best_gap) { best_gap = gap; best = k; }
    }
    Vec3 p = local;
    p[best] = local[best] >= 0.0 ? h[best] : -h[best];
    Vec3 out_local = Vec3::Zero();
    out_local[best] = local[best] >= 0.0 ? 1.0 : -1.0;
    f.point = c + rot * p;
    f.distance = -best_gap;
    f.normal = -(rot * out_local);  // from the centre towards the surface it must leave through
    f.kind = FeatureKind::Inside;
    f.face = 2 * best + (local[best] >= 0.0 ? 1 : 0);
    return f;
  }
  const Vec3 diff = local - clamped;  // from the surface to the centre, in the box frame
  const double dist = diff.norm();
  f.point = c + rot * clamped;
  f.distance = dist;
  f.normal = -(rot * diff) / dist;
  f.kind = clamped_axes == 1 ? FeatureKind::Face : (clamped_axes == 2 ? FeatureKind::Edge : FeatureKind::Vertex);
  // Dominant face: the axis with the largest excursion beyond the box.
  int dom = last_axis;
  double best = -1.0;
  for (int k = 0; k < 3; ++k) {
    const double e = std::abs(diff[k]);
    if (e > best) { best = e; dom = k; }
  }
  f.face = 2 * dom + (local[dom] > 0.0 ? 1 : 0);
  return f;
}

void append_plane_surface(const Vec3& origin, const Vec3& inward, const Vec3& lo, const Vec3& hi, SurfaceMesh& m) {
  auto corner = [&](int k) { return Vec3(k & 1 ? hi[0] : lo[0], k & 2 ? hi[1] : lo[1], k & 4 ? hi[2] : lo[2]); };
  const double tol = 1e-12 * std::max(1.0, (hi - lo).norm());
  std::vector<Vec3> cut;
  auto add = [&](const Vec3& p) {
    for (const Vec3& q : cut)
      if ((q - p).norm() <= tol) return;
    cut.push_back(p);
  };
  // The 12 box edges join corners that differ in one bit; a sign change (or a zero) of the signed
  // distance along an edge is a vertex of the polygon.
  for (int a = 0; a < 8; ++a)
    for (int bit = 1; bit < 8; bit <<= 1) {
      if (a & bit) continue;
      const Vec3 pa = corner(a), pb = corner(a | bit);
      const double sa = (pa - origin).dot(inward), sb = (pb - origin).dot(inward);
      if (std::abs(sa) <= tol) add(pa);
      if (std::abs(sb) <= tol) add(pb);
      if ((sa < -tol && sb > tol) || (sa > tol && sb < -tol)) add(pa + (sa / (sa - sb)) * (pb - pa));
    }
  if (cut.size() < 3) return;
  Vec3 centre = Vec3::Zero();
  for (const Vec3& p : cut) centre += p;
  centre /= (double)cut.size();
  const Vec3 u = inward.unitOrthogonal(), v = inward.cross(u);
  std::sort(cut.begin(), cut.end(), [&](const Vec3& p, const Vec3& q) {
    return std::atan2((p - centre).dot(v), (p - centre).dot(u)) < std::atan2((q - centre).dot(v), (q - centre).dot(u));
  });
  const std::int64_t first = (std::int64_t)m.points.size();
  m.points.insert(m.points.end(), cut.begin(), cut.end());
  for (std::int64_t k = 1; k + 1 < (std::int64_t)cut.size(); ++k) m.triangles.push_back({first, first + k, first + k + 1});
}

void append_box_surface(const Vec3& c, const Quat& q, const Vec3& h, SurfaceMesh& m) {
  const std::int64_t first = (std::int64_t)m.points.size();
  for (int k = 0; k < 8; ++k)
    m.points.push_back(c + q * Vec3(k & 1 ? h[0] : -h[0], k & 2 ? h[1] : -h[1], k & 4 ? h[2] : -h[2]));
  // Faces -x, +x, -y, +y, -z, +z as corner-index quads (bit 0: x, bit 1: y, bit 2: z), outward.
  static constexpr int kQuads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& f : kQuads) {
    m.triangles.push_back({first + f[0], first + f[1], first + f[2]});
    m.triangles.push_back({first + f[0], first + f[2], first + f[3]});
  }
}

}  // namespace dem::phys
