#pragma once
/*
 * Geometry of a straight track section (docs/track.md): N sleepers at a spacing along x, their
 * length across the track (y), on a ballast bed whose cross-section is a trapezoid — floor at
 * z = floor, crest (the bed's top) at z = crest_height with half-width crest_halfwidth around the
 * track's centre line y = centre_y, side slopes of `slope` horizontal per unit rise down to the
 * toe. Shared by the engine (the walls, the glue regions, the bed volume of the glue layer) and the
 * scene generator ballast_track (where the stones go), so both see the same bed. Pure: Eigen only.
 *
 * Glue regions (a point's region; a bond's point is the midpoint of its spheres, or the sphere's
 * centre for a sphere-sleeper bond):
 *   shoulder       |y - centre_y| > half the sleeper length
 *   under_sleeper  otherwise, inside a sleeper's footprint (its x range) and below its underside
 *   crib           everything else (between the sleepers, and above a sleeper's underside)
 */
#include "dem/core/types.hpp"
#include "dem/shapes/bed_insertion.hpp"  // HalfSpace
#include "dem/shapes/sphere_fill.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace dem::shapes {

enum TrackRegionBit : unsigned { kTrackCrib = 1u << 0, kTrackShoulder = 1u << 1, kTrackUnderSleeper = 1u << 2 };

struct TrackProfile {
  int sleepers = 1;
  double spacing = 0.6;                    ///< [m]
  double x0 = 0.0;                         ///< start of the section along x (sleeper k centred at x0 + (k + 1/2) spacing) [m]
  double centre_y = 0.0;                   ///< the track's centre line [m]
  Vec3 sleeper_size = Vec3(0.26, 2.6, 0.2);  ///< width (x), length (y), height (z) [m]
  double sleeper_bottom = 0.3;             ///< z of the sleepers' underside [m] (where they start)
  /// Where each sleeper's underside is now (the engine fills it from its walls: the sleepers settle
  /// with the bed); empty = all at sleeper_bottom. Used by region_of and bed_volume.
  std::vector<double> sleeper_bottoms;
  double bottom_of(int k) const { return sleeper_bottoms.empty() ? sleeper_bottom : sleeper_bottoms[(std::size_t)k]; }
  double floor = 0.0;                      ///< z of the formation (the bed's bottom) [m]
  double crest_height = 0.5;               ///< z of the crest [m]
  double crest_halfwidth = 1.7;            ///< [m]
  double slope = 1.5;                      ///< horizontal per vertical

  double length() const { return sleepers * spacing; }
  Vec3 sleeper_centre(int k) const {
    return Vec3(x0 + (k + 0.5) * spacing, centre_y, sleeper_bottom + 0.5 * sleeper_size.z());
  }
  /// Half-width of the bed at height z (the slope planes; above the crest they go on inwards).
  double half_width_at(double z) const { return crest_halfwidth + slope * (crest_height - z); }
  /// Half-width at the floor.
  double toe_halfwidth() const { return half_width_at(floor); }
  /// The three faces that bound the bed: floor, slope at low y, slope at high y (inward normals).
  std::array<HalfSpace, 3> faces() const;
  /// Smallest signed distance of p to the three faces (> 0 inside the bed's prism).
  double inside_distance(const Vec3& p) const;
  /// Index of the sleeper whose footprint (x range) contains x, or -1.
  int sleeper_at(double x) const;
  /// Region bit of a point (see above).
  unsigned region_of(const Vec3& p) const;
  /// Cross-section area of the trapezoid between the floor and height `top` [m^2].
  double cross_section_area(double top) const;
  /// Bed volume below `top`: length x cross-section minus the sleepers' parts below `top` [m^3].
  double bed_volume(double top) const;
};

/// Spherical ballast for a track scene: one sphere per site of a face-centred cubic lattice whose
/// nearest sites are 2 r_max + gap apart (along the track stretched to fit the length exactly), each site moved by a random offset within the room the lattice leaves and given a
/// radius uniform in [r_min, r_max] (splitmix64 of the seed and the site: the same spheres on any
/// machine). A site is kept if its sphere lies inside the bed's faces by `gap`, below `fill_top`,
/// and clear of every sleeper and the space above it (so no sphere starts on a sleeper). The layers
/// are aligned so that the sleepers start on the ballast (one layer ends a gap below their underside).
struct TrackSphereOptions {
  double r_min = 0.02, r_max = 0.025;  ///< [m]
  double gap = 0.5e-3;                 ///< clearance between spheres and to the faces [m]
  double fill_top = 0.5;               ///< highest sphere top [m]
  std::uint64_t seed = 1;
  bool periodic_x = false;             ///< periodic ends: spheres may cross x0 and x0 + length (the lattice is periodic there)
};
std::vector<Sphere> track_spheres(const TrackProfile& profile, const TrackSphereOptions& options);

}  // namespace dem::shapes
