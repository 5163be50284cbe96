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
#include "dem/app/walls.hpp"
#include "dem/physics/contact_law.hpp"

#include <vector>

namespace dem::nbr {

/// History keyed by global ids; hi < 0 means wall -(hi + 1).
struct HistoryRecord {
  GlobalId lo;
  GlobalId hi;
  phys::ContactHistory h;
};
inline bool operator<(const HistoryRecord& a, const HistoryRecord& b) {
  return a.lo != b.lo ? a.lo < b.lo : a.hi < b.hi;
}
inline GlobalId wall_key(int wall) { return -(GlobalId)wall - 1; }

struct PairList {
  std::vector<std::int32_t> a, b;            ///< local indices; gid[a] < gid[b]
  std::vector<phys::ContactHistory> hist;
  std::vector<double> meff;                  ///< effective mass of the pair (cached: constant)
  std::size_t size() const { return a.size(); }
  std::size_t bytes() const { return a.capacity() * 16 + hist.capacity() * sizeof(phys::ContactHistory); }
};

struct WallPairList {
  std::vector<std::int32_t> body;  ///< owned local index; sorted by body, then wall
  std::vector<std::int32_t> wall;
  std::vector<phys::ContactHistory> hist;
  std::size_t size() const { return body.size(); }
};

/// Records of every active contact in the lists (valid before bodies are moved).
void collect_records(const BodyStore& bodies, const PairList& pairs, const WallPairList& wall_pairs,
                     std::vector<HistoryRecord>& out);

/// Keys of every geometrically touching pair (at x_ref), with empty history: for load weights
/// before any contact has been evaluated.
void collect_contact_keys(const BodyStore& bodies, const PairList& pairs, std::vector<HistoryRecord>& out);

/// Sort by key and drop repeated keys (copies of one contact from two ranks are identical).
void sort_unique(std::vector<HistoryRecord>& recs);

/// Build the pair list over owned and ghost bodies; `cell` >= largest 2r + skin. Needs
/// bodies.order_key set for every body and `recs` sorted by key.
void build_pairs(const BodyStore& bodies, double cell, double skin, const std::vector<HistoryRecord>& recs,
                 PairList& out);

/// Build the wall list for owned bodies (walls at their reference pose).
void build_wall_pairs(const BodyStore& bodies, const std::vector<Wall>& walls, double skin,
                      const std::vector<HistoryRecord>& recs, WallPairList& out);

}  // namespace dem::nbr
