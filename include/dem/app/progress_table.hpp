#pragma once
/*
 * The progress table on standard output (the LAMMPS thermo habit): a header line, then one row
 * per report, with the columns -output_progress_columns chooses. Formatting only, free of MPI and
 * PETSc; src/app/progress.cpp fills the values.
 */
#include <array>
#include <string>

namespace dem {

/// Columns in table order (the bits of -output_progress_columns).
enum ProgressColumn : unsigned {
  kColStep,        ///< step index
  kColTime,        ///< simulated time [s]
  kColDt,          ///< time step [s]
  kColWall,        ///< wall time since the run (this job) started [s]
  kColRate,        ///< steps per second since the last row
  kColEta,         ///< wall time left [s], printed h:mm:ss
  kColCycle,       ///< train cycle (0-based; -1 in the ramp and hold)
  kColSettlement,  ///< sleeper settlement [mm]
  kColKinetic,     ///< kinetic energy [J]
  kColResidual,    ///< relative energy residual
  kColContacts,    ///< active contacts (pairs and walls)
  kColBonds,       ///< intact glue bonds (stored entries)
  kColCount
};

/// The names -output_progress_columns takes, in table order.
const std::array<const char*, kColCount>& progress_column_names();

class ProgressTable {
 public:
  /// `columns`: bits of ProgressColumn.
  explicit ProgressTable(unsigned columns = 0) : columns_(columns) {}
  unsigned columns() const { return columns_; }
  bool has(ProgressColumn c) const { return (columns_ >> c) & 1u; }
  std::string header() const;
  /// One row. A NaN value prints as '-'; `eta_is_bound`: the ETA is an upper bound (the run may
  /// stop earlier, at rest), printed with a leading '<'.
  std::string row(const std::array<double, kColCount>& values, bool eta_is_bound) const;

 private:
  unsigned columns_;
};

/// Seconds as h:mm:ss (hours may exceed 24); '-' for a negative or non-finite value.
std::string format_hms(double seconds);

}  // namespace dem
