#include "dem/util/error.hpp"

namespace dem {

PetscErrorCode error_handler(MPI_Comm comm, int line, const char* fun, const char* file, PetscErrorCode n,
                             PetscErrorType p, const char* mess, void*) {
  int rank = 0, size = 1, world = 1;
  if (comm == MPI_COMM_NULL) comm = PETSC_COMM_WORLD;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  MPI_Comm_size(PETSC_COMM_WORLD, &world);
  const bool local = size < world && comm == PETSC_COMM_SELF;
  static bool printed = false;  // traceback lines follow only a message this rank printed
  if (p == PETSC_ERROR_INITIAL) printed = rank == 0;
  if (printed) {
    int wrank = 0;
    MPI_Comm_rank(PETSC_COMM_WORLD, &wrank);
    if (p == PETSC_ERROR_INITIAL) {
      if (local) PetscErrorPrintf("[rank %d] ERROR: %s\n", wrank, mess ? mess : "(no message)");
      else PetscErrorPrintf("ERROR: %s\n", mess ? mess : "(no message)");
    }
    PetscErrorPrintf("  in %s() at %s:%d\n", fun ? fun : "?", file ? file : "?", line);
  }
  if (local && p == PETSC_ERROR_INITIAL) MPI_Abort(PETSC_COMM_WORLD, (int)n);
  return n;
}

}  // namespace dem
