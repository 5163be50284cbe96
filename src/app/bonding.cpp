#include "dem/app/bonding.hpp"

#include "dem/core/pebble_store.hpp"

#include <cmath>

namespace dem {

namespace {

phys::BondGeometry geometry_for(const io::BondOptions& opt, double r1, double r2, double gap, double D, bool plane) {
  if (opt.model == phys::BondModel::Classic)
    return phys::classic_bond_geometry(r1, r2, gap, D, opt.classic_radius_factor, opt.classic_modulus,
                                       opt.classic_stiffness_ratio, plane);
  phys::BondGeometry g = phys::bond_geometry(r1, r2, gap, D, opt.modulus, opt.stiffness_ratio, plane, opt.section);
  if (g.sub_bonds == 7 && !opt.refine_bsn) {
    // One unrefined disk of radius rho_c = 3 r instead of seven of radius r (spec §4.3).
    g.sub_bonds = 1;
    g.area *= 9.0;
    g.radius *= 3.0;
    g.inertia *= 81.0;
    g.polar *= 81.0;
    g.sub_offset = 0.0;
  }
  return g;
}

void count(BondCensus& c, const phys::BondGeometry& g, bool counted) {
  if (!counted) return;
  ++c.by_type[(int)g.type];
  c.entries += g.sub_bonds;
  c.stiffness += g.Kn() * g.sub_bonds;
}

}  // namespace

void create_bond_records(const BodyStore& bodies, const double* particle_radius, const Quat* orientation,
                         const std::int32_t* row_body, const nbr::PairList& candidates,
                         const std::vector<Wall>& walls, const io::BondOptions& opt, double D, const GlueRegions& glue,
                         std::vector<nbr::BondRecord>& out, BondCensus& census, const Periodicity* periodic) {
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const int a = candidates.a[k], b = candidates.b[k];
    const Vec3 xb = candidates.end_b(k, bodies.x[b], periodic);  // across a periodic face: the image
    const Vec3 d = xb - bodies.x[a];
    const double dist = d.norm();
    const double ra = bond_radius(bodies, particle_radius, a, opt.radius_source);
    const double rb = bond_radius(bodies, particle_radius, b, opt.radius_source);
    // The gap is measured between the spheres that touch (spec A11), whichever radii shape the bond.
    const double gap = dist - bodies.radius[a] - bodies.radius[b];
    if (!(gap < D) || dist == 0.0) continue;
    // Both ranks of a boundary pair decide alike: x_a + x_b is exact-commutative in IEEE arithmetic.
    if (!glue.contains(0.5 * (bodies.x[a] + xb))) continue;
    const Vec3 n = d / dist;
    const phys::BondGeometry g = geometry_for(opt, ra, rb, gap, D, false);
    phys::BondState s = phys::make_bond(g, n, gap, Vec3::Zero());
    s.flags |= phys::kBondCarriesDashpot;
    out.push_back({nbr::bond_key(bodies.gid[a], bodies.gid[b], 0), s});
    count(census, g, (std::size_t)a < bodies.n_owned);
  }
  for (std::size_t i = 0; i < bodies.n_owned; ++i) {
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const Wall& wall = walls[w];
      if (wall.shape != phys::WallShape::Box) continue;  // box planes never bond (spec A12)
      const phys::ClosestFeature cf = wall.closest(bodies.x[i]);
      if (cf.face < 0 || cf.face >= (int)wall.bondable.size() || !wall.bondable[cf.face]) continue;
      const double gap = cf.distance - bodies.radius[i];
      if (!(gap < D) || !glue.contains(bodies.x[i])) continue;
      const double r1 = bond_radius(bodies, particle_radius, i, opt.radius_source);
      const phys::BondGeometry g = geometry_for(opt, r1, 0.0, gap, D, true);
      const Quat q_inv = orientation[body_of_row(row_body, (int)i)].conjugate();
      if (g.sub_bonds == 7) {
        // Sub-bond offsets are fixed in the stone's frame, so they turn with it (spec §4.3).
        const std::array<Vec3, 7> off = phys::sub_bond_offsets(cf.normal, g.sub_offset);
        for (int sub = 0; sub < 7; ++sub) {
          phys::BondState s = phys::make_bond(g, cf.normal, gap, q_inv * off[sub]);
          if (sub == 0) s.flags |= phys::kBondCarriesDashpot;  // one dashpot per group: the centre one
          out.push_back({nbr::wall_bond_key(bodies.gid[i], (int)w, cf.face, sub), s});
        }
      } else {
        phys::BondState s = phys::make_bond(g, cf.normal, gap, Vec3::Zero());
        s.flags |= phys::kBondCarriesDashpot;
        out.push_back({nbr::wall_bond_key(bodies.gid[i], (int)w, cf.face, 0), s});
      }
      count(census, g, true);
    }
  }
}

}  // namespace dem
