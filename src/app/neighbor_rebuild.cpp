/*
 * Neighbour rebuilds: new Verlet references, migration of bodies with their records,
 * repartition, order keys, halo, pair and wall lists and the modules' bond lists.
 */
#include "dem/app/simulation.hpp"

#include "dem/neighbor/order_key.hpp"
#include "dem/parallel/migration.hpp"
#include "dem/util/error.hpp"
#include "dem/util/log_events.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace dem {

void Simulation::collect_travelling_records(std::vector<nbr::HistoryRecord>& records,
                                            std::vector<nbr::BondRecord>& bond_records) const {
  records.clear();
  std::size_t travelling = 0;
  for (const std::unique_ptr<Module>& m : modules_) travelling += m->travelling_contacts();
  records.reserve(travelling);
  for (const std::unique_ptr<Module>& m : modules_) m->collect_contact_records(records);
  for (const std::unique_ptr<Module>& m : modules_) m->keep_contacts();
  for (const std::unique_ptr<Module>& m : modules_) m->collect_bond_records(bond_records);
}

PetscErrorCode Simulation::rebuild() {
  PetscFunctionBeginUser;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    bodies_.x_ref[i] = bodies_.x[i];
    if (clumps()) bodies_.q_ref[i] = bodies_.q[i];
  }
  for (Wall& w : walls_) {
    w.x_ref = w.x;
    w.q_ref = w.q;
  }
  double gap = 0.0;
  PetscCall(measure_bonded_gap(gap));
  std::vector<nbr::HistoryRecord> records;
  std::vector<nbr::BondRecord> bond_records;
  collect_travelling_records(records, bond_records);
  wrap_periodic();
  PetscCall(rebuild_from(std::move(records), std::move(bond_records), gap));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::measure_bonded_gap(double& widest) {
  PetscFunctionBeginUser;
  // At the current positions, while both ends of every bond are still on this rank.
  double gap = -std::numeric_limits<double>::infinity();
  for (const std::unique_ptr<Module>& m : modules_) gap = std::max(gap, m->widest_bonded_gap());
  PetscCallMPI(MPI_Allreduce(&gap, &widest, 1, MPI_DOUBLE, MPI_MAX, comm_));
  // Beyond this room (the one GlueBonds::create_bonds requires of D) a bond's two ends may lie
  // farther apart than a block's neighbours: the run then stops ("torn apart") as soon as a
  // partition puts them on two ranks. The gap is global, so every rank count warns alike (on 1
  // rank too, where nothing can tear yet).
  const double edge = grid_.edge.minCoeff(), room = bonded_gap_room();
  if (!warned_stretched_bond_ && widest > room) {
    warned_stretched_bond_ = true;
    PetscCall(PetscPrintf(comm_,
                          "WARNING: at step %lld a glue bond is stretched to a gap of %g m, beyond the halo's room of %g m "
                          "(block edge %g m less twice the largest radius %g m): should a partition put its ends on two "
                          "ranks the run stops. Restart with -neighbor_skin >= %g (more if the bonds keep stretching)\n",
                          step_, widest, room, edge, r_max_, widest));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::sphere_box_rule(const std::vector<nbr::BondRecord>& bond_records, double gap, double& r_max,
                                           double& extra) {
  PetscFunctionBeginUser;
  r_max = r_max_;
  extra = 0.0;
  if (std::isnan(gap)) {
    long long body_bonds = 0, body_bonds_all = 0;
    for (const nbr::BondRecord& r : bond_records) body_bonds += r.key.hi >= 0;
    PetscCallMPI(MPI_Allreduce(&body_bonds, &body_bonds_all, 1, MPI_LONG_LONG, MPI_SUM, comm_));
    if (body_bonds_all > 0) r_max = 0.0;
  } else {
    // The reach allows r_i + r_j + room (+ the skin the two may move) between two bodies' spheres;
    // a bond whose surfaces are `gap` apart needs r_i + r_j + gap. (A stretched bond is not always
    // kept by the block boxes alone: test_periodic's soft glue on 4 ranks had one only through an
    // empty block next to its partner's.)
    const double room = halo_width_ - 2.0 * r_max_;
    extra = std::max(0.0, gap - room);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::rebuild_from(std::vector<nbr::HistoryRecord> records, std::vector<nbr::BondRecord> bond_records,
                                        double widest_bonded_gap) {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  {
    ScopedEvent e(ev.migrate);
    PetscCall(migrate(false, records, bond_records));
  }
  PetscCall(maybe_repartition(records, bond_records, false, false));
  ScopedEvent e(ev.neighbor_build);
  const double key_cell = halo_width_ / 8.0;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) bodies_.order_key[i] = nbr::morton_key(bodies_.x_ref[i], grid_.lo, key_cell);
  if (opt_.neighbor.sort) {
    // Store owned bodies in canonical-key (Z-order) order: pairs, evaluated in key order, then walk
    // memory almost sequentially. Results do not depend on this (pairs are sorted by key anyway).
    std::vector<std::size_t> order(bodies_.n_owned);
    for (std::size_t i = 0; i < bodies_.n_owned; ++i) order[i] = i;
    const auto& k = bodies_.order_key;
    const auto& g = bodies_.gid;
    std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return nbr::key_less(k[p], g[p], k[q], g[q]); });
    bodies_.clear_ghosts();
    bodies_.permute_owned(order);
  }
  nbr::sort_unique(records);
  std::vector<std::int64_t> blocks(bodies_.n_owned);
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) blocks[i] = block_of(i);
  std::vector<double> reach(bodies_.n_owned);
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) reach[i] = par::ghost_reach(bodies_.radius[i], halo_width_, r_max_, opt_.neighbor.skin);
  // The tighter ghost rule (the blocks' sphere boxes, par::GhostRule) keeps every ghost a contact
  // can need; a stretched glue bond may reach farther, and `extra` allows for the widest.
  double rule_r_max = 0.0, rule_extra = 0.0;
  PetscCall(sphere_box_rule(bond_records, widest_bonded_gap, rule_r_max, rule_extra));
  PetscCall(par::build_halo(comm_, grid_, block_owner_, blocks, reach, bodies_, halo_, rule_r_max, rule_extra));
  halo_pruned_ = false;  // the next forward asks the lists which ghosts they read
  for (std::size_t i = bodies_.n_owned; i < bodies_.size(); ++i)
    bodies_.order_key[i] = nbr::morton_key(bodies_.x_ref[i], grid_.lo, key_cell);
  // Rows derived from the bodies (a stone's pebbles), then the contact lists on them.
  for (const std::unique_ptr<Module>& m : modules_) m->after_halo_build(key_cell);
  for (const std::unique_ptr<Module>& m : modules_) m->list_contacts(records);
  for (const std::unique_ptr<Module>& m : modules_) m->list_bond_records(bond_records);
  ++rebuilds_;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::prune_halo_to_lists() {
  PetscFunctionBeginUser;
  std::vector<std::uint8_t> in_use(bodies_.size(), 0);
  for (const std::unique_ptr<Module>& m : modules_) m->mark_ghosts_in_use(in_use);
  PetscCall(par::prune_halo(comm_, halo_, bodies_, in_use, forward_roles()));
  halo_pruned_ = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

void Simulation::wrap_periodic() {
  // Owned bodies that crossed a periodic face come back into the period, position and reference
  // together, at a rebuild only: rebuild times depend on the state alone, so the same bits wrap
  // on any rank count and across restarts. Between rebuilds a body overshoots by < skin / 2.
  const Periodicity& p = grid_.periodic;
  if (!p.any()) return;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i)
    for (int d = 0; d < 3; ++d) {
      if (!p.axis[d]) continue;
      double shift = 0.0;
      if (bodies_.x[i][d] >= grid_.hi[d]) shift = -p.length[d];
      else if (bodies_.x[i][d] < grid_.lo[d]) shift = p.length[d];
      if (shift == 0.0) continue;
      bodies_.x[i][d] += shift;
      bodies_.x_ref[i][d] = bodies_.x[i][d];
    }
}

