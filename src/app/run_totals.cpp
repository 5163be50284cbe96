/*
 * The run's collective sums: the stored energies (kinetic, the modules' strain) and the energy
 * report, contact counts, totals, memory per body.
 */
#include "dem/app/simulation.hpp"

#include "dem/physics/rigid_rotation.hpp"
#include "dem/util/fixed_point.hpp"
#include "dem/util/log_events.hpp"

#include <algorithm>
#include <cmath>

namespace dem {

PetscErrorCode Simulation::stored_energy(EnergyStored& s) {
  PetscFunctionBeginUser;
  // Exact sums (fixed point): -time_stop_at_rest compares these, so their bits must not depend on
  // the rank count.
  Fixed128 loc[3] = {0, 0, 0};
  const auto fx = [](double x) { return to_fixed(x, kReportFixedScale); };
  for (std::size_t i = 0; i < bodies_.n_owned; ++i) {
    if (clumps() && bodies_.shape[i] >= 0) {
      const Vec3 L = bodies_.angmom[i] + pending_half_dt_ * bodies_.torque[i];
      loc[0] += fx(0.5 * bodies_.mass[i] * full_velocity(i).squaredNorm() +
                   phys::rotational_energy(bodies_.q[i], bodies_.inertia[i], L));
    } else {
      loc[0] += fx(0.5 * bodies_.mass[i] * full_velocity(i).squaredNorm() + 0.5 * bodies_.inertia[i].x() * full_spin(i).squaredNorm());
    }
  }
  if (rank_ == 0)
    for (std::size_t k = 0; k < walls_.size(); ++k)
      if (const Wall& w = walls_[k]; w.dynamic()) {
        const Vec3 v = wall_full_velocity(k), om = wall_full_spin(k);
        loc[0] += fx(0.5 * w.mass * v.squaredNorm() + 0.5 * om.dot(w.inertia.cwiseProduct(om)));
      }
  // The modules' stored energies: the contacts' strain, the bonds'.
  StoredEnergySums sums;
  for (const std::unique_ptr<Module>& m : modules_) m->add_stored_energy(sums);
  loc[1] += sums.contact_strain;
  loc[2] += sums.bond_strain;
  double glob[3];
  PetscCallMPI(allreduce_exact(comm_, loc, 3, kReportFixedScale, glob));
  s.kinetic = glob[0];
  s.strain = glob[1];
  s.bond_strain = glob[2];
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::restart_energy_budget() {
  PetscFunctionBeginUser;
  EnergyStored now;
  PetscCall(stored_energy(now));
  budget_.restart(now);
  for (const std::unique_ptr<Module>& m : modules_) m->restart_budget();
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::energy_report(EnergyReport& r) {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  ScopedEvent e(ev.energy);
  EnergyStored now;
  PetscCall(stored_energy(now));
  PetscCallMPI(budget_.report(comm_, now, r));
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::count_contacts(long long& npair, long long& nwall, double& max_force) {
  PetscFunctionBeginUser;
  ContactCount count;
  for (const std::unique_ptr<Module>& m : modules_) m->count_contacts(count);
  long long loc[2] = {count.pairs, count.walls};
  const double fmax = count.max_force2;
  long long glob[2];
  PetscCallMPI(MPI_Allreduce(loc, glob, 2, MPI_LONG_LONG, MPI_SUM, comm_));
  double gmax;
  PetscCallMPI(MPI_Allreduce(&fmax, &gmax, 1, MPI_DOUBLE, MPI_MAX, comm_));
  npair = glob[0];
  nwall = glob[1];
  max_force = std::sqrt(gmax);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode Simulation::totals(long long& n, Vec3& momentum) {
  PetscFunctionBeginUser;
  long long nl = (long long)bodies_.n_owned;
  double p[3] = {0, 0, 0};
  for (std::size_t i = 0; i < bodies_.n_owned; ++i)
    for (int d = 0; d < 3; ++d) p[d] += bodies_.mass[i] * full_velocity(i)[d];
  double pg[3];
  PetscCallMPI(MPI_Allreduce(&nl, &n, 1, MPI_LONG_LONG, MPI_SUM, comm_));
  PetscCallMPI(MPI_Allreduce(p, pg, 3, MPI_DOUBLE, MPI_SUM, comm_));
  momentum = Vec3(pg[0], pg[1], pg[2]);
  PetscFunctionReturn(PETSC_SUCCESS);
}

double Simulation::bytes_per_body() {
  double b = (double)bodies_.bytes();
  for (const std::unique_ptr<Module>& m : modules_) b += m->bytes();
  return bodies_.n_owned ? b / (double)bodies_.n_owned : 0.0;
}

}  // namespace dem
