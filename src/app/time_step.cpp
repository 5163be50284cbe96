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
  const BodyStore& S = rows();
  const Vec3* cen = centroids();
  // Stiffness per contact row; pebbles' sums go to their bodies below (a clump is rigid: only its
  // mass and inertia count, spec T12).
  std::vector<phys::BodyStiffness> s(S.size());
  const Periodicity* per = &grid_.periodic;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const int a = pairs_.a[k], b = pairs_.b[k];
    const double reach = S.radius[a] + S.radius[b];
    const Vec3 xb = pairs_.end_b(k, S.x[b], per);
    const double dist = (xb - S.x[a]).norm();
    if (dist >= reach) continue;
    const double delta = reach - dist;
    const Vec3 xc = S.x[a] + (S.radius[a] - 0.5 * delta) / dist * (xb - S.x[a]);
    for (int e : {a, b}) {
      const Vec3 ce = e == b ? pairs_.end_b(k, cen[e], per) : cen[e];
      const double arm = clumps() ? (xc - ce).norm() : S.radius[e] - 0.5 * delta;
      s[e].k_tran += law.kn;
      s[e].k_rot += law.ks * arm * arm;
    }
  }
  std::vector<long long> wall_contacts(walls_.size(), 0);
  for (std::size_t k = 0; k < wall_pairs_.size(); ++k) {
    const int i = wall_pairs_.body[k];
    const phys::ClosestFeature f = walls_[wall_pairs_.wall[k]].closest(S.x[i]);
    if (f.distance >= S.radius[i]) continue;
    const double arm = clumps() ? (S.x[i] + (0.5 * (S.radius[i] + f.distance)) * f.normal - cen[i]).norm()
                               : S.radius[i] - 0.5 * (S.radius[i] - f.distance);
    s[i].k_tran += law.kn;
    s[i].k_rot += law.ks * arm * arm;
    ++wall_contacts[wall_pairs_.wall[k]];
  }
  // The modules' stiffness (bonds), after the contacts'; per wall what its contacts do not count.
  std::vector<double> wall_k(walls_.size(), 0.0);
  StiffnessContext sc{s, wall_k};
  for (const std::unique_ptr<Module>& m : modules_) m->add_stiffness(sc);
  if (clumps()) {
    std::vector<phys::BodyStiffness> sb(bodies_.n_owned);
    for (std::size_t i = 0; i < bodies_.n_owned; ++i)
      for (std::int32_t k = pebbles_.first[i]; k < pebbles_.first[i + 1]; ++k) {
        sb[i].k_tran += s[k].k_tran;
        sb[i].k_rot += s[k].k_rot;
      }
    s.swap(sb);
  }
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
