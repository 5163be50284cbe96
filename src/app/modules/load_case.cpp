/*
 * The load-case module: the train load's time origin and the start of its cycles.
 */
#include "dem/app/modules/load_case.hpp"

#include "dem/app/simulation.hpp"
#include "dem/io/checkpoint.hpp"

#include <cstdio>

namespace dem {

LoadCase::LoadCase(Scene& scene, const std::vector<Wall>& walls)
    : scene_(scene), train_(make_train_loading(scene.opt, walls)) {
  // The train load's time origin (TrainOptions::start): a load case counts its ramp, hold and cycles
  // from its own start, also when it restarts from a prepared bed at t > 0.
  train_.origin = scene.opt.train.start >= 0.0 ? scene.opt.train.start : 0.0;
}

PetscErrorCode LoadCase::read_checkpoint(const io::CheckpointScalars& sc) {
  const io::TrainOptions& o = scene_.opt.train;
  train_.origin = o.start >= 0.0 ? o.start : sc.train_origin >= 0.0 ? sc.train_origin : sc.time;
  // The protocol's state belongs to the load case whose origin the checkpoint stored: the same case
  // when the origin is taken from the checkpoint or given as the stored one (a case started from a
  // seated bed names its origin, and its restarts name the same).
  const bool same_case = sc.train_origin >= 0.0 && (o.start < 0.0 || o.start == sc.train_origin);
  cycles_started_ = same_case && sc.cycles_started != 0;
  return PETSC_SUCCESS;
}

PetscErrorCode LoadCase::write_checkpoint(io::CheckpointScalars& sc, io::BondRows&) {
  sc.train_origin = train_.origin;
  sc.cycles_started = cycles_started_ ? 1 : 0;
  return PETSC_SUCCESS;
}

PetscErrorCode LoadCase::maybe_start_cycles() {
  PetscFunctionBeginUser;
  const io::RunOptions& opt = scene_.opt;
  // The time is the same on every rank, so is the decision. The step that reaches the cycles' start
  // ends the hold: the bed has equilibrated under f(0) and bonds now form at zero force (A13).
  if (cycles_started_ || scene_.time < train_.origin + opt.train.load.cycles_start()) PetscFunctionReturn(PETSC_SUCCESS);
  cycles_started_ = true;
  Simulation& engine = scene_.engine;
  if (!engine.bonds_created() && opt.bond.create == io::BondCreate::Cycles && opt.bonds_requested()) PetscCall(engine.create_bonds());
  // Every sleeper (the box test's one, a track's N) measures its settlement from its z now.
  for (Wall& w : scene_.walls)
    if (w.shape == phys::WallShape::Box) w.settlement_z0 = w.x.z();
  // A new budget from the state now: the cycles' energies start at zero, as in the paper's
  // figures; the residual keeps its meaning (input = stored change + dissipated, from here on).
  if (opt.train.reset) PetscCall(engine.restart_energy_budget());
  char where[96];
  if (opt.track.enabled()) std::snprintf(where, sizeof where, "of each of the %d sleepers measured from its z now", (int)opt.track.sleepers);
  else std::snprintf(where, sizeof where, "measured from the sleeper at z = %.9g m", engine.settlement_reference());
  PetscCall(PetscPrintf(scene_.comm, "train cycles start at step %lld (t = %.9g s): %s%ssettlement %s\n", scene_.step, scene_.time,
                        engine.bonds_created() ? "the bed is bonded; " : "",
                        opt.train.reset ? (scene_.sleeper_faces ? "energy budget and sleeper-face bins restarted; " : "energy budget restarted; ") : "",
                        where));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
