#pragma once
/*
 * Closest-feature geometry of rigid faceted walls (pure functions, no state).
 *
 * Two shapes cover the box test: an infinite plane (a box wall, contact on its inner side) and a
 * finite oriented box (the sleeper). For a sphere near a box the closest point of the box is
 * unique, so a sphere touching an edge or a vertex makes exactly one contact, along the normal from
 * the sphere centre to that point; the feature (face, edge, vertex) is reported so that contacts and
 * energies can be classified by face.
 */
#include "dem/core/types.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace dem::phys {

enum class WallShape : int { Plane = 0, Box = 1 };

/// Which feature of a box is closest: a face (one axis clamped), an edge (two) or a vertex (three).
enum class FeatureKind : int { Face = 0, Edge = 1, Vertex = 2, Inside = 3 };

/// Faces of a box in its body frame: -x, +x, -y, +y, -z, +z (ids 0..5).
constexpr int kBoxFaces = 6;

struct ClosestFeature {
  Vec3 point;         ///< closest point on the wall surface
  double distance;    ///< signed distance from the sphere centre to the surface (< 0: centre inside)
  Vec3 normal;        ///< unit vector from the sphere centre towards the wall (spec §0)
  FeatureKind kind;
  int face;           ///< dominant face id (box: 0..5; plane: 0)
};

/// Plane through `origin` with unit normal `inward` pointing into the domain.
ClosestFeature closest_on_plane(const Vec3& origin, const Vec3& inward, const Vec3& x);

/// Oriented box with centre `c`, rotation `q` (body to world) and half extents `h`.
ClosestFeature closest_on_box(const Vec3& c, const Quat& q, const Vec3& h, const Vec3& x);

/// A wall's surface as triangles, for pictures (the snapshots' /walls/mesh_*), not for physics.
struct SurfaceMesh {
  std::vector<Vec3> points;
  std::vector<std::array<std::int64_t, 3>> triangles;  ///< indices into `points`
};
/// Append the part of the plane (through `origin`, normal `inward`) inside the box [lo, hi]: the
/// convex polygon where it cuts the box, fan-triangulated. Nothing when it misses the box.
void append_plane_surface(const Vec3& origin, const Vec3& inward, const Vec3& lo, const Vec3& hi, SurfaceMesh& m);
/// Append the 12 triangles (6 faces) of the oriented box: centre `c`, rotation `q`, half extents `h`.
void append_box_surface(const Vec3& c, const Quat& q, const Vec3& h, SurfaceMesh& m);

}  // namespace dem::phys
