#pragma once
/*
 * Energy budget (physics spec §3), in increments from the start of tracking:
 *   dE_body + dE_boundary = dE_kin + dE_strain + dE_bond + E_slip + E_dashpot + E_local + E_break + E_release
 * Every term is accumulated from its own formula (none is the remainder), so the residual measures
 * the integration error and any missing term. Accumulators are rank-local and reduced only at
 * output times; stored terms are evaluated from the state at output times.
 */
#include "dem/app/series_column.hpp"

#include <mpi.h>

#include <array>
#include <string>

namespace dem {

/// Accumulated (path) terms, rank-local partial sums.
struct EnergyAccumulators {
  double body_work = 0.0;      ///< gravity and applied loads on bodies (incl. the sleeper) [J]
  double boundary_work = 0.0;  ///< work of kinematic walls on the bodies [J]
  double slip = 0.0;           ///< friction [J]
  double dashpot = 0.0;        ///< viscous dashpots [J]
  double local_damping = 0.0;  ///< Cundall local damping [J]
  double release = 0.0;        ///< strain energy lost when contacts open [J]
  double bond_break = 0.0;     ///< bond strain energy released at breakage [J]
  static constexpr int kCount = 7;
  double* data() { return &body_work; }
  const double* data() const { return &body_work; }
};

/// Stored (state) terms, evaluated at one instant.
struct EnergyStored {
  double kinetic = 0.0;     ///< translational + rotational [J]
  double strain = 0.0;      ///< linear springs [J]
  double bond_strain = 0.0; ///< parallel bonds (the paper's "viscous strain energy") [J]
  static constexpr int kCount = 3;
  double* data() { return &kinetic; }
  const double* data() const { return &kinetic; }
};

struct EnergyReport {
  EnergyAccumulators acc;     ///< global, since tracking started
  EnergyStored stored;        ///< global, now
  EnergyStored baseline;      ///< global, at the start of tracking
  double input = 0.0;         ///< dE_body + dE_boundary
  double output = 0.0;        ///< stored changes + dissipated
  double residual = 0.0;      ///< input - output
  double work_scale = 0.0;    ///< max(stored energy at t0, largest |work in| at a series row, |work in| now)
  double relative_residual = 0.0;  ///< |residual| / work_scale
};

EnergyReport make_energy_report(const EnergyAccumulators& acc_global, const EnergyStored& now,
                                const EnergyStored& baseline, double work_scale);

/// The series columns of the energy budget (names and units), in EnergyReport order.
std::array<SeriesColumn, 13> energy_series_columns();
std::array<double, 13> energy_columns(const EnergyReport& r);

/// Index of the accumulator named `term` (slip, dashpot, ...) or -1.
int accumulator_index(const std::string& term);

/// A run's energy budget: the path terms booked as it goes (rank-local tallies), the stored terms
/// at the start of tracking (global baseline) and the residual's scale. Every scene has one: its
/// columns are in every series and its state in every checkpoint; with -energy_track false nothing
/// books into it. The stored terms now come from the caller (they sum over the modules).
class EnergyBudget {
 public:
  EnergyBudget() { mask_.fill(1.0); }
  /// -energy_debug_skip: leave the term out of every booking (a test of the residual); false if
  /// no accumulator has that name.
  bool skip(const std::string& term);
  /// The rank-local tallies the integrator and the modules book into, and the skip mask's factors.
  EnergyAccumulators& tallies() { return acc_; }
  const std::array<double, EnergyAccumulators::kCount>& mask() const { return mask_; }
  /// A force evaluation's increments: slip, dashpot, release, bond break.
  void book_force_increments(const double inc[4]);
  /// Work of body forces (gravity, applied loads) and of kinematic walls.
  void book_work(double body, double boundary);
  /// Tracking starts again from the stored energies `now` (global): tallies to zero.
  void restart(const EnergyStored& now);
  /// The budget with the stored energies `now` (collective: the tallies are summed over ranks).
  int report(MPI_Comm comm, const EnergyStored& now, EnergyReport& r) const;
  /// A series row was written: the residual's scale keeps the largest work put in at any row (so
  /// it does not depend on how often progress lines or tests ask for a report).
  void note_series_row(const EnergyReport& r);
  /// The tallies summed over ranks (collective), for a checkpoint.
  int global_tallies(MPI_Comm comm, EnergyAccumulators& out) const;
  const EnergyStored& baseline() const { return baseline_; }
  double work_scale() const { return work_scale_; }
  /// A restart: the checkpoint's global tallies go to one rank (`keep_tallies`), the others start
  /// from zero, so the sum over ranks is the checkpoint's.
  void load(const double* tallies, bool keep_tallies, const double* baseline, double work_scale);

 private:
  EnergyAccumulators acc_;
  EnergyStored baseline_;
  double work_scale_ = 0.0;
  std::array<double, EnergyAccumulators::kCount> mask_{};
};

}  // namespace dem
