/*
 * The force phase: gravity, the modules' forces between contact rows (pair contacts, bonds), of
 * the boundaries (wall contacts), on bodies (local damping), and the exact reduction of the wall
 * forces.
 */
#include "dem/app/simulation.hpp"

namespace dem {

PetscErrorCode Simulation::compute_forces(bool accumulate, bool reset_owned) {
  PetscFunctionBeginUser;
  const std::size_t n = bodies_.size(), no = bodies_.n_owned;
  const Vec3 g = opt_.time.gravity_at(time_);
  // Owned bodies start from gravity (kick_drift already reset them inside a step); ghosts from 0.
  for (std::size_t i = reset_owned ? 0 : no; i < n; ++i) {
    bodies_.force[i] = i < no ? Vec3(bodies_.mass[i] * g) : Vec3::Zero();
    bodies_.torque[i] = Vec3::Zero();
  }
  // Rows that are not bodies (pebbles) sum their own contacts; reduce_row_forces adds them onto the bodies.
  for (const std::unique_ptr<Module>& m : modules_) m->reset_row_forces();
  const bool track = accumulate && opt_.energy.track;
  double inc[4] = {0, 0, 0, 0};  // slip, dashpot, release, bond break
  std::vector<FixedVec3>& wf = wall_force_fixed_;
  std::vector<FixedVec3>& wt = wall_torque_fixed_;
  wf.assign(walls_.size(), FixedVec3{});
  wt.assign(walls_.size(), FixedVec3{});
  ForceContext fc{track, inc, budget_.tallies(), budget_.mask(), wf, wt};
  // Forces between contact rows, in module order: the pair contacts, then the bonds; then the
  // walls' (the increments are summed in this order).
  for (const std::unique_ptr<Module>& m : modules_) m->add_row_forces(fc);
  for (const std::unique_ptr<Module>& m : modules_) m->add_boundary_forces(fc);
  for (const std::unique_ptr<Module>& m : modules_) m->reduce_row_forces();
  // Modules' forces on the bodies (local damping reads each body's total force).
  for (const std::unique_ptr<Module>& m : modules_) m->add_body_forces(fc);
  // Exact totals of the wall forces: they drive the sleeper identically on every rank. Static
  // walls only need them for output, where reduce_wall_forces() is called on demand.
  wall_forces_current_ = false;
  if (has_dynamic_wall_ || any_moving_wall()) PetscCall(reduce_wall_forces());
  if (track) {
    budget_.book_force_increments(inc);
    // Second half of the trapezoidal work of applied wall loads and kinematic walls.
    if (rank_ == 0) {
      double body_work = 0.0, boundary = 0.0;
      for (std::size_t w = 0; w < walls_.size(); ++w) {
        const Vec3& dx = wall_dx_[w];
        if (walls_[w].dynamic()) body_work += 0.5 * applied_force(w, time_).dot(dx);
        else boundary -= 0.5 * walls_[w].force.dot(dx);
      }
      budget_.book_work(body_work, boundary);
    }
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

bool Simulation::any_moving_wall() const {
  for (const Wall& w : walls_)
    if (!w.dynamic() && (w.v.squaredNorm() > 0.0 || w.w.squaredNorm() > 0.0)) return true;
  return false;
}

PetscErrorCode Simulation::reduce_wall_forces() {
  PetscFunctionBeginUser;
  if (wall_forces_current_ || walls_.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  // Integer sums: exact and independent of the order and of how contacts spread over ranks.
  std::vector<Fixed128> buf(walls_.size() * 6, 0);
  for (std::size_t w = 0; w < walls_.size() && w < wall_force_fixed_.size(); ++w)
    for (int d = 0; d < 3; ++d) {
      buf[w * 6 + d] = wall_force_fixed_[w].c[d];
      buf[w * 6 + 3 + d] = wall_torque_fixed_[w].c[d];
    }
  PetscCallMPI(allreduce_fixed(comm_, buf.data(), (int)buf.size()));
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    FixedVec3 F, T;
    for (int d = 0; d < 3; ++d) {
      F.c[d] = buf[w * 6 + d];
      T.c[d] = buf[w * 6 + 3 + d];
    }
    walls_[w].force = F.value();
    walls_[w].torque = T.value();
  }
  wall_forces_current_ = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
