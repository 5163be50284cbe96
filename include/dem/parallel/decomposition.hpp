#pragma once
/*
 * Spatial decomposition: the domain is cut into a grid of blocks whose edge is at least the halo
 * width (largest interaction reach + skin) divided by the grid's span k, so a body can only
 * interact with bodies of the blocks at most k away on every axis (k = 1: its own and the 26
 * adjacent blocks). The engine uses k = 1; `ballast_partition --span` studies finer grids, which
 * give finer partitions of a small scene of large stones (few blocks of a halo width) for a wider
 * neighbourhood in the halo plan. METIS partitions the graph of super-blocks (s x s x s blocks, at
 * most max(2^15, 256 x parts) of them; vertex weights from bodies, contacts and bonds, edges
 * between adjacent super-blocks) into ranks; the block -> rank map is the same on every rank, and
 * the halo and migration plans are pure functions of it. Fine blocks keep the ghost layer thin;
 * super-blocks keep rank 0's METIS memory and time bounded whatever the scene size.
 */
#include "dem/core/periodic.hpp"
#include "dem/core/types.hpp"

#include <petscsys.h>
#include "dem/util/error.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace dem::par {

struct BlockGrid {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  std::array<int, 3> n{1, 1, 1};
  Vec3 edge = Vec3::Ones();
  /// Periodic axes: [lo, hi] is one period and the blocks wrap around (at least 2 span + 1 per
  /// such axis, so a block never meets another one from both sides).
  Periodicity periodic;
  /// Blocks per halo width: a body's neighbourhood is the blocks at most `span` away per axis.
  int span = 1;

  /// Build a grid over [lo, hi] with block edges >= halo_width / span and at most max_blocks
  /// blocks (the edges grow, and the span stays, until they fit); `periodic` axes have [lo, hi]
  /// as their period.
  static BlockGrid make(const Vec3& lo, const Vec3& hi, double halo_width, std::int64_t max_blocks,
                        const std::array<bool, 3>& periodic = {false, false, false}, int span = 1);

  std::int64_t count() const { return (std::int64_t)n[0] * n[1] * n[2]; }
  std::array<int, 3> coords_of(const Vec3& x) const {
    std::array<int, 3> c;
    for (int d = 0; d < 3; ++d) {
      int k = (int)std::floor((x[d] - lo[d]) / edge[d]);
      c[d] = k < 0 ? 0 : (k >= n[d] ? n[d] - 1 : k);
    }
    return c;
  }
  std::int64_t index(const std::array<int, 3>& c) const {
    return ((std::int64_t)c[2] * n[1] + c[1]) * n[0] + c[0];
  }
  std::array<int, 3> coords(std::int64_t b) const {
    return {(int)(b % n[0]), (int)((b / n[0]) % n[1]), (int)(b / ((std::int64_t)n[0] * n[1]))};
  }
  std::int64_t block_of(const Vec3& x) const { return index(coords_of(x)); }
  /// Lower corner of the block at coordinates c (which may lie outside [0, n): an image's).
  Vec3 corner(const std::array<int, 3>& c) const {
    return Vec3(lo[0] + c[0] * edge[0], lo[1] + c[1] * edge[1], lo[2] + c[2] * edge[2]);
  }
  /// The block at offset (dx, dy, dz) from block coordinates c, wrapped on periodic axes: false if
  /// it lies outside a non-periodic face. `code` is the image code under which a body of block c
  /// is seen from there (+1 on an axis where the offset wrapped below 0: the body appears one
  /// period higher).
  bool neighbour(const std::array<int, 3>& c, int dx, int dy, int dz, std::array<int, 3>& o, std::int8_t& code) const {
    const int off[3] = {dx, dy, dz};
    int s[3] = {0, 0, 0};
    for (int d = 0; d < 3; ++d) {
      o[d] = c[d] + off[d];
      if (o[d] >= 0 && o[d] < n[d]) continue;
      if (!periodic.axis[d]) return false;
      s[d] = o[d] < 0 ? 1 : -1;
      o[d] += s[d] * n[d];
    }
    code = image_code(s[0], s[1], s[2]);
    return true;
  }
  /// visit(offset, o, code) for each of the (2 span + 1)^3 blocks around block coordinates c (c
  /// itself included, offset {0, 0, 0}) that exists: wrapped on periodic axes, none beyond a
  /// non-periodic face; o and code as neighbour() gives them.
  template <class Visit>
  void for_each_neighbour(const std::array<int, 3>& c, Visit&& visit) const {
    for (int dz = -span; dz <= span; ++dz)
      for (int dy = -span; dy <= span; ++dy)
        for (int dx = -span; dx <= span; ++dx) {
          std::array<int, 3> o;
          std::int8_t code;
          if (neighbour(c, dx, dy, dz, o, code)) visit(std::array<int, 3>{dx, dy, dz}, o, code);
        }
  }
  bool inside(const Vec3& x) const {
    for (int d = 0; d < 3; ++d)
      if (!(x[d] >= lo[d] && x[d] <= hi[d])) return false;
    return true;
  }
};

