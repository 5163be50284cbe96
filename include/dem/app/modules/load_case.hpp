#pragma once
/*
 * The load case (spec §7, docs/load_cases.md): the train load on the walls it drives and the
 * protocol at the start of its cycles. Built only with -train_enable.
 */
#include "dem/app/module.hpp"
#include "dem/app/train_loading.hpp"

namespace dem {

class LoadCase final : public Module {
 public:
  /// `walls` as the options build them (a restart moves them later): they fix which walls the
  /// train drives and when it reaches each. A fresh start counts the load from -train_start (or 0).
  LoadCase(Scene& scene, const std::vector<Wall>& walls);

  /// A restarted load case keeps its origin and protocol state; a case started from a prepared
  /// bed (no train load in it) counts from its own start, the checkpoint's time.
  PetscErrorCode read_checkpoint(const io::CheckpointScalars& sc) override;
  /// The protocol, checked after set-up and after every step (maybe_start_cycles).
  PetscErrorCode after_setup() override { return maybe_start_cycles(); }
  PetscErrorCode end_of_step() override { return maybe_start_cycles(); }
  PetscErrorCode write_checkpoint(io::CheckpointScalars& sc, io::BondRows& rows) override;

  const TrainLoading& loading() const { return train_; }
  /// Simulation time of the train load's t = 0 (-train_start; TrainOptions::start).
  double origin() const { return train_.origin; }
  bool cycles_started() const { return cycles_started_; }
  /// The load's cycle number at time t (0-based; negative in ramp and hold), at the last sleeper.
  double cycle(double t) const { return train_.load.cycle_of(t - train_.origin, train_.delay_max()); }
  /// Simulation time at which the last sleeper has had every cycle [s].
  double end_time() const { return train_.origin + scene_.opt.train.load.cycles_end() + train_.delay_max(); }

 private:
  /// At the first step whose time reaches the cycles' start (once): bond the bed (-bond_create
  /// cycles), take the settlement references, restart the energy budget and the face bins
  /// (-train_reset). Collective.
  PetscErrorCode maybe_start_cycles();

  Scene& scene_;
  TrainLoading train_;
  bool cycles_started_ = false;
};

}  // namespace dem
