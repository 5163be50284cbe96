#pragma once
/*
 * Sleeper contacts by face, and fixed energy bins on the faces (spec §10, A29; the paper's
 * Figs 23-30). Names are the paper's view along the track:
 *
 *   face group  box faces (sleeper frame)   bins (u, v)
 *   left        -x                          u = y, v = z
 *   right       +x                          u = y, v = z
 *   bottom      -z                          u = y, v = x
 *   other       -y, +y (ends), +z (top)     none (one total)
 *
 * u runs along the sleeper's length (its y axis) on every binned face, so the columns of the three
 * maps line up. The bins cover each face's full extent, [-h, h] on both axes (h = half extents of
 * the sleeper), in the sleeper frame: they move with the sleeper and are fixed for the run.
 *
 * A contact belongs to the face of its closest feature (`phys::closest_on_box`): for a face contact
 * the face its contact point lies on; for an edge or vertex contact the face whose outward normal is
 * closest to the contact direction (the axis of the largest excursion of the sphere centre beyond
 * the box; a tie goes to the lower axis, x before y before z); for a centre inside the box the
 * nearest face plane. A sleeper bond belongs to its face at creation (a BS-N group stays on one
 * face). A point is binned by its in-plane coordinates, clamped into the face.
 *
 * Energies are accumulated from each step's increments (the contact law's d_slip and d_dashpot, a
 * bond's booked dashpot energy), so the energy of contacts that ended stays in its bins. The
 * accumulators are rank-local, booked only for owned contact rows (the rank that books the energy
 * budget), and reduced only at output times: they never feed back into the physics.
 */
#include "dem/app/series_column.hpp"
#include "dem/physics/wall.hpp"
#include "dem/core/body_store.hpp"
#include "dem/core/types.hpp"
#include "dem/neighbor/bond_list.hpp"
#include "dem/neighbor/pair_list.hpp"

#include <hdf5.h>
#include <petscsys.h>
#include "dem/util/error.hpp"

#include "dem/util/fixed_point.hpp"

#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace dem {

/// Face groups of the sleeper (left, right, bottom carry bins; other is one total).
enum SleeperFaceGroup : int { kSleeperLeft = 0, kSleeperRight = 1, kSleeperBottom = 2, kSleeperOther = 3 };
constexpr int kSleeperFaceGroups = 4;
constexpr int kSleeperBinnedFaces = 3;

/// "left", "right", "bottom", "other".
const char* sleeper_face_name(int group);

/// Face group of a box face id (0..5 = -x, +x, -y, +y, -z, +z in the sleeper frame).
inline int sleeper_face_group(int box_face) {
  static constexpr int kGroup[6] = {kSleeperLeft, kSleeperRight, kSleeperOther, kSleeperOther, kSleeperBottom, kSleeperOther};
  return kGroup[box_face];
}

/// The fixed bin grid of the binned faces (geometry only).
struct SleeperFaceGrid {
  int nu = 12, nv = 6;        ///< bins per face along u (sleeper length, y) and v (x or z)
  Vec3 half = Vec3::Zero();   ///< sleeper half extents [m]

  int bins_per_face() const { return nu * nv; }
  /// Flat accumulator length: the binned faces' bins, then one slot for the other faces.
  std::size_t slots() const { return (std::size_t)kSleeperBinnedFaces * (std::size_t)bins_per_face() + 1; }
  std::size_t other_slot() const { return slots() - 1; }
  /// Sleeper-frame axis of v on a binned face: x on the bottom, z on the sides.
  static int v_axis(int group) { return group == kSleeperBottom ? 0 : 2; }
  static constexpr int kUAxis = 1;
  /// Bin edges of face `group` along u (nu+1 values) or v (nv+1), in the sleeper frame [m].
  std::vector<double> u_edges() const;
  std::vector<double> v_edges(int group) const;
  /// Slot of a point given in the sleeper frame on face group `group`.
  std::size_t slot(int group, const Vec3& local) const {
    if (group == kSleeperOther) return other_slot();
    const int iu = index(local[kUAxis], half[kUAxis], nu);
    const int iv = index(local[v_axis(group)], half[v_axis(group)], nv);
    return (std::size_t)group * (std::size_t)bins_per_face() + (std::size_t)(iu * nv + iv);
  }

