#pragma once
/*
 * PebbleStore: the spheres the contact loops see in a clump scene, one row per pebble of every
 * owned and ghost body (owned bodies' pebbles first), rebuilt at every neighbour rebuild and moved
 * with their bodies every step.
 *
 * A row holds what is the pebble's own: its position, reference, radius, force and torque (and, set
 * once, its stone's mass). Its stone's centroid, velocity, spin and orientation stay in the body
 * table, where the pair, wall and bond loops read them through `body` (Scene::row_bodies): copying
 * them into every row cost 104 of the 128 bytes that update() wrote per pebble and step, the
 * update's main cost (docs/benchmarks.md). The copies' rows hold NaN, so a loop that read them by
 * mistake would stop the run at its NaN check instead of using stale values.
 * Each pebble sums its own contacts in canonical partner order; reduce() adds the pebble sums onto
 * the bodies in pebble order, so a body's total force is as rank-count independent as a sphere's.
 */
#include "dem/core/body_store.hpp"
#include "dem/core/clump_shapes.hpp"

#include <vector>

namespace dem {

/// Body (local index) of contact row k, through a row -> body map (Scene::row_bodies, PebbleStore::body);
/// nullptr where the rows are the bodies (a sphere scene).
inline int body_of_row(const std::int32_t* row_body, int k) { return row_body ? row_body[k] : k; }

/// Mark in `in_use` the bodies of the rows a[k] and b[k] of a contact or bond list (through
/// body_of_row): the bodies the list reads.
inline void mark_bodies_of_rows(const std::vector<std::int32_t>& a, const std::vector<std::int32_t>& b,
                                const std::int32_t* row_body, std::vector<std::uint8_t>& in_use) {
  for (std::size_t k = 0; k < a.size(); ++k) {
    in_use[(std::size_t)body_of_row(row_body, a[k])] = 1;
    in_use[(std::size_t)body_of_row(row_body, b[k])] = 1;
  }
}

struct PebbleStore {
  BodyStore rows;                    ///< gid = pebble id; x, x_ref, radius, mass, force, torque, order_key used (v, w, q: NaN)
  std::vector<std::int32_t> body;    ///< local body index of each row
  std::vector<Vec3> offset;          ///< body-frame centre (scaled template centre)
  std::vector<double> particle_radius;  ///< volume-equivalent radius of the row's stone (spec A11; a sphere's own radius)
  std::vector<std::int32_t> first;   ///< rows of body i are [first[i], first[i + 1])

  /// Rows for every body of `bodies` (owned, then ghosts): positions from (x, q), references from
  /// (x_ref, q_ref). A sphere body (shape -1) is one row at its centroid.
  void build(const BodyStore& bodies, const ShapeTable& shapes);
  /// Move the rows of bodies [begin, end) to their bodies' current pose; returns the largest
  /// squared displacement of those rows from their references.
  double update(const BodyStore& bodies, std::size_t begin, std::size_t end);
  /// update() without the displacement, of the bodies `which` (ascending local indices, run by run:
  /// the refreshed ghosts after a halo forward, whose owners decide the rebuild), so it streams no
  /// references. The same positions, bit for bit.
  void update_positions(const BodyStore& bodies, const std::vector<std::int32_t>& which);
  /// Zero the force and torque of every row.
  void clear_forces();
  /// Add each owned body's pebble forces and torques (about the centroid) onto the body.
  void reduce(BodyStore& bodies) const;
  std::size_t bytes() { return rows.bytes() + body.capacity() * 4 + offset.capacity() * 24 + first.capacity() * 4 + particle_radius.capacity() * 8; }
};

}  // namespace dem
