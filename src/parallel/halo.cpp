#include "dem/parallel/halo.hpp"

#include "dem/parallel/exchange.hpp"

#include <algorithm>
#include <cstring>
#include <limits>

namespace dem::par {

namespace {

constexpr int kTagHalo = 300;
constexpr int kTagSphereBoxes = 305;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kTagForward = 310;
constexpr int kTagPrune = 315;

/// Squared distance from x to the box [lo, hi] (0 inside).
double distance2(const Vec3& x, const Vec3& lo, const Vec3& hi) {
  double s = 0.0;
  for (int d = 0; d < 3; ++d) {
    const double e = x[d] < lo[d] ? lo[d] - x[d] : x[d] > hi[d] ? x[d] - hi[d] : 0.0;
    s += e * e;
  }
  return s;
}

/// What follows from a plan's forward_send / forward_recv: the refreshed slots (the peers' ghosts
/// in slot order, then the self-images, all of them) and the diagnostic row count.
void finish_forward(HaloPlan& plan) {
  plan.refreshed.clear();
  for (const std::vector<std::int32_t>& slots : plan.forward_recv) plan.refreshed.insert(plan.refreshed.end(), slots.begin(), slots.end());
  for (std::size_t j = 0; j < plan.self_source.size(); ++j) plan.refreshed.push_back((std::int32_t)(plan.self_begin + j));
  plan.rows_forward = 0;
  for (const std::vector<std::int32_t>& rows : plan.forward_send) plan.rows_forward += rows.size();
}

}  // namespace

const std::vector<GhostRule::NearBlock>& GhostRule::near(std::int64_t b) {
  if (b == near_block_) return near_;
  // Every block around b (b itself too: it may be an image of itself across a periodic face), with
  // its box in b's unwrapped coordinates.
  std::vector<NearBlock>& out = near_;
  out.clear();
  const auto c = grid_.coords(b);
  grid_.for_each_neighbour(c, [&](const std::array<int, 3>& off, const std::array<int, 3>& o, std::int8_t code) {
    const std::int64_t ob = grid_.index(o);
    NearBlock nb{{owner_[ob], code}, Vec3::Zero(), Vec3::Zero(), Vec3::Constant(kInf), Vec3::Constant(-kInf)};
    const SphereBox* spheres = nullptr;
    if (boxes_) {
      auto it = boxes_->find(ob);
      if (it != boxes_->end()) spheres = &it->second;
    }
    const Vec3 corner = grid_.corner({c[0] + off[0], c[1] + off[1], c[2] + off[2]});  // unwrapped
    for (int d = 0; d < 3; ++d) {
      const int k = c[d] + off[d];
      nb.lo[d] = corner[d];
      nb.hi[d] = grid_.lo[d] + (k + 1) * grid_.edge[d];
      if (!grid_.periodic.axis[d] && k == 0) nb.lo[d] = -kInf;
      if (!grid_.periodic.axis[d] && k == grid_.n[d] - 1) nb.hi[d] = kInf;
      if (spheres) {
        nb.spheres_lo[d] = corner[d] + spheres->lo[d];
        nb.spheres_hi[d] = corner[d] + spheres->hi[d];
      }
    }
    out.push_back(nb);
  });
  near_block_ = b;
  return out;
}

void GhostRule::destinations(std::int64_t b, int rank, const Vec3& x, double reach, std::vector<Destination>& out) {
  out.clear();
  const double wide = reach + extra_, r2 = wide * wide, tight = wide - r_max_, t2 = tight * tight;
  for (const NearBlock& nb : near(b))
    if ((nb.to.rank != rank || nb.to.code != 0) && distance2(x, nb.lo, nb.hi) <= r2 &&
        (!boxes_ || distance2(x, nb.spheres_lo, nb.spheres_hi) <= t2))
      out.push_back(nb.to);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

void block_destinations(const BlockGrid& grid, const std::vector<int>& owner, std::int64_t b, int rank,
                        std::vector<Destination>& out) {
  out.clear();
  grid.for_each_neighbour(grid.coords(b), [&](const std::array<int, 3>&, const std::array<int, 3>& o, std::int8_t code) {
    const int r = owner[grid.index(o)];
    if (r != rank || code != 0) out.push_back({r, code});
  });
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

std::vector<int> neighbour_ranks(const BlockGrid& grid, const std::vector<int>& owner, int rank) {
  std::vector<char> seen;
  std::vector<Destination> tmp;
  std::vector<int> out;
  for (std::int64_t b = 0; b < grid.count(); ++b) {
    if (owner[b] != rank) continue;
    block_destinations(grid, owner, b, rank, tmp);
    for (const Destination& d : tmp) {
      if (d.rank == rank) continue;  // a self-image: no message
      if ((int)seen.size() <= d.rank) seen.resize(d.rank + 1, 0);
      seen[d.rank] = 1;
    }
  }
  for (int r = 0; r < (int)seen.size(); ++r)
    if (seen[r]) out.push_back(r);
  return out;
}

BlockSphereBoxes sphere_boxes(const BlockGrid& grid, const std::vector<std::int64_t>& block_of_body, const Vec3* x,
                              const double* radius, std::size_t n) {
  BlockSphereBoxes out;
  for (std::size_t i = 0; i < n; ++i) {
    const std::int64_t b = block_of_body[i];
    const Vec3 corner = grid.corner(grid.coords(b));
    const Vec3 lo = x[i] - Vec3::Constant(radius[i]) - corner, hi = x[i] + Vec3::Constant(radius[i]) - corner;
    auto [it, fresh] = out.try_emplace(b, SphereBox{lo, hi});
    if (!fresh) {
      it->second.lo = it->second.lo.cwiseMin(lo);
      it->second.hi = it->second.hi.cwiseMax(hi);
    }
  }
  return out;
}

PetscErrorCode exchange_sphere_boxes(MPI_Comm comm, const BlockGrid& grid, const std::vector<int>& owner,
                                     const std::vector<int>& peers, const std::vector<std::int64_t>& block_of_body,
                                     const BodyStore& bodies, BlockSphereBoxes& out) {
  PetscFunctionBeginUser;
  int rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  out = sphere_boxes(grid, block_of_body, bodies.x_ref.data(), bodies.radius.data(), bodies.n_owned);
  // Each peer gets the boxes of this rank's blocks next to one of its own (in any order: a block
  // has one owner, so the receiver's map does not depend on it).
  std::vector<int> peer_slot(*std::max_element(owner.begin(), owner.end()) + 1, -1);
  for (std::size_t k = 0; k < peers.size(); ++k) peer_slot[peers[k]] = (int)k;
  std::vector<std::vector<char>> sendbuf(peers.size()), recvbuf;
  std::vector<char> to_peer(peers.size());
  for (const auto& [b, box] : out) {
    std::fill(to_peer.begin(), to_peer.end(), 0);
    grid.for_each_neighbour(grid.coords(b), [&](const std::array<int, 3>&, const std::array<int, 3>& o, std::int8_t) {
      const int r = owner[grid.index(o)];
      if (r != rank && peer_slot[r] >= 0) to_peer[peer_slot[r]] = 1;
    });
    for (std::size_t k = 0; k < peers.size(); ++k) {
      if (!to_peer[k]) continue;
      const double row[6] = {box.lo.x(), box.lo.y(), box.lo.z(), box.hi.x(), box.hi.y(), box.hi.z()};
      const char* p = reinterpret_cast<const char*>(&b);
      sendbuf[k].insert(sendbuf[k].end(), p, p + sizeof b);
      p = reinterpret_cast<const char*>(row);
      sendbuf[k].insert(sendbuf[k].end(), p, p + sizeof row);
    }
  }
  PetscCall(exchange_buffers(comm, peers, sendbuf, recvbuf, kTagSphereBoxes));
  constexpr std::size_t per = sizeof(std::int64_t) + 6 * sizeof(double);
  for (const std::vector<char>& buf : recvbuf)
    for (std::size_t j = 0; j + per <= buf.size(); j += per) {
      std::int64_t b;
      double row[6];
      std::memcpy(&b, buf.data() + j, sizeof b);
      std::memcpy(row, buf.data() + j + sizeof b, sizeof row);
      out[b] = SphereBox{Vec3(row[0], row[1], row[2]), Vec3(row[3], row[4], row[5])};
    }
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode build_halo(MPI_Comm comm, const BlockGrid& grid, const std::vector<int>& owner,
                          const std::vector<std::int64_t>& block_of_body, const std::vector<double>& reach, BodyStore& bodies,
                          HaloPlan& plan, double r_max, double extra) {
  PetscFunctionBeginUser;
  int rank;
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  bodies.clear_ghosts();
  std::fill(bodies.image.begin(), bodies.image.end(), (std::int8_t)0);  // owned rows are never images
  plan.peers = neighbour_ranks(grid, owner, rank);
  const std::size_t np = plan.peers.size();
  plan.send.assign(np, {});
  plan.send_image.assign(np, {});
  plan.self_source.clear();
  std::vector<std::int8_t> self_image;
  std::vector<int> peer_slot(*std::max_element(owner.begin(), owner.end()) + 1, -1);
  for (std::size_t k = 0; k < np; ++k) peer_slot[plan.peers[k]] = (int)k;

  const bool images = grid.periodic.axis[0] || grid.periodic.axis[1] || grid.periodic.axis[2];
  const bool tight = r_max > 0.0 && (np > 0 || images);
  BlockSphereBoxes boxes;
  if (tight) PetscCall(exchange_sphere_boxes(comm, grid, owner, plan.peers, block_of_body, bodies, boxes));
  GhostRule rule = tight ? GhostRule(grid, owner, boxes, r_max, extra) : GhostRule(grid, owner);
  std::vector<Destination> dest;
  for (std::size_t i = 0; i < bodies.n_owned; ++i) {
    rule.destinations(block_of_body[i], rank, bodies.x_ref[i], reach[i], dest);
    for (const Destination& d : dest) {
      if (d.rank == rank) {
        plan.self_source.push_back((std::int32_t)i);
        self_image.push_back(d.code);
      } else {
        plan.send[peer_slot[d.rank]].push_back((std::int32_t)i);
        plan.send_image[peer_slot[d.rank]].push_back(d.code);
      }
    }
  }
  std::vector<std::vector<char>> sendbuf(np), recvbuf;
  const std::size_t per = bodies.packed_size(kGhost) + 1;  // the fields, then the image code
  for (std::size_t k = 0; k < np; ++k) {
    sendbuf[k].reserve(plan.send[k].size() * per);
    for (std::size_t j = 0; j < plan.send[k].size(); ++j) {
      bodies.pack((std::size_t)plan.send[k][j], kGhost, sendbuf[k]);
      sendbuf[k].push_back((char)plan.send_image[k][j]);
    }
  }
  PetscCall(exchange_buffers(comm, plan.peers, sendbuf, recvbuf, kTagHalo));
  std::size_t total = bodies.n_owned;
  plan.recv_begin.assign(np, 0);
  plan.recv_count.assign(np, 0);
  for (std::size_t k = 0; k < np; ++k) {
    plan.recv_begin[k] = total;
    plan.recv_count[k] = recvbuf[k].size() / per;
    total += plan.recv_count[k];
  }
  plan.self_begin = total;
  total += plan.self_source.size();
  bodies.reserve(total);  // exact capacity: resize alone would double every array
  bodies.resize(total);
  for (std::size_t k = 0; k < np; ++k) {
    const char* p = recvbuf[k].data();
    for (std::size_t j = 0; j < plan.recv_count[k]; ++j) {
      p = bodies.unpack(plan.recv_begin[k] + j, kGhost, p);
      bodies.image[plan.recv_begin[k] + j] = (std::int8_t)*p++;
    }
  }
  std::vector<char> one;
  for (std::size_t j = 0; j < plan.self_source.size(); ++j) {
    one.clear();
    bodies.pack((std::size_t)plan.self_source[j], kGhost, one);
    bodies.unpack(plan.self_begin + j, kGhost, one.data());
    bodies.image[plan.self_begin + j] = self_image[j];
  }
  // Until prune_halo: every ghost is forwarded.
  plan.forward_send = plan.send;
  plan.forward_recv.assign(np, {});
  for (std::size_t k = 0; k < np; ++k)
    for (std::size_t j = 0; j < plan.recv_count[k]; ++j) plan.forward_recv[k].push_back((std::int32_t)(plan.recv_begin[k] + j));
  finish_forward(plan);
  PetscFunctionReturn(PETSC_SUCCESS);
}

PetscErrorCode prune_halo(MPI_Comm comm, HaloPlan& plan, BodyStore& bodies, const std::vector<std::uint8_t>& in_use,
                          unsigned roles) {
  PetscFunctionBeginUser;
  const std::size_t np = plan.peers.size();
  PetscCheck(in_use.size() >= bodies.size(), comm, PETSC_ERR_PLIB, "prune_halo: %zu use marks for %zu bodies", in_use.size(),
             bodies.size());
  // Each peer learns which of the bodies it sends here (their positions in its send list) a list
  // here reads; it forwards those only. The ghosts no list reads get NaN in every forwarded field
  // (they are doubles).
  const std::vector<BodyStore::Column> cols = bodies.columns(roles);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::vector<char>> wanted(np), asked;
  plan.forward_recv.assign(np, {});
  for (std::size_t k = 0; k < np; ++k)
    for (std::size_t j = 0; j < plan.recv_count[k]; ++j) {
      const std::size_t slot = plan.recv_begin[k] + j;
      if (!in_use[slot]) {
        for (const BodyStore::Column& c : cols)
          for (std::size_t o = 0; o + sizeof nan <= c.size; o += sizeof nan) std::memcpy(c.data + slot * c.size + o, &nan, sizeof nan);
        continue;
      }
      plan.forward_recv[k].push_back((std::int32_t)slot);
      const std::int32_t position = (std::int32_t)j;
      const char* p = reinterpret_cast<const char*>(&position);
      wanted[k].insert(wanted[k].end(), p, p + sizeof position);
    }
  PetscCall(exchange_buffers(comm, plan.peers, wanted, asked, kTagPrune));
  plan.forward_send.assign(np, {});
  for (std::size_t k = 0; k < np; ++k)
    for (std::size_t j = 0; j + sizeof(std::int32_t) <= asked[k].size(); j += sizeof(std::int32_t)) {
      std::int32_t position;
      std::memcpy(&position, asked[k].data() + j, sizeof position);
      PetscCheck(position >= 0 && (std::size_t)position < plan.send[k].size(), comm, PETSC_ERR_PLIB,
                 "prune_halo: rank %d asks for ghost %d of the %zu sent to it", plan.peers[k], (int)position,
                 plan.send[k].size());
      plan.forward_send[k].push_back(plan.send[k][(std::size_t)position]);
    }
  finish_forward(plan);
  PetscFunctionReturn(PETSC_SUCCESS);
}

namespace {

// Rows `rows` of a column, one after the other, into out. The common row sizes are compile-time
// constants (Size), so that a copy is a few moves, not a memcpy call per row; Size 0: c.size.
template <std::size_t Size>
char* gather_rows(const BodyStore::Column& c, const std::vector<std::int32_t>& rows, char* out) {
  const std::size_t size = Size ? Size : c.size;
  for (std::int32_t i : rows) {
    std::memcpy(out, c.data + (std::size_t)i * size, size);
    out += size;
  }
  return out;
}
char* gather_rows(const BodyStore::Column& c, const std::vector<std::int32_t>& rows, char* out) {
  switch (c.size) {
    case 8: return gather_rows<8>(c, rows, out);
    case 24: return gather_rows<24>(c, rows, out);
    case 32: return gather_rows<32>(c, rows, out);
    default: return gather_rows<0>(c, rows, out);
  }
}

// The inverse: consecutive rows of `in` into the column's rows `rows`.
template <std::size_t Size>
const char* scatter_rows(const BodyStore::Column& c, const std::vector<std::int32_t>& rows, const char* in) {
  const std::size_t size = Size ? Size : c.size;
  for (std::int32_t i : rows) {
    std::memcpy(c.data + (std::size_t)i * size, in, size);
    in += size;
  }
  return in;
}
const char* scatter_rows(const BodyStore::Column& c, const std::vector<std::int32_t>& rows, const char* in) {
  switch (c.size) {
    case 8: return scatter_rows<8>(c, rows, in);
    case 24: return scatter_rows<24>(c, rows, in);
    case 32: return scatter_rows<32>(c, rows, in);
    default: return scatter_rows<0>(c, rows, in);
  }
}

}  // namespace

PetscErrorCode forward_halo(MPI_Comm comm, const HaloPlan& plan, BodyStore& bodies, unsigned roles) {
  PetscFunctionBeginUser;
  const std::size_t np = plan.peers.size();
  if (np == 0 && plan.self_source.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  // Fixed-size messages: counts are known from the plan, so one round of Isend/Irecv suffices.
  // A message is field-major (each forwarded field's rows of all its bodies, in the plan's order):
  // the sender gathers rows column by column; the receiver's ghosts of one peer are consecutive
  // slots, so each field lands with one copy, or, after prune_halo, is scattered to the slots the
  // lists read. The values are copied, never computed: the same bits.
  const std::vector<BodyStore::Column> cols = bodies.columns(roles);
  std::size_t per = 0;  // bytes per body
  for (const BodyStore::Column& c : cols) per += c.size;
  static thread_local std::vector<std::vector<char>> sendbuf, recvbuf;
  sendbuf.resize(np);
  recvbuf.resize(np);
  std::vector<MPI_Request> req;
  req.reserve(2 * np);
  for (std::size_t k = 0; k < np; ++k) {
    recvbuf[k].resize(plan.forward_recv[k].size() * per);
    if (!recvbuf[k].empty()) {
      req.emplace_back();
      PetscCallMPI(MPI_Irecv(recvbuf[k].data(), (int)recvbuf[k].size(), MPI_BYTE, plan.peers[k], kTagForward, comm, &req.back()));
    }
  }
  for (std::size_t k = 0; k < np; ++k) {
    sendbuf[k].resize(plan.forward_send[k].size() * per);
    char* out = sendbuf[k].data();
    for (const BodyStore::Column& c : cols) out = gather_rows(c, plan.forward_send[k], out);
    if (!sendbuf[k].empty()) {
      req.emplace_back();
      PetscCallMPI(MPI_Isend(sendbuf[k].data(), (int)sendbuf[k].size(), MPI_BYTE, plan.peers[k], kTagForward, comm, &req.back()));
    }
  }
  // Self-images meanwhile: a local copy of the same fields.
  for (const BodyStore::Column& c : cols)
    for (std::size_t j = 0; j < plan.self_source.size(); ++j)
      std::memcpy(c.data + (plan.self_begin + j) * c.size, c.data + (std::size_t)plan.self_source[j] * c.size, c.size);
  if (!req.empty()) PetscCallMPI(MPI_Waitall((int)req.size(), req.data(), MPI_STATUSES_IGNORE));
  for (std::size_t k = 0; k < np; ++k) {
    const char* in = recvbuf[k].data();
    const std::vector<std::int32_t>& slots = plan.forward_recv[k];
    const std::size_t n = slots.size();
    if (n == plan.recv_count[k]) {  // every ghost of the peer: its slots are consecutive
      for (const BodyStore::Column& c : cols) {
        if (n > 0) std::memcpy(c.data + plan.recv_begin[k] * c.size, in, n * c.size);
        in += n * c.size;
      }
    } else {
      for (const BodyStore::Column& c : cols) in = scatter_rows(c, slots, in);
    }
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::par
