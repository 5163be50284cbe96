#pragma once
/*
 * Halo plan: which owned bodies each neighbouring rank needs as ghosts. Built at every neighbour
 * rebuild from the block -> rank map: a body in block b is sent to every other rank that owns one of
 * the 26 blocks around b and whose block comes within the body's reach (the farthest centre
 * distance at which a body of that block could interact with it before the next rebuild), so a
 * rank receives the bodies along its border, not whole blocks. In the time loop `forward` refreshes
 * the ghosts' forwarded fields, from the first forward after a build on only those a contact or
 * bond list reads (prune_halo). There is no reverse (force) pass, because every rank computes the
 * pairs its owned bodies take part in, in a canonical order, so both ranks of a boundary pair get
 * the same bits (docs/ARCHITECTURE.md).
 * On periodic axes a body next to a periodic face is also sent, as an image (its true position and
 * an image code, core/periodic.hpp), to the owners of the blocks across that face — to this rank
 * itself too, as a self-image refreshed by a local copy.
 */
#include "dem/core/body_store.hpp"
#include "dem/parallel/decomposition.hpp"

#include <petscsys.h>
#include "dem/util/error.hpp"

#include <unordered_map>
#include <vector>

namespace dem::par {

struct HaloPlan {
  std::vector<int> peers;                          ///< neighbouring ranks, ascending
  std::vector<std::vector<std::int32_t>> send;     ///< per peer: local indices of owned bodies sent
  std::vector<std::vector<std::int8_t>> send_image;  ///< per peer: the image code of each (core/periodic.hpp)
  std::vector<std::size_t> recv_begin, recv_count; ///< per peer: ghost slots [begin, begin+count)
  /// Periodic self-images: owned body self_source[j] is also ghost self_begin + j of this rank.
  std::vector<std::int32_t> self_source;
  std::size_t self_begin = 0;
  /// What a step's forward refreshes: per peer, the owned bodies sent (a subset of `send`, in its
  /// order) and the ghost slots they land in (ascending); a fresh plan forwards every ghost, a
  /// pruned one (prune_halo) only those a contact or bond reads.
  std::vector<std::vector<std::int32_t>> forward_send, forward_recv;
  /// Every ghost slot a forward refreshes (peers' and self-images), ascending: what rows derived
  /// from the ghosts (a stone's pebbles) must follow.
  std::vector<std::int32_t> refreshed;
  std::size_t rows_forward = 0;                    ///< body rows sent per forward (diagnostic)
};

/// A destination of a body's ghost copy: a rank and the image code it sees the body under.
struct Destination {
  int rank;
  std::int8_t code;
  bool operator<(const Destination& o) const { return rank != o.rank ? rank < o.rank : code < o.code; }
  bool operator==(const Destination& o) const { return rank == o.rank && code == o.code; }
};

/// Distinct (owner, image code) of the 27 blocks around block b (wrapped on periodic axes), except
/// (`rank`, no image): where the bodies of block b go as ghosts when `rank` owns it.
void block_destinations(const BlockGrid& grid, const std::vector<int>& owner, std::int64_t b, int rank,
                        std::vector<Destination>& out);

/// The box of the spheres (x_ref +- radius) of the owned bodies of a block, relative to the block's
/// lower corner, for the blocks that have bodies: this rank's and its peers' blocks next to its own
/// (exchange_sphere_boxes). A block without an entry holds no body.
struct SphereBox {
  Vec3 lo, hi;
};
using BlockSphereBoxes = std::unordered_map<std::int64_t, SphereBox>;

/// The halo's rule for one body: the (rank, image code) of every block around the body's block,
/// other than its own rank's unimaged blocks, that comes within its reach of its Verlet reference
/// (distance to the block's box in the body's unwrapped coordinates; a border block's outer face is
/// open). Keeps the blocks around the last block asked about (bodies come in block order, mostly):
/// a map over every block held 42 MB at S2's rebuild peak for nothing a sphere-only rank needs.
/// build_halo applies it, and so does the offline partition study (src/tools/partition_quality.cpp).
class GhostRule {
 public:
  GhostRule(const BlockGrid& grid, const std::vector<int>& owner) : grid_(grid), owner_(owner) {}
  /// The tighter rule of the engine: a block must also come within reach + extra - r_max of the
  /// box of its bodies' spheres (a body that touches or bonds to one of them is that close to its
  /// sphere), and its own box within reach + extra; `extra` is how far the widest glue bond reaches
  /// beyond what `reach` allows for (0 without bonds). Either test alone keeps every ghost a pair
  /// or bond needs; the block's box alone sent three ghosts in five that no pair used (the full
  /// stone box, 2 ranks).
  GhostRule(const BlockGrid& grid, const std::vector<int>& owner, const BlockSphereBoxes& boxes, double r_max,
            double extra = 0.0)
      : grid_(grid), owner_(owner), boxes_(&boxes), r_max_(r_max), extra_(extra) {}
  /// Destinations of a body of block `b`, owned by `rank`, at `x` with `reach`: each once, in
  /// (rank, code) order.
  void destinations(std::int64_t b, int rank, const Vec3& x, double reach, std::vector<Destination>& out);

