/*
 * The load-case protocol: the train load's time origin and the start of its cycles.
 */
#include "dem/app/simulation.hpp"

#include <cstdio>

namespace dem {

void Simulation::set_train_origin(double t0) {
  // The train load's time origin (TrainOptions::start): a load case counts its ramp, hold and cycles
  // from its own start, also when it restarts from a prepared bed at t > 0.
  train_.origin = t0;
}

PetscErrorCode Simulation::maybe_start_cycles() {
  PetscFunctionBeginUser;
  // time_ is the same on every rank, so is the decision. The step that reaches the cycles' start
  // ends the hold: the bed has equilibrated under f(0) and bonds now form at zero force (A13).
  if (!opt_.train.enable || cycles_started_ || time_ < train_.origin + opt_.train.load.cycles_start())
    PetscFunctionReturn(PETSC_SUCCESS);
  cycles_started_ = true;
  if (!bonds_created() && opt_.bond.create == io::BondCreate::Cycles && opt_.bonds_requested()) PetscCall(create_bonds());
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
                        bonds_created() ? "the bed is bonded; " : "",
                        opt_.train.reset ? (sleeper_faces_.enabled() ? "energy budget and sleeper-face bins restarted; " : "energy budget restarted; ") : "",
                        where));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
