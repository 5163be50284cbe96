#pragma once
/*
 * Synthetic ballast stones: random convex polyhedra in the three shape classes of spec §7.
 *
 * Crushed ballast is angular, with a few large fracture faces, and its Wadell sphericity is about
 * 0.67-0.81 (scanned stones, issue 4). A hull of many points is too round: with 14-24 points the
 * cubic class averages psi = 0.85 and only 9 % fall in the window. So a stone here is the convex
 * hull of 10-14 points, with 12-24 large facets. One attempt, from a counter-based generator
 * (splitmix64 of seed, class and attempt number):
 *  1. draw the target ratios L/I and S/I of the class, kept a little clear of the class limits
 *     (1.8, 0.6): cubic L/I in [1.15, 1.75], S/I in [0.63, 0.90]; long L/I in [1.85, 2.60],
 *     S/I in [0.63, 0.90]; flat L/I in [1.15, 1.75], S/I in [0.35, 0.57];
 *  2. draw n points on a rounded box: a random direction u, pushed out to the superellipsoid
 *     |x|^q + |y|^q + |z|^q = 1 with q in [3, 8] (q = 2 a sphere, large q a box: flat faces and
 *     sharp edges), then jittered radially by up to +-20 % and stretched by the target ratios;
 *  3. take the convex hull, move it to its principal frame (centroid at the origin, axes of
 *     inertia along x, y, z), and stretch each principal axis so that the principal dimensions are
 *     exactly the targets with I = 1. Stretching along principal axes keeps them principal (the
 *     second-moment tensor stays diagonal), so the box of the principal frame is the target box;
 *  4. accept if the class rule of spec §7 holds (with d_m = I), sphericity_min <= psi <=
 *     sphericity_max, the hull has at least min_facets planar facets, and it is angular, i.e. not
 *     close to an ellipsoid (ellipsoid_deviation >= min_ellipsoid_deviation); else the next attempt.
 * Measured over 500 seeds per class: acceptance 56 % (cubic), 94 % (long), 75 % (flat); mean psi
 * 0.78, 0.74, 0.73; ellipsoid_deviation >= 1.65 (the limit 1.3 never binds); < 0.1 ms per stone.
 * The returned mesh is in its principal frame with I = 1; scale it to a sieve size with a factor.
 * Deterministic: the same seed and class give the same mesh, bit for bit, for one build and libm
 * (the integer stream is portable; no standard-library random distributions are used, as their
 * output differs between standard libraries; pow, sin and cos come from libm).
 */
#include "dem/shapes/mesh.hpp"

#include <cstdint>
#include <string>

namespace dem::shapes {

/// Counter-based random numbers (splitmix64, Steele, Lea & Flood 2014): a 64-bit counter hashed by a
/// bijective mixer, so that a stream is reproducible from its seed on any platform.
struct SplitMix64 {
  std::uint64_t state;
  explicit SplitMix64(std::uint64_t seed) : state(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
};

struct StoneShapeOptions {
  double sphericity_min = 0.67;
  double sphericity_max = 0.81;
  int points_min = 10;              ///< points per hull, drawn uniformly in [points_min, points_max]
  int points_max = 14;
  int min_facets = 12;              ///< planar facets of an accepted hull
  double min_ellipsoid_deviation = 1.3;  ///< see ellipsoid_deviation
  int max_attempts = 100000;
};

/// A generated stone and its descriptors (density 1: mass = volume).
struct GeneratedStone {
  TriangleMesh mesh;     ///< principal frame, centroid at the origin, intermediate dimension I = 1
  MassProperties mass;   ///< of `mesh`, density 1
  PrincipalDimensions dims;
  double sphericity = 0.0;
  StoneClass shape_class = StoneClass::Cubic;
  int attempts = 0;      ///< attempts used (1 = the first was accepted)
};

/// How far a solid is from an ellipsoid: map it onto the unit sphere by its equivalent ellipsoid of
/// inertia (the solid ellipsoid with the same volume and second moments, semi-axes
/// a_k = sqrt(5 C_kk / V), C_kk = integral of x_k^2 dV in the principal frame), then take the ratio
/// of the largest vertex radius to the smallest distance of a face plane from the centre. It is 1
/// for an ellipsoid, ~1 for a finely faceted one, 1.258 for the roundest regular polyhedra (the
/// icosahedron and dodecahedron, circumradius over inradius), 1.732 for a cube. Meaningful for
/// convex meshes holding their centroid; `mp` from mass_properties of `mesh`.
double ellipsoid_deviation(const TriangleMesh& mesh, const MassProperties& mp);

/// Generate a stone of class `shape_class` from `seed` (steps above). False with `why` if no attempt
/// was accepted within options.max_attempts.
bool generate_stone(StoneClass shape_class, std::uint64_t seed, GeneratedStone& stone, std::string& why,
                    const StoneShapeOptions& options = {});

}  // namespace dem::shapes
