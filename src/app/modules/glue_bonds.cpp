/*
 * The glue-bond module: glue layer and D (spec §6), bond creation, the bond lists through
 * rebuilds, restarts and checkpoints, the bond census, the bonds' stiffness, stored energy and
 * snapshot fields. The bond loop itself is in glue_bond_forces.cpp.
 */
#include "dem/app/modules/glue_bonds.hpp"

#include "dem/app/simulation.hpp"
#include "dem/app/track.hpp"
#include "dem/io/checkpoint.hpp"
#include "dem/io/output.hpp"
#include "dem/util/error.hpp"
#include "dem/util/log_events.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace dem {

/* ------------------------------------------------------------------------------------------ */
/* the glue layer and bond creation                                                           */

void GlueBonds::glue_from(double area, double top, GlueReport& g) const {
  const io::GlueOptions& o = scene_.opt.glue;
  g.surface_area = area;
  g.bed_top = o.bed_top > 0.0 ? o.bed_top : top;
  // V_bed = box footprint x bed height - the sleeper below the surface (spec §6, A20); on a track
  // the trapezoid's cross-section x length - the sleepers.
  g.bed_volume = o.bed_volume > 0.0 ? o.bed_volume : scene_.engine.bed_volume_below(g.bed_top);
  g.layer = phys::glue_layer(o.amount, g.bed_volume, o.density, area);
  g.direct = o.critical_size > 0.0;
  if (g.direct) {
    g.layer.critical = o.critical_size;
    g.layer.thickness = 0.5 * o.critical_size;
  }
}

