/*
 * The automatic time step (spec T12): contact and bond stiffness summed per body.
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
  // Bonds (spec T12): K_n into k_tran; K_s |r_c|^2 + max(kbar_n I, kbar_s J) into k_rot, over the
  // bond points. A bonded pair is an active contact (spec §1) whose dashpot is sized by the linear
  // k_n, k_s: where the spheres do not touch, the loop above has not counted it, so it is counted
  // here once per pair (its dashpot is as stiff a mode as the contact it stands for).
  std::vector<double> wall_bond_k(walls_.size(), 0.0);
  auto add_bond = [&](int e, const phys::BondState& b, double arm2, bool touching) {
    s[e].k_tran += b.Kn();
    s[e].k_rot += b.Ks() * arm2 + std::max(b.Kbend(), b.Ktwist());
    if (!touching && (b.flags & phys::kBondCarriesDashpot)) {
      s[e].k_tran += law.kn;
      s[e].k_rot += law.ks * arm2;
    }
  };
  for (std::size_t k = 0; k < bonds_.pairs.size(); ++k) {
    if (bonds_.pairs.broken(k)) continue;
    const phys::BondState b = bonds_.pairs.bond(k);
    const int a = bonds_.pairs.a[k], c = bonds_.pairs.b[k];
    const Vec3 xcb = bonds_.pairs.end_b(k, S.x[c], per);
    const double dist = (xcb - S.x[a]).norm();
    const double gap = dist - S.radius[a] - S.radius[c];
    if (clumps()) {
      // A pebble's lever arm reaches from its stone's centroid to the bond point.
      const Vec3 xc = S.x[a] + (S.radius[a] + 0.5 * gap) / dist * (xcb - S.x[a]);
      add_bond(a, b, (xc - cen[a]).squaredNorm(), gap < 0.0);
      add_bond(c, b, (xc - bonds_.pairs.end_b(k, cen[c], per)).squaredNorm(), gap < 0.0);
    } else {
      add_bond(a, b, std::pow(S.radius[a] + 0.5 * gap, 2), gap < 0.0);
      add_bond(c, b, std::pow(S.radius[c] + 0.5 * gap, 2), gap < 0.0);
    }
  }
  for (std::size_t k = 0; k < bonds_.walls.size(); ++k) {
    if (bonds_.walls.broken(k)) continue;
    const phys::BondState b = bonds_.walls.bond(k);
    const int i = bonds_.walls.a[k];
    const phys::ClosestFeature cf = walls_[bonds_.walls.b[k]].closest(S.x[i]);
    const double gap = cf.distance - S.radius[i];
    const double off2 = b.offset_body[0] * b.offset_body[0] + b.offset_body[1] * b.offset_body[1] + b.offset_body[2] * b.offset_body[2];
    const double arm2 = clumps() ? (S.x[i] + (S.radius[i] + 0.5 * gap) * cf.normal - cen[i]).squaredNorm() : std::pow(S.radius[i] + 0.5 * gap, 2);
    add_bond(i, b, arm2 + off2, gap < 0.0);
    wall_bond_k[bonds_.walls.b[k]] += b.Kn() + (gap >= 0.0 && (b.flags & phys::kBondCarriesDashpot) ? law.kn : 0.0);
  }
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
    PetscCallMPI(MPI_Allreduce(wall_bond_k.data(), wbond.data(), (int)walls_.size(), MPI_DOUBLE, MPI_SUM, comm_));
  }
  for (std::size_t w = 0; w < walls_.size(); ++w)
    if (walls_[w].dynamic())
      local = std::min(local, std::sqrt(walls_[w].mass / (law.kn * std::max(1LL, wsum[w]) + wbond[w])));
  PetscCallMPI(MPI_Allreduce(&local, &dt_f1, 1, MPI_DOUBLE, MPI_MIN, comm_));
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