PetscErrorCode Simulation::migrate(bool all_to_all, std::vector<nbr::HistoryRecord>& records,
                                   std::vector<nbr::BondRecord>& bond_records) {
  PetscFunctionBeginUser;
  std::vector<int> peers;
  if (all_to_all) {
    for (int r = 0; r < size_; ++r)
      if (r != rank_) peers.push_back(r);
  } else {
    peers = halo_.peers;
  }
  std::vector<int> new_owner(bodies_.n_owned);
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) new_owner[i] = block_owner_[block_of(i)];
  const par::MigrationPlan plan(rank_, size_, std::move(peers), new_owner, bodies_, step_);
  moved_total_local_ += (long long)plan.leaving();
  // Contact history and bonds travel with each leaving end (keys hold pebble ids: mapped to bodies).
  // The histories a module keeps go as records too, which are dropped here once sent: the module
  // still has them.
  const std::size_t kept_from = records.size();
  if (plan.leaving() > 0) {
    const auto leaves = [&plan](GlobalId body) { return plan.leaves(body); };
    for (const std::unique_ptr<Module>& m : modules_) m->collect_leaving_records(leaves, records);
  }
  const std::size_t kept_to = records.size();
  PetscCall(plan.migrate(comm_, bodies_, pebble_stride(), records, bond_records));
  records.erase(records.begin() + (std::ptrdiff_t)kept_from, records.begin() + (std::ptrdiff_t)kept_to);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::partition_constraints(long long wall_bonds_here, int& ncon) const {
  PetscFunctionBeginUser;
  long long any = 0;
  PetscCallMPI(MPI_Allreduce(&wall_bonds_here, &any, 1, MPI_LONG_LONG, MPI_MAX, comm_));
  ncon = par::work_constraints(clumps(), any);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::maybe_repartition(std::vector<nbr::HistoryRecord>& records,
                                             std::vector<nbr::BondRecord>& bond_records, bool force, bool check_now,
                                             double threshold, bool must_halve_excess,
                                             const std::vector<GlobalId>* contact_lo_ends) {
  PetscFunctionBeginUser;
  // A grid partition is fixed by geometry: nothing to rebalance.
  if (size_ == 1 || opt_.domain.method == par::PartitionMethod::Grid) PetscFunctionReturn(PETSC_SUCCESS);
  ++rebuilds_since_check_;
  if (!force && !check_now && rebuilds_since_check_ < opt_.domain.check_every) PetscFunctionReturn(PETSC_SUCCESS);
  rebuilds_since_check_ = 0;
  const LogEvents& ev = log_events();
  ScopedEvent e(ev.repartition);
  // Block weights from the cost model: its bodies, and the contacts and bonds of its lo ends.
  long long wall_bonds = 0;
  for (const nbr::BondRecord& r : bond_records) wall_bonds += r.key.hi < 0;
  int ncon = 1;
  PetscCall(partition_constraints(wall_bonds, ncon));
  par::BlockWork blocks(grid_.count(), ncon, work_weights());
  std::unordered_map<GlobalId, std::int64_t> block_by_gid;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    const std::int64_t b = block_of(i);
    blocks.body(b);
    block_by_gid[bodies_.gid[i]] = b;
  }
  const GlobalId stride = pebble_stride();
  const auto weigh_contact = [&](GlobalId lo) {
    auto it = block_by_gid.find(body_of_pebble(lo, stride));
    if (it != block_by_gid.end()) blocks.contact(it->second);
  };
  if (contact_lo_ends) {
    for (GlobalId lo : *contact_lo_ends) weigh_contact(lo);
  } else {
    for (const nbr::HistoryRecord& r : records) weigh_contact(r.key.lo);
    for (const std::unique_ptr<Module>& m : modules_) m->visit_kept_contact_lo_ends(weigh_contact);
  }
  for (const nbr::BondRecord& r : bond_records) {
    auto it = block_by_gid.find(body_of_pebble(r.key.lo, stride));
    if (it != block_by_gid.end()) blocks.bond(it->second, r.key.hi < 0);
  }
  std::vector<std::int64_t> wsum(blocks.w.size(), 0);
  PetscCallMPI(MPI_Allreduce(blocks.w.data(), wsum.data(), (int)wsum.size(), MPI_INT64_T, MPI_SUM, comm_));
  // The periodic check weighs the total: the ballast-sleeper bonds apart are a wish of the
  // partitioner (kept only where it pays, par::engine_partition), not a reason to repartition.
  const double before = par::partition_imbalance(size_, wsum, block_owner_, ncon);
  const double limit = threshold > 0.0 ? threshold : opt_.domain.max_imbalance;
  // Right after the bonding (must_halve_excess) the ballast-sleeper bonds apart count too
  // (par::new_work_needs_partition): they may all sit on one rank while the total looks balanced.
  const auto shared_imbalance = [&](const std::vector<int>& owner) {
    return ncon > 1 ? par::partition_imbalance(size_, wsum, owner, ncon, 1) : 1.0;
  };
  const par::NewWorkBalance now{before, shared_imbalance(block_owner_)};
  const bool check = must_halve_excess ? par::new_work_needs_partition(now, limit) : before > limit;
  if (!force && !check) PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<int> owner_new;
  par::PartitionStats stats;
  PetscCall(par::partition_blocks(comm_, grid_, wsum, opt_.domain.method, opt_.domain.grid, owner_new, stats, ncon));
  // (The map is the same on every rank, so is this decision.)
  if (must_halve_excess && !par::keep_new_work_partition(now, {stats.imbalance, shared_imbalance(owner_new)}, limit))
    PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<std::int64_t> overlap((std::size_t)size_ * size_, 0), osum(overlap.size(), 0);
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) overlap[(std::size_t)rank_ * size_ + owner_new[block_of(i)]] += 1;
  PetscCallMPI(MPI_Allreduce(overlap.data(), osum.data(), (int)osum.size(), MPI_INT64_T, MPI_SUM, comm_));
  par::relabel_parts(size_, osum, owner_new);
  long long moved = 0;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) moved += owner_new[block_of(i)] != rank_;
  long long moved_all = 0;
  PetscCallMPI(MPI_Allreduce(&moved, &moved_all, 1, MPI_LONG_LONG, MPI_SUM, comm_));
  block_owner_ = owner_new;
  stats.imbalance = par::partition_imbalance(size_, wsum, block_owner_, ncon);
  PetscCall(migrate(true, records, bond_records));
  ++repartitions_;
  PetscCall(PetscPrintf(comm_, "repartition at step %lld: imbalance %.3f -> %.3f, edge cut %lld, bodies moved %lld\n", step_,
                        before, stats.imbalance, (long long)stats.edge_cut, moved_all));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::repartition_now() {
  PetscFunctionBeginUser;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    bodies_.x_ref[i] = bodies_.x[i];
    if (clumps()) bodies_.q_ref[i] = bodies_.q[i];
  }
  double gap = 0.0;
  PetscCall(measure_bonded_gap(gap));
  std::vector<nbr::HistoryRecord> records;
  std::vector<nbr::BondRecord> bond_records;
  collect_travelling_records(records, bond_records);
  PetscCall(maybe_repartition(records, bond_records, true, true));
  PetscCall(rebuild_from(std::move(records), std::move(bond_records), gap));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::rebalance_for_new_work() {
  PetscFunctionBeginUser;
  if (size_ == 1) PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<nbr::HistoryRecord> records;
  std::vector<nbr::BondRecord> bond_records;
  collect_travelling_records(records, bond_records);
  double gap = 0.0;
  PetscCall(measure_bonded_gap(gap));
  const long long before = repartitions_;
  PetscCall(maybe_repartition(records, bond_records, false, true, std::min(opt_.domain.max_imbalance, kNewWorkImbalance), true));
  if (repartitions_ > before) PetscCall(rebuild_from(std::move(records), std::move(bond_records), gap));
  else
    for (const std::unique_ptr<Module>& m : modules_) m->discard_kept_contacts();
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
