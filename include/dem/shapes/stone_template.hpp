#pragma once
/*
 * Stone templates: the read-only shape data every rank shares (design notes §9). A template is one
 * stone shape in its principal frame (origin at the centroid, axes along the principal axes of
 * inertia, moments ascending), with
 *  - the spheres (pebbles) of its clump, from sphere_fill.hpp;
 *  - the true volume and surface area of the stone (the glue layer of spec §6 needs the true area,
 *    A21) and its principal moments of inertia per unit mass, all from the surface mesh, never from
 *    the sphere union (spec §8);
 *  - its principal dimensions L >= I >= S, shape class (spec §7, d_m = I) and sphericity.
 * A body in a run stores only a template id and a scale: the sieve size of a stone is its
 * intermediate dimension I (spec §7, A26), so scaled_to_sieve_size(t, s) multiplies lengths by
 * s / I: volume by (s/I)^3, area by (s/I)^2, moments per unit mass by (s/I)^2 and so moments of
 * inertia by (s/I)^5.
 *
 * File format (plain text, one key per line, '#' starts a comment line, blank lines ignored; numbers
 * written with %.17g, so save -> load is bit-exact; lengths in the units of the source mesh):
 *
 *   ballastdem-stone-template 1          first non-comment line: magic word and format version
 *   name <text>                          rest of the line, trimmed
 *   source <text>                        where the shape came from (STL path, generator seed)
 *   class cubic|long|flat
 *   volume <V>                           true volume of the stone
 *   area <A>                             true surface area
 *   sphericity <psi>
 *   dimensions <L> <I> <S>
 *   inertia_per_mass <i0> <i1> <i2>      principal moments / mass about body axes x, y, z, ascending
 *   fill <N> <div> <overlap> <r_min_fraction> <match_volume 0|1> <dilation> <inscribed_volume>
 *   spheres <n>                          then n lines "x y z r" (body frame)
 *   end
 *
 * The keys between the header and "spheres" may come in any order, each exactly once. Errors name
 * the file and the line, e.g. "stones/t1.txt: line 9: expected 'volume <number>', found 'volume x'".
 * No exceptions, no MPI or PETSc.
 */
#include "dem/shapes/mesh.hpp"
#include "dem/shapes/sphere_fill.hpp"

#include <string>
#include <vector>

namespace dem::shapes {

/// Version written by save_template and the only one load_template accepts.
constexpr int kStoneTemplateVersion = 1;

struct StoneTemplate {
  std::string name;
  std::string source;
  StoneClass shape_class = StoneClass::Cubic;
  double volume = 0.0;                     ///< true volume of the stone (mesh)
  double area = 0.0;                       ///< true surface area (mesh)
  double sphericity = 0.0;
  double L = 0.0, I = 0.0, S = 0.0;        ///< principal dimensions
  Vec3 inertia_per_mass = Vec3::Zero();    ///< principal moments / mass, body axes x, y, z
  std::vector<Sphere> spheres;             ///< body frame (principal frame, origin at the centroid)
  SphereFillOptions fill;                  ///< how the spheres were made (spheres, div, overlap, ...)
  double dilation = 0.0;                   ///< offset added to the inscribed radii (SphereFill)
  double inscribed_volume = 0.0;           ///< union volume of the spheres before the dilation

  double mass(double density) const { return density * volume; }
  /// Principal moments of inertia [kg m^2] for a density [kg/m^3].
  Vec3 principal_moments(double density) const { return mass(density) * inertia_per_mass; }
};

/// A template from a closed mesh (any position and orientation): validates the mesh, moves it to
/// its principal frame, computes the descriptors and fills it with spheres. `principal_mesh`
/// (optional) receives the mesh in the template's frame, for pictures and checks.
bool build_template(const TriangleMesh& mesh, const SphereFillOptions& fill, const std::string& name,
                    const std::string& source, StoneTemplate& tmpl, std::string& why,
                    TriangleMesh* principal_mesh = nullptr);

/// The template scaled so that its intermediate dimension is `sieve_size` (> 0).
StoneTemplate scaled_to_sieve_size(const StoneTemplate& tmpl, double sieve_size);

/// Write `tmpl` to `path` in the format above. False with "<path>: <reason>" on I/O errors.
bool save_template(const std::string& path, const StoneTemplate& tmpl, std::string& why);

/// Read a template written in the format above. False with "<path>: line <n>: <reason>" (or
/// "<path>: <reason>" for a missing file) on any error; `tmpl` is then unspecified.
bool load_template(const std::string& path, StoneTemplate& tmpl, std::string& why);

}  // namespace dem::shapes
