// dem::read_run_options: the engine's option sections, then each module's from its own file, in
// the order -help and docs/options.md list them.
#include "dem/app/module_options.hpp"

namespace dem {

PetscErrorCode read_run_options(MPI_Comm comm, io::RunOptions& o) {
  io::OptionTable table;
  return read_run_options(comm, o, table);
}

PetscErrorCode read_run_options(MPI_Comm comm, io::RunOptions& o, io::OptionTable& table) {
  PetscFunctionBeginUser;
  PetscCall(io::read_engine_options(comm, o, table));
  PetscCall(read_contact_options(comm, table, o.contact, o.pebbles_per_stone_contact));
  PetscCall(read_sleeper_options(comm, table, o.sleeper));
  PetscCall(read_train_options(comm, table, o.train));
  PetscCall(read_track_options(comm, table, o));
  PetscCall(read_glue_options(comm, table, o));
  PetscCall(read_body_group_options(comm, table, o.groups));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
