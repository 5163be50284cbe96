#pragma once
/*
 * Filling a closed mesh with overlapping spheres by the Euclidean distance transform (spec §8;
 * Angelidakis, Nadimi, Otsubo & Utili, CLUMP, GenerateClump_Euclidean_3D). The spheres stand in for
 * the stone in contacts; mass and inertia still come from the mesh.
 *
 * Algorithm:
 *  1. Voxelise: cubic voxels of size h = (shortest bounding-box edge) / div, 2 voxels of padding
 *     outside. A voxel is inside if its centre has a nonzero winding number, counted along the
 *     x-ray through the voxel centres of its row; ray-triangle hits use a top-left tie rule on
 *     edge functions evaluated in a canonical vertex order (both triangles of an edge compute the
 *     same bits), so a ray through a shared edge or vertex is counted exactly once.
 *  2. Repeat up to `spheres` times: compute the exact squared Euclidean distance transform of the
 *     inside voxels (distance to the nearest outside voxel centre; Felzenszwalb & Huttenlocher 2012,
 *     separable lower envelope of parabolas, exact in integers); put a sphere at the voxel of the
 *     largest distance, radius = that distance; stop early if the radius falls below
 *     r_min_fraction of the first radius; carve out (mark outside) the voxels within
 *     (1 - overlap) * radius of the centre, so the next sphere overlaps this one by about `overlap`
 *     of its radius. Ties of the maximum go, as in CLUMP, to the voxel farthest from the mesh
 *     centroid, then to the lowest voxel index: the result is deterministic.
 *  3. Volume matching (match_volume, on by default): spheres inscribed this way underfill an
 *     angular stone, whose corners and edges stay empty (a generated cubic stone: 53 % of its
 *     volume at 5 spheres, 71 % at 15, 80 % at 40), so a bed of such clumps would be far looser
 *     than one of the stones. All radii are therefore dilated by one common offset delta, found by
 *     bisection, so that the volume of the union equals the mesh volume. The clump surface is then
 *     an offset surface of the inscribed union; it bulges out of the stone's faces by up to delta
 *     (0.037 I at 15 spheres: 1.5 mm on a 40 mm stone) and cuts its corners. What improves with more
 *     spheres is the shape: the volume of the symmetric difference between clump and stone.
 *
 * Default resolution: 10 spheres, div 50, overlap 0.6 (CLUMP's example value; 0.4 gave the same shape
 * error to 0.001, 0.2 and 0.8 larger ones), no minimum radius. Measured on the generated cubic stone of seed 1
 * (test SphereFill.GeneratedCubicStoneVolumeAndConvergence): volume error after matching below
 * 0.01 % (row quadrature) and 0.4 % (independent Monte Carlo) at every resolution; shape error 35 %,
 * 23 %, 19 %, 18 %, 13 % at 5, 10, 15, 20, 40 spheres. Why 10 (docs/stones.md, "Resolution"; the
 * bed benchmark of docs/benchmarks.md): for a rigid clump the pebble count does not change the
 * time step (set by the stone's mass and the contact stiffness, not by pebble size), while the
 * neighbour search and the contact loop grow with it: a prepared quarter box costs 160 us per step
 * at 10 pebbles and 199 at 20 (1 rank). The shape error drops steeply up to about 10 spheres and
 * slowly after it (23 % to 18 % at twice the pebbles), the prepared bed's interior porosity is in
 * the field range at 10 (0.423) and at 20 (0.445), and pebble contacts per touching stone pair
 * barely change (1.06 to 1.09); glue bonds per bonded stone pair do (2.1 to 2.9, spec A24). So 10
 * buys most of the shape at the lowest cost, and the full box prepares in 40 minutes on 2 cores.
 * div 50 (also
 * iso2mesh's default) is converged: div 25 and 80 change the shape error by < 0.02.
 *
 * Volume of the sphere union (and its overlap with the mesh): integrated row by row on a square
 * grid of x-rows in the (y, z) plane, each row exact (the union of the spheres' chords and the
 * mesh's winding intervals are unions of intervals), the rows combined by the midpoint rule.
 * Deterministic, no random numbers; relative error about 1e-4 at 400 rows.
 */
#include "dem/shapes/mesh.hpp"

#include <string>
#include <vector>

namespace dem::shapes {

struct Sphere {
  Vec3 centre = Vec3::Zero();
  double radius = 0.0;
};

struct SphereFillOptions {
  int spheres = 10;              ///< N, the resolution: most spheres per stone
  int div = 50;                  ///< voxels along the shortest bounding-box edge
  double overlap = 0.6;          ///< [0, 1): carve radius = (1 - overlap) * sphere radius
  double r_min_fraction = 0.0;   ///< stop when a radius falls below this fraction of the first one
  bool match_volume = true;      ///< dilate all radii by one offset so the union volume equals the mesh's
  int volume_rows = 256;         ///< rows across the larger (y, z) extent when matching the volume
};

struct SphereFill {
  std::vector<Sphere> spheres;   ///< in the mesh's frame; radii include `dilation`
  double voxel_size = 0.0;       ///< h
  std::array<int, 3> grid{{0, 0, 0}};  ///< voxels along x, y, z (padding included)
  long inside_voxels = 0;        ///< voxels of the stone before carving
  double dilation = 0.0;         ///< delta added to every inscribed radius (0 if !match_volume)
  double inscribed_volume = 0.0; ///< union volume of the spheres before dilation
  double mesh_volume = 0.0;      ///< exact volume of the mesh
};

/// Fill `mesh` (closed, outward oriented; see validate_mesh) with spheres. False with `why` for bad
/// options or if the mesh holds no voxel at this resolution.
bool fill_with_spheres(const TriangleMesh& mesh, const SphereFillOptions& options, SphereFill& fill, std::string& why);

/// Volume of the union of `spheres`, by exact rows on a grid of `rows` rows across the larger of the
/// (y, z) extents of the spheres' bounding box.
double sphere_union_volume(const std::vector<Sphere>& spheres, int rows = 400);

/// The sphere union against the solid of a closed mesh, on one grid of rows (see above).
struct FillComparison {
  double union_volume = 0.0;         ///< |U|
  double mesh_volume = 0.0;          ///< |M|, on the same rows (the exact value is mass_properties)
  double intersection_volume = 0.0;  ///< |U and M|
  /// (|U| - |M|) / |M|: positive if the clump is larger than the stone.
  double volume_error() const { return (union_volume - mesh_volume) / mesh_volume; }
  /// |U xor M| / |M| = (|U| + |M| - 2 |U and M|) / |M|: 0 only if the clump is the stone.
  double shape_error() const { return (union_volume + mesh_volume - 2.0 * intersection_volume) / mesh_volume; }
};
FillComparison compare_fill(const std::vector<Sphere>& spheres, const TriangleMesh& mesh, int rows = 400);

}  // namespace dem::shapes
