#pragma once
/*
 * Rigid faceted walls: infinite planes (the box) and finite oriented boxes (the sleeper). Every
 * rank holds every wall (there are few), and a wall's motion is integrated identically everywhere
 * from the exact (fixed-point) total of its contact forces, so walls never differ between ranks.
 */
#include "dem/core/types.hpp"
#include "dem/io/options.hpp"
#include "dem/physics/train_load.hpp"
#include "dem/physics/wall_geometry.hpp"
#include "dem/util/fixed_point.hpp"

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace dem {

struct Wall {
  std::string name;
  phys::WallShape shape = phys::WallShape::Plane;
  Vec3 x = Vec3::Zero();            ///< plane: a point on it; box: centre [m]
  Vec3 normal = Vec3::UnitZ();      ///< plane: unit normal into the domain
  Vec3 half = Vec3::Zero();         ///< box: half extents [m]
  Quat q = Quat::Identity();        ///< box: orientation
  Vec3 v = Vec3::Zero(), w = Vec3::Zero();
  double mass = 0.0;                ///< 0 = infinite (kinematic: moves with `v` prescribed)
  Vec3 inertia = Vec3::Zero();      ///< principal inertia (box frame)
  std::array<bool, 6> free{};       ///< free DOFs: tx ty tz rx ry rz (dynamic walls)
  Vec3 load_const = Vec3::Zero();   ///< applied force f(t) = c + a sin(2 pi nu t) ...
  Vec3 load_amp = Vec3::Zero();
  double load_freq = 0.0;
  bool train_loaded = false;        ///< ... plus, if set, the train load downwards (spec §7)
  phys::TrainLoad train;
  double train_origin = 0.0;        ///< simulation time at which the train load's own time starts (its t = 0) [s]
  double train_delay = 0.0;         ///< a track's sleeper: the load reaches it this much after the first sleeper [s]
  double settlement_z0 = std::numeric_limits<double>::quiet_NaN();  ///< z when the cycles started (settlement reference; checkpointed)
  std::array<bool, 6> bondable{};   ///< per face; box walls: never (spec A12)
  // State of the last force evaluation:
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();  ///< contact force and torque on the wall
  Vec3 x_ref = Vec3::Zero();        ///< pose at the last neighbour build (rebuild trigger)
  Quat q_ref = Quat::Identity();

  bool dynamic() const { return mass > 0.0; }
  double inv_mass() const { return mass > 0.0 ? 1.0 / mass : 0.0; }
  double bounding_radius() const { return shape == phys::WallShape::Box ? half.norm() : 0.0; }
  Vec3 applied_force(double t) const;
  phys::ClosestFeature closest(const Vec3& p) const {
    return shape == phys::WallShape::Plane ? phys::closest_on_plane(x, normal, p) : phys::closest_on_box(x, q, half, p);
  }
  /// Closest feature at the pose of the last neighbour build.
  phys::ClosestFeature closest_at_reference(const Vec3& p) const {
    return shape == phys::WallShape::Plane ? phys::closest_on_plane(x_ref, normal, p)
                                           : phys::closest_on_box(x_ref, q_ref, half, p);
  }
  Vec3 velocity_at(const Vec3& p) const { return v + w.cross(p - x); }
  /// Largest displacement of any wall point since the last build (translation and rotation).
  double moved_since_reference() const;
};

/// A finite box wall (a sleeper): centre, full extents, mass (0: fixed) and free directions
/// (subset of "xyzXYZ"; used only when dynamic); inertia of the solid box.
Wall make_box_wall(const std::string& name, const Vec3& centre, const Vec3& size, double mass, const std::string& free);

/// Walls of a run: the six box planes (if enabled) and the sleeper (if enabled), or a track's
/// walls (app/track.hpp) instead of both.
std::vector<Wall> make_walls(const io::RunOptions& opt);

}  // namespace dem
