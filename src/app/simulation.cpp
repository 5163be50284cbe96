#include "dem/app/simulation.hpp"

#include "dem/app/modules/bed_rest.hpp"
#include "dem/app/modules/body_groups.hpp"
#include "dem/app/modules/clumps.hpp"
#include "dem/app/modules/glue_bonds.hpp"
#include "dem/app/modules/load_case.hpp"
#include "dem/app/modules/local_damping.hpp"
#include "dem/app/modules/pair_contacts.hpp"
#include "dem/app/modules/sleeper_report.hpp"
#include "dem/app/modules/track_report.hpp"
#include "dem/app/modules/wall_contacts.hpp"
#include "dem/io/hdf5_util.hpp"
#include "dem/io/output.hpp"
#include "dem/parallel/halo.hpp"
#include "dem/util/error.hpp"
#include "dem/util/log_events.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <pthread.h>

namespace dem {

namespace {

std::atomic<int> g_terminate{0};
extern "C" void on_terminate_signal(int) { g_terminate.store(1); }

}  // namespace

double wall_clock() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void block_stop_signals() {
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop, nullptr);
}

void install_signal_handlers() {
  // sigaction, not std::signal: the handler must stay installed after its first call (a batch
  // system may send several SIGTERMs; one that found SIG_DFL would kill a rank mid-checkpoint).
  struct sigaction action = {};
  action.sa_handler = on_terminate_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  // A signal that came since block_stop_signals() is delivered now, to the handler.
  sigset_t stop;
  sigemptyset(&stop);
  sigaddset(&stop, SIGTERM);
  sigaddset(&stop, SIGINT);
  pthread_sigmask(SIG_UNBLOCK, &stop, nullptr);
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
  budget_ = EnergyBudget{};
  if (!opt_.energy.debug_skip.empty())
    DEM_CHECK_COLLECTIVE(budget_.skip(opt_.energy.debug_skip), comm_, "Option -energy_debug_skip: unknown term '%s'",
                         opt_.energy.debug_skip.c_str());
  walls_ = make_walls(opt_);
  has_dynamic_wall_ = std::any_of(walls_.begin(), walls_.end(), [](const Wall& w) { return w.dynamic(); });
  PetscCall(io::make_dir(comm_, opt_.output.dir));
  // Files whose folders are not created: refused now rather than at their first write.
  if (!opt_.output.final_dump.empty()) PetscCall(io::check_file_folder(comm_, "-output_final_dump", opt_.output.final_dump));
  // Any run may write a checkpoint: at a SIGTERM or the wall-clock limit, whatever the cadence.
  PetscCall(io::check_file_folder(comm_, "-checkpoint_file", opt_.checkpoint.file));
  if (!opt_.checkpoint.restart.empty()) PetscCall(setup_restart());
  else PetscCall(setup_fresh());
  DEM_CHECK_COLLECTIVE(opt_.pebbles_per_stone_contact == 1.0 || clumps(), comm_,
                       "Option -contact_pebbles_per_stone_contact %g: a sphere scene has one contact per body pair; it needs stones "
                       "(-input_stones, or a checkpoint of stones)", opt_.pebbles_per_stone_contact);
  if (load_case_) PetscCall(PetscInfo(nullptr, "train load: its t = 0 at simulation time %.9g s\n", train_origin()));
  series_groups_ = make_series_groups();
  std::vector<std::string> cols, units;
  for (const SeriesGroup& g : series_groups_)
    for (const SeriesColumn& c : g.columns) {
      cols.push_back(c.name);
      units.push_back(c.units);
    }
  series_ = std::make_unique<io::SeriesWriter>(comm_, opt_.output.dir, cols, units, !opt_.checkpoint.restart.empty(), step_);
  snapshot_index_ = std::make_unique<io::SnapshotIndex>(comm_, opt_.output.dir, !opt_.checkpoint.restart.empty(), step_);
  last_row_step_ = series_->last_step();  // a resumed series already holds its row at the checkpoint's step
  for (const std::unique_ptr<Module>& m : modules_) PetscCall(m->after_setup());
  if (opt_.checkpoint.restart.empty()) PetscCall(write_series_row());
  choose_progress_columns();
  PetscCall(print_banner());
  PetscCall(PetscLogStagePop());
  PetscFunctionReturn(PETSC_SUCCESS);
}

