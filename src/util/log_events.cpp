#include "dem/util/log_events.hpp"

namespace dem {

const LogEvents& log_events() {
  static LogEvents ev;
  static bool done = false;
  if (!done) {
    PetscCallAbort(PETSC_COMM_WORLD, PetscClassIdRegister("DEM", &ev.classid));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMNeighBuild", ev.classid, &ev.neighbor_build));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMHaloFwd", ev.classid, &ev.halo));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMMigrate", ev.classid, &ev.migrate));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMRepartition", ev.classid, &ev.repartition));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMContact", ev.classid, &ev.contacts));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMBond", ev.classid, &ev.bonds));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMBondWall", ev.classid, &ev.bond_walls));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMWall", ev.classid, &ev.walls));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMIntegrate", ev.classid, &ev.integrate));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMEnergy", ev.classid, &ev.energy));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMOutput", ev.classid, &ev.output));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogEventRegister("DEMCheckpoint", ev.classid, &ev.checkpoint));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogStageRegister("Setup", &ev.stage_setup));
    PetscCallAbort(PETSC_COMM_WORLD, PetscLogStageRegister("TimeLoop", &ev.stage_loop));
    done = true;
  }
  return ev;
}

}  // namespace dem
