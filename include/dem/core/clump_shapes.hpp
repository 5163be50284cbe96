#pragma once
/*
 * Clump shapes: the read-only pebble templates every rank holds (design notes §9). A body with
 * shape s >= 0 and scale c has the pebbles of table[s], offsets and radii multiplied by c, fixed in
 * its principal frame; its true volume, area and inertia per mass (from the stone's mesh, never from
 * the sphere union, spec §8) scale by c^3, c^2 and c^2.
 *
 * Contacts and bonds join pebbles. Their keys (pair_list.hpp) carry pebble ids
 * id = body gid * kPebbleStride + pebble index, which order exactly like (body gid, pebble index)
 * and let the neighbour code treat every pebble as a sphere. A sphere-only scene uses stride 1, so
 * its pebble ids are its body ids and nothing of this applies to it.
 */
#include "dem/core/types.hpp"

#include <cmath>
#include <vector>

namespace dem {

/// Pebble-id stride of clump scenes: at most this many pebbles per template.
constexpr GlobalId kPebbleStride = 1024;
/// Largest body id a clump scene accepts (its pebble ids must fit in 62 bits).
constexpr GlobalId kMaxClumpBodyId = (GlobalId(1) << 52);

struct ClumpShape {
  std::vector<Vec3> center;     ///< pebble centres, principal frame, origin at the centroid
  std::vector<double> radius;   ///< pebble radii
  double volume = 0.0;          ///< true volume of the stone (scale 1)
  double area = 0.0;            ///< true surface area (scale 1)
  Vec3 inertia_per_mass = Vec3::Zero();  ///< principal moments / mass (scale 1)
  double intermediate = 0.0;    ///< intermediate dimension I (the sieve size, spec A26) at scale 1

  /// Radius of the sphere of the stone's true volume at scale 1: the bond radius R of spec A11.
  double equivalent_radius() const { return std::cbrt(3.0 * volume / (4.0 * M_PI)); }

  /// Largest |centre| + radius: the bounding radius at scale 1.
  double bounding_radius() const {
    double b = 0.0;
    for (std::size_t p = 0; p < center.size(); ++p) b = std::max(b, center[p].norm() + radius[p]);
    return b;
  }
};

using ShapeTable = std::vector<ClumpShape>;

/// Body gid of a key end: pebble ids map back to their body; wall ends (< 0) stay as they are.
inline GlobalId body_of_pebble(GlobalId id, GlobalId stride) { return id >= 0 ? id / stride : id; }

}  // namespace dem