void Simulation::build_modules(bool bonded_bed, const std::vector<Wall>& initial_walls) {
  // The fixed order of every phase's hooks. A feature the scene does not use is not built. The
  // glue comes before the load case: a step's bonding (-bond_create step) precedes the protocol.
  modules_.clear();
  pair_contacts_ = nullptr;
  wall_contacts_ = nullptr;
  glue_bonds_ = nullptr;
  load_case_ = nullptr;
  sleeper_report_ = nullptr;
  sleeper_bins_ = nullptr;
  // The pebble rows of a stone scene first: they move after the drift before any module reads them.
  if (clumps()) modules_.push_back(std::make_unique<Clumps>(scene_));
  // Contacts next: their forces precede the bonds' (pairs) or follow them (walls, a separate
  // phase), their stiffness precedes the bonds'.
  auto pairs = std::make_unique<PairContacts>(scene_);
  pair_contacts_ = pairs.get();
  modules_.push_back(std::move(pairs));
  if (!initial_walls.empty()) {
    auto walls = std::make_unique<WallContacts>(scene_);
    wall_contacts_ = walls.get();
    modules_.push_back(std::move(walls));
  }
  if (opt_.bonds_requested() || bonded_bed) {
    auto glue = std::make_unique<GlueBonds>(scene_);
    glue_bonds_ = glue.get();
    modules_.push_back(std::move(glue));
  }
  if (opt_.train.enable) {
    auto load = std::make_unique<LoadCase>(scene_, initial_walls);
    load_case_ = load.get();
    modules_.push_back(std::move(load));
  }
  SleeperFaceEnergy bins;
  bins.setup(initial_walls, (int)opt_.sleeper.bins[0], (int)opt_.sleeper.bins[1]);
  if (bins.enabled()) {
    auto report = std::make_unique<SleeperReport>(scene_, std::move(bins));
    sleeper_report_ = report.get();
    sleeper_bins_ = &report->bins();
    modules_.push_back(std::move(report));
  }
  // Loads before the local damping, which reads each body's total force (the load's included);
  // the damping leaves the fixed and moved bodies alone, so a moved body's constraint cancels all
  // of its force but none of the damping's.
  if (opt_.groups.any()) modules_.push_back(std::make_unique<BodyGroups>(scene_, opt_.groups));
  if (opt_.time.local_damping > 0.0) modules_.push_back(std::make_unique<LocalDamping>(scene_, opt_.time.local_damping));
  // Last: its rest test sees the step's state after every other module's end_of_step.
  if (opt_.time.stop_at_rest > 0.0) modules_.push_back(std::make_unique<BedRest>(scene_));
  // The track's series columns come after every other group.
  if (opt_.track.enabled()) modules_.push_back(std::make_unique<TrackReport>(scene_));
}

Vec3 Simulation::applied_force(std::size_t wall, double t) const {
  return load_case_ ? load_case_->loading().applied_force(walls_, wall, t) : walls_[wall].applied_force(t);
}
const nbr::PairList& Simulation::pairs() const {
  static const nbr::PairList none;
  return pair_contacts_ ? pair_contacts_->list() : none;
}
const nbr::WallPairList& Simulation::wall_pairs() const {
  static const nbr::WallPairList none;
  return wall_contacts_ ? wall_contacts_->list() : none;
}
double Simulation::train_origin() const { return load_case_ ? load_case_->origin() : kNaN; }
double Simulation::train_cycle() const { return load_case_ ? load_case_->cycle(time_) : kNaN; }
bool Simulation::cycles_started() const { return load_case_ && load_case_->cycles_started(); }
int Simulation::sleeper_wall() const { return sleeper_report_ ? sleeper_report_->wall() : -1; }

PetscErrorCode Simulation::sleeper_face_table(SleeperFaceTable& t) {
  PetscFunctionBeginUser;
  t = SleeperFaceTable{};
  if (sleeper_report_) PetscCall(sleeper_report_->table(t));
  PetscFunctionReturn(PETSC_SUCCESS);
}

