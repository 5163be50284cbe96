/*
 * What a run tells its user on standard output while it runs: the start-up banner (what runs, how
 * the time step was chosen, where the files go) and the progress table (app/progress_table.hpp).
 * Output only: nothing here changes the state.
 */
#include "dem/app/modules/load_case.hpp"
#include "dem/app/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace dem {

namespace {

std::string every_text(long long every, const char* what) {
  return every > 0 ? std::string(what) + " every " + std::to_string(every) + " steps" : std::string("no periodic ") + what;
}

}  // namespace

void Simulation::choose_progress_columns() {
  unsigned cols = opt_.output.progress_columns;
  // Only what the scene has: no train load, no cycle; no sleeper, no settlement; no glue, no bonds.
  if (!load_case_) cols &= ~(1u << kColCycle);
  if (!load_case_ || sleeper_wall() < 0) cols &= ~(1u << kColSettlement);
  if (!glue_bonds_) cols &= ~(1u << kColBonds);
  progress_.table = ProgressTable(cols);
}

PetscErrorCode Simulation::print_banner() {
  PetscFunctionBeginUser;
  long long local[3] = {0, 0, 0};  // stones, spheres, pebbles
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) ++local[clumps() && bodies_.shape[i] >= 0 ? 0 : 1];
  if (clumps()) local[2] = (long long)pebbles_.rows.n_owned;
  long long global[3];
  PetscCallMPI(MPI_Allreduce(local, global, 3, MPI_LONG_LONG, MPI_SUM, comm_));
  const long long owned = (long long)bodies_.n_owned;
  long long least = owned, most = owned;
  PetscCallMPI(MPI_Allreduce(&owned, &least, 1, MPI_LONG_LONG, MPI_MIN, comm_));
  PetscCallMPI(MPI_Allreduce(&owned, &most, 1, MPI_LONG_LONG, MPI_MAX, comm_));
  const long long dynamic = std::count_if(walls_.begin(), walls_.end(), [](const Wall& w) { return w.dynamic(); });
  std::string bodies = std::to_string(global[0]) + " stones (" + std::to_string(global[2]) + " pebbles, " +
                       std::to_string(shapes_.size()) + " templates) and " + std::to_string(global[1]) + " spheres";
  if (!clumps()) bodies = std::to_string(global[1]) + " spheres";
  PetscCall(PetscPrintf(comm_, "run: %s; %zu walls (%lld dynamic)%s\n", bodies.c_str(), walls_.size(), dynamic,
                        load_case_ ? "; train load" : ""));
  if (glue_bonds_ && bonds_created()) {
    BondCensus c;
    long long broken = 0;
    PetscCall(count_bonds(c, broken));
    PetscCall(PetscPrintf(comm_, "run: bonds BB-C %lld, BB-N %lld, BS-C %lld, BS-N %lld (%lld stored, %lld broken)\n", c.by_type[0],
                          c.by_type[1], c.by_type[2], c.by_type[3], c.entries, broken));
  }
  PetscCall(PetscPrintf(comm_, "run: %d rank%s, %d x %d x %d blocks, %lld-%lld bodies per rank\n", size_, size_ > 1 ? "s" : "",
                        grid_.n[0], grid_.n[1], grid_.n[2], least, most));
  if (auto_dt_ && dt_estimate_ > 0.0)
    PetscCall(PetscPrintf(comm_, "run: dt %.4e s = %g (-time_safety) x the critical estimate %.4e s, estimated again at every rebuild\n",
                          dt_next_, opt_.time.safety, dt_estimate_));
  else if (auto_dt_)  // a checkpoint of an older build, without its estimate
    PetscCall(PetscPrintf(comm_, "run: dt %.4e s from the checkpoint; -time_safety %g applies from the next estimate (at a rebuild)\n",
                          dt_next_, opt_.time.safety));
  else
    PetscCall(PetscPrintf(comm_, "run: dt %.4e s given (-time_dt)\n", dt_next_));
  const auto& o = opt_.output;
  std::string progress = o.progress_seconds > 0 ? "a progress row every " + std::to_string((int)std::lround(o.progress_seconds)) + " s" : "";
  if (o.progress_every > 0)
    progress += (progress.empty() ? "" : " and ") + std::string("every ") + std::to_string((long long)o.progress_every) + " steps";
  const std::string end = load_case_ && opt_.train.stop_at_end
                              ? " or the end of train cycle " + std::to_string((long long)opt_.train.load.cycles)
                              : "";
  PetscCall(PetscPrintf(comm_, "run: from step %lld to %lld%s; to %s/: series every %lld steps, %s, %s%s%s\n", step_,
                        (long long)opt_.time.steps, end.c_str(), o.dir.c_str(), (long long)o.series_every,
                        o.snapshots ? every_text(o.snapshot_every, "snapshots").c_str() : "no snapshots",
                        every_text(opt_.checkpoint.every, "checkpoint").c_str(), progress.empty() ? "" : ", ", progress.c_str()));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::progress_row() {
  PetscFunctionBeginUser;
  ProgressTable& table = progress_.table;
  if (!table.columns()) PetscFunctionReturn(PETSC_SUCCESS);
  const double now = wall_clock();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::array<double, kColCount> v;
  v.fill(nan);
  v[kColStep] = (double)step_;
  v[kColTime] = time_;
  v[kColDt] = dt_next_;
  v[kColWall] = now - progress_.start;
  EnergyReport r;
  PetscCall(energy_report(r));
  v[kColKinetic] = r.stored.kinetic;
  v[kColResidual] = r.relative_residual;
  if (table.has(kColContacts)) {
    long long np = 0, nw = 0;
    double fmax = 0.0;
    PetscCall(count_contacts(np, nw, fmax));
    v[kColContacts] = (double)(np + nw);
  }
  if (table.has(kColBonds) && bonds_created()) {
    BondCensus c;
    long long broken = 0;
    PetscCall(count_bonds(c, broken));
    v[kColBonds] = (double)c.entries;
  }
  if (table.has(kColCycle)) v[kColCycle] = train_cycle();
  if (table.has(kColSettlement)) v[kColSettlement] = 1e3 * (settlement_reference() - walls_[(std::size_t)sleeper_wall()].x.z());
  // Rate and ETA over the last interval (rank 0's clock prints): the time step and the cost per
  // step change along a run. The end is -time_steps, or the last train cycle's end when that ends
  // the run, whichever comes first; with -time_stop_at_rest the run may end earlier (a bound).
  const double wall = now - progress_.wall;
  bool bound = false;
  if (progress_.rows > 0 && wall > 0.0 && step_ > progress_.step) {
    const double rate = (double)(step_ - progress_.step) / wall, sim_rate = (time_ - progress_.time) / wall;
    v[kColRate] = rate;
    double eta = (double)(opt_.time.steps - step_) / rate;
    if (load_case_ && opt_.train.stop_at_end && sim_rate > 0.0) eta = std::min(eta, std::max(0.0, load_case_->end_time() - time_) / sim_rate);
    v[kColEta] = eta;
    bound = opt_.time.stop_at_rest > 0.0;
  }
  if (progress_.rows % 40 == 0) PetscCall(PetscPrintf(comm_, "%s\n", table.header().c_str()));
  PetscCall(PetscPrintf(comm_, "%s\n", table.row(v, bound).c_str()));
  ++progress_.rows;
  progress_.wall = now;
  progress_.step = step_;
  progress_.time = time_;
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
