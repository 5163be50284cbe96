#pragma once
/*
 * Glue bonds (spec §4, §6; docs/bonds.md): the glue layer and its critical size D, bond creation
 * at the chosen moment (-bond_create), the bond lists and their records, the bond forces (in SIMD
 * lanes), the bonds' stiffness in the time step, their stored energy, per-bond snapshot fields and
 * checkpoint records. Built only when the scene has glue (or restarts a bonded bed): a scene
 * without glue does no bond work at all.
 */
#include "dem/app/bonding.hpp"
#include "dem/app/module.hpp"

namespace dem {

class GlueBonds final : public Module {
 public:
  explicit GlueBonds(Scene& scene) : scene_(scene) {}

  PetscErrorCode halo_room(const std::vector<io::BodySeed>& seeds, double& room) override;
  PetscErrorCode read_checkpoint(const io::CheckpointScalars& sc) override;
  /// -bond_create start.
  PetscErrorCode after_setup() override;
  void collect_bond_records(std::vector<nbr::BondRecord>& out) const override;
  double widest_bonded_gap() const override;
  void list_bond_records(std::vector<nbr::BondRecord>& records) override;
  /// The sphere-sphere bonds' ends (a wall bond's sphere is owned).
  void mark_ghosts_in_use(std::vector<std::uint8_t>& in_use) const override {
    mark_bodies_of_rows(bonds_.pairs.a, bonds_.pairs.b, scene_.row_bodies(), in_use);
  }
  void add_row_forces(ForceContext& c) override;
  /// -bond_create step.
  PetscErrorCode end_of_step() override;
  void add_stiffness(StiffnessContext& c) const override;
  void add_stored_energy(StoredEnergySums& s) const override;
  PetscErrorCode add_snapshot_fields(SnapshotContext& c) override;
  PetscErrorCode write_checkpoint(io::CheckpointScalars& sc, io::BondRows& rows) override;
  double bytes() const override { return (double)bonds_.bytes(); }

  /// Glue the bed now (spec §4.2, §6): compute D, bond every pair and sphere-face pair with gap
  /// < D, log the glue layer and the bond counts, re-estimate the time step. Once per run. Collective.
  PetscErrorCode create_bonds();
  /// Global bond census (each bond once) and the bonds broken so far. Collective.
  PetscErrorCode count_bonds(BondCensus& c, long long& broken) const;
  const nbr::BondLists& bonds() const { return bonds_; }
  bool created() const { return created_; }
  const GlueReport& glue() const { return glue_; }

 private:
  /// The glue layer for a bed of total surface `area` whose surface is at height `top`.
  void glue_from(double area, double top, GlueReport& g) const;
  /// D from the glue layer (spec §6) or -glue_critical_size, with its inputs. Collective.
  PetscErrorCode glue_layer(GlueReport& g) const;
  /// Build the bond lists from `records` (sorted here); a bond whose owned end finds no partner in
  /// the halo aborts the run with both ids and the step.
  void list_bonds(std::vector<nbr::BondRecord>& records);
  /// Spec A11 diagnostic of a clump scene: bonded stone pairs and pebble bonds per pair. Collective.
  PetscErrorCode log_stone_pairs() const;
  /// The bond loop (glue_bond_forces.cpp): sphere-sphere bonds in lanes, then sphere-face bonds.
  template <bool kTrack> void bond_forces(double* inc, std::vector<FixedVec3>& wf, std::vector<FixedVec3>& wt);

  Scene& scene_;
  nbr::BondLists bonds_;         ///< empty until the glue bonded the bed
  GlueReport glue_;              ///< D and its inputs (only D survives a restart)
  bool created_ = false;         ///< the bed was bonded (never again in this run)
  long long broken_local_ = 0;   ///< bonds broken on this rank (each once)
};

}  // namespace dem
