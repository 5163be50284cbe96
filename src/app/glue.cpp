/*
 * Glue: the glue layer and its critical size D (spec §6), bond creation, the bond census.
 */
#include "dem/app/simulation.hpp"

#include "dem/app/track.hpp"
#include "dem/util/fixed_point.hpp"

#include <algorithm>
#include <map>

namespace dem {

void Simulation::glue_from(double area, double top, GlueReport& g) const {
  const io::GlueOptions& o = opt_.glue;
  g.surface_area = area;
  g.bed_top = o.bed_top > 0.0 ? o.bed_top : top;
  // V_bed = box footprint x bed height - the sleeper below the surface (spec §6, A20); on a track
  // the trapezoid's cross-section x length - the sleepers.
  g.bed_volume = o.bed_volume > 0.0 ? o.bed_volume : bed_volume_below(g.bed_top);
  g.layer = phys::glue_layer(o.amount, g.bed_volume, o.density, area);
  g.direct = o.critical_size > 0.0;
  if (g.direct) {
    g.layer.critical = o.critical_size;
    g.layer.thickness = 0.5 * o.critical_size;
  }
}

PetscErrorCode Simulation::glue_layer(GlueReport& g) {
  PetscFunctionBeginUser;
  // True surface of the stones (spec A21): a sphere's own, a clump's template mesh area scaled by
  // the size squared. The bed surface is the highest sphere or pebble top.
  // The area is summed exactly (fixed point): D shapes every bond, so its bits must not depend on
  // the rank count.
  Fixed128 area = 0;
  double top = -kInf;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    if (clumps() && bodies_.shape[i] >= 0)
      area += to_fixed(shapes_[(std::size_t)bodies_.shape[i]].area * bodies_.scale[i] * bodies_.scale[i], kAreaFixedScale);
    else
      area += to_fixed(4.0 * M_PI * bodies_.radius[i] * bodies_.radius[i], kAreaFixedScale);
  }
  const BodyStore& S = rows();
  for (std::size_t k = 0; k < S.n_owned; ++k) top = std::max(top, S.x[k].z() + S.radius[k]);
  double area_all = 0.0, top_all = 0.0;
  PetscCallMPI(allreduce_exact(comm_, area, kAreaFixedScale, area_all));
  PetscCallMPI(MPI_Allreduce(&top, &top_all, 1, MPI_DOUBLE, MPI_MAX, comm_));
  glue_from(area_all, top_all, g);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::create_bonds() {
  PetscFunctionBeginUser;
  PetscCheck(!bonds_created_, comm_, PETSC_ERR_ARG_WRONGSTATE, "create_bonds: the bed was already bonded in this run");
  PetscCheck(opt_.bond.model != phys::BondModel::None, comm_, PETSC_ERR_USER_INPUT,
             "create_bonds: -bond_model is none; choose revised or classic");
  // A fresh neighbour build: positions become the reference and every body within the halo width
  // of an owned one is present.
  PetscCall(rebuild(true));
  GlueReport g;
  PetscCall(glue_layer(g));
  const double D = g.layer.critical;
  // Bonds join contact rows: spheres, or pebbles of different stones (spec A11: each bonded pebble
  // contact carries its own bond; the radii of its geometry follow -bond_radius_source).
  const BodyStore& S = rows();
  const double* particle_radius = clumps() ? pebbles_.particle_radius.data() : nullptr;
  double rmin = kInf;
  for (std::size_t k = 0; k < S.n_owned; ++k) rmin = std::min(rmin, bond_radius(S, particle_radius, k, opt_.bond.radius_source));
  double rmin_all = kInf;
  PetscCallMPI(MPI_Allreduce(&rmin, &rmin_all, 1, MPI_DOUBLE, MPI_MIN, comm_));
  PetscCheck(D <= opt_.glue.max_relative_size * rmin_all, comm_, PETSC_ERR_USER_INPUT,
             "Glue: -glue_amount %g kg/m^3 gives a critical size D = %g m, more than %g of the smallest radius %g m "
             "(-glue_max_relative_size): the glue is no longer a thin layer and the closed forms of spec §4 do not hold. "
             "Lower -glue_amount (or -glue_critical_size)",
             opt_.glue.amount, D, opt_.glue.max_relative_size, rmin_all);
  const double room = grid_.edge.minCoeff() - 2.0 * r_max_;
  PetscCheck(D <= room, comm_, PETSC_ERR_USER_INPUT,
             "Glue: critical size D = %g m does not fit the halo (block edge %g m - 2 x largest radius %g m = %g m). Start "
             "the run (or the bed preparation whose checkpoint it restarts from) with -neighbor_skin >= %g",
             D, grid_.edge.minCoeff(), r_max_, room, D);
  std::vector<nbr::BondRecord> recs;
  BondCensus mine;
  if (D > 0.0) {
    nbr::PairList candidates;
    nbr::build_pairs(S, 2.0 * r_max_ + D, D, {}, candidates, nullptr, pebble_stride(), &grid_.periodic);
    const shapes::TrackProfile track = track_profile(opt_, &walls_);
    const GlueRegions glue{opt_.track.enabled() ? &track : nullptr, opt_.track.glue_regions};
    create_bond_records(S, particle_radius, candidates, walls_, opt_.bond, D, glue, recs, mine, &grid_.periodic);
  }
  list_bonds(recs);
  bonds_created_ = true;
  glue_ = g;
  // The bonds are new work that the partition has not seen: rebalance now if it is needed.
  if (size_ > 1) {
    std::vector<nbr::HistoryRecord> contact_records;
    std::vector<nbr::BondRecord> bond_records;
    nbr::collect_records(rows(), pairs_, wall_pairs_, contact_records);
    nbr::collect_bond_records(rows(), bonds_, bond_records);
    const long long before = repartitions_;
    PetscCall(maybe_repartition(contact_records, bond_records, false, true));
    if (repartitions_ > before) {
      restart_records_ = std::move(contact_records);
      restart_bond_records_ = std::move(bond_records);
      PetscCall(rebuild(false));
    }
  }
  BondCensus all;
  long long broken = 0;
  PetscCall(count_bonds(all, broken));
  if (g.direct)
    PetscCall(PetscPrintf(comm_, "glue: critical size D = %.6g m given by -glue_critical_size\n", D));
  else
    PetscCall(PetscPrintf(comm_,
                          "glue: %g kg/m^3 x bed %.6g m^3 (surface at z = %.6g m) = %.6g kg of glue over %.6g m^2 of stone "
                          "(density %g kg/m^3): layer t_g = %.6g m, critical size D = %.6g m\n",
                          opt_.glue.amount, g.bed_volume, g.bed_top, g.layer.mass, g.surface_area, opt_.glue.density,
                          g.layer.thickness, D));
  PetscCall(PetscPrintf(comm_,
                        "bonds (%s model) at step %lld: BB-C %lld, BB-N %lld, BS-C %lld, BS-N %lld (%lld stored bonds, sum K_n %.6g N/m)\n",
                        opt_.bond.model == phys::BondModel::Revised ? "revised" : "classic", step_, all.by_type[0], all.by_type[1],
                        all.by_type[2], all.by_type[3], all.entries, all.stiffness));
  if (clumps()) {
    // Spec A11 diagnostic: each bonded pebble contact carries its own bond, so a stone pair may hold
    // several. Bond groups (a refined BS-N group once) per bonded stone pair, from the owner of the
    // lower stone (its pebble ids are the lower ones).
    const GlobalId stride = pebble_stride();
    std::map<std::pair<GlobalId, GlobalId>, long long> per_pair;
    for (std::size_t k = 0; k < bonds_.pairs.size(); ++k)
      if ((std::size_t)bonds_.pairs.a[k] < pebbles_.rows.n_owned && bonds_.pairs.sub[k] == 0)
        ++per_pair[{body_of_pebble(pebbles_.rows.gid[bonds_.pairs.a[k]], stride),
                    body_of_pebble(pebbles_.rows.gid[bonds_.pairs.b[k]], stride)}];
    long long loc[2] = {(long long)per_pair.size(), 0}, most = 0, glob[2];
    for (const auto& e : per_pair) {
      loc[1] += e.second;
      most = std::max(most, e.second);
    }
    PetscCallMPI(MPI_Allreduce(loc, glob, 2, MPI_LONG_LONG, MPI_SUM, comm_));
    PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &most, 1, MPI_LONG_LONG, MPI_MAX, comm_));
    PetscCall(PetscPrintf(comm_, "bonds between stones: %lld stone pairs bonded, %.3g pebble bonds per bonded stone pair (max %lld)\n",
                          glob[0], glob[0] ? (double)glob[1] / (double)glob[0] : 0.0, most));
  }
  // Bonds are stiff: the time step follows at once.
  double dt_f1 = 0.0;
  PetscCall(estimate_time_step(dt_f1));
  dt_estimate_ = dt_f1;
  if (auto_dt_) dt_next_ = opt_.time.safety * dt_f1;
  else
    PetscCheck(dt_ <= dt_f1 || opt_.time.force_dt, comm_, PETSC_ERR_USER_INPUT,
               "Option -time_dt %g s exceeds the critical estimate %g s of the bonded bed (f = 1, spec T12); lower it or add "
               "-time_force_dt",
               dt_, dt_f1);
  PetscCall(PetscInfo(nullptr, "time step after bonding: %g s (f=1 estimate %g s)\n", auto_dt_ ? dt_next_ : dt_, dt_f1));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::count_bonds(BondCensus& c, long long& broken) {
  PetscFunctionBeginUser;
  long long loc[6] = {0, 0, 0, 0, 0, bonds_broken_local_};
  double k = 0.0;
  auto visit = [&](const nbr::BondList& l, bool pairs) {
    for (std::size_t j = 0; j < l.size(); ++j) {
      if (pairs && (std::size_t)l.a[j] >= contact_rows().n_owned) continue;
      if (l.broken(j)) continue;
      const phys::BondState s = l.bond(j);
      ++loc[4];
      k += s.Kn();
      if (l.sub[j] == 0) ++loc[s.type];
    }
  };
  visit(bonds_.pairs, true);
  visit(bonds_.walls, false);
  long long glob[6];
  PetscCallMPI(MPI_Allreduce(loc, glob, 6, MPI_LONG_LONG, MPI_SUM, comm_));
  double kg = 0.0;
  PetscCallMPI(MPI_Allreduce(&k, &kg, 1, MPI_DOUBLE, MPI_SUM, comm_));
  for (int t = 0; t < 4; ++t) c.by_type[t] = glob[t];
  c.entries = glob[4];
  c.stiffness = kg;
  broken = glob[5];
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
