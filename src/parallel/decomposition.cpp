#include "dem/parallel/decomposition.hpp"

#include <metis.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <csignal>
#include <numeric>
#include <pthread.h>

namespace dem::par {

namespace {

// METIS (its GKlib) traps SIGTERM and SIGABRT with signal() while it runs. That did two harms:
//  - it puts the previous handlers back with signal(), i.e. with System V semantics (reset to
//    SIG_DFL at their first delivery): after a repartition the run's SIGTERM handler caught one
//    signal and the next one killed the rank mid-checkpoint;
//  - a SIGTERM caught inside METIS longjmps out of whatever it was doing (malloc included, which
//    can deadlock) and fails the partition.
// So SIGTERM and SIGINT are blocked in this thread while METIS runs and the handlers are restored
// exactly as they were; a signal that came meanwhile is delivered when the mask is restored. (For
// a signal sent to the process to wait, no other thread may take it: ballast_dem blocks them
// before MPI starts its threads, see app/main.cpp.)
class StopSignalsHeld {
 public:
  StopSignalsHeld() {
    for (std::size_t k = 0; k < kTrapped.size(); ++k) sigaction(kTrapped[k], nullptr, &saved_[k]);
    sigset_t stop;
    sigemptyset(&stop);
    sigaddset(&stop, SIGTERM);
    sigaddset(&stop, SIGINT);
    pthread_sigmask(SIG_BLOCK, &stop, &mask_);
  }
  ~StopSignalsHeld() {
    for (std::size_t k = 0; k < kTrapped.size(); ++k) sigaction(kTrapped[k], &saved_[k], nullptr);
    pthread_sigmask(SIG_SETMASK, &mask_, nullptr);
  }
  StopSignalsHeld(const StopSignalsHeld&) = delete;
  StopSignalsHeld& operator=(const StopSignalsHeld&) = delete;

