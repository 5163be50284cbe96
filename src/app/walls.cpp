#include "dem/app/walls.hpp"

#include "dem/app/track.hpp"

#include <cmath>

namespace dem {

Vec3 Wall::applied_force(double t) const {
  Vec3 f = load_const;
  if (load_freq != 0.0) f += load_amp * std::sin(2.0 * M_PI * load_freq * t);
  if (train_loaded) f.z() -= train.force(t - train_origin, train_delay);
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

std::vector<Wall> make_walls(const io::RunOptions& o) {
  std::vector<Wall> walls;
  if (o.track.enabled()) return make_track_walls(o);
  if (o.box.walls) {
    static const char* names[6] = {"box_x_lo", "box_x_hi", "box_y_lo", "box_y_hi", "box_z_lo", "box_z_hi"};
    for (int d = 0; d < 3; ++d)
      for (int side = 0; side < 2; ++side) {
        if (o.domain.periodic[d]) continue;  // a periodic axis has no walls across it
        Wall w;
        w.name = names[2 * d + side];
        w.shape = phys::WallShape::Plane;
        w.normal = Vec3::Zero();
        w.normal[d] = side == 0 ? 1.0 : -1.0;
        w.x = side == 0 ? o.box.lo : o.box.hi;
        w.x_ref = w.x;
        walls.push_back(w);
      }
  }
  if (o.sleeper.enable) {
    const auto& s = o.sleeper;
    Wall w = make_box_wall("sleeper", s.center, s.size, s.mass, s.free);
    w.load_const = s.force;
    w.load_amp = s.force_amplitude;
    w.load_freq = s.force_frequency;
    w.train_loaded = o.train.enable == PETSC_TRUE;
    w.train = o.train.load;
    if (!w.dynamic()) w.v = s.velocity;
    w.bondable.fill(s.bondable == PETSC_TRUE);
    w.x_ref = w.x;
    walls.push_back(w);
  }
  return walls;
}

}  // namespace dem
