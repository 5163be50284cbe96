/*
 * Set-up of a run: a fresh start from particle or stone files (bodies, block grid, first
 * partition, lists, time step, initial forces) and a restart from a checkpoint.
 */
#include "dem/app/simulation.hpp"
#include "dem/io/provenance.hpp"

#include "dem/io/checkpoint.hpp"
#include "dem/io/particle_input.hpp"
#include "dem/parallel/migration.hpp"
#include "dem/shapes/stone_template.hpp"
#include "dem/util/error.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>

namespace dem {

PetscErrorCode Simulation::check_periodic_grid() {
  PetscFunctionBeginUser;
  // Three blocks at least per periodic axis: a block then meets each neighbour through one face
  // only, so a body has at most one image per rank and a pair one image code.
  for (int d = 0; d < 3; ++d)
    DEM_CHECK_COLLECTIVE(!grid_.periodic.axis[d] || grid_.n[d] >= 3, comm_,
                         "Option -domain_periodic: the box is %g m long on periodic axis %c, less than 3 halo widths (3 x %g m); "
                         "lengthen it or drop the axis",
                         grid_.hi[d] - grid_.lo[d], "xyz"[d], halo_width_);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::check_bodies_in_box() {
  PetscFunctionBeginUser;
  // Only the six box walls bound the bodies (a track has its own walls; a periodic axis none).
  if (!opt_.box.walls || opt_.track.enabled()) PetscFunctionReturn(PETSC_SUCCESS);
  const Vec3 lo = opt_.box.lo, hi = opt_.box.hi;
  // The lowest offending ids (LLONG_MAX: none): [0] centre outside, [1] larger than the box.
  long long mine[2] = {LLONG_MAX, LLONG_MAX}, all[2];
  for (std::size_t i = 0; i < bodies_.n_owned; ++i)
    for (int d = 0; d < 3; ++d) {
      if (opt_.domain.periodic[d]) continue;
      const long long id = (long long)bodies_.gid[i];
      if (!(bodies_.x[i][d] >= lo[d] && bodies_.x[i][d] <= hi[d])) mine[0] = std::min(mine[0], id);
      // A sphere may be squeezed between two walls (overlapping both); one whose radius exceeds the
      // box's extent cannot be in it at all.
      if (bodies_.radius[i] > hi[d] - lo[d]) mine[1] = std::min(mine[1], id);
    }
  PetscCallMPI(MPI_Allreduce(mine, all, 2, MPI_LONG_LONG, MPI_MIN, comm_));
  const char* whence = opt_.checkpoint.restart.empty() ? "the input" : "the checkpoint";
  PetscCheck(all[1] == LLONG_MAX, comm_, PETSC_ERR_USER_INPUT,
             "Body %lld of %s is larger than the box [%g %g %g] - [%g %g %g] (options -box_lo/-box_hi): its radius exceeds the "
             "box's extent, it cannot be between the walls",
             all[1], whence, lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
  PetscCheck(all[0] == LLONG_MAX, comm_, PETSC_ERR_USER_INPUT,
             "Body %lld of %s has its centre outside the box [%g %g %g] - [%g %g %g] (options -box_lo/-box_hi; a restart "
             "needs the box its checkpoint was run with)",
             all[0], whence, lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::setup_fresh() {
  PetscFunctionBeginUser;
  const bool stones = !opt_.input.stones.empty();
  bodies_.clump_fields = stones;  // a sphere scene stores and ships no clump fields (and clumps() is false)
  build_modules(false, walls_);
  std::vector<io::BodySeed> seeds;
  const bool generated = opt_.input.file.empty() && !stones;
  double stone_density = 0.0;
  if (stones) PetscCall(read_stones(seeds, stone_density));
  else if (!generated) PetscCall(io::read_particle_file(comm_, opt_.input.file, seeds));
  else {
    DEM_CHECK_COLLECTIVE(opt_.input.generate == "lattice", comm_, "No bodies: give -input_file <path> or -input_generate lattice");
    PetscCall(io::generate_lattice(comm_, opt_.input, seeds, nullptr));
  }
  double rmax = 0.0;
  for (const io::BodySeed& b : seeds) rmax = std::max(rmax, b.radius);
  PetscCallMPI(MPI_Allreduce(&rmax, &r_max_, 1, MPI_DOUBLE, MPI_MAX, comm_));
  long long nloc = (long long)seeds.size();
  PetscCallMPI(MPI_Allreduce(&nloc, &n_global_, 1, MPI_LONG_LONG, MPI_SUM, comm_));
  // The halo is at least the skin wide, and as wide as the modules need (room for the glue's D).
  double room = opt_.neighbor.skin;
  for (const std::unique_ptr<Module>& m : modules_) {
    double r = 0.0;
    PetscCall(m->halo_room(seeds, r));
    room = std::max(room, r);
  }
  halo_width_ = 2.0 * r_max_ + room;
  // No margin along a periodic axis: the box is the period there.
  Vec3 margin = Vec3::Constant(opt_.domain.margin);
  for (int d = 0; d < 3; ++d)
    if (opt_.domain.periodic[d]) margin[d] = 0.0;
  grid_ = par::BlockGrid::make(opt_.box.lo - margin, opt_.box.hi + margin, halo_width_, opt_.domain.max_blocks, opt_.domain.periodic);
  PetscCall(check_periodic_grid());
  {
    long long bad = -1;
    for (const io::BodySeed& b : seeds)
      if (!grid_.inside(b.x)) { bad = b.id; break; }
    long long any = -1;
    PetscCallMPI(MPI_Allreduce(&bad, &any, 1, MPI_LONG_LONG, MPI_MAX, comm_));
    PetscCheck(any < 0, comm_, PETSC_ERR_USER_INPUT,
               "Body %lld lies outside the domain [%g %g %g] - [%g %g %g] (options -box_lo/-box_hi/-domain_margin)", any,
               grid_.lo.x(), grid_.lo.y(), grid_.lo.z(), grid_.hi.x(), grid_.hi.y(), grid_.hi.z());
  }
  // Partition the blocks by the bodies they will hold.
  {
    std::vector<Vec3> where(seeds.size());
    for (std::size_t i = 0; i < seeds.size(); ++i) where[i] = seeds[i].x;
    PetscCall(partition_by_positions(where));
  }
  if (generated) {
    // A generator can make any site anywhere: each rank regenerates just the sites it owns, so the
    // bodies never have to move (no migration buffers at set-up).
    std::vector<io::BodySeed>().swap(seeds);
    const auto mine = [this](const Vec3& x) { return block_owner_[grid_.block_of(x)] == rank_; };
    PetscCall(io::generate_lattice(comm_, opt_.input, seeds, mine));
  }
  {
    // A file with a tag column tags every body (each reader checked that every line is alike).
    int tagged = std::any_of(seeds.begin(), seeds.end(), [](const io::BodySeed& s) { return s.tag >= 0; }), any = 0;
    PetscCallMPI(MPI_Allreduce(&tagged, &any, 1, MPI_INT, MPI_MAX, comm_));
    bodies_.tag_field = any != 0;
  }
  bodies_.n_owned = seeds.size();
  bodies_.resize(seeds.size());
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    const io::BodySeed& s = seeds[i];
    bodies_.gid[i] = s.id;
    bodies_.x[i] = s.x;
    bodies_.x_ref[i] = s.x;
    bodies_.v[i] = s.v + opt_.input.gen_velocity * (generated ? 0.0 : 1.0);
    bodies_.w[i] = Vec3::Zero();
    bodies_.force[i] = bodies_.torque[i] = bodies_.force_damp[i] = Vec3::Zero();
    bodies_.radius[i] = s.radius;
    bodies_.q[i] = s.q;
    if (bodies_.tag_field) bodies_.tag[i] = s.tag;
    if (clumps()) {
      bodies_.shape[i] = s.shape;
      bodies_.q_ref[i] = s.q;
      bodies_.angmom[i] = Vec3::Zero();
      bodies_.scale[i] = 1.0;  // a stone's is set below
    }
    if (s.shape < 0) {
      bodies_.mass[i] = opt_.input.density * 4.0 / 3.0 * M_PI * s.radius * s.radius * s.radius;
      const double inertia = 0.4 * bodies_.mass[i] * s.radius * s.radius;
      bodies_.inertia[i] = Vec3::Constant(inertia);
      // A locked rotation is an infinite moment of inertia for the kicks.
      bodies_.inv_inertia[i] = opt_.input.lock_rotation ? 0.0 : 1.0 / inertia;
    } else {
      // Mass and inertia of the true stone (its mesh), not of the sphere union (spec §8).
      const ClumpShape& shape = shapes_[(std::size_t)s.shape];
      const double c = s.sieve_size / shape.intermediate;
      bodies_.scale[i] = c;
      bodies_.mass[i] = stone_density * shape.volume * c * c * c;
      bodies_.inertia[i] = (bodies_.mass[i] * c * c) * shape.inertia_per_mass;
      bodies_.inv_inertia[i] = opt_.input.lock_rotation ? 0.0 : 1.0 / bodies_.inertia[i].minCoeff();
    }
    bodies_.inv_mass[i] = 1.0 / bodies_.mass[i];
  }
  std::vector<io::BodySeed>().swap(seeds);
  PetscCall(check_bodies_in_box());
  for (const std::unique_ptr<Module>& m : modules_) PetscCall(m->bodies_placed());
  if (!generated) {
    std::vector<nbr::HistoryRecord> none;
    std::vector<nbr::BondRecord> no_bonds;
    PetscCall(migrate(true, none, no_bonds));
  }
  PetscCall(rebuild());
  // The first partition only knew bodies; with the contacts now listed, rebalance if needed (the
  // contacts have no history yet: only their count weighs, and the lists start afresh).
  if (size_ > 1) {
    std::vector<nbr::HistoryRecord> none;
    std::vector<nbr::BondRecord> no_bonds;
    const std::vector<GlobalId> contacts = nbr::touching_lo_ends(rows(), pairs(), &grid_.periodic);
    const long long before = repartitions_;
    PetscCall(maybe_repartition(none, no_bonds, false, true, 0.0, false, &contacts));
    if (repartitions_ > before) PetscCall(rebuild_from({}, {}));
  }
  // Time step: the f = 1 estimate from the initial contacts decides; a user step above it is refused.
  double dt_f1 = 0.0;
  PetscCall(estimate_time_step(dt_f1));
  auto_dt_ = opt_.time.dt == 0.0;
  if (auto_dt_) dt_ = opt_.time.safety * dt_f1;
  else {
    dt_ = opt_.time.dt;
    PetscCheck(dt_ <= dt_f1 || opt_.time.force_dt, comm_, PETSC_ERR_USER_INPUT,
               "Option -time_dt %g s exceeds the critical estimate %g s (f = 1, spec T12); lower it or add -time_force_dt",
               dt_, dt_f1);
  }
  dt_next_ = dt_;
  PetscCall(PetscInfo(nullptr, "time step %g s (f=1 estimate %g s)\n", dt_, dt_f1));
  // Initial forces, as LAMMPS's setup: the shear history is not advanced by this evaluation, but
  // touching contacts stay active (their normal springs store strain energy at t0). It runs with
  // energy tracking so that each contact keeps its t0 dashpot force, whose work during the first
  // half kick is booked at step 1 (otherwise a start with overlaps and velocities loses it: 25 %
  // of the budget at damping ratio 1); the accumulators themselves start at zero.
  wall_dx_.assign(walls_.size(), Vec3::Zero());
  PetscCall(check_start_overlaps());
  const EnergyAccumulators before = budget_.tallies();
  PetscCall(compute_forces(true, true));
  budget_.tallies() = before;
  for (const std::unique_ptr<Module>& m : modules_) m->restart_budget();
  for (const std::unique_ptr<Module>& m : modules_) m->after_setup_evaluation();
  EnergyStored now;
  PetscCall(stored_energy(now));
  budget_.restart(now);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::read_stones(std::vector<io::BodySeed>& seeds, double& density) {
  PetscFunctionBeginUser;
  io::StoneFileHeader header;
  PetscCall(io::read_stone_file(comm_, opt_.input.stones, header, seeds));
  density = header.density;
  // Every rank loads the templates (a few kB each): shapes are replicated read-only data.
  shapes_.clear();
  std::string why;
  for (std::size_t t = 0; t < header.templates.size() && why.empty(); ++t) {
    shapes::StoneTemplate tmpl;
    if (!shapes::load_template(header.templates[t], tmpl, why)) break;
    if (tmpl.spheres.empty() || (GlobalId)tmpl.spheres.size() > kPebbleStride) {
      why = header.templates[t] + ": " + std::to_string(tmpl.spheres.size()) + " spheres (a clump needs 1 to " +
            std::to_string(kPebbleStride) + ")";
      break;
    }
    ClumpShape c;
    for (const shapes::Sphere& p : tmpl.spheres) {
      c.center.push_back(p.centre);
      c.radius.push_back(p.radius);
    }
    c.volume = tmpl.volume;
    c.area = tmpl.area;
    c.inertia_per_mass = tmpl.inertia_per_mass;
    c.intermediate = tmpl.I;
    shapes_.push_back(std::move(c));
  }
  int bad = why.empty() ? 0 : 1, any = 0;
  PetscCallMPI(MPI_Allreduce(&bad, &any, 1, MPI_INT, MPI_MAX, comm_));
  char msg[1024] = {0};
  std::snprintf(msg, sizeof msg, "%s", why.empty() ? "a template failed to load on another rank" : why.c_str());
  DEM_CHECK_COLLECTIVE(!any, comm_, "Option -input_stones '%s': %s", opt_.input.stones.c_str(), msg);
  DEM_CHECK_COLLECTIVE(opt_.contact.arm == phys::TorqueArm::ContactPoint, comm_,
                       "Option -contact_torque_arm radius: a pebble's lever arm reaches from its clump's centroid; "
                       "use contact_point with -input_stones");
  for (io::BodySeed& b : seeds) b.radius = b.sieve_size / shapes_[(std::size_t)b.shape].intermediate * shapes_[(std::size_t)b.shape].bounding_radius();
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::partition_by_positions(const std::vector<Vec3>& positions, const std::vector<std::int64_t>& contact_blocks,
                                                  const io::BondRows* bonds) {
  PetscFunctionBeginUser;
  long long wall_bonds = 0;
  if (bonds)
    for (const nbr::BondRecord& r : bonds->recs) wall_bonds += r.key.hi < 0;
  int ncon = 1;
  PetscCall(partition_constraints(wall_bonds, ncon));
  par::BlockWork blocks(grid_.count(), ncon, work_weights());
  for (const Vec3& x : positions) blocks.body(grid_.block_of(x));
  for (std::int64_t b : contact_blocks) blocks.contact(b);
  if (bonds)
    for (std::size_t k = 0; k < bonds->recs.size(); ++k) blocks.bond(bonds->block_lo[k], bonds->recs[k].key.hi < 0);
  std::vector<std::int64_t> wsum(blocks.w.size(), 0);
  PetscCallMPI(MPI_Allreduce(blocks.w.data(), wsum.data(), (int)wsum.size(), MPI_INT64_T, MPI_SUM, comm_));
  par::PartitionStats stats;
  PetscCall(par::partition_blocks(comm_, grid_, wsum, opt_.domain.method, opt_.domain.grid, block_owner_, stats, ncon));
  PetscCall(PetscInfo(nullptr, "initial partition: %lld blocks, edge cut %lld, imbalance %.3f\n", (long long)grid_.count(),
                      (long long)stats.edge_cut, stats.imbalance));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::check_start_overlaps() {
  PetscFunctionBeginUser;
  if (opt_.input.max_overlap <= 0.0) PetscFunctionReturn(PETSC_SUCCESS);
  // The deepest overlap relative to the smaller radius over the pairs of the first neighbour list
  // (every touching pair is in it): coincident or nested bodies would otherwise start with forces
  // that blow the run up a few steps later, blamed on the time step or a body leaving the domain.
  const BodyStore& S = rows();
  struct {
    double ratio;
    int rank;
  } mine{-1.0, rank_}, worst{};
  GlobalId ids[2] = {-1, -1};
  const nbr::PairList& P = pairs();
  for (std::size_t k = 0; k < P.size(); ++k) {
    const int a = P.a[k], b = P.b[k];
    const double dist = (P.end_b(k, S.x[b], &grid_.periodic) - S.x[a]).norm();
    const double ratio = (S.radius[a] + S.radius[b] - dist) / std::min(S.radius[a], S.radius[b]);
    if (ratio > mine.ratio) {
      mine.ratio = ratio;
      ids[0] = body_of_pebble(S.gid[a], pebble_stride());
      ids[1] = body_of_pebble(S.gid[b], pebble_stride());
    }
  }
  PetscCallMPI(MPI_Allreduce(&mine, &worst, 1, MPI_DOUBLE_INT, MPI_MAXLOC, comm_));
  PetscCallMPI(MPI_Bcast(ids, 2, MPI_INT64_T, worst.rank, comm_));
  DEM_CHECK_COLLECTIVE(worst.ratio <= opt_.input.max_overlap, comm_,
                       "Input: bodies %lld and %lld overlap by %.3g of the smaller radius at the start (coincident or nested; "
                       "-input_max_overlap %g): correct the %s, or raise -input_max_overlap",
                       (long long)std::min(ids[0], ids[1]), (long long)std::max(ids[0], ids[1]), worst.ratio, opt_.input.max_overlap,
                       !opt_.input.file.empty() ? ("particle file '" + opt_.input.file + "'").c_str()
                       : !opt_.input.stones.empty() ? ("stone file '" + opt_.input.stones + "'").c_str()
                                                     : "generated lattice (-input_spacing, -input_radius_max, -input_jitter)");
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::check_glue_options(const std::string& stored) const {
  PetscFunctionBeginUser;
  // The options that shaped the stored bonds (docs/output.md, "Restarts"); every other option may
  // change at a restart.
  static const char* const fixed[] = {"-bond_model", "-glue_amount", "-glue_density", "-glue_critical_size", "-glue_bed_top",
                                      "-glue_bed_volume", "-bond_modulus", "-bond_stiffness_ratio", "-bond_refine_bsn",
                                      "-bond_radius_source", "-bond_section"};
  for (const char* name : fixed) {
    char buf[PETSC_MAX_PATH_LEN] = "";
    PetscBool set = PETSC_FALSE;
    PetscCall(PetscOptionsGetString(nullptr, nullptr, name, buf, sizeof buf, &set));
    if (!set) continue;
    const std::string now = buf;
    DEM_CHECK_COLLECTIVE(!(std::string(name) == "-bond_model" && now == "none"), comm_,
                         "Option -bond_model none: the checkpoint '%s' holds a bonded bed (its bonds are kept on a restart); "
                         "restart it with its own glue options, or start the unglued case from an unbonded bed",
                         opt_.checkpoint.restart.c_str());
    std::string before;
    bool found = false;
    io::option_in(stored, name, before, found);
    if (!found) continue;  // the checkpoint's run took the default: not compared
    char* end_a = nullptr;
    char* end_b = nullptr;
    const double a = std::strtod(now.c_str(), &end_a), b = std::strtod(before.c_str(), &end_b);
    const bool numbers = !now.empty() && !before.empty() && *end_a == '\0' && *end_b == '\0';
    const bool same = numbers ? a == b : now == before;
    DEM_CHECK_COLLECTIVE(same, comm_,
                         "Option %s %s: the checkpoint '%s' was bonded with %s %s, and its bonds are kept on a restart; restart "
                         "with %s %s (or without the option)",
                         name, now.c_str(), opt_.checkpoint.restart.c_str(), name, before.c_str(), name, before.c_str());
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {

bool finite_value(double x) { return std::isfinite(x); }
bool finite_value(const Vec3& x) { return x.allFinite(); }
bool finite_value(const Quat& q) { return q.coeffs().allFinite(); }
template <class T>
bool finite_value(const T&) { return true; }  // integers

}  // namespace

PetscErrorCode Simulation::check_restart_bodies() {
  PetscFunctionBeginUser;
  // The first damaged body over the ranks (smallest id wins): every restart field finite, radius,
  // mass and inertia positive, orientations unit quaternions.
  long long bad = -1;
  char what[64] = "";
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    const char* field = nullptr;
    const char* why = "non-finite";
    const auto flag = [&](bool wrong, const char* name, const char* reason) {
      if (field || !wrong) return;
      field = name;
      why = reason;
    };
    bodies_.for_each_field([&](const char* name, auto& vec, unsigned roles) {
      flag((roles & kRestart) && !finite_value(vec[i]), name, "non-finite");
    });
    flag(!(bodies_.radius[i] > 0.0), "radius", "non-positive");
    flag(!(bodies_.mass[i] > 0.0), "mass", "non-positive");
    flag(!(bodies_.inertia[i].minCoeff() > 0.0), "inertia", "non-positive");
    flag(std::abs(bodies_.q[i].norm() - 1.0) > 1e-6, "orientation", "non-unit");
    flag(bodies_.clump_fields && std::abs(bodies_.q_ref[i].norm() - 1.0) > 1e-6, "orientation_reference", "non-unit");
    if (field && (bad < 0 || (long long)bodies_.gid[i] < bad)) {
      bad = (long long)bodies_.gid[i];
      std::snprintf(what, sizeof what, "%s %s", why, field);
    }
  }
  struct {
    long long id;
    int rank;
  } mine{bad < 0 ? LLONG_MAX : bad, rank_}, first{};
  PetscCallMPI(MPI_Allreduce(&mine, &first, 1, MPI_LONG_INT, MPI_MINLOC, comm_));
  PetscCallMPI(MPI_Bcast(what, sizeof what, MPI_CHAR, first.rank, comm_));
  DEM_CHECK_COLLECTIVE(first.id == LLONG_MAX, comm_, "Option -checkpoint_restart: '%s' holds a %s of body %lld (a damaged file?)",
                       opt_.checkpoint.restart.c_str(), what, first.id);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::setup_restart() {
  PetscFunctionBeginUser;
  io::CheckpointScalars sc;
  std::vector<nbr::HistoryRecord> recs;
  std::vector<std::int64_t> blo, bhi;
  io::BondRows bond_rows;
  const std::vector<Wall> initial_walls = walls_;  // as the options build them: the train load's walls and delays
  PetscCall(io::read_checkpoint_file(comm_, opt_.checkpoint.restart, sc, bodies_, recs, blo, bhi, bond_rows, walls_, shapes_));
  // A damaged state is named here, with the body and the field, not blamed on the time step at step 1.
  PetscCall(check_restart_bodies());
  // A bonded bed keeps its bonds (its glue is in the checkpoint), so the glue options it was bonded
  // with cannot change: a restart naming other values would run on with the old bonds.
  if (sc.bonds_created != 0) PetscCall(check_glue_options(sc.provenance_options));
  // The reader gave the bodies their clump fields if the checkpoint has templates: that is clumps().
  build_modules(sc.bonds_created != 0, initial_walls);
  for (const std::unique_ptr<Module>& m : modules_) PetscCall(m->read_checkpoint(sc));
  step_ = sc.step;
  time_ = sc.time;
  // Settlement references belong to the case too: a new case measures from its own cycles' start.
  // Checkpoints written before the walls stored theirs keep the box sleeper's in the scalars.
  const int sleeper = sleeper_wall();
  for (Wall& w : walls_)
    if (!cycles_started()) w.settlement_z0 = kNaN;
  if (cycles_started() && sleeper >= 0 && std::isnan(walls_[(std::size_t)sleeper].settlement_z0))
    walls_[(std::size_t)sleeper].settlement_z0 = sc.settlement_reference;
  dt_ = sc.dt;
  dt_next_ = sc.dt_next;
  dt_estimate_ = sc.dt_estimate;
  pending_half_dt_ = sc.pending_half_dt;
  auto_dt_ = opt_.time.dt == 0.0;
  // -time_safety may differ from the run that wrote the checkpoint (a bed settled at a larger one,
  // its load cases at the default): the next step takes this run's factor of the stored f = 1
  // estimate. Unchanged, that is the stored dt_next bit for bit (the same product).
  if (auto_dt_ && dt_estimate_ > 0.0) dt_next_ = opt_.time.safety * dt_estimate_;
  n_global_ = sc.n_global;
  rebuilds_ = sc.rebuilds;
  budget_.load(sc.energy_acc.data(), rank_ == 0, sc.baseline.data(), sc.work_scale);
  double rmax = 0.0;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) rmax = std::max(rmax, bodies_.radius[i]);
  PetscCallMPI(MPI_Allreduce(&rmax, &r_max_, 1, MPI_DOUBLE, MPI_MAX, comm_));
  // The run's halo width (it may include room for the glue) fixes the order keys: keep it.
  halo_width_ = std::max(sc.halo_width, 2.0 * r_max_ + opt_.neighbor.skin);
  grid_.lo = Vec3(sc.grid_lo[0], sc.grid_lo[1], sc.grid_lo[2]);
  grid_.hi = Vec3(sc.grid_hi[0], sc.grid_hi[1], sc.grid_hi[2]);
  for (int d = 0; d < 3; ++d) {
    grid_.n[d] = (int)sc.grid_n[d];
    grid_.edge[d] = (grid_.hi[d] - grid_.lo[d]) / grid_.n[d];
    grid_.periodic.axis[d] = opt_.domain.periodic[d];
    grid_.periodic.length[d] = opt_.domain.periodic[d] ? grid_.hi[d] - grid_.lo[d] : 0.0;
    DEM_CHECK_COLLECTIVE(!opt_.domain.periodic[d] || (grid_.lo[d] == opt_.box.lo[d] && grid_.hi[d] == opt_.box.hi[d]), comm_,
                         "Option -domain_periodic: axis %d is periodic but the checkpoint '%s' has the domain [%g, %g] there, not "
                         "the box [%g, %g]: restart with the options of the run that wrote it",
                         d, opt_.checkpoint.restart.c_str(), grid_.lo[d], grid_.hi[d], opt_.box.lo[d], opt_.box.hi[d]);
  }
  PetscCall(check_periodic_grid());
  PetscCall(check_bodies_in_box());
  // Partition by the reference positions (ownership as at the last rebuild) and send every body home.
  // A load case from a prepared bed rarely rebuilds, so this first partition is the one it runs
  // with: weigh the contacts and bonds it starts with, not the bodies alone.
  PetscCall(partition_by_positions(std::vector<Vec3>(bodies_.x_ref.begin(), bodies_.x_ref.begin() + bodies_.n_owned), blo, &bond_rows));
  {
    std::vector<nbr::HistoryRecord> none;
    std::vector<nbr::BondRecord> no_bonds;
    PetscCall(migrate(true, none, no_bonds));
  }
  // Route every record to the owners of its ends (by the blocks stored with it).
  par::RoutedRecords<nbr::HistoryRecord> contacts_in{std::move(recs), std::move(blo), std::move(bhi)};
  par::RoutedRecords<nbr::BondRecord> bonds_in{std::move(bond_rows.recs), std::move(bond_rows.block_lo), std::move(bond_rows.block_hi)};
  std::vector<nbr::HistoryRecord> mine;
  std::vector<nbr::BondRecord> my_bonds;
  PetscCall(par::route_to_owners(comm_, block_owner_, par::route(contacts_in, mine), par::route(bonds_in, my_bonds)));
  nbr::sort_unique(mine);
  nbr::sort_unique(my_bonds);
  // Rebuild exactly as after the last neighbour build: ownership and lists from the stored
  // Verlet reference positions; the records seed the history.
  halo_.peers.clear();
  PetscCall(rebuild_from(std::move(mine), std::move(my_bonds)));
  rebuilds_ = sc.rebuilds;  // the restart's own rebuild reproduces the last one; it is not a new one
  rebuilds_since_check_ = sc.rebuilds_since_check;
  for (const std::unique_ptr<Module>& m : modules_) PetscCall(m->bodies_placed());
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