 private:
  static constexpr std::array<int, 3> kTrapped = {SIGTERM, SIGABRT, SIGINT};
  std::array<struct sigaction, 3> saved_{};
  sigset_t mask_{};
};

}  // namespace

BlockGrid BlockGrid::make(const Vec3& lo, const Vec3& hi, double halo_width, std::int64_t max_blocks,
                          const std::array<bool, 3>& periodic, int span) {
  BlockGrid g;
  g.lo = lo;
  g.hi = hi;
  g.span = std::max(1, span);
  g.periodic.axis = periodic;
  for (int d = 0; d < 3; ++d) g.periodic.length[d] = periodic[d] ? hi[d] - lo[d] : 0.0;
  double e = halo_width / g.span;
  for (;;) {
    std::int64_t total = 1;
    for (int d = 0; d < 3; ++d) {
      const double len = hi[d] - lo[d];
      g.n[d] = std::max(1, (int)std::floor(len / e));
      total *= g.n[d];
    }
    if (total <= max_blocks) break;
    e *= 1.25;
  }
  for (int d = 0; d < 3; ++d) g.edge[d] = (hi[d] - lo[d]) / g.n[d];
  return g;
}

double partition_imbalance(int nparts, const std::vector<std::int64_t>& weights, const std::vector<int>& owner, int ncon, int c) {
  std::vector<double> w(nparts, 0.0);
  double total = 0.0;
  for (std::size_t b = 0; b < owner.size(); ++b) {
    const double wb = (double)weights[b * (std::size_t)ncon + (std::size_t)c];
    w[owner[b]] += wb;
    total += wb;
  }
  if (total <= 0.0) return 1.0;
  return *std::max_element(w.begin(), w.end()) / (total / nparts);
}

bool new_work_needs_partition(NewWorkBalance now, double limit) { return now.total > limit || now.shared > kSharedWorkImbalance; }

bool keep_new_work_partition(NewWorkBalance now, NewWorkBalance next, double limit) {
  if (next.total - 1.0 <= 0.5 * (now.total - 1.0)) return true;
  return now.shared > kSharedWorkImbalance && next.shared - 1.0 <= 0.5 * (now.shared - 1.0) &&
         next.total <= std::max(now.total, limit) + kSharedWorkTolerance;
}

void relabel_parts(int nparts, const std::vector<std::int64_t>& overlap, std::vector<int>& owner_new) {
  struct Cell { std::int64_t w; int r, p; };
  std::vector<Cell> cells;
  for (int r = 0; r < nparts; ++r)
    for (int p = 0; p < nparts; ++p) cells.push_back({overlap[(std::size_t)r * nparts + p], r, p});
  // Largest overlap first; ties broken by indices so every rank derives the same labels.
  std::sort(cells.begin(), cells.end(), [](const Cell& a, const Cell& b) {
    if (a.w != b.w) return a.w > b.w;
    if (a.r != b.r) return a.r < b.r;
    return a.p < b.p;
  });
  std::vector<int> label(nparts, -1);
  std::vector<char> rank_used(nparts, 0);
  for (const Cell& c : cells) {
    if (label[c.p] >= 0 || rank_used[c.r]) continue;
    label[c.p] = c.r;
    rank_used[c.r] = 1;
  }
  for (auto& o : owner_new) o = label[o];
}

static void grid_partition(const BlockGrid& grid, std::array<int, 3> parts, std::vector<int>& owner) {
  owner.resize(grid.count());
  for (std::int64_t b = 0; b < grid.count(); ++b) {
    const auto c = grid.coords(b);
    int p[3];
    for (int d = 0; d < 3; ++d) p[d] = std::min(parts[d] - 1, (int)((std::int64_t)c[d] * parts[d] / grid.n[d]));
    owner[b] = (p[2] * parts[1] + p[1]) * parts[0] + p[0];
  }
}

std::int64_t edge_cut_of(const BlockGrid& grid, const std::vector<int>& owner) {
  // Each pair of blocks within the grid's span once (wrapped on periodic axes; with at least
  // 2 span + 1 blocks per periodic axis two blocks meet through one offset only).
  std::int64_t cut = 0;
  for (std::int64_t b = 0; b < grid.count(); ++b) {
    grid.for_each_neighbour(grid.coords(b), [&](const std::array<int, 3>&, const std::array<int, 3>& o, std::int8_t) {
      const std::int64_t nb = grid.index(o);
      if (nb > b && owner[nb] != owner[b]) ++cut;
    });
  }
  return cut;
}

int metis_partition(const BlockGrid& grid, const std::vector<std::int64_t>& weights, int size, std::vector<int>& owner, int ncon) {
  const std::int64_t nb = grid.count();
  owner.assign(nb, 0);
  if (size <= 1) return METIS_OK;
  // METIS partitions a coarse grid of super-blocks (s^3 blocks each, s chosen so the graph has
  // at most kMaxGraphVertices vertices): rank 0's memory and time stay bounded for any scene,
  // while ghosts are still one fine block thick. At least 256 super-blocks per part: with fewer,
  // METIS cannot balance (measured with ballast_partition on a 1000-sleeper track: 32 per part at
  // 1024 parts gave an imbalance of 1.18 and ghosts up to 1.08 x the owned bodies; docs/scaling.md).
  const std::int64_t kMaxGraphVertices = std::max<std::int64_t>(1 << 15, 256 * (std::int64_t)size);
  int sfac = 1;
  std::array<int, 3> nc{};
  for (;;) {
    std::int64_t total = 1;
    for (int d = 0; d < 3; ++d) {
      nc[d] = (grid.n[d] + sfac - 1) / sfac;
      total *= nc[d];
    }
    if (total <= kMaxGraphVertices) break;
    ++sfac;
  }
  const std::int64_t ncoarse = (std::int64_t)nc[0] * nc[1] * nc[2];
  auto coarse_of = [&](std::int64_t b) {
    const auto c = grid.coords(b);
    return ((std::int64_t)(c[2] / sfac) * nc[1] + c[1] / sfac) * nc[0] + c[0] / sfac;
  };
  // Weights block-major, ncon per block (METIS balances each constraint); a small base weight
  // keeps empty space in play.
  std::vector<idx_t> vwgt((std::size_t)ncoarse * ncon, 1);
  for (std::int64_t b = 0; b < nb; ++b)
    for (int c = 0; c < ncon; ++c) vwgt[(std::size_t)coarse_of(b) * ncon + c] += (idx_t)weights[(std::size_t)b * ncon + c];
  // CSR graph of the super-blocks: 26-neighbourhood (faces, edges, corners).
  std::vector<idx_t> xadj(ncoarse + 1, 0), adj;
  adj.reserve((std::size_t)ncoarse * 26);
  for (std::int64_t v = 0; v < ncoarse; ++v) {
    const int cv[3] = {(int)(v % nc[0]), (int)((v / nc[0]) % nc[1]), (int)(v / ((std::int64_t)nc[0] * nc[1]))};
    const std::size_t first = adj.size();
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          if (!dx && !dy && !dz) continue;
          const int off[3] = {dx, dy, dz};
          int o[3];
          bool inside = true;
          for (int d = 0; d < 3; ++d) {
            o[d] = cv[d] + off[d];
            // Periodic axes wrap (the super-blocks at both ends are adjacent), others end.
            if (grid.periodic.axis[d] && nc[d] >= 3) o[d] = (o[d] + nc[d]) % nc[d];
            inside = inside && o[d] >= 0 && o[d] < nc[d];
          }
          if (!inside) continue;
          const idx_t u = (idx_t)(((std::int64_t)o[2] * nc[1] + o[1]) * nc[0] + o[0]);
          if (u != (idx_t)v) adj.push_back(u);
        }
    // METIS wants no repeated edges (short periodic axes may reach one super-block twice).
    std::sort(adj.begin() + (std::ptrdiff_t)first, adj.end());
    adj.erase(std::unique(adj.begin() + (std::ptrdiff_t)first, adj.end()), adj.end());
    xadj[v + 1] = (idx_t)adj.size();
  }
  idx_t nvtxs = (idx_t)ncoarse, nconstraints = ncon, nparts = size, objval = 0;
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_SEED] = 20240601;
  options[METIS_OPTION_NUMBERING] = 0;
  options[METIS_OPTION_UFACTOR] = kMetisUfactor;
  std::vector<idx_t> part(ncoarse, 0);
  int status = METIS_OK;
  if (adj.empty() || ncoarse < size) {
    for (std::int64_t v = 0; v < ncoarse; ++v) part[v] = (idx_t)(v % size);
  } else {
    StopSignalsHeld held;
    status = METIS_PartGraphKway(&nvtxs, &nconstraints, xadj.data(), adj.data(), vwgt.data(), nullptr, nullptr, &nparts,
                                 nullptr, nullptr, options, &objval, part.data());
  }
  for (std::int64_t b = 0; b < nb; ++b) owner[b] = (int)part[coarse_of(b)];
  return status;
}

