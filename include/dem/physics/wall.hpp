#pragma once
/*
 * Rigid faceted walls: infinite planes (the box, a track's floor and slopes) and finite oriented
 * boxes (sleepers), with their mass, free directions, own applied load and pose. Every rank holds
 * every wall (there are few), and a wall's motion is integrated identically everywhere from the
 * exact (fixed-point) total of its contact forces, so walls never differ between ranks. Which
 * walls a run has comes from its options (app/walls.hpp); a train load on top of a wall's own load
 * is the load case's (app/train_loading.hpp).
 */
#include "dem/core/types.hpp"
#include "dem/physics/wall_geometry.hpp"

#include <array>
#include <limits>
#include <string>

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
  Vec3 load_const = Vec3::Zero();   ///< applied force f(t) = c + a sin(2 pi nu t) (a load case's
  Vec3 load_amp = Vec3::Zero();     ///< train load comes on top: app/train_loading.hpp)
  double load_freq = 0.0;
  double settlement_z0 = std::numeric_limits<double>::quiet_NaN();  ///< z when the cycles started (settlement reference; checkpointed)
  std::array<bool, 6> bondable{};   ///< per face; box walls: never (spec A12)
  // State of the last force evaluation:
  Vec3 force = Vec3::Zero(), torque = Vec3::Zero();  ///< contact force and torque on the wall
  Vec3 x_ref = Vec3::Zero();        ///< pose at the last neighbour build (rebuild trigger)
  Quat q_ref = Quat::Identity();

  bool dynamic() const { return mass > 0.0; }
  double inv_mass() const { return mass > 0.0 ? 1.0 / mass : 0.0; }
  double bounding_radius() const { return shape == phys::WallShape::Box ? half.norm() : 0.0; }
  /// The wall's own applied force at time t: c + a sin(2 pi nu t).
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

}  // namespace dem
