#pragma once
/// PETSc log events, one per phase, and log stages. `-log_view` prints them.
#include <petsclog.h>

namespace dem {

/// bond_walls (DEMBondWall) is the part of DEMBond spent on bonds to walls (the sleeper's sub-bonds),
/// nested inside it.
struct LogEvents {
  PetscClassId classid = 0;
  PetscLogEvent neighbor_build = 0, halo = 0, migrate = 0, repartition = 0, contacts = 0, bonds = 0, bond_walls = 0, walls = 0,
                integrate = 0, energy = 0, output = 0, checkpoint = 0;
  PetscLogStage stage_setup = 0, stage_loop = 0;
};

/// Registered once per process (idempotent).
const LogEvents& log_events();

/// RAII bracket of one event.
class ScopedEvent {
 public:
  explicit ScopedEvent(PetscLogEvent e) : e_(e) { PetscCallAbort(PETSC_COMM_SELF, PetscLogEventBegin(e_, 0, 0, 0, 0)); }
  ~ScopedEvent() { PetscCallAbort(PETSC_COMM_SELF, PetscLogEventEnd(e_, 0, 0, 0, 0)); }
  ScopedEvent(const ScopedEvent&) = delete;
  ScopedEvent& operator=(const ScopedEvent&) = delete;

 private:
  PetscLogEvent e_;
};

}  // namespace dem