int engine_partition(const BlockGrid& grid, const std::vector<std::int64_t>& weights, int nparts, int ncon, std::vector<int>& owner) {
  if (ncon == 1) return metis_partition(grid, weights, nparts, owner, 1);
  const std::vector<std::int64_t> total = constraint_column(weights, ncon, kTotalWork);
  std::vector<int> alone;
  int status = metis_partition(grid, total, nparts, alone, 1);
  if (status != METIS_OK) return status;
  status = metis_partition(grid, weights, nparts, owner, ncon);
  if (status != METIS_OK ||
      partition_imbalance(nparts, weights, owner, ncon) > partition_imbalance(nparts, total, alone) + kSharedWorkTolerance)
    owner = std::move(alone);
  return METIS_OK;
}

PetscErrorCode partition_blocks(MPI_Comm comm, const BlockGrid& grid, const std::vector<std::int64_t>& weights,
                                PartitionMethod method, std::array<int, 3> grid_parts, std::vector<int>& owner,
                                PartitionStats& stats, int ncon) {
  PetscFunctionBeginUser;
  int size, rank;
  PetscCallMPI(MPI_Comm_size(comm, &size));
  PetscCallMPI(MPI_Comm_rank(comm, &rank));
  const std::int64_t nb = grid.count();
  owner.assign(nb, 0);
  if (size > 1) {
    if (method == PartitionMethod::Grid) {
      PetscCheck(grid_parts[0] * grid_parts[1] * grid_parts[2] == size, comm, PETSC_ERR_USER_INPUT,
                 "-domain_grid %d,%d,%d has %d parts but the run has %d ranks", grid_parts[0], grid_parts[1],
                 grid_parts[2], grid_parts[0] * grid_parts[1] * grid_parts[2], size);
      grid_partition(grid, grid_parts, owner);
    } else if (rank == 0) {
      const int status = engine_partition(grid, weights, size, ncon, owner);
      PetscCheck(status == METIS_OK, PETSC_COMM_SELF, PETSC_ERR_LIB, "METIS_PartGraphKway failed (status %d) into %d parts", status, size);
    }
    if (method == PartitionMethod::Metis) PetscCallMPI(MPI_Bcast(owner.data(), (int)nb, MPI_INT, 0, comm));
  }
  stats.edge_cut = edge_cut_of(grid, owner);
  stats.imbalance = partition_imbalance(size, weights, owner, ncon);
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::par
