#include "dem/physics/wall.hpp"

#include <algorithm>
#include <cmath>

namespace dem {

Vec3 Wall::applied_force(double t) const {
  Vec3 f = load_const;
  if (load_freq != 0.0) f += load_amp * std::sin(2.0 * M_PI * load_freq * t);
  return f;
}

double Wall::moved_since_reference() const {
  double d = (x - x_ref).norm();
  if (shape == phys::WallShape::Box) {
    const double angle = 2.0 * std::acos(std::min(1.0, std::abs(q.dot(q_ref))));
    d += angle * half.norm();
  }
  return d;
}

Wall make_box_wall(const std::string& name, const Vec3& centre, const Vec3& size, double mass, const std::string& free) {
  Wall w;
  w.name = name;
  w.shape = phys::WallShape::Box;
  w.x = centre;
  w.x_ref = centre;
  w.half = 0.5 * size;
  w.mass = mass;
  const Vec3 L = size;
  w.inertia = mass / 12.0 * Vec3(L.y() * L.y() + L.z() * L.z(), L.x() * L.x() + L.z() * L.z(), L.x() * L.x() + L.y() * L.y());
  const char* dofs = "xyzXYZ";
  for (int k = 0; k < 6; ++k) w.free[k] = free.find(dofs[k]) != std::string::npos;
  return w;
}

}  // namespace dem
