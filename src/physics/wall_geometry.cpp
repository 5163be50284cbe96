#include "dem/physics/wall_geometry.hpp"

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

}  // namespace dem::phys
