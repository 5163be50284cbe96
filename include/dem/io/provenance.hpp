#pragma once
/*
 * Provenance of a run (issue 20): the options as run, the code version, the rank count, the host
 * and the date. Every HDF5 file the run writes (series.h5, snapshots, checkpoints) carries them as
 * root attributes `provenance_*` (docs/output.md), and a restart compares the glue options its
 * checkpoint's bonds were made with against its own.
 */
#include <petscsys.h>
#include <hdf5.h>

#include <string>

namespace dem::io {

/// `git describe --always --dirty --tags` of the source tree at build time, with the project name.
const char* code_version();

struct Provenance {
  std::string options;  ///< every option set, as PETSc holds them (command line, files, environment)
  std::string version;  ///< code_version()
  std::string host;     ///< rank 0's processor name
  std::string date;     ///< start of the run, UTC, ISO 8601
  std::int64_t ranks = 0;
};

/// Collective: fills the run's provenance (rank 0's values, the same on every rank) and keeps it for
/// write_provenance.
PetscErrorCode collect_provenance(MPI_Comm comm);
/// The run's provenance; empty fields before collect_provenance (tools, tests that write files).
const Provenance& run_provenance();
/// The root attributes provenance_options, _version, _host, _date, _ranks on `file` (nothing before
/// collect_provenance). The same on every rank (collective files may call it on all).
PetscErrorCode write_provenance(hid_t file);
/// The value of option `name` in an options string as PETSc lists them ("-a 1 -b -c x"): found is
/// false when the option is absent; a flag without a value gives "".
void option_in(const std::string& options, const std::string& name, std::string& value, bool& found);

}  // namespace dem::io