 private:
  /// Bin of coordinate c on [-h, h] in n equal bins, clamped (an edge point or an overlap past
  /// the edge goes to the outermost bin).
  static int index(double c, double h, int n) {
    const int i = (int)std::floor((c + h) / (2.0 * h) * n);
    return i < 0 ? 0 : (i >= n ? n - 1 : i);
  }
};

/// Rank-local accumulated dissipation of sleeper contacts and bonds, per bin.
class SleeperFaceEnergy {
 public:
  /// Bins for the box wall of `walls` (the sleeper), if there is one; otherwise disabled.
  void setup(const std::vector<Wall>& walls, int nu, int nv);
  bool enabled() const { return wall_ >= 0; }
  /// Index of the sleeper in the walls, -1 without one.
  int wall() const { return wall_; }
  const SleeperFaceGrid& grid() const { return grid_; }

  /// Book one contact's or bond's energy increments at world point `p` on box face `box_face`.
  /// Called from the force loops for owned rows only, with energy tracking on.
  void add(const Wall& sleeper, int box_face, const Vec3& p, double d_slip, double d_dashpot) {
    const Vec3 local = sleeper.q.conjugate() * (p - sleeper.x);
    const std::size_t k = grid_.slot(sleeper_face_group(box_face), local);
    slip_[k] += d_slip;
    dashpot_[k] += d_dashpot;
  }
  /// Forget what the set-up force evaluation booked (the budget starts after it, at zero).
  void clear();
  /// Restart: this rank's accumulators become `slip`, `dashpot` (the global totals on rank 0,
  /// zeros elsewhere), `grid().slots()` values each.
  void assign(const std::vector<double>& slip, const std::vector<double>& dashpot);
  const std::vector<double>& slip() const { return slip_; }
  const std::vector<double>& dashpot() const { return dashpot_; }

 private:
  int wall_ = -1;
  SleeperFaceGrid grid_;
  std::vector<double> slip_, dashpot_;  ///< [J], grid_.slots() each
};

/// Current per-face contact state of this rank (owned rows, each contact and bond once).
struct SleeperFaceCensus {
  std::array<long long, kSleeperFaceGroups> contacts{};    ///< touching sphere-sleeper contacts
  std::array<long long, kSleeperFaceGroups> bonds{};       ///< unbroken bonds, a BS-N group once (sub 0)
  std::array<long long, kSleeperFaceGroups> contacts_a29{};  ///< touching or bonded sphere-sleeper pairs, each once
  std::array<double, kSleeperFaceGroups> force_sum{};      ///< sum of |F_n| over touching contacts [N] (reduced)
  /// This rank's sum of |F_n| in fixed point (kFixedScale): the reduced sum has the same bits on any
  /// partition.
  std::array<Fixed128, kSleeperFaceGroups> force_sum_fixed{};
  std::array<double, kSleeperFaceGroups> force_max{};      ///< max of |F_n| [N]
};

/// Count the owned contact rows' sleeper contacts and bonds by face. `rows` are the contact rows
/// (pebbles in clump scenes), `wall_bonds` the sphere-wall bond list.
SleeperFaceCensus census_sleeper_faces(const BodyStore& rows, const nbr::WallPairList& wall_pairs,
                                       const nbr::BondList& wall_bonds, const std::vector<Wall>& walls, int sleeper);

/// Global per-face table at an output time (identical on every rank).
struct SleeperFaceTable {
  SleeperFaceGrid grid;
  std::vector<double> slip, dashpot;  ///< global bins, SleeperFaceGrid::slots() layout [J]
  SleeperFaceCensus census;           ///< global counts and forces
  std::array<double, kSleeperFaceGroups> slip_total{}, dashpot_total{};  ///< per face: its bins summed [J]
};

/// The one reduction (output only): sums the rank-local bins and census over `comm` with ordinary
/// reductions (totals agree across rank counts to rounding, like the energy budget). Collective.
PetscErrorCode reduce_sleeper_faces(MPI_Comm comm, const SleeperFaceEnergy& energy, const SleeperFaceCensus& census,
                                    SleeperFaceTable& table);

/// Write `table` as group `name` of an open parallel HDF5 file (rank 0 writes the data). Collective.
PetscErrorCode write_sleeper_faces_group(MPI_Comm comm, hid_t file, const char* name, const SleeperFaceTable& table);

/// Series columns: sleeper_<face>_{contacts,bonds,slip,dashpot} for each face group.
std::vector<SeriesColumn> sleeper_face_series_columns();
std::vector<double> sleeper_face_columns(const SleeperFaceTable& table);

}  // namespace dem
