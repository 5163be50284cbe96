#include "dem/app/track.hpp"

#include <cmath>
#include <limits>

namespace dem {

shapes::TrackProfile track_profile(const io::RunOptions& o, const std::vector<Wall>* walls) {
  const io::TrackOptions& t = o.track;
  shapes::TrackProfile p;
  p.sleepers = (int)t.sleepers;
  p.spacing = t.spacing;
  p.x0 = o.box.lo.x();
  p.centre_y = 0.5 * (o.box.lo.y() + o.box.hi.y());
  p.sleeper_size = t.sleeper_size;
  p.sleeper_bottom = t.sleeper_bottom;
  p.floor = o.box.lo.z();
  p.crest_height = t.crest_height;
  p.crest_halfwidth = t.crest_halfwidth;
  p.slope = t.slope;
  if (walls)
    for (const Wall& w : *walls)
      if (is_track_sleeper(w)) p.sleeper_bottoms.push_back(w.x.z() - w.half.z());
  return p;
}

bool is_track_sleeper(const Wall& w) { return w.shape == phys::WallShape::Box && w.name.rfind("sleeper_", 0) == 0; }

std::vector<Wall> make_track_walls(const io::RunOptions& o) {
  const io::TrackOptions& t = o.track;
  const shapes::TrackProfile p = track_profile(o);
  std::vector<Wall> walls;
  static const char* face_names[3] = {"track_floor", "track_slope_lo", "track_slope_hi"};
  const auto faces = p.faces();
  for (int k = 0; k < 3; ++k) {
    Wall w;
    w.name = face_names[k];
    w.x = faces[k].point;
    w.normal = faces[k].normal;
    w.x_ref = w.x;
    walls.push_back(w);
  }
  if (t.end_walls && !o.domain.periodic[0]) {  // periodic ends (-domain_periodic x) need none
    for (int side = 0; side < 2; ++side) {
      Wall w;
      w.name = side == 0 ? "track_end_lo" : "track_end_hi";
      w.normal = Vec3(side == 0 ? 1.0 : -1.0, 0.0, 0.0);
      w.x = side == 0 ? o.box.lo : o.box.hi;
      w.x_ref = w.x;
      walls.push_back(w);
    }
  }
  for (int k = 0; k < p.sleepers; ++k) {
    Wall w = make_box_wall("sleeper_" + std::to_string(k), p.sleeper_centre(k), t.sleeper_size, t.sleeper_mass, t.sleeper_free);
    w.load_const = t.sleeper_force;
    w.bondable.fill(true);
    walls.push_back(w);
  }
  return walls;
}

std::vector<SeriesColumn> track_series_columns(const std::vector<Wall>& walls) {
  std::vector<SeriesColumn> cols = {{"train_cycle", "1"}, {"track_settlement_mean", "m"}, {"track_settlement_max", "m"}};
  for (const Wall& w : walls)
    if (is_track_sleeper(w))
      for (const auto& [what, units] : {std::pair{"_z", "m"}, {"_contact_force_z", "N"}, {"_applied_force_z", "N"}})
        cols.push_back({w.name + what, units});
  return cols;
}

void append_track_series(const std::vector<Wall>& walls, const std::function<Vec3(std::size_t)>& applied_force,
                         double train_cycle, std::vector<double>& row) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double sum = 0.0, most = -std::numeric_limits<double>::infinity();
  int n = 0;
  for (const Wall& w : walls)
    if (is_track_sleeper(w)) {
      const double s = w.settlement_z0 - w.x.z();
      sum += s;
      most = std::isnan(s) || std::isnan(most) ? nan : std::max(most, s);
      ++n;
    }
  for (double c : {train_cycle, n ? sum / n : nan, n ? most : nan}) row.push_back(c);
  for (std::size_t k = 0; k < walls.size(); ++k) {
    const Wall& w = walls[k];
    if (is_track_sleeper(w))
      for (double c : {w.x.z(), w.force.z(), w.dynamic() ? applied_force(k).z() : 0.0}) row.push_back(c);
  }
}

}  // namespace dem