PetscErrorCode GlueBonds::halo_room(const std::vector<io::BodySeed>& seeds, double& room) {
  PetscFunctionBeginUser;
  room = 0.0;
  if (!scene_.opt.bonds_requested()) PetscFunctionReturn(PETSC_SUCCESS);
  // Bond creation needs every partner within D in the halo: make room for the D this bed
  // would get now (a settled bed is lower, so its D is smaller), with 10 % to spare.
  // Exact sums: the halo width fixes the block grid and the order keys, so its bits must not
  // depend on how the bodies are spread over ranks.
  Fixed128 area = 0;
  double top = -kInf;
  for (const io::BodySeed& b : seeds) {
    if (b.shape >= 0) {
      // A stone: its template's true area scaled by the size squared (spec A21).
      const ClumpShape& c = scene_.shapes[(std::size_t)b.shape];
      const double scale = b.sieve_size / c.intermediate;
      area += to_fixed(c.area * scale * scale, kAreaFixedScale);
    } else {
      area += to_fixed(4.0 * M_PI * b.radius * b.radius, kAreaFixedScale);
    }
    top = std::max(top, b.x.z() + b.radius);
  }
  double area_all = 0.0, top_all = 0.0;
  PetscCallMPI(allreduce_exact(scene_.comm, area, kAreaFixedScale, area_all));
  PetscCallMPI(MPI_Allreduce(&top, &top_all, 1, MPI_DOUBLE, MPI_MAX, scene_.comm));
  GlueReport estimate;
  glue_from(area_all, top_all, estimate);
  room = 1.1 * estimate.layer.critical;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode GlueBonds::glue_layer(GlueReport& g) const {
  PetscFunctionBeginUser;
  // True surface of the stones (spec A21): a sphere's own, a clump's template mesh area scaled by
  // the size squared. The bed surface is the highest sphere or pebble top.
  // The area is summed exactly (fixed point): D shapes every bond, so its bits must not depend on
  // the rank count.
  const BodyStore& B = scene_.bodies;
  Fixed128 area = 0;
  double top = -kInf;
  for (std::size_t i = 0; i < B.n_owned; ++i) {
    if (scene_.clumps() && B.shape[i] >= 0)
      area += to_fixed(scene_.shapes[(std::size_t)B.shape[i]].area * B.scale[i] * B.scale[i], kAreaFixedScale);
    else
      area += to_fixed(4.0 * M_PI * B.radius[i] * B.radius[i], kAreaFixedScale);
  }
  const BodyStore& S = scene_.rows();
  for (std::size_t k = 0; k < S.n_owned; ++k) top = std::max(top, S.x[k].z() + S.radius[k]);
  double area_all = 0.0, top_all = 0.0;
  PetscCallMPI(allreduce_exact(scene_.comm, area, kAreaFixedScale, area_all));
  PetscCallMPI(MPI_Allreduce(&top, &top_all, 1, MPI_DOUBLE, MPI_MAX, scene_.comm));
  glue_from(area_all, top_all, g);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode GlueBonds::after_setup() {
  PetscFunctionBeginUser;
  const io::RunOptions& opt = scene_.opt;
  if (opt.bonds_requested() && opt.bond.create == io::BondCreate::Start && !created_) PetscCall(create_bonds());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode GlueBonds::end_of_step() {
  PetscFunctionBeginUser;
  const io::RunOptions& opt = scene_.opt;
  if (!created_ && opt.bond.create == io::BondCreate::Step && scene_.step >= opt.bond.create_step && opt.bonds_requested())
    PetscCall(create_bonds());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode GlueBonds::create_bonds() {
  PetscFunctionBeginUser;
  const io::RunOptions& opt = scene_.opt;
  const MPI_Comm comm = scene_.comm;
  Simulation& engine = scene_.engine;
  PetscCheck(!created_, comm, PETSC_ERR_ARG_WRONGSTATE, "create_bonds: the bed was already bonded in this run");
  PetscCheck(opt.bond.model != phys::BondModel::None, comm, PETSC_ERR_USER_INPUT,
             "create_bonds: -bond_model is none; choose revised or classic");
  // A fresh neighbour build: positions become the reference and every body within the halo width
  // of an owned one is present.
  PetscCall(engine.rebuild());
  GlueReport g;
  PetscCall(glue_layer(g));
  const double D = g.layer.critical;
  // Bonds join contact rows: spheres, or pebbles of different stones (spec A11: each bonded pebble
  // contact carries its own bond; the radii of its geometry follow -bond_radius_source).
  const BodyStore& S = scene_.rows();
  const double* particle_radius = scene_.clumps() ? scene_.pebbles.particle_radius.data() : nullptr;
  double rmin = kInf;
  for (std::size_t k = 0; k < S.n_owned; ++k) rmin = std::min(rmin, bond_radius(S, particle_radius, k, opt.bond.radius_source));
  double rmin_all = kInf;
  PetscCallMPI(MPI_Allreduce(&rmin, &rmin_all, 1, MPI_DOUBLE, MPI_MIN, comm));
  PetscCheck(D <= opt.glue.max_relative_size * rmin_all, comm, PETSC_ERR_USER_INPUT,
             "Glue: -glue_amount %g kg/m^3 gives a critical size D = %g m, more than %g of the smallest radius %g m "
             "(-glue_max_relative_size): the glue is no longer a thin layer and the closed forms of spec §4 do not hold. "
             "Lower -glue_amount (or -glue_critical_size)",
             opt.glue.amount, D, opt.glue.max_relative_size, rmin_all);
  const double r_max = engine.r_max(), edge = scene_.grid.edge.minCoeff(), room = engine.bonded_gap_room();
  PetscCheck(D <= room, comm, PETSC_ERR_USER_INPUT,
             "Glue: critical size D = %g m does not fit the halo (block edge %g m - 2 x largest radius %g m = %g m). Start "
             "the run (or the bed preparation whose checkpoint it restarts from) with -neighbor_skin >= %g",
             D, edge, r_max, room, D);
  std::vector<nbr::BondRecord> recs;
  BondCensus mine;
  if (D > 0.0) {
    nbr::PairList candidates;
    nbr::build_pairs(S, 2.0 * r_max + D, D, {}, candidates, nullptr, scene_.pebble_stride(), &scene_.grid.periodic);
    const shapes::TrackProfile track = track_profile(opt, &scene_.walls);
    const GlueRegions glue{opt.track.enabled() ? &track : nullptr, opt.track.glue_regions};
    create_bond_records(S, particle_radius, scene_.bodies.q.data(), scene_.row_bodies(), candidates, scene_.walls, opt.bond, D, glue, recs, mine, &scene_.grid.periodic);
  }
  list_bonds(recs);
  created_ = true;
  glue_ = g;
  // The bonds are new work that the partition has not seen: rebalance now (tightly) if needed.
  PetscCall(engine.rebalance_for_new_work());
  BondCensus all;
  long long broken = 0;
  PetscCall(count_bonds(all, broken));
  if (g.direct)
    PetscCall(PetscPrintf(comm, "glue: critical size D = %.6g m given by -glue_critical_size\n", D));
  else
    PetscCall(PetscPrintf(comm,
                          "glue: %g kg/m^3 x bed %.6g m^3 (surface at z = %.6g m) = %.6g kg of glue over %.6g m^2 of stone "
                          "(density %g kg/m^3): layer t_g = %.6g m, critical size D = %.6g m\n",
                          opt.glue.amount, g.bed_volume, g.bed_top, g.layer.mass, g.surface_area, opt.glue.density,
                          g.layer.thickness, D));
  PetscCall(PetscPrintf(comm,
                        "bonds (%s model) at step %lld: BB-C %lld, BB-N %lld, BS-C %lld, BS-N %lld (%lld stored bonds, sum K_n %.6g N/m)\n",
                        opt.bond.model == phys::BondModel::Revised ? "revised" : "classic", scene_.step, all.by_type[0],
                        all.by_type[1], all.by_type[2], all.by_type[3], all.entries, all.stiffness));
  if (scene_.clumps()) PetscCall(log_stone_pairs());
  // Bonds are stiff: the time step follows at once.
  PetscCall(engine.retime_after_bonding());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode GlueBonds::log_stone_pairs() const {
  PetscFunctionBeginUser;
  // Spec A11 diagnostic: each bonded pebble contact carries its own bond, so a stone pair may hold
  // several. Bond groups (a refined BS-N group once) per bonded stone pair, from the owner of the
  // lower stone (its pebble ids are the lower ones).
  const GlobalId stride = scene_.pebble_stride();
  const BodyStore& P = scene_.pebbles.rows;
  std::map<std::pair<GlobalId, GlobalId>, long long> per_pair;
  for (std::size_t k = 0; k < bonds_.pairs.size(); ++k)
    if ((std::size_t)bonds_.pairs.a[k] < P.n_owned && bonds_.pairs.sub[k] == 0)
      ++per_pair[{body_of_pebble(P.gid[bonds_.pairs.a[k]], stride), body_of_pebble(P.gid[bonds_.pairs.b[k]], stride)}];
  long long loc[2] = {(long long)per_pair.size(), 0}, most = 0, glob[2];
  for (const auto& e : per_pair) {
    loc[1] += e.second;
    most = std::max(most, e.second);
  }
  PetscCallMPI(MPI_Allreduce(loc, glob, 2, MPI_LONG_LONG, MPI_SUM, scene_.comm));
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, &most, 1, MPI_LONG_LONG, MPI_MAX, scene_.comm));
  PetscCall(PetscPrintf(scene_.comm, "bonds between stones: %lld stone pairs bonded, %.3g pebble bonds per bonded stone pair (max %lld)\n",
                        glob[0], glob[0] ? (double)glob[1] / (double)glob[0] : 0.0, most));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode GlueBonds::count_bonds(BondCensus& c, long long& broken) const {
  PetscFunctionBeginUser;
  long long loc[6] = {0, 0, 0, 0, 0, broken_local_};
  double k = 0.0;
  const std::size_t n_owned = scene_.rows().n_owned;
  auto visit = [&](const nbr::BondList& l, bool pairs) {
    for (std::size_t j = 0; j < l.size(); ++j) {
      if (pairs && (std::size_t)l.a[j] >= n_owned) continue;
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
  PetscCallMPI(MPI_Allreduce(loc, glob, 6, MPI_LONG_LONG, MPI_SUM, scene_.comm));
  double kg = 0.0;
  PetscCallMPI(MPI_Allreduce(&k, &kg, 1, MPI_DOUBLE, MPI_SUM, scene_.comm));
  for (int t = 0; t < 4; ++t) c.by_type[t] = glob[t];
  c.entries = glob[4];
  c.stiffness = kg;
  broken = glob[5];
  PetscFunctionReturn(PETSC_SUCCESS);
}

/* ------------------------------------------------------------------------------------------ */
/* the bond lists through rebuilds, restarts and checkpoints                                  */

void GlueBonds::collect_bond_records(std::vector<nbr::BondRecord>& out) const {
  nbr::collect_bond_records(scene_.rows(), bonds_, out);
}

double GlueBonds::widest_bonded_gap() const {
  const BodyStore& S = scene_.rows();
  const nbr::BondList& P = bonds_.pairs;
  double widest = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < P.size(); ++k) {
    if (P.broken(k)) continue;
    const Vec3 xb = seen_from_a(&scene_.grid.periodic, P.image[k], S.x[P.b[k]]);
    widest = std::max(widest, (xb - S.x[P.a[k]]).norm() - S.radius[P.a[k]] - S.radius[P.b[k]]);
  }
  return widest;
}

void GlueBonds::list_bond_records(std::vector<nbr::BondRecord>& records) {
  if (!records.empty() || !bonds_.empty()) list_bonds(records);
}

void GlueBonds::list_bonds(std::vector<nbr::BondRecord>& records) {
  nbr::sort_unique(records);
  const std::vector<Wall>& walls = scene_.walls;
  std::vector<double> wall_mass(walls.size());
  for (std::size_t w = 0; w < walls.size(); ++w) wall_mass[w] = walls[w].mass;
  GlobalId orphan = -1, partner = -1;
  if (!nbr::build_bond_lists(scene_.rows(), wall_mass, records, bonds_, orphan, partner, &scene_.grid.periodic))
    DEM_ABORT("bond between bodies %lld and %lld at step %lld: body %lld is owned by rank %d but its partner is not in "
              "the halo (they are further apart than the halo width %g m); the bonded pair has been torn apart",
              (long long)std::min(orphan, partner), (long long)std::max(orphan, partner), scene_.step, (long long)orphan,
              scene_.rank, scene_.engine.halo_width());
}

PetscErrorCode GlueBonds::read_checkpoint(const io::CheckpointScalars& sc) {
  created_ = sc.bonds_created != 0;
  glue_.layer.critical = sc.critical_size;
  // The global count of broken bonds continues on rank 0 (the others count their own from zero).
  if (scene_.rank == 0) broken_local_ = sc.bonds_broken;
  return PETSC_SUCCESS;
}

PetscErrorCode GlueBonds::write_checkpoint(io::CheckpointScalars& sc, io::BondRows& rows) {
  PetscFunctionBeginUser;
  const BodyStore& S = scene_.rows();
  // Each bond once: sphere-sphere bonds by the owner of their lower-id end, wall bonds by the body's.
  for (std::size_t k = 0; k < bonds_.pairs.size(); ++k) {
    const int a = bonds_.pairs.a[k], b = bonds_.pairs.b[k];
    if ((std::size_t)a >= S.n_owned || bonds_.pairs.broken(k)) continue;
    rows.recs.push_back({nbr::bond_key(S.gid[a], S.gid[b], bonds_.pairs.sub[k]), bonds_.pairs.bond(k)});
    rows.block_lo.push_back(scene_.block_of_row(a));
    rows.block_hi.push_back(scene_.block_of_row(b));
  }
  for (std::size_t k = 0; k < bonds_.walls.size(); ++k) {
    if (bonds_.walls.broken(k)) continue;
    const int i = bonds_.walls.a[k];
    rows.recs.push_back({nbr::wall_bond_key(S.gid[i], bonds_.walls.b[k], bonds_.walls.face[k], bonds_.walls.sub[k]),
                         bonds_.walls.bond(k)});
    rows.block_lo.push_back(scene_.block_of_row(i));
    rows.block_hi.push_back(scene_.block_of_row(i));
  }
  sc.bonds_created = created_ ? 1 : 0;
  sc.critical_size = glue_.layer.critical;
  long long broken_all = 0;
  PetscCallMPI(MPI_Allreduce(&broken_local_, &broken_all, 1, MPI_LONG_LONG, MPI_SUM, scene_.comm));
  sc.bonds_broken = broken_all;
  PetscFunctionReturn(PETSC_SUCCESS);
}

/* ------------------------------------------------------------------------------------------ */
/* time step, stored energy, snapshot fields                                                  */

void GlueBonds::add_stiffness(StiffnessContext& c) const {
  // Bonds (spec T12): K_n into k_tran; K_s |r_c|^2 + max(kbar_n I, kbar_s J) into k_rot, over the
  // bond points. A bonded pair is an active contact (spec §1) whose dashpot is sized by the linear
  // k_n, k_s: where the spheres do not touch, the contact loop has not counted it, so it is counted
  // here once per pair (its dashpot is as stiff a mode as the contact it stands for).
  const phys::ContactLaw& law = scene_.opt.contact;
  const BodyStore& S = scene_.rows();
  const Periodicity* per = &scene_.grid.periodic;
  std::vector<phys::BodyStiffness>& s = c.rows;
  auto add_bond = [&](int e, const phys::BondState& b, double arm2, bool touching) {
    s[e].k_tran += b.Kn();
    s[e].k_rot += b.Ks() * arm2 + std::max(b.Kbend(), b.Ktwist());
    if (!touching && (b.flags & phys::kBondCarriesDashpot)) {
      s[e].k_tran += law.kn;
      s[e].k_rot += law.ks * arm2;
    }
  };
  for (std::size_t k = 0; k < bonds_.pairs.size(); ++k) {
    if (bonds_.pairs.broken(k)) continue;
    const phys::BondState b = bonds_.pairs.bond(k);
    const int a = bonds_.pairs.a[k], e = bonds_.pairs.b[k];
    const Vec3 xcb = bonds_.pairs.end_b(k, S.x[e], per);
    const double dist = (xcb - S.x[a]).norm();
    const double gap = dist - S.radius[a] - S.radius[e];
    if (scene_.clumps()) {
      // A pebble's lever arm reaches from its stone's centroid to the bond point.
      const Vec3 xc = S.x[a] + (S.radius[a] + 0.5 * gap) / dist * (xcb - S.x[a]);
      add_bond(a, b, (xc - scene_.centroid_of_row((std::size_t)a)).squaredNorm(), gap < 0.0);
      add_bond(e, b, (xc - bonds_.pairs.end_b(k, scene_.centroid_of_row((std::size_t)e), per)).squaredNorm(), gap < 0.0);
    } else {
      add_bond(a, b, std::pow(S.radius[a] + 0.5 * gap, 2), gap < 0.0);
      add_bond(e, b, std::pow(S.radius[e] + 0.5 * gap, 2), gap < 0.0);
    }
  }
  for (std::size_t k = 0; k < bonds_.walls.size(); ++k) {
    if (bonds_.walls.broken(k)) continue;
    const phys::BondState b = bonds_.walls.bond(k);
    const int i = bonds_.walls.a[k];
    const phys::ClosestFeature cf = scene_.walls[bonds_.walls.b[k]].closest(S.x[i]);
    const double gap = cf.distance - S.radius[i];
    const double off2 = b.offset_body[0] * b.offset_body[0] + b.offset_body[1] * b.offset_body[1] + b.offset_body[2] * b.offset_body[2];
    const double arm2 = scene_.clumps() ? (S.x[i] + (S.radius[i] + 0.5 * gap) * cf.normal - scene_.centroid_of_row((std::size_t)i)).squaredNorm()
                                        : std::pow(S.radius[i] + 0.5 * gap, 2);
    add_bond(i, b, arm2 + off2, gap < 0.0);
    c.wall[bonds_.walls.b[k]] += b.Kn() + (gap >= 0.0 && (b.flags & phys::kBondCarriesDashpot) ? law.kn : 0.0);
  }
}

void GlueBonds::add_stored_energy(StoredEnergySums& s) const {
  // Each bond once: a pair by the owner of its end a, a wall bond by its body's.
  const std::size_t n_owned = scene_.rows().n_owned;
  for (std::size_t k = 0; k < bonds_.pairs.size(); ++k)
    if ((std::size_t)bonds_.pairs.a[k] < n_owned) s.bond_strain += to_fixed(phys::bond_strain_energy(bonds_.pairs.bond(k)), kReportFixedScale);
  for (std::size_t k = 0; k < bonds_.walls.size(); ++k) s.bond_strain += to_fixed(phys::bond_strain_energy(bonds_.walls.bond(k)), kReportFixedScale);
}

PetscErrorCode GlueBonds::add_snapshot_fields(SnapshotContext& c) {
  PetscFunctionBeginUser;
  io::SnapshotData& s = c.data;
  s.with_bonds = created_ && c.with_contacts;
  if (!s.with_bonds) PetscFunctionReturn(PETSC_SUCCESS);
  const BodyStore& S = scene_.rows();
  const GlobalId stride = scene_.pebble_stride();
  const bool clumps = scene_.clumps();
  const std::size_t nr = S.n_owned;
  // Each bond once (pairs by the owner of the lower-id end); point = the bond's own point x_k.
  auto add_bond = [&](GlobalId lo, GlobalId hi, int face, int sub, const Vec3& point, const phys::BondState& b,
                      const Vec3& end_lo, const Vec3& end_hi) {
    if (!c.in_region(point)) return;
    s.bond_ends.insert(s.bond_ends.end(), {end_lo[0], end_lo[1], end_lo[2], end_hi[0], end_hi[1], end_hi[2]});
    // Keys hold pebble ids: written as body id + pebble index, like the contacts.
    s.bond_lo.push_back(body_of_pebble(lo, stride));
    s.bond_hi.push_back(body_of_pebble(hi, stride));
    if (clumps) {
      s.bond_pebble_lo.push_back((std::int32_t)(lo % stride));
      s.bond_pebble_hi.push_back(hi >= 0 ? (std::int32_t)(hi % stride) : 0);
    }
    s.bond_type.push_back(b.type);
    s.bond_sub.push_back(sub);
    s.bond_face.push_back(face);
    for (int d = 0; d < 3; ++d) {
      s.bond_point.push_back(point[d]);
      s.bond_normal.push_back(b.normal_old[d]);
      s.bond_fs.push_back(b.fs[d]);
      s.bond_mb.push_back(b.mb[d]);
    }
    s.bond_area.push_back(b.area);
    s.bond_radius.push_back(b.radius);
    s.bond_kn.push_back(b.kn);
    s.bond_ks.push_back(b.ks);
    s.bond_fn.push_back(b.fn);
    s.bond_mt.push_back(b.mt);
    s.bond_strain.push_back(phys::bond_strain_energy(b));
    s.bond_dashpot.push_back(b.dashpot_energy);
  };
  for (std::size_t k = 0; k < bonds_.pairs.size(); ++k) {
    const int a = bonds_.pairs.a[k], b = bonds_.pairs.b[k];
    if ((std::size_t)a >= nr || bonds_.pairs.broken(k)) continue;
    const phys::BondState st = bonds_.pairs.bond(k);
    const Vec3 d = bonds_.pairs.end_b(k, S.x[b], &scene_.grid.periodic) - S.x[a];
    const double dist = d.norm();
    const Vec3 nrm = d / dist;
    const Vec3 xc = S.x[a] + (S.radius[a] + 0.5 * (dist - S.radius[a] - S.radius[b])) * nrm;
    add_bond(S.gid[a], S.gid[b], 0, bonds_.pairs.sub[k], xc, st, S.x[a], S.x[a] + d);
  }
  for (std::size_t k = 0; k < bonds_.walls.size(); ++k) {
    const int i = bonds_.walls.a[k];
    if (bonds_.walls.broken(k)) continue;
    const phys::BondState st = bonds_.walls.bond(k);
    const phys::ClosestFeature f = scene_.walls[bonds_.walls.b[k]].closest(S.x[i]);
    Vec3 off = scene_.bodies.q[scene_.body_of_row((std::size_t)i)] * Vec3(st.offset_body[0], st.offset_body[1], st.offset_body[2]);
    off -= off.dot(f.normal) * f.normal;
    const Vec3 xk = S.x[i] + (S.radius[i] + 0.5 * (f.distance - S.radius[i])) * f.normal + off;
    add_bond(S.gid[i], nbr::wall_key(bonds_.walls.b[k]), bonds_.walls.face[k], bonds_.walls.sub[k], xk, st, S.x[i], xk);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

void GlueBonds::add_row_forces(ForceContext& c) {
  if (bonds_.empty()) return;  // not bonded yet (or every bond gone from this rank): no bond work
  ScopedEvent e(log_events().bonds);
  if (c.track) bond_forces<true>(c.increments, c.wall_force, c.wall_torque);
  else bond_forces<false>(c.increments, c.wall_force, c.wall_torque);
}

}  // namespace dem
