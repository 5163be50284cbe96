#include "dem/app/simulation.hpp"

#include "dem/app/contact_census.hpp"
#include "dem/app/track.hpp"

#include "dem/physics/bond_batch.hpp"
#include "dem/physics/contact_batch.hpp"
#include "dem/physics/rigid_rotation.hpp"
#include "dem/shapes/stone_template.hpp"

#include "dem/io/checkpoint.hpp"
#include "dem/io/hdf5_util.hpp"
#include "dem/io/output.hpp"
#include "dem/io/particle_input.hpp"
#include "dem/neighbor/order_key.hpp"
#include "dem/parallel/exchange.hpp"
#include "dem/physics/timestep.hpp"
#include "dem/util/error.hpp"
#include "dem/util/log_events.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <type_traits>
#include <unordered_map>

namespace dem {

namespace {

std::atomic<int> g_terminate{0};
extern "C" void on_terminate_signal(int) { g_terminate.store(1); }

constexpr int kTagMigrate = 400;
constexpr int kTagRestart = 420;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Append a trivially copyable value to a byte buffer.
template <class T>
void put(std::vector<char>& buf, const T& v) {
  const std::size_t off = buf.size();
  buf.resize(off + sizeof(T));
  std::memcpy(buf.data() + off, &v, sizeof(T));
}
template <class T>
T take(const char*& p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  p += sizeof(T);
  return v;
}

double wall_clock() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

void install_signal_handlers() {
  std::signal(SIGTERM, on_terminate_signal);
  std::signal(SIGINT, on_terminate_signal);
}
bool termination_requested() { return g_terminate.load() != 0; }

Simulation::Simulation() = default;
Simulation::~Simulation() = default;

/* ------------------------------------------------------------------------------------------ */
/* set-up                                                                                     */

PetscErrorCode Simulation::setup(MPI_Comm comm, const io::RunOptions& opt) {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  PetscCall(PetscLogStagePush(ev.stage_setup));
  comm_ = comm;
  PetscCallMPI(MPI_Comm_rank(comm_, &rank_));
  PetscCallMPI(MPI_Comm_size(comm_, &size_));
  opt_ = opt;
  acc_mask_.fill(1.0);
  if (!opt_.energy.debug_skip.empty()) {
    const int k = accumulator_index(opt_.energy.debug_skip);
    DEM_CHECK_COLLECTIVE(k >= 0, comm_, "Option -energy_debug_skip: unknown term '%s'", opt_.energy.debug_skip.c_str());
    acc_mask_[k] = 0.0;
  }
  walls_ = make_walls(opt_);
  for (const Wall& w : walls_) train_delay_max_ = std::max(train_delay_max_, w.train_delay);
  sleeper_faces_.setup(walls_, (int)opt_.sleeper.bins[0], (int)opt_.sleeper.bins[1]);
  has_dynamic_wall_ = std::any_of(walls_.begin(), walls_.end(), [](const Wall& w) { return w.dynamic(); });
  PetscCall(io::make_dir(comm_, opt_.output.dir));
  if (!opt_.checkpoint.restart.empty()) PetscCall(setup_restart());
  else PetscCall(setup_fresh());
  if (opt_.train.enable) PetscCall(PetscInfo(nullptr, "train load: its t = 0 at simulation time %.9g s\n", train_origin_));
  std::vector<std::string> cols = {"step", "time", "dt"};
  for (const char* c : energy_column_names()) cols.push_back(c);
  for (const char* c : {"contacts_pair", "contacts_wall", "max_contact_force", "bodies", "rebuilds", "bonds", "bonds_broken"})
    cols.push_back(c);
  if (sleeper_faces_.enabled()) {
    for (const std::string& c : sleeper_face_column_names()) cols.push_back(c);
    // The sleeper's motion (settlement = its z against the start of a load case) and the forces on it.
    for (const char* c : {"sleeper_z", "sleeper_vz", "sleeper_contact_force_z", "sleeper_applied_force_z", "train_cycle", "settlement",
                          "contacts_ballast_ballast", "stone_pairs_in_contact", "contacts_sleeper_ballast", "contacts_box_wall",
                          "max_force_ballast_ballast", "max_force_sleeper_ballast"})
      cols.push_back(c);
  }
  if (opt_.track.enabled())
    for (const std::string& c : track_series_columns(walls_)) cols.push_back(c);
  series_ = std::make_unique<io::SeriesWriter>(comm_, opt_.output.dir, cols, !opt_.checkpoint.restart.empty(), step_);
  if (opt_.bonds_requested() && opt_.bond.create == io::BondCreate::Start && !bonds_created_) PetscCall(create_bonds());
  PetscCall(maybe_start_cycles());
  if (opt_.checkpoint.restart.empty()) PetscCall(write_series_row());
  PetscCall(PetscLogStagePop());
  PetscFunctionReturn(PETSC_SUCCESS);
}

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

PetscErrorCode Simulation::setup_fresh() {
  PetscFunctionBeginUser;
  set_train_origin(opt_.train.start >= 0.0 ? opt_.train.start : 0.0);
  std::vector<io::BodySeed> seeds;
  const bool stones = !opt_.input.stones.empty();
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
  halo_width_ = 2.0 * r_max_ + opt_.neighbor.skin;
  if (opt_.bonds_requested()) {
    // Bond creation needs every partner within D in the halo: make room for the D this bed
    // would get now (a settled bed is lower, so its D is smaller), with 10 % to spare.
    // Exact sums: the halo width fixes the block grid and the order keys, so its bits must not
    // depend on how the bodies are spread over ranks.
    Fixed128 area = 0;
    double top = -kInf;
    for (const io::BodySeed& b : seeds) {
      if (b.shape >= 0) {
        // A stone: its template's true area scaled by the size squared (spec A21).
        const ClumpShape& c = shapes_[(std::size_t)b.shape];
        const double scale = b.sieve_size / c.intermediate;
        area += to_fixed(c.area * scale * scale, kAreaFixedScale);
      } else {
        area += to_fixed(4.0 * M_PI * b.radius * b.radius, kAreaFixedScale);
      }
      top = std::max(top, b.x.z() + b.radius);
    }
    double area_all = 0.0, top_all = 0.0;
    PetscCallMPI(allreduce_exact(comm_, area, kAreaFixedScale, area_all));
    PetscCallMPI(MPI_Allreduce(&top, &top_all, 1, MPI_DOUBLE, MPI_MAX, comm_));
    GlueReport estimate;
    glue_from(area_all, top_all, estimate);
    halo_width_ = 2.0 * r_max_ + std::max(opt_.neighbor.skin, 1.1 * estimate.layer.critical);
  }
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
  bodies_.n_owned = seeds.size();
  bodies_.resize(seeds.size());
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    const io::BodySeed& s = seeds[i];
    bodies_.gid[i] = s.id;
    bodies_.x[i] = s.x;
    bodies_.x_ref[i] = s.x;
    bodies_.v[i] = s.v + opt_.input.gen_velocity * (generated ? 0.0 : 1.0);
    bodies_.w[i] = Vec3::Zero();
    bodies_.q[i] = Quat::Identity();
    bodies_.force[i] = bodies_.torque[i] = bodies_.force_damp[i] = Vec3::Zero();
    bodies_.radius[i] = s.radius;
    bodies_.shape[i] = s.shape;
    bodies_.q_ref[i] = bodies_.q[i] = s.q;
    bodies_.angmom[i] = Vec3::Zero();
    if (s.shape < 0) {
      bodies_.scale[i] = 1.0;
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
  if (!generated) {
    std::vector<nbr::HistoryRecord> none;
    std::vector<nbr::BondRecord> no_bonds;
    PetscCall(migrate(true, none, no_bonds));
  }
  PetscCall(rebuild(true));
  // The first partition only knew bodies; with the contacts now listed, rebalance if needed.
  if (size_ > 1) {
    std::vector<nbr::HistoryRecord> records;
    std::vector<nbr::BondRecord> no_bonds;
    nbr::collect_contact_keys(rows(), pairs_, records, &grid_.periodic);
    const long long before = repartitions_;
    PetscCall(maybe_repartition(records, no_bonds, false, true));
    if (repartitions_ > before) {
      restart_records_.clear();
      PetscCall(rebuild(false));
    }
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
  const EnergyAccumulators before = acc_;
  PetscCall(compute_forces(true, true));
  acc_ = before;
  sleeper_faces_.clear();
  auto restart_history = [](phys::ContactHistory& h) {
    const std::uint32_t active = h.active;
    const double n[3] = {h.normal_old[0], h.normal_old[1], h.normal_old[2]};
    const double fd[3] = {h.damp_force[0], h.damp_force[1], h.damp_force[2]};
    h = phys::ContactHistory{};
    h.active = active;
    for (int d = 0; d < 3; ++d) {
      h.normal_old[d] = n[d];
      h.damp_force[d] = fd[d];
    }
  };
  for (auto& h : pairs_.hist) restart_history(h);
  for (auto& h : wall_pairs_.hist) restart_history(h);
  PetscCall(stored_energy(baseline_));
  work_scale_ = baseline_.kinetic + baseline_.strain + baseline_.bond_strain;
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
  clumps_ = true;
  for (io::BodySeed& b : seeds) b.radius = b.sieve_size / shapes_[(std::size_t)b.shape].intermediate * shapes_[(std::size_t)b.shape].bounding_radius();
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::partition_by_positions(const std::vector<Vec3>& positions) {
  PetscFunctionBeginUser;
  std::vector<std::int64_t> weights(grid_.count(), 0), wsum(grid_.count(), 0);
  for (const Vec3& x : positions) weights[grid_.block_of(x)] += 10;
  PetscCallMPI(MPI_Allreduce(weights.data(), wsum.data(), (int)weights.size(), MPI_INT64_T, MPI_SUM, comm_));
  par::PartitionStats stats;
  PetscCall(par::partition_blocks(comm_, grid_, wsum, opt_.domain.method, opt_.domain.grid, block_owner_, stats));
  PetscCall(PetscInfo(nullptr, "initial partition: %lld blocks, edge cut %lld, imbalance %.3f\n", (long long)grid_.count(),
                      (long long)stats.edge_cut, stats.imbalance));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::setup_restart() {
  PetscFunctionBeginUser;
  io::CheckpointScalars sc;
  std::vector<nbr::HistoryRecord> recs;
  std::vector<std::int64_t> blo, bhi;
  io::BondRows bond_rows;
  PetscCall(io::read_checkpoint_file(comm_, opt_.checkpoint.restart, sc, bodies_, recs, blo, bhi, bond_rows, walls_, shapes_));
  clumps_ = !shapes_.empty();
  bonds_created_ = sc.bonds_created != 0;
  glue_.layer.critical = sc.critical_size;
  if (rank_ == 0) bonds_broken_local_ = sc.bonds_broken;
  step_ = sc.step;
  time_ = sc.time;
  // A restarted load case keeps the origin its checkpoint stored; a case started from a prepared
  // bed (no train load in it) counts from its own start, the checkpoint's time.
  set_train_origin(opt_.train.start >= 0.0 ? opt_.train.start : sc.train_origin >= 0.0 ? sc.train_origin : time_);
  // The protocol's state belongs to the load case whose origin the checkpoint stored.
  const bool same_case = opt_.train.enable && opt_.train.start < 0.0 && sc.train_origin >= 0.0;
  cycles_started_ = same_case && sc.cycles_started != 0;
  // Settlement references belong to the case too: a new case measures from its own cycles' start.
  // Checkpoints written before the walls stored theirs keep the box sleeper's in the scalars.
  const int sleeper = sleeper_faces_.wall();
  for (Wall& w : walls_)
    if (!cycles_started_) w.settlement_z0 = kNaN;
  if (cycles_started_ && sleeper >= 0 && std::isnan(walls_[(std::size_t)sleeper].settlement_z0))
    walls_[(std::size_t)sleeper].settlement_z0 = sc.settlement_reference;
  dt_ = sc.dt;
  dt_next_ = sc.dt_next;
  pending_half_dt_ = sc.pending_half_dt;
  auto_dt_ = opt_.time.dt == 0.0;
  n_global_ = sc.n_global;
  rebuilds_ = sc.rebuilds;
  if (rank_ == 0) std::copy(sc.energy_acc.begin(), sc.energy_acc.end(), acc_.data());
  if (sleeper_faces_.enabled() && sc.sleeper_bins_u > 0) {
    // The face bins continue from the global totals, held by rank 0 (the others start from zero).
    const SleeperFaceGrid& bins = sleeper_faces_.grid();
    DEM_CHECK_COLLECTIVE(sc.sleeper_bins_u == bins.nu && sc.sleeper_bins_v == bins.nv && sc.sleeper_slip.size() == bins.slots(),
                         comm_, "Option -sleeper_bins %d,%d: the checkpoint '%s' has %lld,%lld bins; restart with the same bins",
                         bins.nu, bins.nv, opt_.checkpoint.restart.c_str(), (long long)sc.sleeper_bins_u, (long long)sc.sleeper_bins_v);
    if (rank_ == 0) sleeper_faces_.assign(sc.sleeper_slip, sc.sleeper_dashpot);
  }
  std::copy(sc.baseline.begin(), sc.baseline.end(), baseline_.data());
  work_scale_ = sc.work_scale;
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
  // Partition by the reference positions (ownership as at the last rebuild) and send every body home.
  PetscCall(partition_by_positions(std::vector<Vec3>(bodies_.x_ref.begin(), bodies_.x_ref.begin() + bodies_.n_owned)));
  {
    std::vector<nbr::HistoryRecord> none;
    std::vector<nbr::BondRecord> no_bonds;
    PetscCall(migrate(true, none, no_bonds));
  }
  // Route every record to the owners of its ends (by the blocks stored with it).
  // Messages: [n contacts][contacts][bonds].
  std::vector<std::vector<char>> send(size_), recv;
  std::vector<long long> ncontacts(size_, 0);
  for (auto& buf : send) put(buf, 0LL);
  auto route = [&](const auto& rs, const std::vector<std::int64_t>& bl, const std::vector<std::int64_t>& bh, bool count) {
    for (std::size_t k = 0; k < rs.size(); ++k) {
      const int o1 = block_owner_[bl[k]], o2 = block_owner_[bh[k]];
      put(send[o1], rs[k]);
      if (count) ++ncontacts[o1];
      if (o2 != o1) {
        put(send[o2], rs[k]);
        if (count) ++ncontacts[o2];
      }
    }
  };
  route(recs, blo, bhi, true);
  for (int r = 0; r < size_; ++r) std::memcpy(send[r].data(), &ncontacts[r], sizeof(long long));
  route(bond_rows.recs, bond_rows.block_lo, bond_rows.block_hi, false);
  PetscCall(par::exchange_all(comm_, send, recv, kTagRestart));
  std::vector<nbr::HistoryRecord> mine;
  std::vector<nbr::BondRecord> my_bonds;
  for (auto& buf : recv) {
    if (buf.empty()) continue;
    const char* p = buf.data();
    const long long nc = take<long long>(p);
    for (long long j = 0; j < nc; ++j) mine.push_back(take<nbr::HistoryRecord>(p));
    while (p < buf.data() + buf.size()) my_bonds.push_back(take<nbr::BondRecord>(p));
  }
  nbr::sort_unique(mine);
  nbr::sort_unique(my_bonds);
  // Rebuild exactly as after the last neighbour build: ownership and lists from the stored
  // Verlet reference positions; the records seed the history.
  halo_.peers.clear();
  pairs_ = nbr::PairList{};
  wall_pairs_ = nbr::WallPairList{};
  restart_records_ = std::move(mine);
  restart_bond_records_ = std::move(my_bonds);
  bonds_ = nbr::BondLists{};
  PetscCall(rebuild(false));
  rebuilds_ = sc.rebuilds;  // the restart's own rebuild reproduces the last one; it is not a new one
  rebuilds_since_check_ = sc.rebuilds_since_check;
  PetscFunctionReturn(PETSC_SUCCESS);
}

/* ------------------------------------------------------------------------------------------ */
/* neighbour rebuild, migration, repartition                                                  */

PetscErrorCode Simulation::rebuild(bool reset_reference) {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  std::vector<nbr::HistoryRecord> records;
  std::vector<nbr::BondRecord> bond_records;
  if (reset_reference) {
    for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
      bodies_.x_ref[i] = bodies_.x[i];
      bodies_.q_ref[i] = bodies_.q[i];
    }
    for (Wall& w : walls_) {
      w.x_ref = w.x;
      w.q_ref = w.q;
    }
    nbr::collect_records(rows(), pairs_, wall_pairs_, records);
    nbr::collect_bond_records(rows(), bonds_, bond_records);
    wrap_periodic();
  } else {
    records = std::move(restart_records_);
    restart_records_.clear();
    bond_records = std::move(restart_bond_records_);
    restart_bond_records_.clear();
  }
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
  PetscCall(par::build_halo(comm_, grid_, block_owner_, blocks, bodies_, halo_));
  for (std::size_t i = bodies_.n_owned; i < bodies_.size(); ++i)
    bodies_.order_key[i] = nbr::morton_key(bodies_.x_ref[i], grid_.lo, key_cell);
  if (clumps_) {
    // Contacts join pebbles: expand every owned and ghost body into its rows, keyed like spheres.
    pebbles_.build(bodies_, shapes_);
    BodyStore& pr = pebbles_.rows;
    for (std::size_t k = 0; k < pr.size(); ++k) pr.order_key[k] = nbr::morton_key(pr.x_ref[k], grid_.lo, key_cell);
  }
  nbr::build_pairs(rows(), halo_width_, opt_.neighbor.skin, records, pairs_, nullptr, pebble_stride(), &grid_.periodic);
  nbr::build_wall_pairs(rows(), walls_, opt_.neighbor.skin, records, wall_pairs_);
  if (!bond_records.empty() || !bonds_.empty()) list_bonds(bond_records);
  ++rebuilds_;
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

void Simulation::list_bonds(std::vector<nbr::BondRecord>& records) {
  nbr::sort_unique(records);
  std::vector<double> wall_mass(walls_.size());
  for (std::size_t w = 0; w < walls_.size(); ++w) wall_mass[w] = walls_[w].mass;
  GlobalId orphan = -1, partner = -1;
  if (!nbr::build_bond_lists(rows(), wall_mass, records, bonds_, orphan, partner, &grid_.periodic))
    DEM_ABORT("bond between bodies %lld and %lld at step %lld: body %lld is owned by rank %d but its partner is not in "
              "the halo (they are further apart than the halo width %g m); the bonded pair has been torn apart",
              (long long)std::min(orphan, partner), (long long)std::max(orphan, partner), step_, (long long)orphan, rank_,
              halo_width_);
}

PetscErrorCode Simulation::migrate(bool all_to_all, std::vector<nbr::HistoryRecord>& records,
                                   std::vector<nbr::BondRecord>& bond_records) {
  PetscFunctionBeginUser;
  bodies_.clear_ghosts();
  std::vector<int> peers;
  if (all_to_all) {
    for (int r = 0; r < size_; ++r)
      if (r != rank_) peers.push_back(r);
  } else {
    peers = halo_.peers;
  }
  std::vector<int> slot(size_, -1);
  for (std::size_t k = 0; k < peers.size(); ++k) slot[peers[k]] = (int)k;
  // Messages are [n bodies][bodies][n records][records][n bonds][bonds], packed in place.
  std::vector<std::vector<char>> send(peers.size()), recv;
  std::vector<long long> nbody(peers.size(), 0), nrec(peers.size(), 0), nbond(peers.size(), 0);
  for (auto& buf : send) put(buf, 0LL);
  std::vector<char> keep(bodies_.n_owned, 1);
  std::unordered_map<GlobalId, int> leaving;  // gid -> peer slot
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    const int dest = block_owner_[block_of(i)];
    if (dest == rank_) continue;
    if (slot[dest] < 0)
      DEM_ABORT("body %lld at step %lld must move to rank %d, which is not a neighbour of rank %d", (long long)bodies_.gid[i],
                step_, dest, rank_);
    keep[i] = 0;
    leaving[bodies_.gid[i]] = slot[dest];
    bodies_.pack(i, kExchange, send[slot[dest]]);
    ++nbody[slot[dest]];
  }
  std::vector<std::size_t> rec_count_at(peers.size());
  for (std::size_t k = 0; k < peers.size(); ++k) {
    std::memcpy(send[k].data(), &nbody[k], sizeof(long long));
    rec_count_at[k] = send[k].size();
    put(send[k], 0LL);
  }
  // Contact history and bonds travel with each leaving end (keys hold pebble ids: map to bodies).
  const GlobalId stride = pebble_stride();
  auto send_with_ends = [&](const auto& recs, std::vector<long long>& counts) {
    if (leaving.empty()) return;
    for (const auto& r : recs) {
      auto a = leaving.find(body_of_pebble(r.key.lo, stride));
      int sa = a == leaving.end() ? -1 : a->second;
      if (sa >= 0) { put(send[sa], r); ++counts[sa]; }
      if (r.key.hi >= 0) {
        auto b = leaving.find(body_of_pebble(r.key.hi, stride));
        if (b != leaving.end() && b->second != sa) { put(send[b->second], r); ++counts[b->second]; }
      }
    }
  };
  send_with_ends(records, nrec);
  std::vector<std::size_t> bond_count_at(peers.size());
  for (std::size_t k = 0; k < peers.size(); ++k) {
    std::memcpy(send[k].data() + rec_count_at[k], &nrec[k], sizeof(long long));
    bond_count_at[k] = send[k].size();
    put(send[k], 0LL);
  }
  send_with_ends(bond_records, nbond);
  for (std::size_t k = 0; k < peers.size(); ++k) std::memcpy(send[k].data() + bond_count_at[k], &nbond[k], sizeof(long long));
  PetscCall(par::exchange_buffers(comm_, peers, send, recv, kTagMigrate));
  long long moved = (long long)leaving.size();
  moved_total_local_ += moved;
  bodies_.compact_owned(keep);
  for (auto& buf : recv) {
    if (buf.empty()) continue;
    const char* p = buf.data();
    const long long nb = take<long long>(p);
    const std::size_t base = bodies_.n_owned;
    bodies_.resize(base + (std::size_t)nb);
    bodies_.n_owned = base + (std::size_t)nb;
    for (long long j = 0; j < nb; ++j) p = bodies_.unpack(base + (std::size_t)j, kExchange, p);
    const long long nr = take<long long>(p);
    for (long long j = 0; j < nr; ++j) records.push_back(take<nbr::HistoryRecord>(p));
    const long long nbd = take<long long>(p);
    for (long long j = 0; j < nbd; ++j) bond_records.push_back(take<nbr::BondRecord>(p));
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::maybe_repartition(std::vector<nbr::HistoryRecord>& records,
                                             std::vector<nbr::BondRecord>& bond_records, bool force, bool check_now) {
  PetscFunctionBeginUser;
  // A grid partition is fixed by geometry: nothing to rebalance.
  if (size_ == 1 || opt_.domain.method == par::PartitionMethod::Grid) PetscFunctionReturn(PETSC_SUCCESS);
  ++rebuilds_since_check_;
  if (!force && !check_now && rebuilds_since_check_ < opt_.domain.check_every) PetscFunctionReturn(PETSC_SUCCESS);
  rebuilds_since_check_ = 0;
  const LogEvents& ev = log_events();
  ScopedEvent e(ev.repartition);
  // Block weights: 10 per body plus 1 per contact and 2 per bond (contacts dominate in dense beds).
  std::vector<std::int64_t> w(grid_.count(), 0), wsum(grid_.count(), 0);
  std::unordered_map<GlobalId, std::int64_t> block_by_gid;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    const std::int64_t b = block_of(i);
    w[b] += 10;
    block_by_gid[bodies_.gid[i]] = b;
  }
  const GlobalId stride = pebble_stride();
  for (const nbr::HistoryRecord& r : records) {
    auto it = block_by_gid.find(body_of_pebble(r.key.lo, stride));
    if (it != block_by_gid.end()) w[it->second] += 1;
  }
  // A bond costs about 2.3 contacts per step (docs/benchmarks.md, glued S2): weight 2.
  for (const nbr::BondRecord& r : bond_records) {
    auto it = block_by_gid.find(body_of_pebble(r.key.lo, stride));
    if (it != block_by_gid.end()) w[it->second] += 2;
  }
  PetscCallMPI(MPI_Allreduce(w.data(), wsum.data(), (int)w.size(), MPI_INT64_T, MPI_SUM, comm_));
  const double before = par::partition_imbalance(size_, wsum, block_owner_);
  if (!force && before <= opt_.domain.max_imbalance) PetscFunctionReturn(PETSC_SUCCESS);
  std::vector<int> owner_new;
  par::PartitionStats stats;
  PetscCall(par::partition_blocks(comm_, grid_, wsum, opt_.domain.method, opt_.domain.grid, owner_new, stats));
  std::vector<std::int64_t> overlap((std::size_t)size_ * size_, 0), osum(overlap.size(), 0);
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) overlap[(std::size_t)rank_ * size_ + owner_new[block_of(i)]] += 1;
  PetscCallMPI(MPI_Allreduce(overlap.data(), osum.data(), (int)osum.size(), MPI_INT64_T, MPI_SUM, comm_));
  par::relabel_parts(size_, osum, owner_new);
  long long moved = 0;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) moved += owner_new[block_of(i)] != rank_;
  long long moved_all = 0;
  PetscCallMPI(MPI_Allreduce(&moved, &moved_all, 1, MPI_LONG_LONG, MPI_SUM, comm_));
  block_owner_ = owner_new;
  stats.imbalance = par::partition_imbalance(size_, wsum, block_owner_);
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
    bodies_.q_ref[i] = bodies_.q[i];
  }
  std::vector<nbr::HistoryRecord> records;
  std::vector<nbr::BondRecord> bond_records;
  nbr::collect_records(rows(), pairs_, wall_pairs_, records);
  nbr::collect_bond_records(rows(), bonds_, bond_records);
  PetscCall(maybe_repartition(records, bond_records, true, true));
  restart_records_ = std::move(records);
  restart_bond_records_ = std::move(bond_records);
  PetscCall(rebuild(false));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/* ------------------------------------------------------------------------------------------ */
/* time step                                                                                  */

PetscErrorCode Simulation::estimate_time_step(double& dt_f1) {
  PetscFunctionBeginUser;
  const auto& law = opt_.contact;
  const BodyStore& S = rows();
  const Vec3* cen = centroids();
  // Stiffness per contact row; pebbles' sums go to their bodies below (a clump is rigid: only its
  // mass and inertia count, spec T12).
  std::vector<phys::BodyStiffness> s(S.size());
  const Periodicity* per = &grid_.periodic;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const int a = pairs_.a[k], b = pairs_.b[k];
    const double reach = S.radius[a] + S.radius[b];
    const Vec3 xb = pairs_.end_b(k, S.x[b], per);
    const double dist = (xb - S.x[a]).norm();
    if (dist >= reach) continue;
    const double delta = reach - dist;
    const Vec3 xc = S.x[a] + (S.radius[a] - 0.5 * delta) / dist * (xb - S.x[a]);
    for (int e : {a, b}) {
      const Vec3 ce = e == b ? pairs_.end_b(k, cen[e], per) : cen[e];
      const double arm = clumps_ ? (xc - ce).norm() : S.radius[e] - 0.5 * delta;
      s[e].k_tran += law.kn;
      s[e].k_rot += law.ks * arm * arm;
    }
  }
  std::vector<long long> wall_contacts(walls_.size(), 0);
  for (std::size_t k = 0; k < wall_pairs_.size(); ++k) {
    const int i = wall_pairs_.body[k];
    const phys::ClosestFeature f = walls_[wall_pairs_.wall[k]].closest(S.x[i]);
    if (f.distance >= S.radius[i]) continue;
    const double arm = clumps_ ? (S.x[i] + (0.5 * (S.radius[i] + f.distance)) * f.normal - cen[i]).norm()
                               : S.radius[i] - 0.5 * (S.radius[i] - f.distance);
    s[i].k_tran += law.kn;
    s[i].k_rot += law.ks * arm * arm;
    ++wall_contacts[wall_pairs_.wall[k]];
  }
  // Bonds (spec T12): K_n into k_tran; K_s |r_c|^2 + max(kbar_n I, kbar_s J) into k_rot, over the
  // bond points. A bonded pair is an active contact (spec §1) whose dashpot is sized by the linear
  // k_n, k_s: where the spheres do not touch, the loop above has not counted it, so it is counted
  // here once per pair (its dashpot is as stiff a mode as the contact it stands for).
  std::vector<double> wall_bond_k(walls_.size(), 0.0);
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
    const int a = bonds_.pairs.a[k], c = bonds_.pairs.b[k];
    const Vec3 xcb = bonds_.pairs.end_b(k, S.x[c], per);
    const double dist = (xcb - S.x[a]).norm();
    const double gap = dist - S.radius[a] - S.radius[c];
    if (clumps_) {
      // A pebble's lever arm reaches from its stone's centroid to the bond point.
      const Vec3 xc = S.x[a] + (S.radius[a] + 0.5 * gap) / dist * (xcb - S.x[a]);
      add_bond(a, b, (xc - cen[a]).squaredNorm(), gap < 0.0);
      add_bond(c, b, (xc - bonds_.pairs.end_b(k, cen[c], per)).squaredNorm(), gap < 0.0);
    } else {
      add_bond(a, b, std::pow(S.radius[a] + 0.5 * gap, 2), gap < 0.0);
      add_bond(c, b, std::pow(S.radius[c] + 0.5 * gap, 2), gap < 0.0);
    }
  }
  for (std::size_t k = 0; k < bonds_.walls.size(); ++k) {
    if (bonds_.walls.broken(k)) continue;
    const phys::BondState b = bonds_.walls.bond(k);
    const int i = bonds_.walls.a[k];
    const phys::ClosestFeature cf = walls_[bonds_.walls.b[k]].closest(S.x[i]);
    const double gap = cf.distance - S.radius[i];
    const double off2 = b.offset_body[0] * b.offset_body[0] + b.offset_body[1] * b.offset_body[1] + b.offset_body[2] * b.offset_body[2];
    const double arm2 = clumps_ ? (S.x[i] + (S.radius[i] + 0.5 * gap) * cf.normal - cen[i]).squaredNorm() : std::pow(S.radius[i] + 0.5 * gap, 2);
    add_bond(i, b, arm2 + off2, gap < 0.0);
    wall_bond_k[bonds_.walls.b[k]] += b.Kn() + (gap >= 0.0 && (b.flags & phys::kBondCarriesDashpot) ? law.kn : 0.0);
  }
  if (clumps_) {
    std::vector<phys::BodyStiffness> sb(bodies_.n_owned);
    for (std::size_t i = 0; i < bodies_.n_owned; ++i)
      for (std::int32_t k = pebbles_.first[i]; k < pebbles_.first[i + 1]; ++k) {
        sb[i].k_tran += s[k].k_tran;
        sb[i].k_rot += s[k].k_rot;
      }
    s.swap(sb);
  }
  double local = kInf;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    const double t = phys::body_step_estimate(bodies_.mass[i], bodies_.inertia[i].minCoeff(), s[i], law.kn, law.ks,
                                              bodies_.radius[i]);
    local = std::min(local, t);
  }
  std::vector<long long> wsum(walls_.size(), 0);
  std::vector<double> wbond(walls_.size(), 0.0);
  if (!walls_.empty()) {
    PetscCallMPI(MPI_Allreduce(wall_contacts.data(), wsum.data(), (int)walls_.size(), MPI_LONG_LONG, MPI_SUM, comm_));
    PetscCallMPI(MPI_Allreduce(wall_bond_k.data(), wbond.data(), (int)walls_.size(), MPI_DOUBLE, MPI_SUM, comm_));
  }
  for (std::size_t w = 0; w < walls_.size(); ++w)
    if (walls_[w].dynamic())
      local = std::min(local, std::sqrt(walls_[w].mass / (law.kn * std::max(1LL, wsum[w]) + wbond[w])));
  PetscCallMPI(MPI_Allreduce(&local, &dt_f1, 1, MPI_DOUBLE, MPI_MIN, comm_));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/* ------------------------------------------------------------------------------------------ */
/* glue bonds                                                                                 */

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

void Simulation::set_train_origin(double t0) {
  // The train load's time origin (TrainOptions::start): a load case counts its ramp, hold and cycles
  // from its own start, also when it restarts from a prepared bed at t > 0.
  train_origin_ = t0;
  for (Wall& w : walls_) w.train_origin = t0;
}

double Simulation::bed_volume_below(double top) const {
  // A track's bed: the trapezoid's cross-section along the section minus the sleepers (docs/track.md).
  if (opt_.track.enabled()) return track_profile(opt_, &walls_).bed_volume(top);
  const Vec3 lo = opt_.box.lo, hi = opt_.box.hi;
  return box_volume_minus_sleeper(lo, Vec3(hi.x(), hi.y(), std::max(lo.z(), top)));
}

std::vector<Eigen::AlignedBox3d> Simulation::sleeper_bounds() const {
  std::vector<Eigen::AlignedBox3d> boxes;
  for (const Wall& w : walls_) {
    if (w.shape != phys::WallShape::Box) continue;
    const Vec3 e = w.q.toRotationMatrix().cwiseAbs() * w.half;  // half extents of the rotated box's bounds
    boxes.emplace_back(w.x - e, w.x + e);
  }
  return boxes;
}

double Simulation::box_volume_minus_sleeper(const Vec3& lo, const Vec3& hi) const {
  const Eigen::AlignedBox3d region(lo, hi);
  double v = (hi - lo).cwiseMax(0.0).prod();
  for (const Eigen::AlignedBox3d& b : sleeper_bounds())
    if (region.intersects(b)) v -= region.intersection(b).volume();
  return std::max(0.0, v);
}

PetscErrorCode Simulation::bed_report(BedReport& r, bool interior) {
  PetscFunctionBeginUser;
  EnergyStored e;
  PetscCall(stored_energy(e));
  r = BedReport{};
  r.kinetic = e.kinetic;
  const Vec3 g = opt_.time.gravity, lo = opt_.box.lo, hi = opt_.box.hi;
  // Exact sums: the rest test and the interior window (its inset) must not depend on the rank count.
  Fixed128 loc[3] = {0, 0, 0};  // potential, solid volume, radius sum
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    loc[0] += to_fixed(-bodies_.mass[i] * g.dot(bodies_.x[i] - lo), kReportFixedScale);
    if (clumps_ && bodies_.shape[i] >= 0)
      loc[1] += to_fixed(shapes_[(std::size_t)bodies_.shape[i]].volume * std::pow(bodies_.scale[i], 3), kReportFixedScale);
    else
      loc[1] += to_fixed(4.0 / 3.0 * M_PI * std::pow(bodies_.radius[i], 3), kReportFixedScale);
    loc[2] += to_fixed(bodies_.radius[i], kReportFixedScale);
  }
  double glob[3];
  PetscCallMPI(allreduce_exact(comm_, loc, 3, kReportFixedScale, glob));
  r.potential = glob[0];
  r.solid_volume = glob[1];
  // The surface: columns of edge 2 x mean radius over the footprint, the highest top in each, averaged
  // over the columns that hold any stone (a single stone sticking out does not lift it).
  const double cell = n_global_ > 0 ? std::max(1e-6, 2.0 * glob[2] / (double)n_global_) : 1.0;
  const int nx = std::max(1, (int)std::floor((hi.x() - lo.x()) / cell)), ny = std::max(1, (int)std::floor((hi.y() - lo.y()) / cell));
  std::vector<double> top((std::size_t)nx * ny, -kInf);
  const BodyStore& S = rows();
  for (std::size_t k = 0; k < S.n_owned; ++k) {
    const int cx = std::min(nx - 1, std::max(0, (int)std::floor((S.x[k].x() - lo.x()) / (hi.x() - lo.x()) * nx)));
    const int cy = std::min(ny - 1, std::max(0, (int)std::floor((S.x[k].y() - lo.y()) / (hi.y() - lo.y()) * ny)));
    double& t = top[(std::size_t)cy * nx + cx];
    t = std::max(t, S.x[k].z() + S.radius[k]);
  }
  PetscCallMPI(MPI_Allreduce(MPI_IN_PLACE, top.data(), (int)top.size(), MPI_DOUBLE, MPI_MAX, comm_));
  // Columns under the sleeper hold the ballast below it, not the bed surface: they are left out (the
  // bulk volume below subtracts the sleeper instead).
  const std::vector<Eigen::AlignedBox3d> sleeper = sleeper_bounds();
  r.sleeper_bottom = kNaN;
  for (const Eigen::AlignedBox3d& b : sleeper)
    r.sleeper_bottom = std::isnan(r.sleeper_bottom) ? b.min().z() : std::min(r.sleeper_bottom, b.min().z());
  double sum = 0.0;
  long long filled = 0;
  for (int cy = 0; cy < ny; ++cy)
    for (int cx = 0; cx < nx; ++cx) {
      const double t = top[(std::size_t)cy * nx + cx];
      if (!(t > -kInf)) continue;
      const double px = lo.x() + (cx + 0.5) * (hi.x() - lo.x()) / nx, py = lo.y() + (cy + 0.5) * (hi.y() - lo.y()) / ny;
      bool covered = false;
      for (const Eigen::AlignedBox3d& b : sleeper)
        covered = covered || (px > b.min().x() && px < b.max().x() && py > b.min().y() && py < b.max().y());
      if (covered) continue;
      sum += t;
      ++filled;
    }
  r.surface = filled ? sum / (double)filled : lo.z();
  r.bulk_volume = bed_volume_below(r.surface);
  r.porosity = r.bulk_volume > 0.0 ? 1.0 - r.solid_volume / r.bulk_volume : 0.0;
  // Interior window: one mean stone size in from the side walls, the floor, the surface and the
  // sleeper's faces.
  r.window_inset = n_global_ > 0 ? 2.0 * glob[2] / (double)n_global_ : 0.0;
  if (!interior || !(r.window_inset > 0.0)) PetscFunctionReturn(PETSC_SUCCESS);
  const double h = r.window_inset / 20.0;
  const Vec3 wlo(lo.x() + r.window_inset, lo.y() + r.window_inset, lo.z() + r.window_inset);
  const Vec3 span = Vec3(hi.x() - r.window_inset, hi.y() - r.window_inset, r.surface - r.window_inset) - wlo;
  if (span.minCoeff() <= 0.0) PetscFunctionReturn(PETSC_SUCCESS);
  std::array<long long, 3> n;
  for (int d = 0; d < 3; ++d) n[d] = (long long)std::floor(span[d] / h);
  // The sleeper grown by the inset, as ranges of grid points strictly inside it.
  struct PointRange {
    std::array<long long, 3> a, b;
    bool contains(long long ix, long long iy, long long iz) const {
      return ix >= a[0] && ix <= b[0] && iy >= a[1] && iy <= b[1] && iz >= a[2] && iz <= b[2];
    }
  };
  std::vector<PointRange> out;
  for (const Eigen::AlignedBox3d& s : sleeper) {
    PointRange q;
    for (int d = 0; d < 3; ++d) {
      q.a[d] = (long long)std::floor((s.min()[d] - r.window_inset - wlo[d]) / h - 0.5) + 1;
      q.b[d] = (long long)std::ceil((s.max()[d] + r.window_inset - wlo[d]) / h - 0.5) - 1;
    }
    out.push_back(q);
  }
  // Inside the first `k` ranges.
  auto excluded = [&out](long long ix, long long iy, long long iz, std::size_t k) {
    for (std::size_t i = 0; i < k; ++i)
      if (out[i].contains(ix, iy, iz)) return true;
    return false;
  };
  // Window volume: the grid points left outside the grown sleeper (every rank counts the same).
  long long points = n[0] * n[1] * n[2];
  for (std::size_t j = 0; j < out.size(); ++j) {
    std::array<long long, 3> a, b;
    for (int d = 0; d < 3; ++d) a[d] = std::max(0LL, out[j].a[d]), b[d] = std::min(n[d] - 1, out[j].b[d]);
    for (long long iz = a[2]; iz <= b[2]; ++iz)
      for (long long iy = a[1]; iy <= b[1]; ++iy)
        for (long long ix = a[0]; ix <= b[0]; ++ix)
          if (!excluded(ix, iy, iz, j)) --points;  // not counted by an earlier box already
  }
  long long solid = 0;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    const std::size_t r0 = clumps_ ? (std::size_t)pebbles_.first[i] : i, r1 = clumps_ ? (std::size_t)pebbles_.first[i + 1] : i + 1;
    std::array<long long, 3> a, b;  // grid points of the stone's bounding box, clipped to the window
    bool empty = false;
    for (int d = 0; d < 3; ++d) {
      double mn = kInf, mx = -kInf;
      for (std::size_t k = r0; k < r1; ++k) {
        mn = std::min(mn, S.x[k][d] - S.radius[k]);
        mx = std::max(mx, S.x[k][d] + S.radius[k]);
      }
      a[d] = std::max(0LL, (long long)std::ceil((mn - wlo[d]) / h - 0.5));
      b[d] = std::min(n[d] - 1, (long long)std::floor((mx - wlo[d]) / h - 0.5));
      empty = empty || a[d] > b[d];
    }
    if (empty) continue;
    for (long long iz = a[2]; iz <= b[2]; ++iz)
      for (long long iy = a[1]; iy <= b[1]; ++iy)
        for (long long ix = a[0]; ix <= b[0]; ++ix) {
          if (excluded(ix, iy, iz, out.size())) continue;
          const Vec3 p = wlo + h * Vec3(ix + 0.5, iy + 0.5, iz + 0.5);
          for (std::size_t k = r0; k < r1; ++k)
            if ((p - S.x[k]).squaredNorm() < S.radius[k] * S.radius[k]) {
              ++solid;
              break;
            }
        }
  }
  long long solid_all = 0;
  PetscCallMPI(MPI_Allreduce(&solid, &solid_all, 1, MPI_LONG_LONG, MPI_SUM, comm_));
  r.window_solid = (double)solid_all * h * h * h;
  r.window_volume = (double)points * h * h * h;
  r.window_porosity = r.window_volume > 0.0 ? 1.0 - r.window_solid / r.window_volume : 0.0;
  PetscFunctionReturn(PETSC_SUCCESS);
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
    if (clumps_ && bodies_.shape[i] >= 0)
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
  const double* particle_radius = clumps_ ? pebbles_.particle_radius.data() : nullptr;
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
  if (clumps_) {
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

/* ------------------------------------------------------------------------------------------ */
/* one step                                                                                   */

void Simulation::kick_walls(double half_dt) {
  for (Wall& w : walls_) {
    if (!w.dynamic()) continue;
    const Vec3 f = w.force + w.applied_force(time_);
    for (int d = 0; d < 3; ++d) {
      if (w.free[d]) w.v[d] += half_dt * f[d] / w.mass;
      if (w.free[3 + d]) w.w[d] += half_dt * w.torque[d] / w.inertia[d];
    }
  }
}

template <bool kClumps>
double Simulation::kick_drift(double kick_dt) {
  // One pass over the owned bodies: first half kick, drift, orientation, energy of body forces,
  // fault checks, the displacement for the rebuild decision, and the reset of the force to gravity
  // (memory traffic, not arithmetic, bounds this loop).
  const std::size_t n = bodies_.n_owned;
  // kick_dt = the pending half kick of the last step + half of this one (leapfrog form of velocity
  // Verlet: one pass over the bodies per step instead of two).
  const double dt = dt_, half_dt = kick_dt;
  // Gravity of this step's kick (its forces were reset to it), and of the next force evaluation;
  // their mean works on the step's displacement. Equal unless the box is shaken.
  const Vec3 g = opt_.time.gravity_at(time_), g_next = opt_.time.gravity_at(time_ + dt), g_work = 0.5 * (g + g_next);
  const bool track = opt_.energy.track;
  const bool damped = opt_.time.local_damping > 0.0;
  double body_work = 0.0, local_damp = 0.0, boundary = 0.0, disp2 = 0.0;
  Vec3* __restrict xs = bodies_.x.data();
  Vec3* __restrict vs = bodies_.v.data();
  Vec3* __restrict ws = bodies_.w.data();
  Vec3* __restrict fs = bodies_.force.data();
  Vec3* __restrict ts = bodies_.torque.data();
  Quat* __restrict qs = bodies_.q.data();
  const Vec3* __restrict xr = bodies_.x_ref.data();
  const Vec3* __restrict fd = bodies_.force_damp.data();
  const double* __restrict ms = bodies_.mass.data();
  const double* __restrict im = bodies_.inv_mass.data();
  const double* __restrict ii = bodies_.inv_inertia.data();
  const std::int64_t* __restrict shape = bodies_.shape.data();
  Vec3* __restrict am = bodies_.angmom.data();
  const Vec3* __restrict inertia = bodies_.inertia.data();
  // Along a periodic axis a body may overshoot the period until the next rebuild wraps it (by less
  // than skin / 2); a whole period is the bound, which still stops NaN and runaway bodies.
  const Vec3 lo = grid_.lo - grid_.periodic.length, hi = grid_.hi + grid_.periodic.length;
  long long bad = -1;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 v = vs[i] + (half_dt * im[i]) * fs[i];
    vs[i] = v;
    const Vec3 dx = dt * v;
    const Vec3 x = xs[i] + dx;
    xs[i] = x;
    Vec3 w;
    if (kClumps && shape[i] >= 0) {
      // An asymmetric body: kick the world angular momentum, then the torque-free rotation of the
      // step (implicit midpoint + Cayley, physics/rigid_rotation.hpp) gives the spin it used.
      const Vec3 L = ii[i] == 0.0 ? Vec3::Zero() : Vec3(am[i] + half_dt * ts[i]);
      am[i] = L;
      w = phys::rotate_free(qs[i], L, inertia[i], dt);
      ws[i] = w;
    } else {
      w = ws[i] + (half_dt * ii[i]) * ts[i];
      ws[i] = w;
      if (w.x() != 0.0 || w.y() != 0.0 || w.z() != 0.0) {
        // First-order quaternion update, dq/dt = w q / 2, renormalised: a sphere's orientation
        // feeds back only into the offsets of BS-N sub-bonds (a small rotation per step), so no
        // trigonometry is spent on it.
        Quat& q = qs[i];
        const double h = 0.5 * dt;
        const Quat dq = Quat(0.0, h * w.x(), h * w.y(), h * w.z()) * q;
        q.coeffs() += dq.coeffs();
        q.normalize();
      }
    }
    if (track) {
      body_work += ms[i] * g_work.dot(dx);
      if (damped) local_damp -= 0.5 * fd[i].dot(dx);
    }
    const double d2 = (x - xr[i]).squaredNorm();
    disp2 = d2 > disp2 ? d2 : disp2;
    fs[i] = ms[i] * g_next;
    ts[i] = Vec3::Zero();
    // NaN fails every comparison, so this one test catches non-finite states and lost bodies.
    if (!(x.x() >= lo.x() && x.x() <= hi.x() && x.y() >= lo.y() && x.y() <= hi.y() && x.z() >= lo.z() && x.z() <= hi.z() &&
          w.squaredNorm() < 1e300))
      bad = (long long)i;
  }
  if (bad >= 0) {
    const Vec3 x = xs[bad];
    const bool finite = std::isfinite(x.squaredNorm()) && std::isfinite(ws[bad].squaredNorm());
    if (!finite)
      DEM_ABORT("body %lld has a non-finite state at step %lld (x = %g %g %g): the run is unstable (time step %g s)",
                (long long)bodies_.gid[bad], step_ + 1, x.x(), x.y(), x.z(), dt);
    DEM_ABORT("body %lld left the domain at step %lld: x = (%g %g %g), domain [%g %g %g] - [%g %g %g]",
              (long long)bodies_.gid[bad], step_ + 1, x.x(), x.y(), x.z(), lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
  }
  kick_walls(half_dt);
  for (Wall& w : walls_) {
    const Vec3 dx = dt * w.v;
    if (dx.squaredNorm() == 0.0 && w.w.squaredNorm() == 0.0) continue;
    w.x += dx;
    const Vec3 dth = dt * w.w;
    const double angle = dth.norm();
    if (angle > 0.0) w.q = (Quat(Eigen::AngleAxisd(angle, dth / angle)) * w.q).normalized();
    if (track && rank_ == 0) {
      // Walls are replicated: rank 0 books their work once.
      if (w.dynamic()) body_work += 0.5 * w.applied_force(time_).dot(dx);
      else boundary -= 0.5 * w.force.dot(dx);
    }
    wall_dx_[&w - walls_.data()] = dx;
  }
  time_ += dt;
  // With clumps the rebuild watches the pebbles, rotation included.
  if (kClumps) disp2 = pebbles_.update(bodies_, 0, n);
  acc_.body_work += acc_mask_[0] * body_work;
  acc_.boundary_work += acc_mask_[1] * boundary;
  acc_.local_damping += acc_mask_[4] * local_damp;
  return disp2;
}

namespace {
/// Ask for body j's rows that the pair and bond loops read (x, v, w) and add to (force, torque):
/// end b of an entry some entries ahead (its rows are scattered, end a's follow the list order).
__attribute__((always_inline)) inline void prefetch_body_rows(const Vec3* x, const Vec3* v, const Vec3* w, Vec3* f, Vec3* t,
                                                              std::size_t j) {
  __builtin_prefetch(&x[j]);
  __builtin_prefetch(&v[j]);
  __builtin_prefetch(&w[j]);
  __builtin_prefetch(&f[j], 1);
  __builtin_prefetch(&t[j], 1);
}

/// Whether a law variant's lever arms reach from the body centroids (the lanes then gather them).
template <class Variant>
constexpr bool lever_arms_from_centroids() {
  if constexpr (std::is_same_v<Variant, phys::RuntimeVariant>) return true;
  else return Variant::arm(phys::ContactLaw{}) == phys::TorqueArm::ContactPoint;
}
}  // namespace

template <bool kTrack, class Variant>
void Simulation::pair_forces(double* inc) {
  BodyStore& S = rows();
  const Vec3* c = centroids();
  // A local copy: the compiler may keep the law's constants in registers across the stores below.
  const phys::ContactLaw law = opt_.contact;
  const std::size_t np = pairs_.size();
  const std::size_t no = S.n_owned;
  const double dt = dt_;
  const std::int32_t* pa = pairs_.a.data();
  const std::int32_t* pb = pairs_.b.data();
  phys::ContactHistory* hist = pairs_.hist.data();
  const double* meff = pairs_.meff.data();
  const std::int8_t* img = pairs_.image.data();
  const Vec3* x = S.x.data();
  const Vec3* v = S.v.data();
  const Vec3* w = S.w.data();
  const double* r = S.radius.data();
  const double* m = S.mass.data();
  Vec3* f = S.force.data();
  Vec3* t = S.torque.data();
  double slip = 0.0, dash = 0.0, rel = 0.0;
  // The compile-time laws evaluate touching pairs kContactLanes at a time (physics/contact_batch.hpp):
  // gathered into lanes in pair order, scattered in pair order. Any other law combination runs the
  // scalar kernel one pair at a time.
  constexpr bool kInLanes = !std::is_same_v<Variant, phys::RuntimeVariant>;
  constexpr bool kCentroidArms = lever_arms_from_centroids<Variant>();
  const double inv_ks = 1.0 / law.ks;
  const bool centroids_are_centres = !clumps_;  // a sphere body's centroid is its centre: not gathered
  phys::ContactLanes L{};  // zeroed once: rows never gathered (a sphere's centroid) are copied by the padding
  std::size_t lane_pair[phys::kContactLanes];
  int lanes = 0;
  auto gather = [&](int l, int a, int b, const Vec3& d, double dist2, const Vec3& cb, const phys::ContactHistory& h)
      __attribute__((always_inline)) {
    for (int k = 0; k < 3; ++k) {
      L.d[k][l] = d[k];
      L.xa[k][l] = x[a][k];
      if (kCentroidArms) {
        if (!centroids_are_centres) L.ca[k][l] = c[a][k];
        L.cb[k][l] = cb[k];
      }
      L.va[k][l] = v[a][k];
      L.vb[k][l] = v[b][k];
      L.wa[k][l] = w[a][k];
      L.wb[k][l] = w[b][k];
      L.shear[k][l] = h.shear[k];
      L.n_old[k][l] = h.normal_old[k];
      if (kTrack) L.damp[k][l] = h.damp_force[k];
    }
    L.dist2[l] = dist2;
    L.ra[l] = r[a];
    L.rb[l] = r[b];
    L.active[l] = h.active ? 1.0 : 0.0;
  };
  auto flush = [&]() __attribute__((always_inline)) {
    phys::lanes::pad_from_first(L, lanes);
    phys::step_contact_lanes<kTrack, Variant>(L, law, dt, inv_ks, centroids_are_centres);
    for (int l = 0; l < lanes; ++l) {
      const std::size_t k = lane_pair[l];
      const int a = pa[k], b = pb[k];
      phys::ContactHistory& h = hist[k];
      const Vec3 F(L.force[0][l], L.force[1][l], L.force[2][l]);
      f[b] += F;
      f[a] -= F;
      t[a] += Vec3(L.torque_a[0][l], L.torque_a[1][l], L.torque_a[2][l]);
      t[b] += Vec3(L.torque_b[0][l], L.torque_b[1][l], L.torque_b[2][l]);
      for (int d = 0; d < 3; ++d) {
        h.shear[d] = L.shear[d][l];
        h.normal_old[d] = L.n_old[d][l];
      }
      h.fn = L.fn[l];
      h.active = 1;
      if (kTrack) {
        for (int d = 0; d < 3; ++d) h.damp_force[d] = L.damp[d][l];
        h.slip_energy += L.d_slip[l];
        h.dashpot_energy += L.d_dashpot[l];
        if ((std::size_t)a < no) {
          slip += L.d_slip[l];
          dash += L.d_dashpot[l];
        }
      }
    }
    lanes = 0;
  };
  constexpr std::size_t kPrefetchHistory = 16, kPrefetchBodies = 8;  // pairs ahead
  for (std::size_t k = 0; k < np; ++k) {
    // The histories stream from memory and end b's rows are scattered: ask for them ahead.
    if (k + kPrefetchHistory < np) __builtin_prefetch(&hist[k + kPrefetchHistory], 1);
    if (k + kPrefetchBodies < np) prefetch_body_rows(x, v, w, f, t, (std::size_t)pb[k + kPrefetchBodies]);
    const int a = pa[k], b = pb[k];
    // Across a periodic face end b is its image (core/periodic.hpp): the same bits on every rank.
    Vec3 xb = x[b], cb = c[b];
    apply_image(grid_.periodic, img[k], xb, cb);
    const Vec3 d = xb - x[a];
    const double reach = r[a] + r[b];
    const double dist2 = d.squaredNorm();
    phys::ContactHistory& h = hist[k];
    if (dist2 >= reach * reach) {
      if (h.active) {
        const phys::ContactEnd ea{x[a], c[a], v[a], w[a], r[a], m[a]};
        const phys::ContactEnd eb{xb, cb, v[b], w[b], r[b], m[b]};
        double tail = 0.0;
        const double e = phys::open_contact(law, h, phys::opening_velocity(ea, eb, h), dt, tail);
        if (kTrack && (std::size_t)a < no) {
          rel += e;
          dash += tail;
        }
      }
      continue;
    }
    if constexpr (kInLanes) {
      lane_pair[lanes] = k;
      L.meff[lanes] = meff[k];
      gather(lanes++, a, b, d, dist2, cb, h);
      if (lanes == phys::kContactLanes) flush();
      continue;
    }
    const double dist = std::sqrt(dist2);
    const phys::ContactEnd ea{x[a], c[a], v[a], w[a], r[a], m[a]};
    const phys::ContactEnd eb{xb, cb, v[b], w[b], r[b], m[b]};
    const phys::ContactResult res = phys::evaluate_touching<kTrack, Variant>(law, ea, eb, d * (1.0 / dist), reach - dist, meff[k], dt, h);
    f[b] += res.force_on_b;
    f[a] -= res.force_on_b;
    t[a] += res.torque_on_a;
    t[b] += res.torque_on_b;
    if (kTrack && (std::size_t)a < no) {
      slip += res.d_slip;
      dash += res.d_dashpot;
    }
  }
  if (kInLanes && lanes > 0) flush();
  inc[0] += slip;
  inc[1] += dash;
  inc[2] += rel;
}

template <bool kTrack>
void Simulation::wall_forces(double* inc, std::vector<FixedVec3>& wf, std::vector<FixedVec3>& wt) {
  BodyStore& S = rows();
  const Vec3* c = centroids();
  const phys::ContactLaw& law = opt_.contact;
  // Energy of sleeper contacts also goes into its face bins (output only; -1: nothing to bin).
  const int sleeper = kTrack ? sleeper_faces_.wall() : -1;
  double slip = 0.0, dash = 0.0, rel = 0.0;
  for (std::size_t k = 0; k < wall_pairs_.size(); ++k) {
    const int i = wall_pairs_.body[k];
    const Wall& wall = walls_[wall_pairs_.wall[k]];
    phys::ContactHistory& h = wall_pairs_.hist[k];
    const phys::ClosestFeature cf = wall.closest(S.x[i]);
    const double overlap = S.radius[i] - cf.distance;
    const phys::ContactEnd ea{S.x[i], c[i], S.v[i], S.w[i], S.radius[i], S.mass[i]};
    const phys::ContactEnd eb{cf.point, wall.x, wall.v, wall.w, 0.0, wall.dynamic() ? wall.mass : kInf};
    if (overlap <= 0.0) {
      if (h.active) {
        double tail = 0.0;
        rel += phys::open_contact(law, h, phys::opening_velocity(ea, eb, h), dt_, tail);
        dash += tail;
        if (wall_pairs_.wall[k] == sleeper) sleeper_faces_.add(wall, cf.face, cf.point, 0.0, tail);
      }
      continue;
    }
    const phys::ContactResult res =
        phys::evaluate_touching<kTrack, phys::RuntimeVariant>(law, ea, eb, cf.normal, overlap, phys::effective_mass(ea.mass, eb.mass), dt_, h);
    S.force[i] -= res.force_on_b;
    S.torque[i] += res.torque_on_a;
    wf[wall_pairs_.wall[k]].add(res.force_on_b);
    wt[wall_pairs_.wall[k]].add(res.torque_on_b);
    slip += res.d_slip;
    dash += res.d_dashpot;
    if (wall_pairs_.wall[k] == sleeper) sleeper_faces_.add(wall, cf.face, res.point, res.d_slip, res.d_dashpot);
  }
  inc[0] += slip;
  inc[1] += dash;
  inc[2] += rel;
}

template <bool kTrack>
void Simulation::bond_forces(double* inc, std::vector<FixedVec3>& wf, std::vector<FixedVec3>& wt) {
  BodyStore& S = rows();
  const Vec3* __restrict c = centroids();
  const phys::ContactLaw law = opt_.contact;
  const phys::BondStrength strength = opt_.bond.strength;
  const bool breakable = strength.breakable();
  const std::size_t no = S.n_owned;
  const double dt = dt_;
  // Restrict: bond states, body fields and sums never alias, so the compiler may keep values in
  // registers across the stores.
  const Vec3* __restrict x = S.x.data();
  const Vec3* __restrict v = S.v.data();
  const Vec3* __restrict w = S.w.data();
  const Quat* __restrict q = S.q.data();
  const double* __restrict r = S.radius.data();
  Vec3* __restrict f = S.force.data();
  Vec3* __restrict t = S.torque.data();
  double dash = 0.0, brk = 0.0;
  long long broken = 0;
  // The pair dashpot stays on while bonded (spec A14). While the spheres touch the pair loop applies
  // it; otherwise the entry that carries it (the centre of a BS-N group) does, here. Its energy is
  // booked as in the contact law (half with this step's velocity, half with the next one's).
  // A flag (kBondDashpotPending) says whether damp_force holds a force whose second half is unbooked.
  auto dashpot = [&](phys::BondState& s, const Vec3& n, const Vec3& v_rel, double mc, bool touching, Vec3& force) {
    double booked = 0.0;
    if (touching || s.broken() || !(s.flags & phys::kBondCarriesDashpot)) {
      if (kTrack && (s.flags & phys::kBondDashpotPending)) {
        const Vec3 fd_old(s.damp_force[0], s.damp_force[1], s.damp_force[2]);
        booked = -0.5 * dt * fd_old.dot(v_rel);
        s.damp_force[0] = s.damp_force[1] = s.damp_force[2] = 0.0;
        s.dashpot_energy += booked;
        s.flags &= ~phys::kBondDashpotPending;
      }
      return booked;
    }
    const Vec3 fd_old(s.damp_force[0], s.damp_force[1], s.damp_force[2]);
    double cn, cs;
    if (law.dashpot == phys::DashpotForm::Ratio) {
      cn = 2.0 * law.beta_n * std::sqrt(mc * law.kn);
      cs = 2.0 * law.beta_s * std::sqrt(mc * law.ks);
    } else {
      cn = mc * law.gamma_n;
      cs = mc * law.gamma_s;
    }
    const double vn = v_rel.dot(n);
    const Vec3 vt = v_rel - vn * n;
    const Vec3 fd = -cn * vn * n - cs * vt;
    force += fd;
    if (kTrack) {
      booked = 0.5 * dt * ((cn * vn * vn + cs * vt.squaredNorm()) - fd_old.dot(v_rel));
      for (int d = 0; d < 3; ++d) s.damp_force[d] = fd[d];
      s.dashpot_energy += booked;
      s.flags |= phys::kBondDashpotPending;
    }
    return booked;
  };
  // A bond that fails at this step applies no force now. Its strain energy before the step's
  // increment was paid for in full; the increment only half (the force that would have paid the
  // other half is never applied): book the mean of the two, which keeps the balance second order.
  auto maybe_break = [&](phys::BondState& s, phys::BondLoad& load, double e_before) {
    if (!breakable || phys::bond_failure(s, strength) == phys::BondFailure::None) return 0.0;
    load.force_on_b = load.moment_on_b = Vec3::Zero();
    return 0.5 * (e_before + phys::break_bond(s));
  };

  // Sphere-sphere bonds, a block of kBondLanes consecutive bonds at a time (physics/bond_batch.hpp):
  // gather the ends into lanes, advance the block's hot state in place in SIMD registers, then
  // scatter in bond order, so every body sums its contributions in the same order as one bond at a
  // time would. A block with a broken bond advances a copy of its active lanes instead (a broken
  // bond's state must stay as break_bond left it).
  nbr::BondList& bp = bonds_.pairs;
  std::uint32_t* __restrict flags = bp.flags();
  const phys::BondState* __restrict records = bp.records();  // read only to test a breakable bond
  phys::BondHotLanes* __restrict blocks = bp.hot_blocks();
  const std::int32_t* __restrict ia = bp.a.data();
  const std::int32_t* __restrict ib = bp.b.data();
  const double* __restrict meff = bp.meff.data();
  const std::int8_t* __restrict img = bp.image.data();
  const std::size_t nb = bp.size();
  const phys::DashpotCoefficients dashpot_coeffs(law);
  const bool centroids_are_centres = !clumps_;  // a sphere body's centroid is its centre: not gathered
  constexpr int kLanes = phys::kBondLanes;
  constexpr std::size_t kPrefetchBodies = 16, kPrefetchBlocks = 3;  // bonds, blocks ahead
  phys::BondLanes L{};  // zeroed once: rows never gathered (a sphere's centroid) are copied by the padding
  phys::BondHotLanes compact{};  // the active lanes of a block with a broken bond
  std::size_t lane_bond[kLanes];
  double lane_energy_before[kLanes] = {};
  // Bond k, whole, from its record and lane l of the state st it is being advanced in.
  auto whole_bond = [&](std::size_t k, const phys::BondHotLanes& st, int l) {
    phys::BondState s = records[k];
    st.store_advanced(l, s);
    s.flags = flags[k];
    return s;
  };
  auto gather = [&](int l, std::size_t k, const phys::BondHotLanes& st) __attribute__((always_inline)) {
    const int a = ia[k], b = ib[k];
    // Across a periodic face end b is its image (core/periodic.hpp): the same bits on every rank.
    Vec3 xb = x[b], cb = c[b];
    apply_image(grid_.periodic, img[k], xb, cb);
    for (int d = 0; d < 3; ++d) {
      L.xa[d][l] = x[a][d];
      L.xb[d][l] = xb[d];
      if (!centroids_are_centres) {
        L.ca[d][l] = c[a][d];
        L.cb[d][l] = cb[d];
      }
      L.va[d][l] = v[a][d];
      L.vb[d][l] = v[b][d];
      L.wa[d][l] = w[a][d];
      L.wb[d][l] = w[b][d];
    }
    L.ra[l] = r[a];
    L.rb[l] = r[b];
    L.meff[l] = meff[k];
    L.carries[l] = (flags[k] & phys::kBondCarriesDashpot) ? 1.0 : 0.0;
    if (breakable) lane_energy_before[l] = phys::bond_strain_energy(whole_bond(k, st, l));
  };
  auto scatter = [&](int l, phys::BondHotLanes& st) __attribute__((always_inline)) {
    const std::size_t k = lane_bond[l];
    const int a = ia[k], b = ib[k];
    Vec3 F(L.force[0][l], L.force[1][l], L.force[2][l]);
    Vec3 ta(L.torque_a[0][l], L.torque_a[1][l], L.torque_a[2][l]);
    Vec3 tb(L.torque_b[0][l], L.torque_b[1][l], L.torque_b[2][l]);
    double released = 0.0;
    // A bond that fails at this step applies no force now, its carried dashpot included (see
    // maybe_break).
    if (breakable) {
      phys::BondState s = whole_bond(k, st, l);
      if (phys::bond_failure(s, strength) != phys::BondFailure::None) {
        released = 0.5 * (lane_energy_before[l] + phys::break_bond(s));
        st.load_advanced(l, s);
        flags[k] = s.flags;
        F = ta = tb = Vec3::Zero();
      }
    }
    std::uint32_t& fl = flags[k];
    const bool is_broken = (fl & phys::kBondBroken) != 0;
    double booked = 0.0;
    if (kTrack) {
      const Vec3 v_rel(L.v_rel[0][l], L.v_rel[1][l], L.v_rel[2][l]);
      if (!is_broken && L.carries[l] != 0.0 && L.touching[l] == 0.0) {
        const Vec3 fd_old(st.damp_force[0][l], st.damp_force[1][l], st.damp_force[2][l]);
        booked = 0.5 * dt * (L.damp_power[l] - fd_old.dot(v_rel));
        for (int d = 0; d < 3; ++d) st.damp_force[d][l] = L.damp[d][l];
        st.dashpot_energy[l] += booked;
        fl |= phys::kBondDashpotPending;
      } else if (fl & phys::kBondDashpotPending) {
        const Vec3 fd_old(st.damp_force[0][l], st.damp_force[1][l], st.damp_force[2][l]);
        booked = -0.5 * dt * fd_old.dot(v_rel);
        st.damp_force[0][l] = st.damp_force[1][l] = st.damp_force[2][l] = 0.0;
        st.dashpot_energy[l] += booked;
        fl &= ~phys::kBondDashpotPending;
      }
    }
    f[b] += F;
    f[a] -= F;
    t[a] -= ta;
    t[b] += tb;
    if ((std::size_t)a < no) {
      if (kTrack) {
        dash += booked;
        brk += released;
      }
      broken += is_broken;
    }
  };
  for (std::size_t k0 = 0; k0 < nb; k0 += kLanes) {
    phys::BondHotLanes& block = blocks[k0 / kLanes];
    const std::size_t k1 = std::min(nb, k0 + kLanes);
    if (k0 / kLanes + kPrefetchBlocks < bp.blocks()) {  // several streams at once: ask for the states ahead
      const char* p = (const char*)&blocks[k0 / kLanes + kPrefetchBlocks];
      for (std::size_t line = 0; line < sizeof(phys::BondHotLanes); line += 64) __builtin_prefetch(p + line, 1);
    }
    int lanes = 0;
    for (std::size_t k = k0; k < k1; ++k) {
      // End b's rows are scattered: ask for them ahead (the blocks and flags stream in order).
      if (k + kPrefetchBodies < nb) {
        prefetch_body_rows(x, v, w, f, t, (std::size_t)ib[k + kPrefetchBodies]);
      }
      if (!(flags[k] & phys::kBondBroken)) lane_bond[lanes++] = k;
    }
    if (lanes == 0) continue;
    const bool in_place = lanes == (int)(k1 - k0);  // no broken bond in the block
    phys::BondHotLanes& st = in_place ? block : compact;
    if (!in_place) {
      for (int l = 0; l < lanes; ++l) phys::lanes::copy_lane(compact, l, block, (int)(lane_bond[l] - k0));
      phys::lanes::pad_from_first(compact, lanes);
    }
    for (int l = 0; l < lanes; ++l) gather(l, lane_bond[l], st);
    phys::lanes::pad_from_first(L, lanes);
    phys::step_bond_lanes(L, st, dt, dashpot_coeffs, centroids_are_centres);
    for (int l = 0; l < lanes; ++l) scatter(l, st);
    if (!in_place)
      for (int l = 0; l < lanes; ++l) phys::lanes::copy_lane(block, (int)(lane_bond[l] - k0), compact, l);
  }

  nbr::BondList& bw = bonds_.walls;
  // The sub-bonds of a BS-N group are consecutive entries with one sphere and one wall: they share
  // its closest feature, found once per group.
  phys::ClosestFeature cf{};
  int cf_body = -1, cf_wall = -1;
  const int sleeper = kTrack ? sleeper_faces_.wall() : -1;  // its bonds' dashpot energy is binned by face too
  for (std::size_t k = 0; k < bw.size(); ++k) {
    if (bw.broken(k)) continue;
    phys::BondState s = bw.bond(k);  // advanced whole here (wall bonds are few), stored back below
    const int i = bw.a[k];
    const Wall& wall = walls_[bw.b[k]];
    if (i != cf_body || bw.b[k] != cf_wall) {
      cf = wall.closest(x[i]);
      cf_body = i;
      cf_wall = bw.b[k];
    }
    const Vec3& n = cf.normal;
    const Vec3 xc = x[i] + (r[i] + 0.5 * (cf.distance - r[i])) * n;
    // A sub-bond's offset is fixed in the stone's frame and kept in the contact plane.
    Vec3 off = q[i] * Vec3(s.offset_body[0], s.offset_body[1], s.offset_body[2]);
    off -= off.dot(n) * n;
    const Vec3 xk = xc + off;
    const Vec3 arm_a = xk - c[i], arm_b = xk - wall.x;
    const Vec3 v_rel = (wall.v + wall.w.cross(arm_b)) - (v[i] + w[i].cross(arm_a));
    const phys::FrameRotation rot(Vec3(s.normal_old[0], s.normal_old[1], s.normal_old[2]), n,
                                  (0.5 * dt * (w[i] + wall.w).dot(n)) * n);
    const double e_before = breakable ? phys::bond_strain_energy(s) : 0.0;
    phys::BondLoad load = phys::update_bond(s, rot, n, v_rel * dt, (wall.w - w[i]) * dt);
    const double released = maybe_break(s, load, e_before);
    const double booked = dashpot(s, n, v_rel, bw.meff[k], cf.distance < r[i], load.force_on_b);
    if (bw.b[k] == sleeper) sleeper_faces_.add(wall, bw.face[k], xk, 0.0, booked);
    const Vec3& F = load.force_on_b;
    f[i] -= F;
    t[i] -= arm_a.cross(F) + load.moment_on_b;
    wf[bw.b[k]].add(F);
    wt[bw.b[k]].add(arm_b.cross(F) + load.moment_on_b);
    if (kTrack) {
      dash += booked;
      brk += released;
    }
    broken += s.broken();
    bw.set_bond(k, s);
  }
  inc[1] += dash;
  inc[3] += brk;
  bonds_broken_local_ += broken;
}

PetscErrorCode Simulation::compute_forces(bool accumulate, bool reset_owned) {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  const std::size_t n = bodies_.size(), no = bodies_.n_owned;
  const Vec3 g = opt_.time.gravity_at(time_);
  // Owned bodies start from gravity (kick_drift already reset them inside a step); ghosts from 0.
  for (std::size_t i = reset_owned ? 0 : no; i < n; ++i) {
    bodies_.force[i] = i < no ? Vec3(bodies_.mass[i] * g) : Vec3::Zero();
    bodies_.torque[i] = Vec3::Zero();
  }
  // Pebbles sum their own contacts; reduce() below adds them onto the bodies.
  if (clumps_) pebbles_.clear_forces();
  const bool track = accumulate && opt_.energy.track;
  double inc[4] = {0, 0, 0, 0};  // slip, dashpot, release, bond break
  {
    ScopedEvent e(ev.contacts);
    // One dispatch per step: the spec's law and the benchmark law run branch-free kernels.
    const phys::ContactLaw& law = opt_.contact;
    if (phys::SpecVariant::matches(law)) {
      if (track) pair_forces<true, phys::SpecVariant>(inc);
      else pair_forces<false, phys::SpecVariant>(inc);
    } else if (phys::BenchVariant::matches(law)) {
      if (track) pair_forces<true, phys::BenchVariant>(inc);
      else pair_forces<false, phys::BenchVariant>(inc);
    } else {
      if (track) pair_forces<true, phys::RuntimeVariant>(inc);
      else pair_forces<false, phys::RuntimeVariant>(inc);
    }
  }
  std::vector<FixedVec3>& wf = wall_force_fixed_;
  std::vector<FixedVec3>& wt = wall_torque_fixed_;
  wf.assign(walls_.size(), FixedVec3{});
  wt.assign(walls_.size(), FixedVec3{});
  if (!bonds_.empty()) {
    // No glue, no bond work: unbonded runs never enter this block.
    ScopedEvent e(ev.bonds);
    if (track) bond_forces<true>(inc, wf, wt);
    else bond_forces<false>(inc, wf, wt);
  }
  {
    ScopedEvent e(ev.walls);
    if (track) wall_forces<true>(inc, wf, wt);
    else wall_forces<false>(inc, wf, wt);
  }
  if (clumps_) pebbles_.reduce(bodies_);
  // Local (Cundall) damping: F_ld = -alpha |F| sign(v), per component (spec §1; preparation only).
  const double alpha = opt_.time.local_damping;
  if (alpha > 0.0) {
    double work = 0.0;
    for (std::size_t i = 0; i < no; ++i) {
      Vec3 fd, td;
      for (int d = 0; d < 3; ++d) {
        const double sv = bodies_.v[i][d] > 0 ? 1.0 : (bodies_.v[i][d] < 0 ? -1.0 : 0.0);
        const double sw = bodies_.w[i][d] > 0 ? 1.0 : (bodies_.w[i][d] < 0 ? -1.0 : 0.0);
        fd[d] = -alpha * std::abs(bodies_.force[i][d]) * sv;
        td[d] = -alpha * std::abs(bodies_.torque[i][d]) * sw;
      }
      bodies_.force[i] += fd;
      bodies_.torque[i] += td;
      bodies_.force_damp[i] = fd;
      // Rotational damping work is booked at once (the torque part is small and not stored).
      work -= 0.5 * fd.dot(dt_ * bodies_.v[i]) + td.dot(dt_ * bodies_.w[i]);
    }
    if (track) acc_.local_damping += acc_mask_[4] * work;
  }
  // Exact totals of the wall forces: they drive the sleeper identically on every rank. Static
  // walls only need them for output, where reduce_wall_forces() is called on demand.
  wall_forces_current_ = false;
  if (has_dynamic_wall_ || any_moving_wall()) PetscCall(reduce_wall_forces());
  if (track) {
    acc_.slip += acc_mask_[2] * inc[0];
    acc_.dashpot += acc_mask_[3] * inc[1];
    acc_.release += acc_mask_[5] * inc[2];
    acc_.bond_break += acc_mask_[6] * inc[3];
    // Second half of the trapezoidal work of applied wall loads and kinematic walls.
    if (rank_ == 0) {
      double body_work = 0.0, boundary = 0.0;
      for (std::size_t w = 0; w < walls_.size(); ++w) {
        const Vec3& dx = wall_dx_[w];
        if (walls_[w].dynamic()) body_work += 0.5 * walls_[w].applied_force(time_).dot(dx);
        else boundary -= 0.5 * walls_[w].force.dot(dx);
      }
      acc_.body_work += acc_mask_[0] * body_work;
      acc_.boundary_work += acc_mask_[1] * boundary;
    }
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

bool Simulation::any_moving_wall() const {
  for (const Wall& w : walls_)
    if (!w.dynamic() && (w.v.squaredNorm() > 0.0 || w.w.squaredNorm() > 0.0)) return true;
  return false;
}

PetscErrorCode Simulation::step() {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  dt_ = dt_next_;
  wall_dx_.assign(walls_.size(), Vec3::Zero());
  double local[2] = {0.0, termination_requested() ? 1.0 : 0.0};
  {
    ScopedEvent e(ev.integrate);
    local[0] = clumps_ ? kick_drift<true>(pending_half_dt_ + 0.5 * dt_) : kick_drift<false>(pending_half_dt_ + 0.5 * dt_);
  }
  // Collective rebuild decision: it depends on the state only, never on timings or rank count.
  for (const Wall& w : walls_) {
    const double d = w.moved_since_reference();
    local[0] = std::max(local[0], d * d);
  }
  double global[2] = {local[0], local[1]};
  if (size_ > 1) PetscCallMPI(MPI_Allreduce(local, global, 2, MPI_DOUBLE, MPI_MAX, comm_));
  stop_requested_ = global[1] > 0.0;
  const double half_skin = 0.5 * opt_.neighbor.skin;
  if (global[0] > half_skin * half_skin) {
    PetscCall(rebuild(true));
    if (auto_dt_) {
      double dt_f1 = 0.0;
      PetscCall(estimate_time_step(dt_f1));
      dt_next_ = opt_.time.safety * dt_f1;  // takes effect from the next step
    }
  } else {
    ScopedEvent e(ev.halo);
    if (clumps_) {
      PetscCall(par::forward_halo(comm_, halo_, bodies_, kForward | kForwardClump));
      pebbles_.update(bodies_, bodies_.n_owned, bodies_.size());
    } else {
      PetscCall(par::forward_halo(comm_, halo_, bodies_));
    }
  }
  PetscCall(compute_forces(true, false));
  // The second half kick is left pending: velocities stay at the half step between steps and
  // full-step values are formed on demand (full_velocity), so each step touches the bodies once.
  pending_half_dt_ = 0.5 * dt_;
  ++step_;
  if (!bonds_created_ && opt_.bond.create == io::BondCreate::Step && step_ >= opt_.bond.create_step && opt_.bonds_requested())
    PetscCall(create_bonds());
  PetscCall(maybe_start_cycles());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::maybe_start_cycles() {
  PetscFunctionBeginUser;
  // time_ is the same on every rank, so is the decision. The step that reaches the cycles' start
  // ends the hold: the bed has equilibrated under f(0) and bonds now form at zero force (A13).
  if (!opt_.train.enable || cycles_started_ || time_ < train_origin_ + opt_.train.load.cycles_start())
    PetscFunctionReturn(PETSC_SUCCESS);
  cycles_started_ = true;
  if (!bonds_created_ && opt_.bond.create == io::BondCreate::Cycles && opt_.bonds_requested()) PetscCall(create_bonds());
  // Every sleeper (the box test's one, a track's N) measures its settlement from its z now.
  for (Wall& w : walls_)
    if (w.shape == phys::WallShape::Box) w.settlement_z0 = w.x.z();
  if (opt_.train.reset) {
    // A new budget from the state now: the cycles' energies start at zero, as in the paper's
    // figures; the residual keeps its meaning (input = stored change + dissipated, from here on).
    acc_ = EnergyAccumulators{};
    PetscCall(stored_energy(baseline_));
    work_scale_ = baseline_.kinetic + baseline_.strain + baseline_.bond_strain;
    sleeper_faces_.clear();
  }
  char where[96];
  if (opt_.track.enabled()) std::snprintf(where, sizeof where, "of each of the %d sleepers measured from its z now", (int)opt_.track.sleepers);
  else std::snprintf(where, sizeof where, "measured from the sleeper at z = %.9g m", settlement_reference());
  PetscCall(PetscPrintf(comm_, "train cycles start at step %lld (t = %.9g s): %s%ssettlement %s\n", step_, time_,
                        bonds_created_ ? "the bed is bonded; " : "",
                        opt_.train.reset ? (sleeper_faces_.enabled() ? "energy budget and sleeper-face bins restarted; " : "energy budget restarted; ") : "",
                        where));
  PetscFunctionReturn(PETSC_SUCCESS);
}

/* ------------------------------------------------------------------------------------------ */
/* energy, diagnostics                                                                        */

PetscErrorCode Simulation::stored_energy(EnergyStored& s) {
  PetscFunctionBeginUser;
  // Exact sums (fixed point): -time_stop_at_rest compares these, so their bits must not depend on
  // the rank count.
  Fixed128 loc[3] = {0, 0, 0};
  const auto fx = [](double x) { return to_fixed(x, kReportFixedScale); };
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    if (clumps_ && bodies_.shape[i] >= 0) {
      const Vec3 L = bodies_.angmom[i] + pending_half_dt_ * bodies_.torque[i];
      loc[0] += fx(0.5 * bodies_.mass[i] * full_velocity(i).squaredNorm() +
                   phys::rotational_energy(bodies_.q[i], bodies_.inertia[i], L));
    } else {
      loc[0] += fx(0.5 * bodies_.mass[i] * full_velocity(i).squaredNorm() + 0.5 * bodies_.inertia[i].x() * full_spin(i).squaredNorm());
    }
  }
  const BodyStore& S = rows();
  if (rank_ == 0)
    for (const Wall& w : walls_)
      if (w.dynamic()) {
        const Vec3 v = wall_full_velocity(w), om = wall_full_spin(w);
        loc[0] += fx(0.5 * w.mass * v.squaredNorm() + 0.5 * om.dot(w.inertia.cwiseProduct(om)));
      }
  const auto& law = opt_.contact;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const int a = pairs_.a[k], b = pairs_.b[k];
    if ((std::size_t)a >= S.n_owned || !pairs_.hist[k].active) continue;
    const double overlap = S.radius[a] + S.radius[b] - (pairs_.end_b(k, S.x[b], &grid_.periodic) - S.x[a]).norm();
    loc[1] += fx(phys::strain_energy(law, pairs_.hist[k], overlap));
  }
  for (std::size_t k = 0; k < wall_pairs_.size(); ++k) {
    if (!wall_pairs_.hist[k].active) continue;
    const int i = wall_pairs_.body[k];
    const double overlap = S.radius[i] - walls_[wall_pairs_.wall[k]].closest(S.x[i]).distance;
    loc[1] += fx(phys::strain_energy(law, wall_pairs_.hist[k], overlap));
  }
  for (std::size_t k = 0; k < bonds_.pairs.size(); ++k)
    if ((std::size_t)bonds_.pairs.a[k] < S.n_owned) loc[2] += fx(phys::bond_strain_energy(bonds_.pairs.bond(k)));
  for (std::size_t k = 0; k < bonds_.walls.size(); ++k) loc[2] += fx(phys::bond_strain_energy(bonds_.walls.bond(k)));
  double glob[3];
  PetscCallMPI(allreduce_exact(comm_, loc, 3, kReportFixedScale, glob));
  s.kinetic = glob[0];
  s.strain = glob[1];
  s.bond_strain = glob[2];
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::energy_report(EnergyReport& r) {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  ScopedEvent e(ev.energy);
  EnergyStored now;
  PetscCall(stored_energy(now));
  EnergyAccumulators glob;
  PetscCallMPI(MPI_Allreduce(acc_.data(), glob.data(), EnergyAccumulators::kCount, MPI_DOUBLE, MPI_SUM, comm_));
  r = make_energy_report(glob, now, baseline_, std::max(work_scale_, std::abs(glob.body_work + glob.boundary_work)));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::count_contacts(long long& npair, long long& nwall, double& max_force) {
  PetscFunctionBeginUser;
  long long loc[2] = {0, 0};
  double fmax = 0.0;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    if ((std::size_t)pairs_.a[k] >= rows().n_owned || !pairs_.hist[k].active) continue;
    ++loc[0];
    const auto& h = pairs_.hist[k];
    const double f2 = h.fn * h.fn + h.shear[0] * h.shear[0] + h.shear[1] * h.shear[1] + h.shear[2] * h.shear[2];
    fmax = std::max(fmax, f2);
  }
  for (std::size_t k = 0; k < wall_pairs_.size(); ++k)
    if (wall_pairs_.hist[k].active) {
      ++loc[1];
      const auto& h = wall_pairs_.hist[k];
      fmax = std::max(fmax, h.fn * h.fn + h.shear[0] * h.shear[0] + h.shear[1] * h.shear[1] + h.shear[2] * h.shear[2]);
    }
  long long glob[2];
  PetscCallMPI(MPI_Allreduce(loc, glob, 2, MPI_LONG_LONG, MPI_SUM, comm_));
  double gmax;
  PetscCallMPI(MPI_Allreduce(&fmax, &gmax, 1, MPI_DOUBLE, MPI_MAX, comm_));
  npair = glob[0];
  nwall = glob[1];
  max_force = std::sqrt(gmax);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::totals(long long& n, Vec3& momentum) {
  PetscFunctionBeginUser;
  long long nl = (long long)bodies_.n_owned;
  double p[3] = {0, 0, 0};
  for (std::size_t i = 0; i < bodies_.n_owned; ++i)
    for (int d = 0; d < 3; ++d) p[d] += bodies_.mass[i] * full_velocity(i)[d];
  double pg[3];
  PetscCallMPI(MPI_Allreduce(&nl, &n, 1, MPI_LONG_LONG, MPI_SUM, comm_));
  PetscCallMPI(MPI_Allreduce(p, pg, 3, MPI_DOUBLE, MPI_SUM, comm_));
  momentum = Vec3(pg[0], pg[1], pg[2]);
  PetscFunctionReturn(PETSC_SUCCESS);
}

Vec3 Simulation::full_velocity(std::size_t i) const {
  return bodies_.v[i] + (pending_half_dt_ * bodies_.inv_mass[i]) * bodies_.force[i];
}
Vec3 Simulation::full_spin(std::size_t i) const {
  if (clumps_ && bodies_.shape[i] >= 0)
    return phys::world_spin(bodies_.q[i], bodies_.inertia[i], bodies_.angmom[i] + pending_half_dt_ * bodies_.torque[i]);
  return bodies_.w[i] + (pending_half_dt_ * bodies_.inv_inertia[i]) * bodies_.torque[i];
}
Vec3 Simulation::full_angular_momentum(std::size_t i) const {
  if (clumps_ && bodies_.shape[i] >= 0) return bodies_.angmom[i] + pending_half_dt_ * bodies_.torque[i];
  return bodies_.inertia[i].cwiseProduct(full_spin(i));  // a sphere: isotropic inertia
}
Vec3 Simulation::wall_full_velocity(const Wall& w) const {
  Vec3 v = w.v;
  const Vec3 f = w.force + w.applied_force(time_);
  for (int d = 0; d < 3; ++d)
    if (w.dynamic() && w.free[d]) v[d] += pending_half_dt_ * f[d] / w.mass;
  return v;
}
Vec3 Simulation::wall_full_spin(const Wall& w) const {
  Vec3 om = w.w;
  for (int d = 0; d < 3; ++d)
    if (w.dynamic() && w.free[3 + d]) om[d] += pending_half_dt_ * w.torque[d] / w.inertia[d];
  return om;
}

double Simulation::bytes_per_body() {
  const double b = (double)bodies_.bytes() + (clumps_ ? (double)pebbles_.bytes() : 0.0) + (double)pairs_.bytes() + (double)bonds_.bytes() +
                   (double)wall_pairs_.hist.capacity() * sizeof(phys::ContactHistory) + wall_pairs_.body.capacity() * 8.0;
  return bodies_.n_owned ? b / (double)bodies_.n_owned : 0.0;
}

/* ------------------------------------------------------------------------------------------ */
/* output                                                                                     */

PetscErrorCode Simulation::sleeper_face_table(SleeperFaceTable& t) {
  PetscFunctionBeginUser;
  t = SleeperFaceTable{};
  if (!sleeper_faces_.enabled()) PetscFunctionReturn(PETSC_SUCCESS);
  const SleeperFaceCensus mine = census_sleeper_faces(rows(), wall_pairs_, bonds_.walls, walls_, sleeper_faces_.wall());
  PetscCall(reduce_sleeper_faces(comm_, sleeper_faces_, mine, t));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::write_series_row() {
  PetscFunctionBeginUser;
  EnergyReport r;
  PetscCall(energy_report(r));
  long long np, nw;
  double fmax;
  PetscCall(count_contacts(np, nw, fmax));
  std::vector<double> row = {(double)step_, time_, dt_};
  for (double c : energy_columns(r)) row.push_back(c);
  BondCensus census;
  long long broken = 0;
  PetscCall(count_bonds(census, broken));
  const long long nbonds = census.by_type[0] + census.by_type[1] + census.by_type[2] + census.by_type[3];
  for (double c : {(double)np, (double)nw, fmax, (double)n_global_, (double)rebuilds_, (double)nbonds, (double)broken})
    row.push_back(c);
  if (sleeper_faces_.enabled()) {
    SleeperFaceTable faces;
    PetscCall(sleeper_face_table(faces));
    for (double c : sleeper_face_columns(faces)) row.push_back(c);
    const Wall& w = walls_[(std::size_t)sleeper_faces_.wall()];
    // train_cycle: the load's cycle number counted from 0 (< 0 in ramp and hold; NaN without the
    // train load); settlement: how far the sleeper sank since the cycles started (NaN before).
    for (double c : {w.x.z(), wall_full_velocity(w).z(), w.force.z(), w.dynamic() ? w.applied_force(time_).z() : 0.0, train_cycle(),
                     w.settlement_z0 - w.x.z()})
      row.push_back(c);
    // The paper's counts and peak forces (A29): bonded or touching pairs once, bond force included.
    ContactCensus a29;
    PetscCall(reduce_contact_census(comm_, census_contacts(rows(), clumps_ ? pebbles_.body.data() : nullptr, pairs_, wall_pairs_, bonds_,
                                                           sleeper_faces_.wall()),
                                    a29));
    for (double c : {(double)a29.ballast_ballast, (double)a29.stone_pairs, (double)a29.sleeper_ballast, (double)a29.box_wall,
                     a29.max_force_ballast_ballast, a29.max_force_sleeper_ballast})
      row.push_back(c);
  }
  if (opt_.track.enabled()) append_track_series(walls_, time_, train_cycle(), row);
  PetscCall(series_->append(row));
  last_row_step_ = step_;
  // The residual's scale: the largest work put in at any series row (so it does not depend on how
  // often progress lines or tests ask for a report), at least the stored energy at t0.
  work_scale_ = std::max(work_scale_, std::abs(r.input));
  last_report_ = r;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::write_snapshot() {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  ScopedEvent e(ev.output);
  io::SnapshotData s;
  s.step = step_;
  s.time = time_;
  const std::size_t n = bodies_.n_owned;
  s.id.resize(n);
  s.position.resize(3 * n);
  s.velocity.resize(3 * n);
  s.spin.resize(3 * n);
  s.radius.resize(n);
  s.rank.assign(n, rank_);
  for (std::size_t i = 0; i < n; ++i) {
    s.id[i] = bodies_.gid[i];
    s.radius[i] = bodies_.radius[i];
    for (int d = 0; d < 3; ++d) {
      s.position[3 * i + d] = bodies_.x[i][d];
      s.velocity[3 * i + d] = full_velocity(i)[d];
      s.spin[3 * i + d] = full_spin(i)[d];
    }
  }
  s.with_clumps = clumps_;
  if (clumps_) {
    s.orientation.resize(4 * n);
    s.shape.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Quat& q = bodies_.q[i];
      s.orientation[4 * i] = q.w();
      s.orientation[4 * i + 1] = q.x();
      s.orientation[4 * i + 2] = q.y();
      s.orientation[4 * i + 3] = q.z();
      s.shape[i] = bodies_.shape[i];
    }
  }
  // Volume limits at track scale (docs/output.md): contacts only every -output_contacts_every
  // steps, only inside -output_contacts_region, only the field groups of -output_contact_fields.
  const io::OutputOptions& oo = opt_.output;
  s.with_contacts = oo.contacts && (oo.contacts_every == 0 || step_ % oo.contacts_every == 0);
  s.fields = oo.contact_fields;
  const Eigen::AlignedBox3d region(oo.contacts_region_lo, oo.contacts_region_hi);
  auto in_region = [&](const Vec3& p) { return !oo.contacts_region_set || region.contains(p); };
  const BodyStore& S = rows();
  const GlobalId stride = pebble_stride();
  const std::size_t nr = S.n_owned;
  if (s.with_contacts) {
    const auto& law = opt_.contact;
    auto add = [&](GlobalId lo, GlobalId hi, const Vec3& point, const Vec3& normal, const phys::ContactHistory& h,
                   double overlap) {
      if (!in_region(point)) return;
      // Keys hold pebble ids: written as body id + pebble index.
      s.contact_lo.push_back(body_of_pebble(lo, stride));
      s.contact_hi.push_back(body_of_pebble(hi, stride));
      if (clumps_) {
        s.contact_pebble_lo.push_back((std::int32_t)(lo % stride));
        s.contact_pebble_hi.push_back(hi >= 0 ? (std::int32_t)(hi % stride) : 0);
      }
      for (int d = 0; d < 3; ++d) {
        s.contact_point.push_back(point[d]);
        s.contact_normal.push_back(normal[d]);
        s.contact_fs.push_back(h.shear[d]);
      }
      s.contact_fn.push_back(h.fn);
      s.contact_strain.push_back(phys::strain_energy(law, h, overlap));
      s.contact_slip.push_back(h.slip_energy);
      s.contact_dashpot.push_back(h.dashpot_energy);
    };
    for (std::size_t k = 0; k < pairs_.size(); ++k) {
      const int a = pairs_.a[k], b = pairs_.b[k];
      if ((std::size_t)a >= nr || !pairs_.hist[k].active) continue;
      const Vec3 d = pairs_.end_b(k, S.x[b], &grid_.periodic) - S.x[a];
      const double dist = d.norm();
      const double overlap = S.radius[a] + S.radius[b] - dist;
      const Vec3 nrm = d / dist;
      add(S.gid[a], S.gid[b], S.x[a] + (S.radius[a] - 0.5 * overlap) * nrm, nrm, pairs_.hist[k], overlap);
    }
    for (std::size_t k = 0; k < wall_pairs_.size(); ++k) {
      if (!wall_pairs_.hist[k].active) continue;
      const int i = wall_pairs_.body[k];
      const phys::ClosestFeature f = walls_[wall_pairs_.wall[k]].closest(S.x[i]);
      const double overlap = S.radius[i] - f.distance;
      add(S.gid[i], nbr::wall_key(wall_pairs_.wall[k]), S.x[i] + (S.radius[i] - 0.5 * overlap) * f.normal,
          f.normal, wall_pairs_.hist[k], overlap);
    }
  }
  s.with_bonds = bonds_created_ && s.with_contacts;
  if (s.with_bonds) {
    // Each bond once (pairs by the owner of the lower-id end); point = the bond's own point x_k.
    auto add_bond = [&](GlobalId lo, GlobalId hi, int face, int sub, const Vec3& point, const phys::BondState& b) {
      if (!in_region(point)) return;
      // Keys hold pebble ids: written as body id + pebble index, like the contacts.
      s.bond_lo.push_back(body_of_pebble(lo, stride));
      s.bond_hi.push_back(body_of_pebble(hi, stride));
      if (clumps_) {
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
      const Vec3 d = bonds_.pairs.end_b(k, S.x[b], &grid_.periodic) - S.x[a];
      const double dist = d.norm();
      const Vec3 nrm = d / dist;
      const Vec3 xc = S.x[a] + (S.radius[a] + 0.5 * (dist - S.radius[a] - S.radius[b])) * nrm;
      add_bond(S.gid[a], S.gid[b], 0, bonds_.pairs.sub[k], xc, st);
    }
    for (std::size_t k = 0; k < bonds_.walls.size(); ++k) {
      const int i = bonds_.walls.a[k];
      if (bonds_.walls.broken(k)) continue;
      const phys::BondState st = bonds_.walls.bond(k);
      const phys::ClosestFeature f = walls_[bonds_.walls.b[k]].closest(S.x[i]);
      Vec3 off = S.q[i] * Vec3(st.offset_body[0], st.offset_body[1], st.offset_body[2]);
      off -= off.dot(f.normal) * f.normal;
      const Vec3 xk = S.x[i] + (S.radius[i] + 0.5 * (f.distance - S.radius[i])) * f.normal + off;
      add_bond(S.gid[i], nbr::wall_key(bonds_.walls.b[k]), bonds_.walls.face[k], bonds_.walls.sub[k], xk, st);
    }
  }
  PetscCall(reduce_wall_forces());
  for (const Wall& w : walls_) {
    s.wall_names.push_back(w.name);
    for (int d = 0; d < 3; ++d) {
      s.wall_position.push_back(w.x[d]);
      s.wall_force.push_back(w.force[d]);
    }
  }
  SleeperFaceTable faces;
  if (sleeper_faces_.enabled()) {
    PetscCall(sleeper_face_table(faces));
    s.sleeper_faces = &faces;
  }
  std::string path;
  PetscCall(io::write_snapshot_file(comm_, opt_.output.dir, s, path));
  snapshots_written_.emplace_back(step_, time_);
  snapshot_counts_.push_back(n_global_);
  PetscCall(io::write_xdmf(comm_, opt_.output.dir, snapshots_written_, snapshot_counts_));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::reduce_wall_forces() {
  PetscFunctionBeginUser;
  if (wall_forces_current_ || walls_.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  // Integer sums: exact and independent of the order and of how contacts spread over ranks.
  std::vector<Fixed128> buf(walls_.size() * 6, 0);
  for (std::size_t w = 0; w < walls_.size() && w < wall_force_fixed_.size(); ++w)
    for (int d = 0; d < 3; ++d) {
      buf[w * 6 + d] = wall_force_fixed_[w].c[d];
      buf[w * 6 + 3 + d] = wall_torque_fixed_[w].c[d];
    }
  PetscCallMPI(allreduce_fixed(comm_, buf.data(), (int)buf.size()));
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    FixedVec3 F, T;
    for (int d = 0; d < 3; ++d) {
      F.c[d] = buf[w * 6 + d];
      T.c[d] = buf[w * 6 + 3 + d];
    }
    walls_[w].force = F.value();
    walls_[w].torque = T.value();
  }
  wall_forces_current_ = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::write_text_dump(const std::string& path) {
  PetscFunctionBeginUser;
  // Gather to rank 0 in chunks is enough for benchmark sizes (10^5 bodies); rows sorted by id.
  // Clump scenes add the orientation (qw qx qy qz): a stone's pose is not its centroid alone.
  const std::size_t n = bodies_.n_owned, nc = clumps_ ? 12 : 8;
  std::vector<double> rows(n * nc);
  for (std::size_t i = 0; i < n; ++i) {
    double* r = &rows[nc * i];
    r[0] = (double)bodies_.gid[i];
    r[1] = bodies_.radius[i];
    for (int d = 0; d < 3; ++d) {
      r[2 + d] = bodies_.x[i][d];
      r[5 + d] = full_velocity(i)[d];
    }
    if (clumps_) {
      r[8] = bodies_.q[i].w();
      r[9] = bodies_.q[i].x();
      r[10] = bodies_.q[i].y();
      r[11] = bodies_.q[i].z();
    }
  }
  int cnt = (int)rows.size();
  std::vector<int> counts(size_), displs(size_, 0);
  PetscCallMPI(MPI_Gather(&cnt, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_));
  std::vector<double> all;
  if (rank_ == 0) {
    for (int r = 1; r < size_; ++r) displs[r] = displs[r - 1] + counts[r - 1];
    all.resize((std::size_t)displs[size_ - 1] + counts[size_ - 1]);
  }
  PetscCallMPI(MPI_Gatherv(rows.data(), cnt, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE, 0, comm_));
  int ok = 1;
  if (rank_ == 0) {
    const std::size_t nb = all.size() / nc;
    std::vector<std::size_t> order(nb);
    for (std::size_t k = 0; k < nb; ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return all[nc * a] < all[nc * b]; });
    const std::string tmp = path + ".tmp";
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) ok = 0;
    else {
      std::fprintf(f, "ITEM: TIMESTEP\n%lld\nITEM: NUMBER OF ATOMS\n%zu\nITEM: BOX BOUNDS ff ff ff\n", step_, nb);
      for (int d = 0; d < 3; ++d) std::fprintf(f, "%.10e %.10e\n", opt_.box.lo[d], opt_.box.hi[d]);
      std::fprintf(f, clumps_ ? "ITEM: ATOMS id radius x y z vx vy vz qw qx qy qz\n" : "ITEM: ATOMS id radius x y z vx vy vz\n");
      for (std::size_t k : order) {
        const double* r = &all[nc * k];
        std::fprintf(f, "%lld %.10e %.10e %.10e %.10e %.10e %.10e %.10e", (long long)r[0], r[1], r[2], r[3], r[4], r[5],
                     r[6], r[7]);
        if (clumps_) std::fprintf(f, " %.10e %.10e %.10e %.10e", r[8], r[9], r[10], r[11]);
        std::fprintf(f, "\n");
      }
      ok = std::fclose(f) == 0 && std::rename(tmp.c_str(), path.c_str()) == 0;
    }
  }
  PetscCallMPI(MPI_Bcast(&ok, 1, MPI_INT, 0, comm_));
  PetscCheck(ok, comm_, PETSC_ERR_FILE_WRITE, "Option -output_final_dump: cannot write '%s'", path.c_str());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::write_checkpoint(const std::string& path) {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  ScopedEvent e(ev.checkpoint);
  io::CheckpointScalars sc;
  sc.step = step_;
  sc.time = time_;
  sc.dt = dt_;
  sc.dt_next = dt_next_;
  sc.pending_half_dt = pending_half_dt_;
  sc.n_global = n_global_;
  sc.rebuilds = rebuilds_;
  sc.rebuilds_since_check = rebuilds_since_check_;
  EnergyAccumulators glob;
  PetscCallMPI(MPI_Allreduce(acc_.data(), glob.data(), EnergyAccumulators::kCount, MPI_DOUBLE, MPI_SUM, comm_));
  std::copy(glob.data(), glob.data() + EnergyAccumulators::kCount, sc.energy_acc.begin());
  std::copy(baseline_.data(), baseline_.data() + EnergyStored::kCount, sc.baseline.begin());
  sc.work_scale = work_scale_;
  for (int d = 0; d < 3; ++d) {
    sc.grid_lo[d] = grid_.lo[d];
    sc.grid_hi[d] = grid_.hi[d];
    sc.grid_n[d] = grid_.n[d];
  }
  const BodyStore& S = rows();
  // Each contact once: by the rank owning its lower end (wall contacts by the body's owner).
  std::vector<nbr::HistoryRecord> recs;
  std::vector<std::int64_t> blo, bhi;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const int a = pairs_.a[k], b = pairs_.b[k];
    if ((std::size_t)a >= S.n_owned || !pairs_.hist[k].active) continue;
    recs.push_back({nbr::sphere_key(S.gid[a], S.gid[b]), pairs_.hist[k]});
    blo.push_back(block_of(body_of_row(a)));
    bhi.push_back(block_of(body_of_row(b)));
  }
  for (std::size_t k = 0; k < wall_pairs_.size(); ++k) {
    if (!wall_pairs_.hist[k].active) continue;
    const int i = wall_pairs_.body[k];
    recs.push_back({nbr::wall_contact_key(S.gid[i], wall_pairs_.wall[k]), wall_pairs_.hist[k]});
    blo.push_back(block_of(body_of_row(i)));
    bhi.push_back(block_of(body_of_row(i)));
  }
  // Each bond once: sphere-sphere bonds by the owner of their lower-id end, wall bonds by the body's.
  io::BondRows bond_rows;
  for (std::size_t k = 0; k < bonds_.pairs.size(); ++k) {
    const int a = bonds_.pairs.a[k], b = bonds_.pairs.b[k];
    if ((std::size_t)a >= S.n_owned || bonds_.pairs.broken(k)) continue;
    bond_rows.recs.push_back({nbr::bond_key(S.gid[a], S.gid[b], bonds_.pairs.sub[k]), bonds_.pairs.bond(k)});
    bond_rows.block_lo.push_back(block_of(body_of_row(a)));
    bond_rows.block_hi.push_back(block_of(body_of_row(b)));
  }
  for (std::size_t k = 0; k < bonds_.walls.size(); ++k) {
    if (bonds_.walls.broken(k)) continue;
    const int i = bonds_.walls.a[k];
    bond_rows.recs.push_back({nbr::wall_bond_key(S.gid[i], bonds_.walls.b[k], bonds_.walls.face[k], bonds_.walls.sub[k]),
                              bonds_.walls.bond(k)});
    bond_rows.block_lo.push_back(block_of(body_of_row(i)));
    bond_rows.block_hi.push_back(block_of(body_of_row(i)));
  }
  sc.halo_width = halo_width_;
  sc.bonds_created = bonds_created_ ? 1 : 0;
  sc.train_origin = opt_.train.enable ? train_origin() : -1.0;
  sc.cycles_started = cycles_started_ ? 1 : 0;
  sc.settlement_reference = settlement_reference();  // also in the walls; kept for older readers
  sc.critical_size = glue_.layer.critical;
  long long broken_all = 0;
  PetscCallMPI(MPI_Allreduce(&bonds_broken_local_, &broken_all, 1, MPI_LONG_LONG, MPI_SUM, comm_));
  sc.bonds_broken = broken_all;
  if (sleeper_faces_.enabled()) {
    // The bins' global totals (rank 0 writes them; a restart gives them back to its rank 0).
    SleeperFaceTable faces;
    PetscCall(sleeper_face_table(faces));
    sc.sleeper_bins_u = faces.grid.nu;
    sc.sleeper_bins_v = faces.grid.nv;
    sc.sleeper_slip = std::move(faces.slip);
    sc.sleeper_dashpot = std::move(faces.dashpot);
  }
  PetscCall(io::write_checkpoint_file(comm_, path, sc, bodies_, recs, blo, bhi, bond_rows, walls_, shapes_, opt_.checkpoint.debug_stall));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::progress_line(double elapsed) {
  PetscFunctionBeginUser;
  EnergyReport r;
  PetscCall(energy_report(r));
  const double done = (double)(step_ - first_step_);
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  // Steps left: to -time_steps, or to the end of the last train cycle when that ends the run
  // (estimated with the current time step).
  double left = (double)(opt_.time.steps - step_);
  if (opt_.train.enable && opt_.train.stop_at_end && dt_ > 0.0) {
    left = std::min(left, std::max(0.0, (train_origin_ + opt_.train.load.cycles_end() + train_delay_max_ - time_) / dt_));
  }
  const double eta = rate > 0 ? left / rate : 0.0;
  PetscCall(PetscPrintf(comm_, "step %lld  t = %.6e s  dt = %.3e s  %.1f steps/s  ETA %.0f s  E_kin %.4e J  residual %.2e\n",
                        step_, time_, dt_, rate, eta, r.stored.kinetic, r.relative_residual));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::run() {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  PetscCall(PetscLogStagePush(ev.stage_loop));
  const double t0 = wall_clock();
  first_step_ = step_;
  const auto& o = opt_.output;
  bool stopped_early = false;
  // -time_stop_at_rest: armed once the bed has moved (E_kin >= r E_pot at a check), so that a bed
  // that starts at rest is not declared settled before it has fallen.
  const double rest_ratio = opt_.time.stop_at_rest;
  bool rest_armed = false, at_rest = false;
  // A series row at the first step of every train cycle (and the first after the last), so that
  // per-cycle analyses take their increments at the cycle boundaries, not at the series cadence.
  // Without the train load the cycle is NaN and no row is added.
  double cycle_before = train_cycle();
  while (step_ < opt_.time.steps) {
    PetscCall(step());
    const double cycle = train_cycle();
    const long long last_cycle = opt_.train.load.cycles;
    const bool cycle_row = cycle != cycle_before && cycle >= 0.0 && (last_cycle == 0 || cycle <= (double)last_cycle);
    cycle_before = cycle;
    if (rest_ratio > 0.0 && step_ % opt_.time.rest_check_every == 0) {
      BedReport bed;
      PetscCall(bed_report(bed));
      const bool below = bed.potential > 0.0 && bed.kinetic < rest_ratio * bed.potential && !opt_.time.shaking(time_);
      if (!below) rest_armed = true;
      else if (rest_armed) at_rest = true;
    }
    if (step_ % o.series_every == 0 || cycle_row) PetscCall(write_series_row());
    if (o.snapshots && o.snapshot_every > 0 && step_ % o.snapshot_every == 0) PetscCall(write_snapshot());
    if (opt_.checkpoint.every > 0 && step_ % opt_.checkpoint.every == 0) PetscCall(write_checkpoint(opt_.checkpoint.file));
    if (o.progress_every > 0 && step_ % o.progress_every == 0) PetscCall(progress_line(wall_clock() - t0));
    // Wall-clock limit: rank 0's clock decides and the decision is broadcast, so all ranks agree.
    int over = 0;
    if (opt_.checkpoint.walltime > 0 && step_ % 100 == 0) {
      over = rank_ == 0 && wall_clock() - t0 > opt_.checkpoint.walltime;
      PetscCallMPI(MPI_Bcast(&over, 1, MPI_INT, 0, comm_));
    }
    if (cycle_row && opt_.train.stop_at_end && cycle == (double)last_cycle) {
      PetscCall(PetscPrintf(comm_, "train load: %lld cycles done at step %lld (t = %.9g s)\n", last_cycle, step_, time_));
      break;  // a normal end, as below
    }
    if (at_rest) break;  // a normal end: final series row, snapshot and checkpoint as after the last step
    if (stop_requested_ || over) {
      PetscCall(PetscPrintf(comm_, "%s at step %lld: writing checkpoint %s and stopping\n",
                            over ? "wall-clock limit reached" : "termination signal", step_, opt_.checkpoint.file.c_str()));
      stopped_early = true;
      break;
    }
  }
  PetscCall(PetscLogStagePop());
  if (last_row_step_ != step_) PetscCall(write_series_row());
  if (rest_ratio > 0.0) {
    BedReport bed;
    PetscCall(bed_report(bed, true));
    PetscCall(PetscPrintf(comm_,
                          "bed %s at step %lld (t = %.6g s): E_kin %.4e J = %.3e of the potential energy %.6g J (-time_stop_at_rest %g); "
                          "surface at z = %.6g m, solid %.6g m^3 in %.6g m^3, porosity %.4f; interior (%.3g m in from walls, floor, surface and sleeper) "
                          "porosity %.4f\n",
                          at_rest ? "at rest" : "NOT at rest", step_, time_, bed.kinetic,
                          bed.potential > 0 ? bed.kinetic / bed.potential : 0.0, bed.potential, rest_ratio, bed.surface,
                          bed.solid_volume, bed.bulk_volume, bed.porosity, bed.window_inset, bed.window_porosity));
    if (!std::isnan(bed.sleeper_bottom))
      PetscCall(PetscPrintf(comm_, "sleeper bottom at z = %.6g m: %.6g m of ballast below it\n", bed.sleeper_bottom,
                            bed.sleeper_bottom - opt_.box.lo.z()));
  }
  const bool snapshot_done = o.snapshot_every > 0 && step_ % o.snapshot_every == 0 && step_ > first_step_;
  if (o.snapshots && !stopped_early && !snapshot_done) PetscCall(write_snapshot());
  if (!o.final_dump.empty()) PetscCall(write_text_dump(o.final_dump));
  const bool checkpoint_done = opt_.checkpoint.every > 0 && step_ % opt_.checkpoint.every == 0 && step_ > first_step_;
  if ((opt_.checkpoint.at_end || stopped_early) && !checkpoint_done) PetscCall(write_checkpoint(opt_.checkpoint.file));
  const double elapsed = wall_clock() - t0;
  long long np, nw;
  double fmax;
  PetscCall(count_contacts(np, nw, fmax));
  EnergyReport r;
  PetscCall(energy_report(r));
  long long moved = moved_total_local_, moved_all = 0;
  PetscCallMPI(MPI_Allreduce(&moved, &moved_all, 1, MPI_LONG_LONG, MPI_SUM, comm_));
  double bpb = bytes_per_body(), bpb_max = 0.0;
  PetscCallMPI(MPI_Allreduce(&bpb, &bpb_max, 1, MPI_DOUBLE, MPI_MAX, comm_));
  const double steps = (double)(step_ - first_step_);
  PetscCall(PetscPrintf(comm_,
                        "done: %lld steps in %.3f s (%.3f Mparticle-steps/s), %lld bodies, %lld rebuilds, %lld repartitions, %lld migrated\n"
                        "      contacts %lld pair + %lld wall, max contact force %.6e N, E_kin %.6e J, energy residual %.3e (relative %.3e)\n"
                        "      memory: %.0f bytes per body (max over ranks)\n",
                        (long long)steps, elapsed, elapsed > 0 ? steps * n_global_ / elapsed * 1e-6 : 0.0, n_global_, rebuilds_,
                        repartitions_, moved_all, np, nw, fmax, r.stored.kinetic, r.residual, r.relative_residual, bpb_max));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
