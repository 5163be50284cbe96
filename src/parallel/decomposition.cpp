#include "dem/parallel/decomposition.hpp"

#include <metis.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace dem::par {

BlockGrid BlockGrid::make(const Vec3& lo, const Vec3& hi, double min_edge, std::int64_t max_blocks) {
  BlockGrid g;
  g.lo = lo;
  g.hi = hi;
  double e = min_edge;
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

double partition_imbalance(int nparts, const std::vector<std::int64_t>& weights, const std::vector<int>& owner) {
  std::vector<double> w(nparts, 0.0);
  double total = 0.0;
  for (std::size_t b = 0; b < weights.size(); ++b) {
    w[owner[b]] += (double)weights[b];
    total += (double)weights[b];
  }
  if (total <= 0.0) return 1.0;
  return *std::max_element(w.begin(), w.end()) / (total / nparts);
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

static std::int64_t edge_cut_of(const BlockGrid& grid, const std::vector<int>& owner) {
  std::int64_t cut = 0;
  for (std::int64_t b = 0; b < grid.count(); ++b) {
    const auto c = grid.coords(b);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          std::array<int, 3> o{c[0] + dx, c[1] + dy, c[2] + dz};
          if (o[0] < 0 || o[1] < 0 || o[2] < 0 || o[0] >= grid.n[0] || o[1] >= grid.n[1] || o[2] >= grid.n[2]) continue;
          const std::int64_t nb = grid.index(o);
          if (nb > b && owner[nb] != owner[b]) ++cut;
        }
  }
  return cut;
}

PetscErrorCode partition_blocks(MPI_Comm comm, const BlockGrid& grid, const std::vector<std::int64_t>& weights,
                                PartitionMethod method, std::array<int, 3> grid_parts, std::vector<int>& owner,
                                PartitionStats& stats) {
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
      // CSR graph of the blocks: 26-neighbourhood (faces, edges, corners).
      std::vector<idx_t> xadj(nb + 1, 0), adj, vwgt(nb);
      adj.reserve((std::size_t)nb * 26);
      for (std::int64_t b = 0; b < nb; ++b) {
        const auto c = grid.coords(b);
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              if (!dx && !dy && !dz) continue;
              std::array<int, 3> o{c[0] + dx, c[1] + dy, c[2] + dz};
              if (o[0] < 0 || o[1] < 0 || o[2] < 0 || o[0] >= grid.n[0] || o[1] >= grid.n[1] || o[2] >= grid.n[2])
                continue;
              adj.push_back((idx_t)grid.index(o));
            }
        xadj[b + 1] = (idx_t)adj.size();
        // A small base weight keeps empty space from being ignored entirely.
        vwgt[b] = (idx_t)(1 + weights[b]);
      }
      idx_t nvtxs = (idx_t)nb, ncon = 1, nparts = size, objval = 0;
      idx_t options[METIS_NOPTIONS];
      METIS_SetDefaultOptions(options);
      options[METIS_OPTION_SEED] = 20240601;
      options[METIS_OPTION_NUMBERING] = 0;
      std::vector<idx_t> part(nb, 0);
      int status = METIS_OK;
      if (adj.empty()) {
        for (std::int64_t b = 0; b < nb; ++b) part[b] = (idx_t)(b % size);
      } else {
        status = METIS_PartGraphKway(&nvtxs, &ncon, xadj.data(), adj.data(), vwgt.data(), nullptr, nullptr, &nparts,
                                     nullptr, nullptr, options, &objval, part.data());
      }
      PetscCheck(status == METIS_OK, PETSC_COMM_SELF, PETSC_ERR_LIB, "METIS_PartGraphKway failed (status %d) on %lld blocks into %d parts",
                 status, (long long)nb, size);
      for (std::int64_t b = 0; b < nb; ++b) owner[b] = (int)part[b];
    }
    if (method == PartitionMethod::Metis) PetscCallMPI(MPI_Bcast(owner.data(), (int)nb, MPI_INT, 0, comm));
  }
  stats.edge_cut = edge_cut_of(grid, owner);
  stats.imbalance = partition_imbalance(size, weights, owner);
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem::par
