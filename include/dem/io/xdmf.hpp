#pragma once
/*
 * The XDMF index of the snapshots (docs/output.md, "ParaView"): snapshots.xmf lists every
 * snap_<step>.h5 of an output folder as a temporal collection; each step is a spatial collection of
 * the grids its file holds, so ParaView shows the scene as it is:
 *   bodies    one vertex per body (a stone's centroid, a sphere's centre), with velocity, spin, ...
 *   pebbles   one vertex per pebble of every stone, with its radius (Glyph: sphere, scaled by radius)
 *   contacts  one line cell per contact, centre to centre (wall contacts: centre to contact point),
 *             carrying the per-contact fields as cell data
 *   bonds     one line cell per glue bond, with its type and per-bond fields
 *   walls     the box walls (clipped to the domain) and the sleeper as triangles
 * snapshots.index holds the same entries as text, so a restart lists the snapshots written before it.
 */
#include <mpi.h>
#include <petscsys.h>

#include <string>
#include <vector>

namespace dem::io {

/// What one snapshot file holds: global counts (the same on every rank).
struct SnapshotEntry {
  long long step = 0;
  double time = 0.0;
  long long bodies = 0, pebbles = 0, contacts = 0, bonds = 0, wall_points = 0, wall_triangles = 0;
  unsigned fields = 0;  ///< field groups of the contacts and bonds (ContactFieldGroup, options.hpp)
  bool clumps = false;  ///< orientation and shape per body, a pebbles grid
};

class SnapshotIndex {
 public:
  /// With `resume`, the entries of dir/snapshots.index up to `resume_step` whose files exist are kept
  /// (read at the first add: a run refused during its set-up touches nothing).
  SnapshotIndex(MPI_Comm comm, std::string dir, bool resume, long long resume_step);
  /// Add an entry and rewrite snapshots.index and snapshots.xmf (rank 0; each under a temporary
  /// name, then renamed, so a kill leaves the previous or the new index, never a part).
  PetscErrorCode add(const SnapshotEntry& e);
  const std::vector<SnapshotEntry>& entries() const { return entries_; }

 private:
  void load();
  PetscErrorCode write_index() const;
  PetscErrorCode write_xmf() const;
  MPI_Comm comm_;
  int rank_ = 0;
  std::string dir_;
  bool resume_ = false, loaded_ = false;
  long long resume_step_ = -1;
  std::vector<SnapshotEntry> entries_;  ///< rank 0
};

}  // namespace dem::io
