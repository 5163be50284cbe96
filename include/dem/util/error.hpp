#pragma once
/*
 * Error conventions (PETSc style):
 * - functions that touch MPI, PETSc or HDF5 return PetscErrorCode and wrap calls in PetscCall;
 * - DEM_CHECK_COLLECTIVE: every rank evaluates the same condition (input checks);
 * - DEM_ABORT: a rank-local fault (NaN, a lost body, a missing ghost) that other ranks cannot see:
 *   prints the message with the rank and aborts the whole job, so nothing hangs;
 * - DEM_H5: every HDF5 call, so that a failed write names the file and never passes silently.
 */
#include <petscsys.h>

// PETSc < 3.19 has no PETSC_SUCCESS.
#ifndef PETSC_SUCCESS
#define PETSC_SUCCESS 0
#endif

#define DEM_CHECK_COLLECTIVE(cond, comm, ...) PetscCheck((cond), (comm), PETSC_ERR_USER_INPUT, __VA_ARGS__)

#define DEM_ABORT(...)                                                                   \
  do {                                                                                   \
    PetscMPIInt dem_rank_;                                                               \
    MPI_Comm_rank(PETSC_COMM_WORLD, &dem_rank_);                                         \
    PetscErrorPrintf("[rank %d] ", (int)dem_rank_);                                      \
    PetscErrorPrintf(__VA_ARGS__);                                                       \
    PetscErrorPrintf("\n");                                                              \
    MPI_Abort(PETSC_COMM_WORLD, 3);                                                      \
  } while (0)

#define DEM_H5(call, what)                                                                      \
  do {                                                                                          \
    if ((call) < 0) SETERRQ(PETSC_COMM_SELF, PETSC_ERR_FILE_WRITE, "HDF5 call failed: %s", what); \
  } while (0)

namespace dem {

/// PETSc error handler for ballastdem: prints the message once (rank 0 of the raising
/// communicator) with a short traceback, and returns the error so every rank of a collective
/// error unwinds and exits non-zero at once. An error raised on a sub-communicator of a larger
/// job (rank-local: other ranks cannot know) aborts the job instead, so nothing hangs.
PetscErrorCode error_handler(MPI_Comm comm, int line, const char* fun, const char* file, PetscErrorCode n,
                             PetscErrorType p, const char* mess, void* ctx);

/// Install error_handler (call after PetscInitialize).
inline void install_error_handler() { PetscPushErrorHandler(error_handler, nullptr); }

}  // namespace dem
