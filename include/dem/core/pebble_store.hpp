#pragma once
/*
 * PebbleStore: the spheres the contact loops see in a clump scene, one row per pebble of every
 * owned and ghost body (owned bodies' pebbles first), rebuilt at every neighbour rebuild and moved
 * with their bodies every step.
 *
 * Why rows carry copies of their body's velocity, spin, orientation, mass and centroid: the pair,
 * wall and bond loops then run unchanged on this table as on the body table of a sphere scene (the
 * contact law takes the lever arm from the centroid, spec §0), and each pebble sums its own
 * contacts in canonical partner order; reduce() adds the pebble sums onto the bodies in pebble
 * order, so a body's total force is as rank-count independent as a sphere's.
 */
#include "dem/core/body_store.hpp"
#include "dem/core/clump_shapes.hpp"

#include <vector>

namespace dem {

struct PebbleStore {
  BodyStore rows;                    ///< gid = pebble id; x, x_ref, radius, v, w, q, mass, force, torque, order_key used
  std::vector<std::int32_t> body;    ///< local body index of each row
  std::vector<Vec3> offset;          ///< body-frame centre (scaled template centre)
  std::vector<Vec3> centroid;        ///< world centroid of the row's body (copy)
  std::vector<double> particle_radius;  ///< volume-equivalent radius of the row's stone (spec A11; a sphere's own radius)
  std::vector<std::int32_t> first;   ///< rows of body i are [first[i], first[i + 1])

  /// Rows for every body of `bodies` (owned, then ghosts): positions from (x, q), references from
  /// (x_ref, q_ref). A sphere body (shape -1) is one row at its centroid.
  void build(const BodyStore& bodies, const ShapeTable& shapes);
  /// Move the rows of bodies [begin, end) to their bodies' current pose and velocity; returns the
  /// largest squared displacement of those rows from their references.
  double update(const BodyStore& bodies, std::size_t begin, std::size_t end);
  /// Zero the force and torque of every row.
  void clear_forces();
  /// Add each owned body's pebble forces and torques (about the centroid) onto the body.
  void reduce(BodyStore& bodies) const;
  std::size_t bytes() { return rows.bytes() + body.capacity() * 4 + offset.capacity() * 48 + first.capacity() * 4 + particle_radius.capacity() * 8; }
};

}  // namespace dem
