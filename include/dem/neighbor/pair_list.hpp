#pragma once
/*
 * Verlet pair lists and contact history.
 *
 * At a neighbour build every rank lists each pair of bodies that has at least one owned end and
 * whose spheres are closer than the sum of radii plus the skin (using the Verlet reference
 * positions), and each (owned body, wall) pair within radius plus skin. End A of a pair is the
 * lower global id (the physics orientation, which the stored history follows), and the list is
 * sorted lexicographically by the canonical keys (order_key.hpp) of its two ends. Evaluating pairs
 * in this order and adding each result to both ends makes every body sum its contributions by
 * ascending partner key, whatever the rank count (docs/ARCHITECTURE.md, determinism).
 *
 * History survives rebuilds and migration as HistoryRecord (ids + the POD), merged into the new
 * lists by key; a key that is no longer listed is dropped.
 */
#include "dem/core/body_store.hpp"
#include "dem/core/periodic.hpp"
#include "dem/physics/wall.hpp"
#include "dem/physics/contact_law.hpp"

#include <cstdint>
#include <vector>

namespace dem::nbr {

/// What a contact record joins: a linear contact or a glue bond, sphere-sphere or sphere-wall.
enum class ContactKind : std::uint16_t { SphereSphere = 0, SphereWall = 1, BondSphereSphere = 2, BondSphereWall = 3 };

/// Identity of a contact, independent of ranks and of list positions: the two ends as
/// (body id, part) with part = sphere index in the body (0 for a one-sphere body) or, for a wall
/// end, the face id (0: one contact per sphere and wall, whatever feature it touches); hi < 0 is
/// wall -(hi + 1). `sub` numbers sub-contacts of one pair (the 7 sub-bonds of a BS-N bond).
struct ContactKey {
  GlobalId lo;
  GlobalId hi;
  std::int32_t part_lo = 0, part_hi = 0;
  ContactKind kind = ContactKind::SphereSphere;
  std::uint16_t sub = 0;
  std::uint32_t pad_ = 0;
};
inline bool operator<(const ContactKey& a, const ContactKey& b) {
  if (a.lo != b.lo) return a.lo < b.lo;
  if (a.hi != b.hi) return a.hi < b.hi;
  if (a.part_lo != b.part_lo) return a.part_lo < b.part_lo;
  if (a.part_hi != b.part_hi) return a.part_hi < b.part_hi;
  if (a.kind != b.kind) return a.kind < b.kind;
  return a.sub < b.sub;
}
inline bool operator==(const ContactKey& a, const ContactKey& b) { return !(a < b) && !(b < a); }

/// A contact's history in transit (migration, rebuild merge, checkpoint).
struct HistoryRecord {
  ContactKey key;
  phys::ContactHistory h;
};
inline bool operator<(const HistoryRecord& a, const HistoryRecord& b) { return a.key < b.key; }
inline GlobalId wall_key(int wall) { return -(GlobalId)wall - 1; }
inline ContactKey sphere_key(GlobalId lo, GlobalId hi) {
  ContactKey k;
  k.lo = lo;
  k.hi = hi;
  return k;
}
inline ContactKey wall_contact_key(GlobalId body, int wall) {
  ContactKey k;
  k.lo = body;
  k.hi = wall_key(wall);
  k.kind = ContactKind::SphereWall;
  return k;
}

struct PairList {
  std::vector<std::int32_t> a, b;            ///< local indices; gid[a] < gid[b]
  std::vector<phys::ContactHistory> hist;
  std::vector<double> meff;                  ///< effective mass of the pair (cached: constant)
  /// Image code of end b as seen from end a (core/periodic.hpp): 0 unless the pair crosses a
  /// periodic face; the pair is evaluated at (x_a, x_b + shift), the same bits on every rank.
  std::vector<std::int8_t> image;
  std::size_t size() const { return a.size(); }
  std::size_t bytes() const { return a.capacity() * 17 + hist.capacity() * sizeof(phys::ContactHistory); }
  /// Where end b of pair k is seen from end a, given b's stored position `xb`.
  Vec3 end_b(std::size_t k, const Vec3& xb, const Periodicity* periodic) const {
    return seen_from_a(periodic, image[k], xb);
  }
  /// Visit (k, a, b) of every touching pair this rank is authoritative for: end a owned (of
  /// `n_owned` contact rows). The owner of end a books, counts and writes a contact, so each is
  /// seen once over all ranks.
  template <class Visit>
  void for_each_owned_active(std::size_t n_owned, Visit&& visit) const {
    for (std::size_t k = 0; k < a.size(); ++k)
      if ((std::size_t)a[k] < n_owned && hist[k].active) visit(k, a[k], b[k]);
  }
};

struct WallPairList {
  std::vector<std::int32_t> body;  ///< owned local index; sorted by body, then wall
  std::vector<std::int32_t> wall;
  std::vector<phys::ContactHistory> hist;
  std::size_t size() const { return body.size(); }
  /// Visit (k, body) of every touching wall contact (their bodies are owned: each is seen once).
  template <class Visit>
  void for_each_active(Visit&& visit) const {
    for (std::size_t k = 0; k < body.size(); ++k)
      if (hist[k].active) visit(k, body[k]);
  }
};

/// Active contacts of a list, and a wall list's records appended to `out` (valid before bodies are
/// moved). The caller reserves the sum of the counts first: a growing vector would hold up to
/// twice the records at a rebuild's memory peak. (The sphere pairs keep theirs: KeptHistories.)
std::size_t active_count(const std::vector<phys::ContactHistory>& histories);
void append_records(const BodyStore& bodies, const WallPairList& wall_pairs, std::vector<HistoryRecord>& out);

/// The lo end of every geometrically touching pair (at x_ref): the load weights of the contacts
/// before any has been evaluated (8 bytes a contact, where empty history records took 120).
std::vector<GlobalId> touching_lo_ends(const BodyStore& bodies, const PairList& pairs, const Periodicity* periodic = nullptr);

/// The histories of a pair list kept through a rebuild in the list's own storage, named by the ids
/// of their ends, instead of copied out as records (S2: 20 MB of records at the rebuild's memory
/// peak). Valid while the list is not built again: build_pairs then permutes them in place.
struct KeptHistories {
  struct Entry {
    GlobalId lo, hi;     ///< row ids of the two ends (the sphere_key of the pair)
    std::uint32_t slot;  ///< index of the pair, and of its history, in the old list
  };
  std::vector<Entry> entries;  ///< every touching pair of the old list, sorted by (lo, hi)
  bool empty() const { return entries.empty(); }
  /// The slot of pair (lo, hi), or -1.
  std::int64_t find(GlobalId lo, GlobalId hi) const;
};
KeptHistories keep_histories(const BodyStore& bodies, const PairList& pairs);

/// Sort by key and drop repeated keys (copies of one contact from two ranks are identical).
void sort_unique(std::vector<HistoryRecord>& recs);

/// Work counters of one build_pairs call (tests and diagnostics; counting costs one increment).
struct PairSearchStats {
  std::size_t distance_tests = 0;  ///< sphere-sphere distance evaluations
  int levels = 0;                  ///< non-empty levels of the hierarchical grid
  std::size_t cells = 0;           ///< cells allocated over all levels
};

/// Build the pair list over owned and ghost bodies. Needs bodies.order_key set for every body and
/// `recs` sorted by key. The search is a hierarchical grid (one level per octave of 2r + skin) whose
/// cell edges follow from the radii and `skin`, so polydisperse scenes stay O(n); `cell` (>= the
/// largest 2r + skin) is no longer needed by it and kept for the callers. The result does not depend
/// on the search structure.
/// `pebble_stride` > 1: rows are pebbles with ids gid * stride + index (clump_shapes.hpp), and two
/// pebbles of one body never pair.
/// `periodic`: image ghosts (BodyStore::image) are searched at their shifted positions and each pair
/// gets the image code of its b end (PairList::image); nullptr = no periodic axis.
/// `kept` (of `out` before this build): a pair takes the history `kept` names in out's old
/// histories, moved into place without a copy, and else the one in `recs` (what arrived with
/// migrated bodies); copies of one contact from two ranks are identical, so either will do.
void build_pairs(const BodyStore& bodies, double cell, double skin, const std::vector<HistoryRecord>& recs,
                 PairList& out, PairSearchStats* stats = nullptr, GlobalId pebble_stride = 1,
                 const Periodicity* periodic = nullptr, const KeptHistories* kept = nullptr);

/// Build the wall list for owned bodies (walls at their reference pose).
void build_wall_pairs(const BodyStore& bodies, const std::vector<Wall>& walls, double skin,
                      const std::vector<HistoryRecord>& recs, WallPairList& out);

}  // namespace dem::nbr