const nbr::BondLists& Simulation::bonds() const {
  static const nbr::BondLists none;
  return glue_bonds_ ? glue_bonds_->bonds() : none;
}
bool Simulation::bonds_created() const { return glue_bonds_ && glue_bonds_->created(); }
const GlueReport& Simulation::glue() const {
  static const GlueReport none;
  return glue_bonds_ ? glue_bonds_->glue() : none;
}

PetscErrorCode Simulation::count_bonds(BondCensus& c, long long& broken) {
  PetscFunctionBeginUser;
  c = BondCensus{};
  broken = 0;
  if (glue_bonds_) PetscCall(glue_bonds_->count_bonds(c, broken));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::create_bonds() {
  PetscFunctionBeginUser;
  PetscCheck(glue_bonds_, comm_, PETSC_ERR_USER_INPUT,
             "create_bonds: the scene has no glue (-bond_model none, or neither -glue_amount nor -glue_critical_size)");
  PetscCall(glue_bonds_->create_bonds());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::stop_at_drift_fault(long long gid) {
  PetscFunctionBeginUser;
  // The rank that found body gid says why; all ranks raise the same error, so the job ends with a
  // message and exit code 1.
  int mine = drift_fault_.gid == gid ? rank_ : -1, root = mine;
  if (size_ > 1) PetscCallMPI(MPI_Allreduce(&mine, &root, 1, MPI_INT, MPI_MAX, comm_));
  if (size_ > 1) PetscCallMPI(MPI_Bcast(drift_fault_.message, sizeof drift_fault_.message, MPI_CHAR, root, comm_));
  SETERRQ(comm_, PETSC_ERR_NOT_CONVERGED, "%s", drift_fault_.message);
}

PetscErrorCode Simulation::step() {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  dt_ = dt_next_;
  wall_dx_.assign(walls_.size(), Vec3::Zero());
  double local[3] = {0.0, termination_requested() ? 1.0 : 0.0, -1.0};
  {
    ScopedEvent e(ev.integrate);
    local[0] = clumps() ? kick_drift<true>(pending_half_dt_ + 0.5 * dt_) : kick_drift<false>(pending_half_dt_ + 0.5 * dt_);
    const DriftContext drift{opt_.energy.track, budget_.tallies(), budget_.mask(), local[0]};
    for (const std::unique_ptr<Module>& m : modules_) m->after_drift(drift);
  }
  // Collective rebuild decision: it depends on the state only, never on timings or rank count.
  for (const Wall& w : walls_) {
    const double d = w.moved_since_reference();
    local[0] = std::max(local[0], d * d);
  }
  local[2] = (double)drift_fault_.gid;  // ids are below 2^53: exact as a double
  double global[3] = {local[0], local[1], local[2]};
  if (size_ > 1) PetscCallMPI(MPI_Allreduce(local, global, 3, MPI_DOUBLE, MPI_MAX, comm_));
  if (global[2] >= 0.0) PetscCall(stop_at_drift_fault((long long)global[2]));
  stop_requested_ = global[1] > 0.0;
  const double half_skin = 0.5 * opt_.neighbor.skin;
  if (global[0] > half_skin * half_skin) {
    PetscCall(rebuild());
    if (auto_dt_) {
      double dt_f1 = 0.0;
      PetscCall(estimate_time_step(dt_f1));
      dt_next_ = opt_.time.safety * dt_f1;  // takes effect from the next step
    }
  } else {
    ScopedEvent e(ev.halo);
    if (!halo_pruned_) PetscCall(prune_halo_to_lists());  // the first forward since the build
    PetscCall(par::forward_halo(comm_, halo_, bodies_, forward_roles()));
    for (const std::unique_ptr<Module>& m : modules_) m->after_halo_forward(halo_.refreshed);
  }
  PetscCall(compute_forces(true, false));
  // The second half kick is left pending: velocities stay at the half step between steps and
  // full-step values are formed on demand (full_velocity), so each step touches the bodies once.
  pending_half_dt_ = 0.5 * dt_;
  ++step_;
  for (const std::unique_ptr<Module>& m : modules_) PetscCall(m->end_of_step());
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::run() {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  PetscCall(PetscLogStagePush(ev.stage_loop));
  const double t0 = wall_clock();
  first_step_ = step_;
  const auto& o = opt_.output;
  const bool progress = o.progress_seconds > 0 || o.progress_every > 0;
  progress_.start = progress_.wall = t0;
  if (progress) PetscCall(progress_row());  // the header and the start
  bool stopped_early = false;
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
    if (step_ % o.series_every == 0 || cycle_row) PetscCall(write_series_row());
    if (o.snapshots && o.snapshot_every > 0 && step_ % o.snapshot_every == 0) PetscCall(write_snapshot());
    if (opt_.checkpoint.every > 0 && step_ % opt_.checkpoint.every == 0) PetscCall(write_checkpoint(opt_.checkpoint.file));
    // Wall-clock decisions, the walltime stop and a progress row every -output_progress_seconds:
    // rank 0's clock decides every 100 steps and broadcasts, so all ranks agree.
    int clock[2] = {0, 0};
    if ((opt_.checkpoint.walltime > 0 || o.progress_seconds > 0) && step_ % 100 == 0) {
      if (rank_ == 0) {
        const double now = wall_clock();
        clock[0] = opt_.checkpoint.walltime > 0 && now - t0 > opt_.checkpoint.walltime;
        clock[1] = o.progress_seconds > 0 && now - progress_.wall >= o.progress_seconds;
      }
      PetscCallMPI(MPI_Bcast(clock, 2, MPI_INT, 0, comm_));
    }
    const int over = clock[0];
    if (clock[1] || (o.progress_every > 0 && step_ % o.progress_every == 0)) PetscCall(progress_row());
    if (cycle_row && opt_.train.stop_at_end && cycle == (double)last_cycle) {
      PetscCall(PetscPrintf(comm_, "train load: %lld cycles done at step %lld (t = %.9g s)\n", last_cycle, step_, time_));
      break;  // a normal end, as below
    }
    // A module may end the run normally (the bed at rest): final series row, snapshot and
    // checkpoint as after the last step.
    if (std::any_of(modules_.begin(), modules_.end(), [](const std::unique_ptr<Module>& m) { return m->stop_run(); })) break;
    if (stop_requested_ || over) {
      PetscCall(PetscPrintf(comm_, "%s at step %lld: writing checkpoint %s and stopping\n",
                            over ? "wall-clock limit reached" : "termination signal", step_, opt_.checkpoint.file.c_str()));
      stopped_early = true;
      break;
    }
  }
  PetscCall(PetscLogStagePop());
  if (last_row_step_ != step_) PetscCall(write_series_row());
  PetscCall(series_->flush());  // series.h5 complete at a normal end (it may lag series.csv in between)
  // The modules' closing reports (the bed's, in bed preparation).
  for (const std::unique_ptr<Module>& m : modules_) PetscCall(m->after_run());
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
  // The decomposition at the end: owned bodies per rank (min, max), ghosts per owned body and halo
  // bytes sent per step (max over ranks): what a second rank pays for (docs/scaling.md).
  double dec[4] = {-(double)bodies_.n_owned, (double)bodies_.n_owned,
                   bodies_.n_owned > 0 ? (double)bodies_.n_ghost() / (double)bodies_.n_owned : 0.0, (double)(halo_.rows_forward * bodies_.packed_size(forward_roles()))};
  double dec_max[4];
  PetscCallMPI(MPI_Allreduce(dec, dec_max, 4, MPI_DOUBLE, MPI_MAX, comm_));
  PetscCall(PetscPrintf(comm_,
                        "done: %lld steps in %.3f s (%.3f Mparticle-steps/s), %lld bodies, %lld rebuilds, %lld repartitions, %lld migrated\n"
                        "      contacts %lld pair + %lld wall, max contact force %.6e N, E_kin %.6e J, energy residual %.3e (relative %.3e)\n"
                        "      memory: %.0f bytes per body (max over ranks)\n"
                        "      decomposition: %d ranks, %.0f-%.0f owned bodies per rank, %.3f ghosts per owned body, %.0f halo bytes sent per step (max over ranks)\n",
                        (long long)steps, elapsed, elapsed > 0 ? steps * n_global_ / elapsed * 1e-6 : 0.0, n_global_, rebuilds_,
                        repartitions_, moved_all, np, nw, fmax, r.stored.kinetic, r.residual, r.relative_residual, bpb_max, size_,
                        -dec_max[0], dec_max[1], dec_max[2], dec_max[3]));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
