#pragma once
/*
 * Bond creation (physics spec §4.2, §6, A11-A13): which sphere pairs and sphere-face pairs the glue
 * bonds, and with which geometry. Called once per run at the chosen moment (-bond_create), on the
 * current positions, after a neighbour rebuild so that every partner within the critical size D is
 * present (owned or ghost). Each rank creates the bonds that have an owned end; a boundary bond is
 * created identically on both ranks (same bits in, same bits out).
 */
#include "dem/physics/wall.hpp"
#include "dem/core/body_store.hpp"
#include "dem/io/options.hpp"
#include "dem/neighbor/bond_list.hpp"
#include "dem/shapes/track_profile.hpp"

#include <array>
#include <vector>

namespace dem {

/// How many bonds of each type a rank created (each bond once: pairs by their lower-id end's owner).
struct BondCensus {
  std::array<long long, 4> by_type{};  ///< BB-C, BB-N, BS-C, BS-N (a BS-N group counts once)
  long long entries = 0;               ///< stored (sub-)bonds, a BS-N group counts 7 when refined
  double stiffness = 0.0;              ///< sum of K_n [N/m] (diagnostic)
};

/// Glue-layer inputs and result (spec §6), global values.
struct GlueReport {
  double bed_volume = 0.0;    ///< V_bed [m^3]
  double surface_area = 0.0;  ///< sum of the true particle surface areas [m^2]
  double bed_top = 0.0;       ///< height of the bed surface [m]
  phys::GlueLayer layer{};    ///< mass, t_g, D
  bool direct = false;        ///< D given by -glue_critical_size
};

/// Radius of contact row k as the bond geometry sees it (spec A11): the particle's
/// volume-equivalent radius (`particle_radius`, the stone's; nullptr in sphere scenes, where it is
/// the sphere's own) or the pebble's radius. The gap is always measured between the pebbles.
inline double bond_radius(const BodyStore& rows, const double* particle_radius, std::size_t k, io::BondRadiusSource source) {
  return (source == io::BondRadiusSource::Particle && particle_radius) ? particle_radius[k] : rows.radius[k];
}

/// Where the glue is (a track's regions, -track_glue_regions): a bond forms only if its point — the
/// midpoint of its two spheres, or the sphere's centre for a sphere-face bond — lies in one of the
/// chosen regions. Without a track (profile == nullptr) the glue is everywhere.
struct GlueRegions {
  const shapes::TrackProfile* profile = nullptr;
  unsigned regions = 7u;
  bool contains(const Vec3& p) const { return !profile || (profile->region_of(p) & regions) != 0; }
};

/// Bond records for the candidate pairs of contact rows (spheres or pebbles of different bodies
/// with an owned end, any distance; only those with gap < D bond) and for owned rows near bondable
/// wall faces, inside the glue regions. Appends to `out`. `particle_radius`: per row, nullptr for
/// sphere scenes. `orientation`: the body orientations, `row_body`: each row's body (nullptr where
/// the rows are the bodies), which fix a sub-bond's offset in its stone's frame.
void create_bond_records(const BodyStore& rows, const double* particle_radius, const Quat* orientation,
                         const std::int32_t* row_body, const nbr::PairList& candidates,
                         const std::vector<Wall>& walls, const io::BondOptions& opt, double D, const GlueRegions& glue,
                         std::vector<nbr::BondRecord>& out, BondCensus& census, const Periodicity* periodic = nullptr);

}  // namespace dem
