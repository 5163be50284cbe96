#pragma once
/*
 * 3D convex hull of a point set, as a closed, outward-oriented TriangleMesh (the synthetic stones of
 * stone_generator.hpp are hulls of random points).
 *
 * Algorithm: incremental insertion (Clarkson-Shor style, without conflict lists, since a stone has
 * tens of points). Start from the tetrahedron of four extreme points; for each further point, in
 * input order, find the face it is farthest in front of, grow the region of faces it can see by
 * adjacency, remove that region and close the hole with a fan of triangles from the point to the
 * region's boundary (the horizon). Growing the region by adjacency, rather than testing every face,
 * keeps the visible region a disk even when round-off misjudges a face far away, so the surface
 * stays closed and manifold.
 * Robustness: a point counts as in front of a face only if it is more than 1e-11 of the point set's
 * bounding-box diagonal in front of the face's plane; points closer to the hull than that are
 * dropped (they could only add slivers). Coplanar points (the 4 corners of a cube face) therefore
 * give two coplanar triangles, never a degenerate one.
 * Deterministic: same points in the same order give the same mesh, bit for bit.
 */
#include "dem/shapes/mesh.hpp"

#include <string>
#include <vector>

namespace dem::shapes {

/// Convex hull of `points`. The hull's vertices are the input points it uses, in ascending input
/// order; `used` (optional) receives their input indices. False (with `why`) if there are fewer than
/// four points, a point is not finite, or all points lie in one plane.
bool convex_hull(const std::vector<Vec3>& points, TriangleMesh& hull, std::string& why,
                 std::vector<int>* used = nullptr);

/// Number of planar facets: edge-adjacent triangles whose unit normals differ by less than
/// `normal_tolerance` (in norm) are merged into one facet. A triangulated cube has 6.
int count_facets(const TriangleMesh& mesh, double normal_tolerance = 1e-9);

/// Largest distance by which a vertex of `mesh` lies in front of the plane of any of its triangles
/// (0 or round-off for a convex mesh; positive where the surface is concave).
double max_convexity_violation(const TriangleMesh& mesh);

}  // namespace dem::shapes
