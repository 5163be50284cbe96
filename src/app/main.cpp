/*
 * ballast_dem: the MPI DEM driver. All parameters come from PETSc options (see docs/options.md):
 *   mpirun -np 2 ballast_dem -options_file inputs/demo.opts [-log_view]
 *   ballast_dem -options_markdown docs/options.md    regenerate the option tables and stop
 */
#include "dem/app/simulation.hpp"
#include "dem/io/hdf5_util.hpp"
#include "dem/app/module_options.hpp"
#include "dem/io/options.hpp"
#include "dem/io/options_files.hpp"
#include "dem/io/provenance.hpp"
#include "dem/util/error.hpp"
#include "dem/util/memory_release.hpp"
#include "dem/util/mpi_transport.hpp"

#include <petscsys.h>

#include <cstdio>
#include <cstdlib>
#include <string>

static const char help[] = "ballastdem: MPI DEM for glued railway ballast. Options: docs/options.md\n";

static PetscErrorCode run_main() {
  PetscFunctionBeginUser;
  dem::io::OptionTable table;
  std::string markdown_file;
  PetscCall(dem::io::read_markdown_request(PETSC_COMM_WORLD, table, markdown_file));
  dem::io::RunOptions opt;
  PetscCall(dem::read_run_options(PETSC_COMM_WORLD, opt, table));
  PetscCall(dem::io::check_unused_options(PETSC_COMM_WORLD));
  if (!markdown_file.empty()) {
    PetscCall(dem::io::write_options_markdown(PETSC_COMM_WORLD, table, markdown_file));
    PetscFunctionReturn(PETSC_SUCCESS);
  }
  // -help printed every option as it was read (and checked the values given with it): nothing runs,
  // no folder is made.
  PetscBool help_asked = PETSC_FALSE;
  PetscCall(PetscOptionsHasHelp(nullptr, &help_asked));
  if (help_asked) PetscFunctionReturn(PETSC_SUCCESS);
  PetscCall(dem::io::h5_bound_free_lists());
  PetscCall(dem::io::collect_provenance(PETSC_COMM_WORLD));  // recorded in every HDF5 file the run writes
  dem::install_signal_handlers();
  dem::Simulation sim;
  PetscCall(sim.setup(PETSC_COMM_WORLD, opt));
  PetscCall(sim.run());
  PetscFunctionReturn(PETSC_SUCCESS);
}

int main(int argc, char** argv) {
  dem::release_freed_memory_to_the_system();
  dem::prefer_eager_shared_memory_messages();
  // Before PETSc reads the options files: one that includes itself would overflow its stack, one
  // that is missing or malformed would stop PetscInitialize with exit code 62.
  const std::string loop = dem::io::options_file_problem(argc, argv);
  if (!loop.empty()) {
    const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");  // every rank finds it; one reports it
    if (!rank || std::string(rank) == "0") std::fprintf(stderr, "ERROR: Option -options_file: %s\n", loop.c_str());
    return 1;
  }
  // Stop signals wait from here until the run's handler is installed (after the options are read):
  // a SIGTERM during start-up then stops the run cleanly at its first step instead of killing it,
  // and MPI's threads, started inside PetscInitialize, inherit the mask and never take one.
  dem::block_stop_signals();
  PetscCall(PetscInitialize(&argc, &argv, nullptr, help));
  // PETSc's own signal handler goes: PetscFinalize would reset SIGTERM to SIG_DFL under it, so a
  // second SIGTERM after a clean stop killed the rank (exit 143); ours is installed in run_main.
  PetscCall(PetscPopSignalHandler());
  dem::install_error_handler();
  PetscErrorCode ierr = run_main();
  if (ierr) {
    PetscCallAbort(PETSC_COMM_WORLD, PetscFinalize());
    return 1;
  }
  PetscCall(PetscFinalize());
  return 0;
}
