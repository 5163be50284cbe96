#pragma once
/*
 * Checkpoint file (versioned HDF5, docs/output.md): everything the next step reads, so a restart
 * on any rank count continues bit for bit: every kRestart body field (positions, velocities,
 * orientation, the last forces, the Verlet reference positions, ...), the contact history of
 * every contact (with the blocks of both ends, so a restart can route each record to the owners),
 * wall states, energy accumulators, step, time and time step, and the clump templates (a restart
 * needs no template file). Written under a temporary name and
 * renamed, so a crash during the write leaves the previous checkpoint intact.
 */
#include "dem/physics/wall.hpp"
#include "dem/core/body_store.hpp"
#include "dem/core/clump_shapes.hpp"
#include "dem/neighbor/bond_list.hpp"
#include "dem/neighbor/pair_list.hpp"

#include <petscsys.h>
#include "dem/util/error.hpp"

#include <array>
#include <limits>
#include <string>
#include <vector>

namespace dem::io {

/// 2: contact keys carry parts, kind, sub; 3: bonds, halo width; 4: clumps; 5: the rank-dependent
/// bookkeeping in group /rank_dependent (version 4 is still read: those values at the root).
constexpr std::int64_t kCheckpointVersion = 5;
constexpr std::int64_t kOldestCheckpointVersion = 4;

struct CheckpointScalars {
  std::int64_t step = 0;
  double time = 0.0, dt = 0.0, dt_next = 0.0;
  double pending_half_dt = 0.0;  ///< velocities are stored at the half step, lacking this kick
  double dt_estimate = 0.0;      ///< the f = 1 estimate dt_next came from (automatic dt; absent in older checkpoints: 0)
  std::int64_t n_global = 0, rebuilds = 0, rebuilds_since_check = 0;
  std::array<double, 7> energy_acc{};  ///< global accumulators (EnergyAccumulators order)
  std::array<double, 3> baseline{};    ///< stored energies at the start of tracking
  double work_scale = 0.0;
  std::array<double, 3> grid_lo{}, grid_hi{};
  std::array<double, 3> grid_n{};
  double halo_width = 0.0;          ///< block grid and order-key scale of the run
  std::int64_t bonds_created = 0;   ///< the glue has bonded the bed (never again in this run)
  double critical_size = 0.0;       ///< D of the glue [m]
  std::int64_t bonds_broken = 0;    ///< bonds broken so far
  double train_origin = -1.0;       ///< time origin of the train load; < 0: no train load in this run (older checkpoints: absent)
  std::int64_t cycles_started = 0;  ///< the train load's cycles have started (the protocol's reset is done; absent: 0)
  double settlement_reference = std::numeric_limits<double>::quiet_NaN();  ///< sleeper height when the cycles started [m] (NaN before; older checkpoints: absent)
  /// The sleeper report's per-cycle settlement peaks (app/modules/sleeper_report.hpp): the train
  /// cycle they belong to, its largest settlement so far, and the previous cycle's [m]. NaN:
  /// none yet (older checkpoints: absent).
  double settlement_peak_cycle = std::numeric_limits<double>::quiet_NaN();
  double settlement_cycle_peak = std::numeric_limits<double>::quiet_NaN();
  double settlement_previous_cycle_peak = std::numeric_limits<double>::quiet_NaN();
  /// Sleeper face energy bins (group /sleeper_faces; app/sleeper_faces.hpp): the global totals,
  /// rank 0's are written. bins_u = 0: no group (no sleeper, or a checkpoint written before it).
  std::int64_t sleeper_bins_u = 0, sleeper_bins_v = 0;
  std::vector<double> sleeper_slip, sleeper_dashpot;  ///< SleeperFaceGrid::slots() values each [J]
  /// The options of the run that wrote it (root attribute provenance_options, io/provenance.hpp);
  /// empty in older checkpoints. Read only: a writer writes the current run's provenance.
  std::string provenance_options;

  /// Every attribute of the file's root as (name, field, optional), in file order: the writer and
  /// the reader walk this one list. An optional attribute may be absent from a checkpoint written
  /// before it existed; the field then keeps its default. (The sleeper bins are a group of their own.)
  template <class Self, class Visit>
  static void for_each_attribute(Self& s, Visit&& visit) {
    visit("step", s.step, false);
    visit("time", s.time, false);
    visit("dt", s.dt, false);
    visit("dt_next", s.dt_next, false);
    visit("pending_half_dt", s.pending_half_dt, false);
    visit("n_global", s.n_global, false);
    visit("energy_baseline", s.baseline, false);
    visit("grid_lo", s.grid_lo, false);
    visit("grid_hi", s.grid_hi, false);
    visit("grid_n", s.grid_n, false);
    visit("halo_width", s.halo_width, false);
    visit("bonds_created", s.bonds_created, false);
    visit("train_origin", s.train_origin, true);
    visit("cycles_started", s.cycles_started, true);
    visit("settlement_reference", s.settlement_reference, true);
    visit("critical_size", s.critical_size, false);
    visit("bonds_broken", s.bonds_broken, false);
    visit("dt_estimate", s.dt_estimate, true);
    visit("settlement_peak_cycle", s.settlement_peak_cycle, true);
    visit("settlement_cycle_peak", s.settlement_cycle_peak, true);
    visit("settlement_previous_cycle_peak", s.settlement_previous_cycle_peak, true);
  }

  /// The attributes whose values depend on the rank count (group /rank_dependent; at the root in
  /// version 4): rebuild counts (a repartition forces one) and the energy accumulators, which are
  /// rank-local sums in floating point (their rounding follows the partition). They steer nothing
  /// in the trajectory; everything outside this group is the same bits on any rank count.
  template <class Self, class Visit>
  static void for_each_rank_dependent(Self& s, Visit&& visit) {
    visit("rebuilds", s.rebuilds, false);
    visit("rebuilds_since_check", s.rebuilds_since_check, false);
    visit("energy_accumulators", s.energy_acc, false);
    visit("energy_work_scale", s.work_scale, false);
  }
};

/// Bonds of one rank for a checkpoint: each bond once over all ranks, with the blocks of its ends.
struct BondRows {
  std::vector<nbr::BondRecord> recs;
  std::vector<std::int64_t> block_lo, block_hi;
};

/// Collective. `bodies` rows [0, n_owned) are written; `recs` are this rank's records (each
/// contact once over all ranks) with the blocks of their ends.
PetscErrorCode write_checkpoint_file(MPI_Comm comm, const std::string& path, const CheckpointScalars& sc,
                                     BodyStore& bodies, const std::vector<nbr::HistoryRecord>& recs,
                                     const std::vector<std::int64_t>& block_lo, const std::vector<std::int64_t>& block_hi,
                                     const BondRows& bonds, const std::vector<Wall>& walls, const ShapeTable& shapes,
                                     double debug_stall);

/// Collective. Each rank receives a contiguous slice of bodies (as owned, unsorted) and records;
/// wall states are restored into `walls` (which must be built from the same options).
PetscErrorCode read_checkpoint_file(MPI_Comm comm, const std::string& path, CheckpointScalars& sc, BodyStore& bodies,
                                    std::vector<nbr::HistoryRecord>& recs, std::vector<std::int64_t>& block_lo,
                                    std::vector<std::int64_t>& block_hi, BondRows& bonds, std::vector<Wall>& walls,
                                    ShapeTable& shapes);

}  // namespace dem::io
