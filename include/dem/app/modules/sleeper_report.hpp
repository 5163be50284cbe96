#pragma once
/*
 * The box test's sleeper report (spec §10, A29; app/sleeper_faces.hpp): the fixed energy bins on
 * the sleeper's faces that the force loops fill, its contacts and bonds by face, its motion and the
 * paper's contact counts — series columns, the snapshot group /sleeper_faces and the bins in
 * checkpoints, and the settlement's peak in every train cycle (checked every step, so the resilient
 * settlement of a cycle is exact however sparse the series rows). Built only when the walls have the
 * box test's sleeper. Output only: nothing is read back into the physics.
 */
#include "dem/app/module.hpp"
#include "dem/app/sleeper_faces.hpp"

#include <limits>

namespace dem {

class SleeperReport final : public Module {
 public:
  /// `bins`: set up on the walls (SleeperFaceEnergy::setup), enabled.
  SleeperReport(Scene& scene, SleeperFaceEnergy bins) : scene_(scene), bins_(std::move(bins)) {}

  /// The bins continue from the checkpoint's global totals, held by rank 0 (the others start at zero).
  PetscErrorCode read_checkpoint(const io::CheckpointScalars& sc) override;
  /// What the bins booked before the budget's start is forgotten.
  void restart_budget() override { bins_.clear(); }
  /// The settlement's peak in the current train cycle, and the previous cycle's once it ends.
  PetscErrorCode end_of_step() override;
  void add_series_groups(std::vector<SeriesGroup>& groups) override;
  PetscErrorCode add_snapshot_fields(SnapshotContext& c) override;
  PetscErrorCode write_checkpoint(io::CheckpointScalars& sc, io::BondRows& rows) override;

  /// The rank-local bins the force loops fill (energy tracking on, owned rows).
  SleeperFaceEnergy& bins() { return bins_; }
  int wall() const { return bins_.wall(); }
  /// Sleeper contacts, bonds and accumulated energy bins by face, global. Collective.
  PetscErrorCode table(SleeperFaceTable& t) const;

 private:
  Scene& scene_;
  SleeperFaceEnergy bins_;
  SleeperFaceTable snapshot_table_;  ///< the table of the snapshot being written (its group writes it)
  double settlement() const;
  // Largest settlement [m] seen in train cycle peak_cycle_ (0-based; negative in ramp and hold) and
  // in the cycle before it; NaN until known. Equal on every rank (the sleeper's state is).
  double peak_cycle_ = std::numeric_limits<double>::quiet_NaN();
  double cycle_peak_ = std::numeric_limits<double>::quiet_NaN();
  double previous_cycle_peak_ = std::numeric_limits<double>::quiet_NaN();
};

}  // namespace dem
