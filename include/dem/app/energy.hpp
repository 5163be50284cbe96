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

}  // namespace dem
