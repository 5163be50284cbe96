#pragma once
/*
 * Spatial decomposition: the domain is cut into a grid of blocks whose edge is at least the halo
 * width (largest interaction reach + skin), so a body can only interact with bodies of its own and
 * the 26 adjacent blocks. METIS partitions the graph of super-blocks (s x s x s blocks, at most
 * max(2^15, 256 x parts) of them; vertex weights from bodies and contacts, edges between adjacent super-blocks) into
 * ranks; the block -> rank map is the same on every rank, and the halo and migration plans are
 * pure functions of it. Fine blocks keep the ghost layer thin; super-blocks keep rank 0's METIS
 * memory and time bounded whatever the scene size.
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
  /// Periodic axes: [lo, hi] is one period and the blocks wrap around (at least 3 per such axis,
  /// so a block never meets another one from both sides).
  Periodicity periodic;

  /// Build a grid over [lo, hi] with block edges >= min_edge and at most max_blocks blocks;
  /// `periodic` axes have [lo, hi] as their period.
  static BlockGrid make(const Vec3& lo, const Vec3& hi, double min_edge, std::int64_t max_blocks,
                        const std::array<bool, 3>& periodic = {false, false, false});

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
  /// visit(offset, o, code) for each of the 27 blocks around block coordinates c (c itself
  /// included, offset {0, 0, 0}) that exists: wrapped on periodic axes, none beyond a
  /// non-periodic face; o and code as neighbour() gives them.
  template <class Visit>
  void for_each_neighbour(const std::array<int, 3>& c, Visit&& visit) const {
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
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
/// costs about 2.3 contacts). Stone scenes (the glued full box on 1 rank), in units of 4 ns: a stone
/// of 10 pebbles 127 ns (its rotation and pebble rows), a pebble contact 36 ns (its share of the
/// pair and wall loops), a ballast bond 33 ns, a ballast-sleeper (sub-)bond about 100 ns (3.1-3.4x
/// a ballast bond: the 2-rank bond time ratio with all of them on one rank).
inline WorkWeights work_weights(bool stones) { return stones ? WorkWeights{15, 12, 7, 25} : WorkWeights{10, 1, 2, 2}; }

/// Compute a block -> rank map. `weights` (one per block, identical on every rank) drive METIS.
/// `grid_parts` is used by PartitionMethod::Grid (px*py*pz must equal the rank count).
/// Collective: rank 0 runs METIS with a fixed seed and broadcasts the map.
PetscErrorCode partition_blocks(MPI_Comm comm, const BlockGrid& grid, const std::vector<std::int64_t>& weights,
                                PartitionMethod method, std::array<int, 3> grid_parts, std::vector<int>& owner,
                                PartitionStats& stats);

/// METIS k-way partition of the block graph into `nparts` parts (no MPI): what partition_blocks runs
/// on rank 0, also used offline (ballast_partition). Returns METIS_OK (1) or METIS's error status.
int metis_partition(const BlockGrid& grid, const std::vector<std::int64_t>& weights, int nparts, std::vector<int>& owner);

/// Relabel the parts of `owner_new` so that as few bodies as possible change rank. `overlap` is the
/// nparts x nparts matrix (row = current rank, column = new part) of bodies, summed over ranks.
void relabel_parts(int nparts, const std::vector<std::int64_t>& overlap, std::vector<int>& owner_new);

/// Block-graph edges (26-neighbourhood, wrapped on periodic axes) between blocks of different owners.
std::int64_t edge_cut_of(const BlockGrid& grid, const std::vector<int>& owner);

/// max/mean of the per-rank sums of `weights` under `owner`.
double partition_imbalance(int nparts, const std::vector<std::int64_t>& weights, const std::vector<int>& owner);

}  // namespace dem::par
