/*
 * The automatic time step (spec T12): contact and module (bond) stiffness summed per body.
 */
#include "dem/app/simulation.hpp"

#include "dem/physics/timestep.hpp"

#include <algorithm>
#include <cmath>

namespace dem {

PetscErrorCode Simulation::estimate_time_step(double& dt_f1) {
  PetscFunctionBeginUser;
  const auto& law = opt_.contact;
  // Stiffness per contact row, in module order (pair contacts, wall contacts, bonds); pebbles'
  // sums go to their bodies below (a clump is rigid: only its mass and inertia count, spec T12).
  std::vector<phys::BodyStiffness> s(rows().size());
  std::vector<long long> wall_contacts(walls_.size(), 0);
  // Per wall what its contacts do not count (bonds to it).
  std::vector<double> wall_k(walls_.size(), 0.0);
  StiffnessContext sc{s, wall_contacts, wall_k};
  for (const std::unique_ptr<Module>& m : modules_) m->add_stiffness(sc);
  for (const std::unique_ptr<Module>& m : modules_) m->stiffness_per_body(s);
  double local = kInf;
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    const double t = phys::body_step_estimate(bodies_.mass[i], bodies_.inertia[i].minCoeff(), s[i], law.kn, law.ks,
                                              bodies_.radius[i]);
    local = std::min(local, t);
  }
  std::vector<long long> wsum(walls_.size(), 0);
  std::vector<double> wbond(walls_.size(), 0.0);
  if (!walls_.empty()) {
    PetscCallMPI(MPI_Allreduce(wall_contacts.data(), wsum.data(), (int)walls_.size(), MPI_LONG_LONG, MPI_SUM, comm_));
    PetscCallMPI(MPI_Allreduce(wall_k.data(), wbond.data(), (int)walls_.size(), MPI_DOUBLE, MPI_SUM, comm_));
  }
  for (std::size_t w = 0; w < walls_.size(); ++w)
    if (walls_[w].dynamic())
      local = std::min(local, std::sqrt(walls_[w].mass / (law.kn * std::max(1LL, wsum[w]) + wbond[w])));
  PetscCallMPI(MPI_Allreduce(&local, &dt_f1, 1, MPI_DOUBLE, MPI_MIN, comm_));
  dt_estimate_ = dt_f1;  // every estimate is the one a checkpoint keeps (a restart scales it by its -time_safety)
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::retime_after_bonding() {
  PetscFunctionBeginUser;
  double dt_f1 = 0.0;
  PetscCall(estimate_time_step(dt_f1));
  if (auto_dt_) dt_next_ = opt_.time.safety * dt_f1;
  else
    PetscCheck(dt_ <= dt_f1 || opt_.time.force_dt, comm_, PETSC_ERR_USER_INPUT,
               "Option -time_dt %g s exceeds the critical estimate %g s of the bonded bed (f = 1, spec T12); lower it or add "
               "-time_force_dt",
               dt_, dt_f1);
  PetscCall(PetscInfo(nullptr, "time step after bonding: %g s (f=1 estimate %g s)\n", auto_dt_ ? dt_next_ : dt_, dt_f1));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