 private:
  struct NearBlock {
    Destination to;
    Vec3 lo, hi;              ///< the block's box
    Vec3 spheres_lo, spheres_hi;  ///< its bodies' spheres (empty: lo > hi)
  };
  const std::vector<NearBlock>& near(std::int64_t b);
  const BlockGrid& grid_;
  const std::vector<int>& owner_;
  const BlockSphereBoxes* boxes_ = nullptr;
  double r_max_ = 0.0, extra_ = 0.0;
  std::int64_t near_block_ = -1;  ///< the block near_ lists (-1: none yet)
  std::vector<NearBlock> near_;
};

/// A body's reach for GhostRule: another rank's body i can touch it, or bond to it, before the next
/// rebuild only if their references are within r_i + r + room (the skin, the glue's D) + the skin
/// the two may move meanwhile, with r_i <= r_max and the halo width 2 r_max + room.
inline double ghost_reach(double radius, double halo_width, double r_max, double skin) {
  return radius + (halo_width - r_max) + skin;
}

/// Ranks that own a block adjacent to (or equal to) one of this rank's blocks, except this rank.
std::vector<int> neighbour_ranks(const BlockGrid& grid, const std::vector<int>& owner, int rank);

/// The sphere box of every block that holds one of the `n` bodies (x +- radius; block_of_body[i] is
/// body i's block). Pure: the engine's owned bodies, or every body of an offline study.
BlockSphereBoxes sphere_boxes(const BlockGrid& grid, const std::vector<std::int64_t>& block_of_body, const Vec3* x,
                              const double* radius, std::size_t n);

/// The sphere boxes of this rank's blocks (of owned bodies' x_ref and radius) and of its peers'
/// blocks next to them: one message per peer. Collective over the peers.
PetscErrorCode exchange_sphere_boxes(MPI_Comm comm, const BlockGrid& grid, const std::vector<int>& owner,
                                     const std::vector<int>& peers, const std::vector<std::int64_t>& block_of_body,
                                     const BodyStore& bodies, BlockSphereBoxes& out);

/// Drop old ghosts, send each owned body to the peers that need it and append the received ghosts.
/// `block_of_body[i]` is the block of owned body i at this rebuild (of its `x_ref`); `reach[i]` the
/// distance from its `x_ref` within which another rank's block makes that rank need it (at most
/// the block edge; larger is safe and costs ghosts). Collective over the peers.
/// With r_max > 0 (the largest radius, which `reach` allows for) the engine's tighter rule applies
/// (GhostRule with the blocks' sphere boxes and `extra`); 0 keeps the block boxes alone. A rank
/// with no peers and no periodic axis asks no block about its bodies, so it makes no boxes.
PetscErrorCode build_halo(MPI_Comm comm, const BlockGrid& grid, const std::vector<int>& owner,
                          const std::vector<std::int64_t>& block_of_body, const std::vector<double>& reach, BodyStore& bodies,
                          HaloPlan& plan, double r_max = 0.0, double extra = 0.0);

/// Forward from now on only the ghosts with `in_use[slot]` set (indexed by local body index, owned
/// rows ignored; self-images are always refreshed): each rank tells the owner of its ghosts which
/// of them its contact and bond lists read, and the ghosts no list reads get NaN in their `roles`
/// fields, so that a read of one stops the run instead of using a stale pose. Between rebuilds no
/// list gains a ghost (the Verlet skin and the halo reach), so the forwarded values are the ones
/// every list reads, bit for bit. Collective over the peers.
PetscErrorCode prune_halo(MPI_Comm comm, HaloPlan& plan, BodyStore& bodies, const std::vector<std::uint8_t>& in_use,
                          unsigned roles);

/// Refresh the fields with any of `roles` (kForward, plus kForwardClump in clump scenes) of every
/// ghost. Collective over the peers.
PetscErrorCode forward_halo(MPI_Comm comm, const HaloPlan& plan, BodyStore& bodies, unsigned roles = kForward);

}  // namespace dem::par
