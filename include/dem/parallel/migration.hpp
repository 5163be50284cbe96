#pragma once
/*
 * Migration: the communication plan that moves owned bodies to their new ranks at a rebuild or a
 * repartition, together with the records that travel with them (contact histories, bonds), and the
 * routing of a checkpoint's records to the owners of their ends at a restart. The ideas are
 * Cabana's Distributor (a plan built once from the export ranks, then applied to any data) and
 * LAMMPS's fix_neigh_history pack_exchange (per-contact data travels with each end that leaves).
 *
 * Records are carriers: any trivially copyable type with a key whose `lo` / `hi` are the contact
 * row ids of its two ends (hi < 0: a wall). They are sent with every end that leaves, so a record
 * whose two ends go to different ranks is sent to both; the receiving code merges them by key.
 * Each message is a sequence of sections [count][items]: bodies first, then each carrier in the
 * order it is passed. Physics-free: bodies move as BodyStore rows of their exchange fields.
 */
#include "dem/core/body_store.hpp"
#include "dem/core/clump_shapes.hpp"
#include "dem/parallel/exchange.hpp"

#include <petscsys.h>
#include "dem/util/error.hpp"

#include <cstring>
#include <type_traits>
#include <unordered_map>
#include <vector>

namespace dem::par {

/// One message per peer slot, built as sections of [count][items] and read back in the same order.
class SectionedMessages {
 public:
  explicit SectionedMessages(std::size_t slots) : buf_(slots), count_at_(slots), count_(slots) {}
  /// Start a section in every message (a zero count, patched by end_section).
  void begin_section() {
    for (std::size_t k = 0; k < buf_.size(); ++k) {
      count_at_[k] = buf_[k].size();
      count_[k] = 0;
      put(k, 0LL);
    }
  }
  void end_section() {
    for (std::size_t k = 0; k < buf_.size(); ++k) std::memcpy(buf_[k].data() + count_at_[k], &count_[k], sizeof(long long));
  }
  /// Append one item of the open section to message `slot`.
  template <class T>
  void add(std::size_t slot, const T& v) {
    put(slot, v);
    ++count_[slot];
  }
  /// The raw buffer of `slot`, for items that pack themselves; count them with counted().
  std::vector<char>& buffer(std::size_t slot) { return buf_[slot]; }
  void counted(std::size_t slot) { ++count_[slot]; }
  std::vector<std::vector<char>>& buffers() { return buf_; }

  /// Read a section's count from a received message.
  static long long take_count(const char*& p) { return take<long long>(p); }
  /// Read a section of trivially copyable items into `out` (appended).
  template <class T>
  static void take_section(const char*& p, std::vector<T>& out) {
    const long long n = take<long long>(p);
    for (long long j = 0; j < n; ++j) out.push_back(take<T>(p));
  }

 private:
  template <class T>
  void put(std::size_t slot, const T& v) {
    static_assert(std::is_trivially_copyable_v<T>, "messages carry trivially copyable items");
    std::vector<char>& b = buf_[slot];
    const std::size_t off = b.size();
    b.resize(off + sizeof(T));
    std::memcpy(b.data() + off, &v, sizeof(T));
  }
  template <class T>
  static T take(const char*& p) {
    T v;
    std::memcpy(&v, p, sizeof(T));
    p += sizeof(T);
    return v;
  }
  std::vector<std::vector<char>> buf_;
  std::vector<std::size_t> count_at_;
  std::vector<long long> count_;
};

/// Which owned bodies leave for which peer, built from each owned body's new owner.
class MigrationPlan {
 public:
  /// `new_owner[i]` is the rank owning body i after this migration; `peers` the ranks this rank
  /// exchanges with (the halo peers between rebuilds, every other rank at a repartition or
  /// set-up). A body bound for a rank that is not a peer aborts the run, naming it and `step`.
  MigrationPlan(int rank, int size, std::vector<int> peers, const std::vector<int>& new_owner, const BodyStore& bodies,
                long long step);

  const std::vector<int>& peers() const { return peers_; }
  /// Bodies that leave this rank.
  std::size_t leaving() const { return leaving_rows_.size(); }
  /// Whether the body of global id `body` is one of them.
  bool leaves(GlobalId body) const { return slot_of_.count(body) != 0; }

  /// Send the leaving bodies (their kExchange fields) and, for each carrier, every record with an
  /// end among them (`stride`: contact row ids per body, core/clump_shapes.hpp); drop the leaving
  /// bodies and ghosts, append the arrived bodies as owned and their records to the carriers.
  /// Collective over the peers.
  template <class... Records>
  PetscErrorCode migrate(MPI_Comm comm, BodyStore& bodies, GlobalId stride, std::vector<Records>&... carriers) const;

