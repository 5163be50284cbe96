#pragma once
/*
 * Module WallContacts: the contacts of spheres (pebbles) with the walls (box faces, the sleeper)
 * under the same law as the pairs: their list and histories, their forces and the rank's exact
 * sums of each wall's force and torque, the sleeper-face energy bins they fill, their stiffness
 * (and each wall's contact count for a dynamic wall's step), strain energy, snapshot rows and
 * checkpoint records. Built when the scene has walls; its forces come after every row force
 * (pairs, bonds), its stiffness after the pairs' and before the bonds'.
 */
#include "dem/app/module.hpp"

namespace dem {

class WallContacts final : public Module {
 public:
  explicit WallContacts(Scene& scene) : scene_(scene) {}
  const nbr::WallPairList& list() const { return wall_pairs_; }

  void after_setup_evaluation() override;
  std::size_t travelling_contacts() const override;
  void collect_contact_records(std::vector<nbr::HistoryRecord>& out) const override;
  void list_contacts(const std::vector<nbr::HistoryRecord>& records) override;
  void add_boundary_forces(ForceContext& c) override;
  void add_stiffness(StiffnessContext& c) const override;
  void add_stored_energy(StoredEnergySums& sums) const override;
  void count_contacts(ContactCount& c) const override;
  PetscErrorCode add_snapshot_fields(SnapshotContext& c) override;
  void add_checkpoint_contacts(CheckpointContacts& c) const override;
  double bytes() const override {
    return (double)wall_pairs_.hist.capacity() * sizeof(phys::ContactHistory) + wall_pairs_.body.capacity() * 8.0;
  }

 private:
  template <bool kTrack> void wall_forces(ForceContext& c);
  Scene& scene_;
  nbr::WallPairList wall_pairs_;
};

}  // namespace dem
