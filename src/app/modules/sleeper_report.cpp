/*
 * The sleeper-report module: the face table, its series columns, snapshot group and checkpoint bins.
 */
#include "dem/app/modules/sleeper_report.hpp"

#include "dem/app/contact_census.hpp"
#include "dem/app/simulation.hpp"
#include "dem/io/checkpoint.hpp"
#include "dem/io/output.hpp"
#include "dem/util/error.hpp"

#include <cmath>

namespace dem {

PetscErrorCode SleeperReport::table(SleeperFaceTable& t) const {
  PetscFunctionBeginUser;
  const Simulation& sim = scene_.engine;
  const SleeperFaceCensus mine = census_sleeper_faces(scene_.rows(), sim.wall_pairs(), sim.bonds().walls, scene_.walls, bins_.wall());
  PetscCall(reduce_sleeper_faces(scene_.comm, bins_, mine, t));
  PetscFunctionReturn(PETSC_SUCCESS);
}

void SleeperReport::add_series_groups(std::vector<SeriesGroup>& groups) {
  // The box test's sleeper: contacts and energy by face, its motion (settlement = its z against
  // the start of a load case), the forces on it, and the paper's contact counts (A29).
  SeriesGroup sleeper{sleeper_face_series_columns(), [this](const EnergyReport&, std::vector<double>& row) -> PetscErrorCode {
                        PetscFunctionBeginUser;
                        SleeperFaceTable faces;
                        PetscCall(table(faces));
                        for (double c : sleeper_face_columns(faces)) row.push_back(c);
                        const Simulation& sim = scene_.engine;
                        const std::size_t k = (std::size_t)bins_.wall();
                        const Wall& w = scene_.walls[k];
                        // train_cycle: the load's cycle number counted from 0 (< 0 in ramp and hold;
                        // NaN without the train load); settlement: how far the sleeper sank since the
                        // cycles started (NaN before).
                        for (double c : {w.x.z(), sim.wall_full_velocity(k).z(), w.force.z(),
                                         w.dynamic() ? sim.applied_force(k, scene_.time).z() : 0.0, sim.train_cycle(),
                                         settlement()})
                          row.push_back(c);
                        // Bonded or touching pairs once, bond force included.
                        ContactCensus a29;
                        const std::int32_t* body_of_row = scene_.clumps() ? scene_.pebbles.body.data() : nullptr;
                        PetscCall(reduce_contact_census(
                            scene_.comm, census_contacts(scene_.rows(), body_of_row, sim.pairs(), sim.wall_pairs(), sim.bonds(), (int)k), a29));
                        for (double c : {(double)a29.ballast_ballast, (double)a29.stone_pairs, (double)a29.sleeper_ballast,
                                         (double)a29.box_wall, a29.max_force_ballast_ballast, a29.max_force_sleeper_ballast})
                          row.push_back(c);
                        // Permanent and resilient settlement per cycle: the peak since this cycle
                        // began, and the whole previous cycle's peak (at a cycle's first row, the
                        // peak of the cycle that just ended; its permanent part is `settlement` there).
                        row.push_back(cycle_peak_);
                        row.push_back(previous_cycle_peak_);
                        PetscFunctionReturn(PETSC_SUCCESS);
                      }};
  for (SeriesColumn c : {SeriesColumn{"sleeper_z", "m"}, {"sleeper_vz", "m/s"}, {"sleeper_contact_force_z", "N"},
                         {"sleeper_applied_force_z", "N"}, {"train_cycle", "1"}, {"settlement", "m"},
                         {"contacts_ballast_ballast", "1"}, {"stone_pairs_in_contact", "1"}, {"contacts_sleeper_ballast", "1"},
                         {"contacts_box_wall", "1"}, {"max_force_ballast_ballast", "N"}, {"max_force_sleeper_ballast", "N"},
                         {"settlement_cycle_peak", "m"}, {"settlement_previous_cycle_peak", "m"}})
    sleeper.columns.push_back(std::move(c));
  groups.push_back(std::move(sleeper));
}

double SleeperReport::settlement() const {
  const Wall& w = scene_.walls[(std::size_t)bins_.wall()];
  return w.settlement_z0 - w.x.z();  // NaN before the cycles start
}

PetscErrorCode SleeperReport::end_of_step() {
  const double cycle = scene_.engine.train_cycle(), s = settlement();
  if (!(cycle == peak_cycle_)) {  // a new cycle (or the first step): its peak starts here
    if (peak_cycle_ >= 0.0) previous_cycle_peak_ = cycle_peak_;
    peak_cycle_ = cycle;
    cycle_peak_ = s;
  } else if (std::isnan(cycle_peak_) || s > cycle_peak_) {
    cycle_peak_ = s;
  }
  return PETSC_SUCCESS;
}

PetscErrorCode SleeperReport::add_snapshot_fields(SnapshotContext& c) {
  PetscFunctionBeginUser;
  PetscCall(table(snapshot_table_));
  c.data.module_groups.push_back(
      [this](MPI_Comm comm, hid_t file) { return write_sleeper_faces_group(comm, file, "sleeper_faces", snapshot_table_); });
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SleeperReport::write_checkpoint(io::CheckpointScalars& sc, io::BondRows&) {
  PetscFunctionBeginUser;
  // The bins' global totals (rank 0 writes them; a restart gives them back to its rank 0).
  SleeperFaceTable faces;
  PetscCall(table(faces));
  sc.sleeper_bins_u = faces.grid.nu;
  sc.sleeper_bins_v = faces.grid.nv;
  sc.sleeper_slip = std::move(faces.slip);
  sc.sleeper_dashpot = std::move(faces.dashpot);
  sc.settlement_peak_cycle = peak_cycle_;
  sc.settlement_cycle_peak = cycle_peak_;
  sc.settlement_previous_cycle_peak = previous_cycle_peak_;
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode SleeperReport::read_checkpoint(const io::CheckpointScalars& sc) {
  PetscFunctionBeginUser;
  // The peaks continue within the same load case only (its cycles count from the stored origin;
  // a case that starts from a bed or a seated bed counts its own).
  if (sc.train_origin >= 0.0 && sc.train_origin == scene_.engine.train_origin()) {
    peak_cycle_ = sc.settlement_peak_cycle;
    cycle_peak_ = sc.settlement_cycle_peak;
    previous_cycle_peak_ = sc.settlement_previous_cycle_peak;
  }
  if (sc.sleeper_bins_u == 0) PetscFunctionReturn(PETSC_SUCCESS);  // written without bins: they start at zero
  const SleeperFaceGrid& grid = bins_.grid();
  DEM_CHECK_COLLECTIVE(sc.sleeper_bins_u == grid.nu && sc.sleeper_bins_v == grid.nv && sc.sleeper_slip.size() == grid.slots(),
                       scene_.comm, "Option -sleeper_bins %d,%d: the checkpoint '%s' has %lld,%lld bins; restart with the same bins",
                       grid.nu, grid.nv, scene_.opt.checkpoint.restart.c_str(), (long long)sc.sleeper_bins_u,
                       (long long)sc.sleeper_bins_v);
  if (scene_.rank == 0) bins_.assign(sc.sleeper_slip, sc.sleeper_dashpot);
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
