#pragma once
/*
 * Closed triangle meshes of stones and the shape descriptors of physics spec §7 and §8.
 *
 * A stone's mass, centroid and inertia come from its surface mesh, never from the union of the
 * spheres that later stand in for it in contacts (spec §8), so this file computes them exactly:
 * by the divergence theorem, each triangle spans a signed tetrahedron with a reference point, and
 * the volume, first and second moments of the tetrahedra add up to those of the solid (Mirtich
 * 1996; Eberly, "Polyhedral mass properties"; the tetrahedron covariance of Tonon 2004). The result
 * is exact up to rounding for any closed, consistently oriented mesh, convex or not.
 *
 * The shape descriptors: the principal dimensions L >= I >= S (the extents of the bounding box
 * aligned with the principal axes of inertia), the sphericity psi = pi^(1/3) (6V)^(2/3) / A
 * (Wadell: the area of the equal-volume sphere over the true area), and the shape class of spec §7
 * (long if L > 1.8 d_m, flat if S < 0.6 d_m, cubic otherwise).
 *
 * Pure functions and plain structs: no MPI, no PETSc, no exceptions.
 */
#include "dem/core/types.hpp"

#include <Eigen/Core>

#include <array>
#include <string>
#include <vector>

namespace dem::shapes {

/// A surface mesh: vertex positions and triangles as index triples into `vertices`. A solid's mesh
/// is closed and its triangles wind counter-clockwise seen from outside (normals point out).
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<std::array<int, 3>> triangles;
};

/// Mass properties of a homogeneous solid bounded by a closed mesh.
struct MassProperties {
  double volume = 0.0;         ///< [m^3]; negative if the mesh is inside out
  double area = 0.0;           ///< surface area [m^2]
  double mass = 0.0;           ///< density * volume [kg]
  Vec3 centroid = Vec3::Zero();
  /// Inertia tensor about the centroid, in the mesh's (world) axes [kg m^2].
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  /// Principal moments, ascending: principal_moments[k] is the moment about body axis k.
  Vec3 principal_moments = Vec3::Zero();
  /// Rotation body -> world whose body axes are the principal axes: world = centroid + q * body.
  /// Convention (deterministic for given input bits): axis k belongs to principal_moments[k]; the
  /// largest-magnitude component of axes 0 and 1 is positive (the first such component on a tie);
  /// axis 2 = axis 0 x axis 1 (right-handed); w >= 0. If all three moments agree to 1e-12
  /// (relative) the tensor is isotropic, any frame is principal, and q is the identity.
  Quat principal_axes = Quat::Identity();
};

/// Exact mass properties of the solid bounded by `mesh` for a uniform `density` (divergence theorem,
/// signed tetrahedra from the mean vertex, which keeps the cancellation small far from the origin).
/// The mesh is not validated here; call validate_mesh first for untrusted input.
MassProperties mass_properties(const TriangleMesh& mesh, double density = 1.0);

/// True if `mesh` bounds a solid: every index in range, no degenerate triangle (repeated index or
/// area below 1e-14 of the squared bounding-box diagonal), closed (every edge in exactly two
/// triangles, once in each direction, which is also what consistent orientation means), and
/// outward oriented (positive volume). Otherwise false, with the first problem found in `why`, e.g.
/// "mesh is not closed: edge (3,7) has 1 triangle". Edges are checked in ascending index order.
bool validate_mesh(const TriangleMesh& mesh, std::string& why);

/// Principal dimensions: the extents of the box aligned with the principal axes of inertia that
/// holds the mesh, sorted L >= I >= S, plus the box itself in the principal frame.
struct PrincipalDimensions {
  double L = 0.0, I = 0.0, S = 0.0;
  Vec3 box_min = Vec3::Zero();  ///< corner of the box in the principal frame (origin at the centroid)
  Vec3 box_max = Vec3::Zero();
};

/// Principal dimensions of `mesh` in the frame of `mp` (from mass_properties of the same mesh).
PrincipalDimensions principal_dimensions(const TriangleMesh& mesh, const MassProperties& mp);

/// Wadell sphericity psi = pi^(1/3) (6V)^(2/3) / A: 1 for a sphere, 0.806 for a cube, 0.671 for a
/// regular tetrahedron.
double sphericity(double volume, double area);

/// Shape classes of spec §7.
enum class StoneClass : int { Cubic = 0, Long = 1, Flat = 2 };

/// "cubic", "long", "flat".
const char* stone_class_name(StoneClass c);
/// Inverse of stone_class_name; false for any other text.
bool parse_stone_class(const std::string& text, StoneClass& c);

/// Shape class of spec §7 for principal dimensions L >= I >= S and d_m, the mean of the two sieve
/// sizes that bound the stone's fraction: long if L > 1.8 d_m, else flat if S < 0.6 d_m, else
/// cubic (a stone that is both is counted long, the first rule of the list). A template has no
/// fraction yet; it is classified with d_m = I, i.e. by L/I > 1.8 and S/I < 0.6.
StoneClass classify_stone(double L, double S, double d_m);

/// The mesh moved into its principal frame: vertex' = q^-1 (vertex - centroid), with q and the
/// centroid from `mp`. Triangles are unchanged.
TriangleMesh to_principal_frame(const TriangleMesh& mesh, const MassProperties& mp);

}  // namespace dem::shapes
