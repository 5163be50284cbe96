#include "dem/app/walls.hpp"

#include "dem/app/track.hpp"


namespace dem {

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
    if (!w.dynamic()) w.v = s.velocity;
    w.bondable.fill(s.bondable == PETSC_TRUE);
    w.x_ref = w.x;
    walls.push_back(w);
  }
  return walls;
}

}  // namespace dem
