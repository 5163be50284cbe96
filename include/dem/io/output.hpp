#pragma once
/*
 * Output files (docs/output.md):
 * - series.h5 / series.csv: one row per output step (energy terms, residual, contact counts, max
 *   contact force). Rank 0 writes both. series.csv is appended and flushed at every row: the
 *   durable record. series.h5 grows in place (chunked extendible columns, H5Dset_extent) a chunk of
 *   rows at a time and at every flush; it is made again from series.csv when a run (or a restart)
 *   starts, so a crash during an append costs at most the h5 copy until the next run.
 * - snap_<step>.h5: collective parallel HDF5 snapshot of bodies and per-contact fields.
 * - snapshots.xmf: XDMF index of the snapshots for ParaView (io/xdmf.hpp).
 */
#include "dem/core/types.hpp"
#include "dem/io/options.hpp"
#include "dem/io/xdmf.hpp"

#include <hdf5.h>
#include <petscsys.h>
#include "dem/util/error.hpp"

#include <functional>
#include <string>
#include <vector>

namespace dem {
}

namespace dem::io {

class SeriesWriter {
 public:
  /// With `resume`, the rows of series.csv up to `resume_step` are kept (a restart continues the
  /// series; rows after the checkpoint, written before a crash, are dropped), and series.h5 is
  /// rebuilt from them. Nothing is written before the first row (or flush): a run refused during
  /// its set-up leaves the folder as it was. A fresh run in a folder that holds another run's
  /// series moves it aside to series.previous-<k>.csv|h5 (the first free k) instead of truncating it.
  /// `units`: one per column (UDUNITS spelling, as hdf5_util.hpp).
  SeriesWriter(MPI_Comm comm, std::string dir, std::vector<std::string> columns, std::vector<std::string> units, bool resume,
               long long resume_step);
  /// Append a row (values identical on every rank; only rank 0 writes). series.csv gets it at once
  /// (appended and flushed: the durable record). series.h5 is made from series.csv at this run's
  /// first row (under a temporary name, then renamed), then grows in place: the rows are appended
  /// (H5Dset_extent) whenever they complete a chunk of kChunkRows, and at every flush(). Each row
  /// is written once: O(1) per row, at most kChunkRows rows held.
  PetscErrorCode append(const std::vector<double>& row);
  /// Bring series.h5 up to series.csv (rank 0; a no-op when it is). Called at checkpoints and at the
  /// end of a run.
  PetscErrorCode flush();
  // append() and flush() are collective: rank 0 writes, and a failure there stops every rank.

  /// Step of the last row (kept from the run a restart continues, or appended); -1 if none. The
  /// same on every rank.
  long long last_step() const { return last_step_; }

 private:
  /// Rank 0, at the first row or flush: keep the rows a restart continues, or move another run's
  /// series aside; then the header.
  PetscErrorCode open();
  /// Rank 0: the rows of the series.csv a restart continues, up to resume_step; rewrite the file.
  void keep_rows();
  PetscErrorCode append_on_root(const std::vector<double>& row);
  PetscErrorCode flush_on_root();
  /// Rank 0: series.h5 from series.csv, streamed in blocks of rows.
  PetscErrorCode rewrite_h5();
  /// Rank 0: the pending rows appended to series.h5 in place (made again from series.csv if it
  /// does not hold this run's rows).
  PetscErrorCode append_h5();
  long long pending_rows() const { return (long long)(pending_.size() / columns_.size()); }
  static constexpr unsigned long long kChunkRows = 64;  ///< rows per chunk of a series.h5 column
  MPI_Comm comm_;
  int rank_ = 0;
  std::string dir_;
  std::vector<std::string> columns_, units_;
  std::vector<double> pending_;   ///< rows not yet in series.h5, row-major (rank 0)
  bool resume_ = false, opened_ = false;
  long long resume_step_ = -1;
  long long n_rows_ = 0;          ///< rows in series.csv (rank 0)
  long long rows_in_h5_ = -1;     ///< rows series.h5 holds (rank 0); -1: not made by this run yet
  long long last_step_ = -1;
};

/// Per-body and per-contact arrays of one snapshot, this rank's part (row-major).
struct SnapshotData {
  long long step = 0;
  double time = 0.0;
  std::vector<std::int64_t> id;
  std::vector<double> position, velocity, spin;  // 3 per body
  std::vector<double> radius;
  std::vector<std::int32_t> rank;
  bool with_tags = false;                   // the bodies have tags (same on every rank)
  std::vector<std::int64_t> tag;            // the input file's tag of each body (with_tags only)
  bool with_clumps = false;  // the scene has clumps (same on every rank): orientation, shape, pebble ids
  std::vector<double> orientation;          // 4 per body (w x y z), clumps only
  std::vector<std::int64_t> shape;          // template id, -1 = sphere; clumps only
  // The pebbles of this rank's stones (clumps only): what a stone looks like in ParaView.
  std::vector<std::int64_t> pebble_body;    // body id of each pebble
  std::vector<double> pebble_position, pebble_velocity;  // 3 per pebble (velocity of its centre)
  std::vector<double> pebble_radius;
  bool with_contacts = true;
  unsigned fields = ~0u;     // field groups written (ContactFieldGroup, options.hpp); keys and point always
  std::vector<std::int64_t> contact_lo, contact_hi;  // body ids; hi < 0: wall -(hi+1)
  std::vector<std::int32_t> contact_pebble_lo, contact_pebble_hi;  // pebble index in each body (clumps only)
  std::vector<double> contact_point, contact_normal, contact_fs;  // 3 per contact
  std::vector<double> contact_fn, contact_strain, contact_slip, contact_dashpot;
  std::vector<double> contact_ends;  // 6 per contact: the two centres (a wall contact: centre, point)
  bool with_bonds = false;  // the run has bonds (same on every rank)
  std::vector<std::int64_t> bond_lo, bond_hi;        // body ids; hi < 0: wall -(hi+1)
  std::vector<std::int32_t> bond_pebble_lo, bond_pebble_hi;  // pebble index in each body (clumps only)
  std::vector<std::int32_t> bond_type, bond_sub, bond_face;  // type: 0 BB-C, 1 BB-N, 2 BS-C, 3 BS-N
  std::vector<double> bond_point, bond_normal, bond_fs, bond_mb;  // 3 per bond
  std::vector<double> bond_area, bond_radius, bond_kn, bond_ks, bond_fn, bond_mt, bond_strain, bond_dashpot;
  std::vector<double> bond_ends;     // 6 per bond, as contact_ends
  std::vector<std::string> wall_names;
  std::vector<double> wall_position, wall_force;  // 3 per wall (identical on every rank)
  // The walls' surfaces as triangles (planes clipped to the domain), identical on every rank.
  std::vector<double> wall_mesh_points;              // 3 per point
  std::vector<std::int64_t> wall_mesh_triangles;     // 3 point indices per triangle
  std::vector<std::int32_t> wall_mesh_wall;          // wall index of each triangle
  /// Further groups, each written into the open file by the module that owns its data (e.g.
  /// /sleeper_faces of a run with a sleeper); collective, so every rank lists the same groups.
  std::vector<std::function<PetscErrorCode(MPI_Comm comm, hid_t file)>> module_groups;
};

/// Write dir/snap_<step>.h5 (temporary name, then rename) and say what it holds in `entry`
/// (global counts, the same on every rank). Collective.
PetscErrorCode write_snapshot_file(MPI_Comm comm, const std::string& dir, const SnapshotData& s, std::string& path,
                                   SnapshotEntry& entry);

}  // namespace dem::io
