#pragma once
/*
 * Fixed, moved and loaded bodies (-fix_*, -move_*, -load_*; LAMMPS fix setforce / move / addforce,
 * PFC ball fix), built only when one of the groups is given:
 * - a fixed body has velocity and spin 0 and infinite mass and inertia (inverse 0), so no force
 *   moves it; a moved body has infinite mass and inertia and the prescribed velocity (and, for a
 *   sphere, spin). Both are body fields, so they travel through migrations and checkpoints; they
 *   are set again at every set-up (the same bits on a restart).
 * - a loaded body gets -load_force and -load_torque, or the -load_table row of the time, on top of
 *   its contact forces.
 * Energy: the load's work is body work, the constraint's work on a moved body (the force it takes
 * to keep the velocity, −F·dx) boundary work, each trapezoidal over the step as the local damping's.
 * A group is its id list, the bodies with its tags (a body field from the input file's tag column,
 * kept in checkpoints) and the bodies inside its region when the run, or a restart, starts.
 */
#include "dem/app/module.hpp"

#include <vector>

namespace dem {

class BodyGroups final : public Module {
 public:
  BodyGroups(Scene& scene, const io::BodyGroupOptions& opt) : scene_(scene), opt_(opt) {}
  /// The bodies are on their ranks (collective): the regions' members are found, the fixed and
  /// moved bodies get their velocities and inverse masses. Before the set-up's force evaluation.
  PetscErrorCode bodies_placed() override;
  void after_drift(const DriftContext& c) override;
  void add_body_forces(ForceContext& c) override;
  double bytes() const override;

  /// Force and torque on each loaded body at time t.
  void load_at(double t, Vec3& force, Vec3& torque) const;

 private:
  bool member(const io::BodySelection& sel, const std::vector<GlobalId>& region, GlobalId id, std::int64_t tag) const;
  /// Local indices of the owned members, found again after every rebuild (bodies move between ranks).
  void refresh_members();
  Scene& scene_;
  const io::BodyGroupOptions& opt_;
  std::vector<GlobalId> fix_region_, move_region_, load_region_;  ///< sorted ids found in the regions at set-up
  std::vector<int> fixed_, moved_, loaded_;                          ///< owned members (local indices)
  long long members_rebuild_ = -1;                                  ///< rebuild count they were found at
  std::size_t members_owned_ = 0;                                   ///< and owned bodies then
  std::vector<Vec3> moved_force_;  ///< each moved body's total force of the last evaluation
  Vec3 load_force_ = Vec3::Zero(), load_torque_ = Vec3::Zero();  ///< the load of the last evaluation
};

}  // namespace dem
