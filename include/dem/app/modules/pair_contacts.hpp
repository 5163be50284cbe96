#pragma once
/*
 * Module PairContacts: the contacts between spheres (pebbles of stones, in a clump scene) under the
 * linear spring-dashpot-Coulomb law of -contact_* (spec §3): their Verlet list and histories,
 * their forces (in SIMD lanes for the two compiled law variants), their stiffness for the time
 * step, their strain energy, their snapshot rows and checkpoint records. Every scene has it, first
 * in the module order: its forces come before the bonds', its stiffness before the walls'.
 */
#include "dem/app/module.hpp"

namespace dem {

class PairContacts final : public Module {
 public:
  explicit PairContacts(Scene& scene) : scene_(scene) {}
  const nbr::PairList& list() const { return pairs_; }

  void after_setup_evaluation() override;
  void keep_contacts() override;
  void collect_leaving_records(const std::function<bool(GlobalId body)>& leaves,
                               std::vector<nbr::HistoryRecord>& out) const override;
  void visit_kept_contact_lo_ends(const std::function<void(GlobalId lo)>& visit) const override;
  void discard_kept_contacts() override { kept_ = nbr::KeptHistories{}; }
  void list_contacts(const std::vector<nbr::HistoryRecord>& records) override;
  void mark_ghosts_in_use(std::vector<std::uint8_t>& in_use) const override {
    mark_bodies_of_rows(pairs_.a, pairs_.b, scene_.row_bodies(), in_use);
  }
  void add_row_forces(ForceContext& c) override;
  void add_stiffness(StiffnessContext& c) const override;
  void add_stored_energy(StoredEnergySums& sums) const override;
  void count_contacts(ContactCount& c) const override;
  PetscErrorCode add_snapshot_fields(SnapshotContext& c) override;
  void add_checkpoint_contacts(CheckpointContacts& c) const override;
  double bytes() const override { return (double)(pairs_.bytes() + touched_.capacity()); }

 private:
  template <bool kTrack, class Variant, bool kBlocks> void pair_forces(double* inc);
  template <class Variant> void dispatch_pair_forces(bool track, double* inc);
  Scene& scene_;
  nbr::PairList pairs_;
  /// While the list is tested in blocks: touched_[k] = pairs_.hist[k].active, derived at the
  /// list's build and kept by pair_forces (the only writers of the list's histories), so the test
  /// pass reads a byte instead of a history's cache line. Empty for the one pass.
  std::vector<std::uint8_t> touched_;
  static constexpr std::size_t kTestBlock = 256;  ///< pairs per block of the blocked distance test
  /// `auto` tests in blocks above this many bytes of histories on a rank: then the histories stream
  /// from memory, and skipping the lines of the pairs apart pays for the second pass (S2: 24 MB on
  /// one rank); below it they stay in cache between steps and one pass is cheaper (the stone box:
  /// 1 MB). docs/benchmarks.md, eleventh session.
  static constexpr std::size_t kBlockedTestHistoryBytes = std::size_t(4) << 20;
  bool test_in_blocks_ = false;  ///< set at each list build from -neighbor_pair_test
  nbr::KeptHistories kept_;  ///< from keep_contacts to list_contacts: pairs_.hist's touching pairs
};

/// Shared by the pair and wall contacts: |F|^2 of a contact from its normal force and shear
/// spring, the set-up evaluation's reset of one history, and one contact's snapshot row (keys hold
/// pebble ids: written as body id + pebble index).
inline double contact_force2(const phys::ContactHistory& h) {
  return h.fn * h.fn + h.shear[0] * h.shear[0] + h.shear[1] * h.shear[1] + h.shear[2] * h.shear[2];
}
void restart_contact_history(phys::ContactHistory& h);
void append_contact_row(const Scene& scene, io::SnapshotData& s, GlobalId lo, GlobalId hi, const Vec3& point,
                        const Vec3& normal, const phys::ContactHistory& h, double overlap, const Vec3& end_lo,
                        const Vec3& end_hi);

}  // namespace dem