 private:
  template <class Record>
  void pack_carrier(SectionedMessages& m, GlobalId stride, const std::vector<Record>& records) const;

  std::vector<int> peers_;
  std::vector<char> keep_;                       ///< per owned body: stays on this rank
  std::vector<std::size_t> leaving_rows_;        ///< owned rows that leave, ascending
  std::vector<int> leaving_slot_;                ///< their peer slots
  std::unordered_map<GlobalId, int> slot_of_;    ///< gid of a leaving body -> peer slot
};

/// A checkpoint's records with the blocks of their two ends as stored (restart routing).
template <class Record>
struct RoutedRecords {
  std::vector<Record> records;
  std::vector<std::int64_t> block_lo, block_hi;
};

/// One carrier of a restart routing: the records read, and where the arrived ones are appended.
template <class Record>
struct RecordRoute {
  const RoutedRecords<Record>& in;
  std::vector<Record>& out;
};
template <class Record>
RecordRoute<Record> route(const RoutedRecords<Record>& in, std::vector<Record>& out) {
  return {in, out};
}

/// Restart routing: every record goes to the owners of its ends' blocks (once if they are the
/// same rank); what arrives is appended to each route's `out`. Collective on comm.
template <class... Records>
PetscErrorCode route_to_owners(MPI_Comm comm, const std::vector<int>& block_owner, RecordRoute<Records>... routes);

constexpr int kTagMigrate = 400;
constexpr int kTagRoute = 420;

/* ---------------------------------------------------------------------------------------- */

template <class Record>
void MigrationPlan::pack_carrier(SectionedMessages& m, GlobalId stride, const std::vector<Record>& records) const {
  m.begin_section();
  if (!slot_of_.empty())
    for (const Record& r : records) {
      const auto a = slot_of_.find(body_of_pebble(r.key.lo, stride));
      const int sa = a == slot_of_.end() ? -1 : a->second;
      if (sa >= 0) m.add((std::size_t)sa, r);
      if (r.key.hi >= 0) {
        const auto b = slot_of_.find(body_of_pebble(r.key.hi, stride));
        if (b != slot_of_.end() && b->second != sa) m.add((std::size_t)b->second, r);
      }
    }
  m.end_section();
}

template <class... Records>
PetscErrorCode MigrationPlan::migrate(MPI_Comm comm, BodyStore& bodies, GlobalId stride, std::vector<Records>&... carriers) const {
  PetscFunctionBeginUser;
  bodies.clear_ghosts();
  SectionedMessages m(peers_.size());
  m.begin_section();
  for (std::size_t j = 0; j < leaving_rows_.size(); ++j) {
    bodies.pack(leaving_rows_[j], kExchange, m.buffer((std::size_t)leaving_slot_[j]));
    m.counted((std::size_t)leaving_slot_[j]);
  }
  m.end_section();
  (pack_carrier(m, stride, carriers), ...);
  std::vector<std::vector<char>> recv;
  PetscCall(exchange_buffers(comm, peers_, m.buffers(), recv, kTagMigrate));
  bodies.compact_owned(keep_);
  for (const std::vector<char>& buf : recv) {
    if (buf.empty()) continue;
    const char* p = buf.data();
    const long long nb = SectionedMessages::take_count(p);
    const std::size_t base = bodies.n_owned;
    bodies.resize(base + (std::size_t)nb);
    bodies.n_owned = base + (std::size_t)nb;
    for (long long j = 0; j < nb; ++j) p = bodies.unpack(base + (std::size_t)j, kExchange, p);
    (SectionedMessages::take_section(p, carriers), ...);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

template <class... Records>
PetscErrorCode route_to_owners(MPI_Comm comm, const std::vector<int>& block_owner, RecordRoute<Records>... routes) {
  PetscFunctionBeginUser;
  int size = 1;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  SectionedMessages m((std::size_t)size);
  auto pack = [&](const auto& r) {
    const auto& rs = r.in;
    m.begin_section();
    for (std::size_t k = 0; k < rs.records.size(); ++k) {
      const int o1 = block_owner[rs.block_lo[k]], o2 = block_owner[rs.block_hi[k]];
      m.add((std::size_t)o1, rs.records[k]);
      if (o2 != o1) m.add((std::size_t)o2, rs.records[k]);
    }
    m.end_section();
  };
  (pack(routes), ...);
  std::vector<std::vector<char>> recv;
  PetscCall(exchange_all(comm, m.buffers(), recv, kTagRoute));
  for (const std::vector<char>& buf : recv) {
    if (buf.empty()) continue;
    const char* p = buf.data();
    (SectionedMessages::take_section(p, routes.out), ...);
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::par