enum class PartitionMethod : int { Metis = 0, Grid = 1 };

struct PartitionStats {
  std::int64_t edge_cut = 0;  ///< sum of weights of block-graph edges between ranks
  double imbalance = 1.0;     ///< max rank weight / mean rank weight
  std::int64_t bodies_moved = 0;
};

/// The partitioner's cost model: what one body, one active contact (a history record, pair or
/// wall), one bond between bodies and one body-wall bond cost per step, relative to each other;
/// a block weighs the sum over its bodies and the records of its lo ends (docs/benchmarks.md,
/// "Load balance"; docs/scaling.md, "The stone box").
struct WorkWeights {
  std::int64_t body, contact, bond, wall_bond;
  /// A bond's weight; `to_wall`: its hi end is a wall (a negative key, nbr::wall_key).
  std::int64_t bond_weight(bool to_wall) const { return to_wall ? wall_bond : bond; }
};
/// Measured per item with -log_view. Sphere scenes (S2): a body 10, a contact 1, a bond 2 (a bond
/// costs about 2.3 contacts). Stone scenes (the glued full box on 1 rank, engine a7cbe92), in units
/// of 4 ns: a stone of 10 pebbles 59 ns (its rotation and pebble rows), a pebble contact 47 ns (its
/// share of the pair and wall loops), a ballast bond 33 ns, a ballast-sleeper (sub-)bond 49 ns
/// (docs/benchmarks.md, 2026-12-24).
inline WorkWeights work_weights(bool stones) { return stones ? WorkWeights{15, 12, 8, 12} : WorkWeights{10, 1, 2, 2}; }

/// Block weights carry one or two METIS constraints, block-major: [0] the step's whole cost by the
/// model above, [1] (a stone scene with ballast-sleeper bonds) those bonds' cost alone, which sits
/// in the few blocks under the sleeper and is shared out only as a constraint of its own.
constexpr int kTotalWork = 0, kSleeperBondWork = 1;
/// How many constraints a scene's partition has: two for stones with ballast-sleeper bonds
/// (`wall_bonds`: their count over all ranks), else one. The engine and ballast_partition use it.
inline int work_constraints(bool stones, long long wall_bonds) { return stones && wall_bonds > 0 ? 2 : 1; }
/// Constraint `c` of block weights with `ncon` per block, one value per block.
inline std::vector<std::int64_t> constraint_column(const std::vector<std::int64_t>& weights, int ncon, int c) {
  std::vector<std::int64_t> out(weights.size() / (std::size_t)ncon);
  for (std::size_t b = 0; b < out.size(); ++b) out[b] = weights[b * (std::size_t)ncon + (std::size_t)c];
  return out;
}

/// Block weights being summed: each item adds its cost to its block (a contact or bond to its lo
/// end's); `ncon` 2 also books the ballast-sleeper bonds under kSleeperBondWork.
struct BlockWork {
  BlockWork(std::int64_t blocks, int constraints, WorkWeights weights)
      : w((std::size_t)blocks * constraints, 0), ncon(constraints), work(weights) {}
  void body(std::int64_t b) { w[(std::size_t)b * ncon + kTotalWork] += work.body; }
  void contact(std::int64_t b) { w[(std::size_t)b * ncon + kTotalWork] += work.contact; }
  void bond(std::int64_t b, bool to_wall) {
    w[(std::size_t)b * ncon + kTotalWork] += work.bond_weight(to_wall);
    if (ncon > 1 && to_wall) w[(std::size_t)b * ncon + kSleeperBondWork] += work.wall_bond;
  }
  std::vector<std::int64_t> w;
  int ncon;
  WorkWeights work;
};

