#pragma once
/*
 * Glue bonds as the time loop sees them: two lists (sphere-sphere, sphere-wall) of local indices
 * and bond states, built at every neighbour rebuild from BondRecords keyed by global ids (the
 * records carry a BondState whole; a list splits it into hot and cold parts, see BondList).
 *
 * Unlike contacts, a bond does not come and go with distance: it lives until it breaks. A rank
 * lists every bond with an owned end (a boundary bond is listed, and evaluated identically, on
 * both ranks, like a boundary pair), so every body sums its bond contributions in canonical
 * partner-key order whatever the rank count. A record whose owned end finds no partner in the
 * halo is an error (the partner has moved further than the halo width).
 * A BS-N bond is seven entries with the same ends and sub = 0..6 (spec §4.3).
 */
#include "dem/core/body_store.hpp"
#include "dem/neighbor/pair_list.hpp"
#include "dem/physics/bond_batch.hpp"
#include "dem/physics/bond_law.hpp"

#include <cstdint>
#include <vector>

namespace dem::nbr {

/// A bond in transit (migration, rebuild, checkpoint).
struct BondRecord {
  ContactKey key;
  phys::BondState s;
};
inline bool operator<(const BondRecord& a, const BondRecord& b) { return a.key < b.key; }

inline ContactKey bond_key(GlobalId lo, GlobalId hi, int sub) {
  ContactKey k;
  k.lo = lo;
  k.hi = hi;
  k.kind = ContactKind::BondSphereSphere;
  k.sub = (std::uint16_t)sub;
  return k;
}
inline ContactKey wall_bond_key(GlobalId body, int wall, int face, int sub) {
  ContactKey k;
  k.lo = body;
  k.hi = wall_key(wall);
  k.part_hi = face;
  k.kind = ContactKind::BondSphereWall;
  k.sub = (std::uint16_t)sub;
  return k;
}

/// One list of bonds. Per bond: its ends, its pair data, and its state, kept in three parts so that
/// the time loop streams only what it uses (the glued S2 bed has 200,000 bonds, docs/benchmarks.md):
///  - the hot state (loads, normal, stiffnesses, carried dashpot force and energy) in lane blocks
///    (bond_batch.hpp BondHotLanes), which the sphere-sphere loop advances in place, eight bonds at
///    a time;
///  - the flags, one word per bond;
///  - the rest of BondState (type, section, offset, gap at creation) in a record per bond, whose
///    hot fields and flags are not kept up to date.
/// bond(k) and set_bond(k) read and write a bond whole; the time loop reaches the parts directly.
struct BondList {
  static constexpr std::size_t kBlock = phys::kBondLanes;  ///< bonds per hot block
  std::vector<std::int32_t> a;     ///< local index of end A (the lower global id; the sphere of a wall bond)
  std::vector<std::int32_t> b;     ///< local index of end B, or the wall index of a wall bond
  std::vector<std::int32_t> face;  ///< wall face of a wall bond (0 for sphere-sphere)
  std::vector<std::uint16_t> sub;  ///< sub-bond number
  std::vector<double> meff;        ///< effective mass of the pair (its dashpot)
  std::vector<std::int8_t> image;  ///< image code of end B seen from end A (PairList::image); 0 for wall bonds
  std::size_t size() const { return a.size(); }
  /// Room for n bonds (their states zero).
  void resize(std::size_t n);
  /// Bond k whole.
  phys::BondState bond(std::size_t k) const {
    phys::BondState s = cold_[k];
    hot_[k / kBlock].store_advanced((int)(k % kBlock), s);
    s.flags = flags_[k];
    return s;
  }
  /// Replace bond k.
  void set_bond(std::size_t k, const phys::BondState& s) {
    cold_[k] = s;
    hot_[k / kBlock].load((int)(k % kBlock), s);
    flags_[k] = s.flags;
  }
  bool broken(std::size_t k) const { return (flags_[k] & phys::kBondBroken) != 0; }
  /// The time loop's view: the flags, the records (read only; hot fields and flags there are
  /// stale) and the hot blocks.
  std::uint32_t* flags() { return flags_.data(); }
  const phys::BondState* records() const { return cold_.data(); }
  phys::BondHotLanes* hot_blocks() { return hot_.data(); }
  std::size_t blocks() const { return hot_.size(); }
  /// The lanes past the last bond of a short last block copy its first lane, so a whole block can be
  /// evaluated (those lanes are never scattered). Call after the last set_bond.
  void pad_last_block();
  std::size_t bytes() const {
    return a.capacity() * 12 + sub.capacity() * 2 + meff.capacity() * 8 + image.capacity() + flags_.capacity() * 4 +
           cold_.capacity() * sizeof(phys::BondState) + hot_.capacity() * sizeof(phys::BondHotLanes);
  }
  void clear() { resize(0); }
  /// Where end b of bond k is seen from end a, given b's stored position `xb`.
  Vec3 end_b(std::size_t k, const Vec3& xb, const Periodicity* periodic) const {
    return seen_from_a(periodic, image[k], xb);
  }

 private:
  std::vector<phys::BondState> cold_;
  std::vector<phys::BondHotLanes> hot_;
  std::vector<std::uint32_t> flags_;
};

struct BondLists {
  BondList pairs;  ///< sphere-sphere
  BondList walls;  ///< sphere-wall (sleeper faces)
  bool empty() const { return pairs.size() == 0 && walls.size() == 0; }
  std::size_t bytes() const { return pairs.bytes() + walls.bytes(); }
};

/// Records of every listed, unbroken bond (copies from two ranks are identical).
void collect_bond_records(const BodyStore& bodies, const BondLists& lists, std::vector<BondRecord>& out);

/// Sort by key and drop repeated keys.
void sort_unique(std::vector<BondRecord>& recs);

/// Build the lists from `recs` (sorted by key) for the bodies present (owned + ghosts, with
/// order_key set). Broken bonds are dropped. Returns false and the ids of the first bond whose
/// owned end has no partner in the halo. With periodic axes a body may be present twice (a plain
/// ghost and an image, or owned and a self-image): each owned end takes the copy of its partner
/// nearest to it, and a bond across a periodic face whose two ends this rank owns is listed once
/// from each end (as two ranks would), each entry acting on its owned end only.
bool build_bond_lists(const BodyStore& bodies, const std::vector<double>& wall_mass, const std::vector<BondRecord>& recs,
                      BondLists& out, GlobalId& orphan_body, GlobalId& orphan_partner, const Periodicity* periodic = nullptr);

}  // namespace dem::nbr