/// Compute a block -> rank map. `weights` (one per block, identical on every rank) drive METIS.
/// `grid_parts` is used by PartitionMethod::Grid (px*py*pz must equal the rank count).
/// Collective: rank 0 runs METIS with a fixed seed and broadcasts the map.
PetscErrorCode partition_blocks(MPI_Comm comm, const BlockGrid& grid, const std::vector<std::int64_t>& weights,
                                PartitionMethod method, std::array<int, 3> grid_parts, std::vector<int>& owner,
                                PartitionStats& stats, int ncon = 1);

/// METIS's load imbalance tolerance, in thousandths (METIS_OPTION_UFACTOR): each constraint within
/// 1 % of the mean. METIS's default, 3 %, was used to the full: S2's two ranks got 34,365 and
/// 32,595 bodies (1.026 by the cost model) and the fuller one computed 2.8 % longer; the glued
/// stone box's repartition kept 1.027. With 1 %: 1.006 and 1.004 (docs/benchmarks.md, tenth session).
constexpr int kMetisUfactor = 10;

/// METIS k-way partition of the block graph into `nparts` parts (no MPI): what partition_blocks runs
/// on rank 0, also used offline (ballast_partition). Returns METIS_OK (1) or METIS's error status.
/// `ncon` > 1: `weights` holds ncon values per block (block-major) and METIS balances each of them
/// (e.g. the step's total cost and the ballast-sleeper bonds apart).
int metis_partition(const BlockGrid& grid, const std::vector<std::int64_t>& weights, int nparts, std::vector<int>& owner,
                    int ncon = 1);

/// The engine's METIS partition (rank 0 of partition_blocks; ballast_partition offline). `weights`
/// as above with `ncon` constraints. With two, both the two-constraint partition and the one of
/// the total alone are computed, and the two-constraint one is kept unless its total's imbalance
/// is more than kSharedWorkTolerance above the other's: the sleeper's blocks are few, and past a
/// few parts sharing them out costs the total more than it saves (docs/scaling.md).
constexpr double kSharedWorkTolerance = 0.03;
int engine_partition(const BlockGrid& grid, const std::vector<std::int64_t>& weights, int nparts, int ncon, std::vector<int>& owner);

/// The check right after new work that the partition has not seen (the bonds), on the imbalances
/// (max / mean) of the total and of the ballast-sleeper bonds apart (1 where there is no such
/// constraint). A new partition is computed if the total exceeds `limit`, or if the shared bonds'
/// imbalance exceeds kSharedWorkImbalance (on 2 ranks all of them on one is 2): the total can look
/// balanced while one rank runs every sleeper bond alone (measured: docs/benchmarks.md).
constexpr double kSharedWorkImbalance = 1.5;
struct NewWorkBalance {
  double total = 1.0, shared = 1.0;
};
bool new_work_needs_partition(NewWorkBalance now, double limit);
/// ... and it replaces the current one if it halves the total's excess, or, where the shared bonds
/// triggered, halves theirs without the total exceeding max(now, limit) by more than
/// kSharedWorkTolerance. Moving bodies costs a rebuild, and bonds appear once: a small gain is not
/// worth it.
bool keep_new_work_partition(NewWorkBalance now, NewWorkBalance next, double limit);

/// Relabel the parts of `owner_new` so that as few bodies as possible change rank. `overlap` is the
/// nparts x nparts matrix (row = current rank, column = new part) of bodies, summed over ranks.
void relabel_parts(int nparts, const std::vector<std::int64_t>& overlap, std::vector<int>& owner_new);

/// Pairs of blocks within the grid's span (wrapped on periodic axes) with different owners.
std::int64_t edge_cut_of(const BlockGrid& grid, const std::vector<int>& owner);

/// max/mean of the per-rank sums of constraint `c` of `weights` (ncon per block) under `owner`.
double partition_imbalance(int nparts, const std::vector<std::int64_t>& weights, const std::vector<int>& owner, int ncon = 1,
                           int c = kTotalWork);

}  // namespace dem::par
