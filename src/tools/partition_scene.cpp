// ballast_partition --checkpoint FILE.h5: what the engine's partition gives a checkpointed scene
// (the glued stone box after its bonding) at each part count, and a strong-scaling projection.
//
// The scene is read as a restart reads it: the block grid of the checkpoint (grid_lo, grid_hi,
// grid_n), the bodies at their Verlet references, the contact histories and bonds with their lo
// ends' blocks. The partition is the engine's first one at a restart (setup.cpp): METIS
// (par::metis_partition) on block weights from the stone cost model (par::work_weights: a stone,
// and each contact and bond at its lo end's block). Per part:
//   stones, pebbles        owned
//   contacts               active pebble contacts a part evaluates: a pair across the cut on
//                          both sides (each rank computes the forces on what it owns)
//   bonds, wall bonds      likewise for ballast-ballast bonds; ballast-sleeper (sub-)bonds on the
//                          stone's owner
//   ghosts                 stones held as ghosts, by the engine's rule (par::GhostRule, reach
//                          par::ghost_reach)
//   halo bytes             forwarded per step: ghosts sent x the forward bytes per ghost
//   peers                  parts this part sends ghosts to
// and the projection (its model is StepCostModel): compute per part = the sum of its items x
// their measured costs, communication = peers x latency + bytes / bandwidth; the step is the
// slowest part's (every step ends in a collective).
#include "cli.hpp"
#include "partition_scene.hpp"

#include "dem/core/clump_shapes.hpp"
#include "dem/parallel/decomposition.hpp"
#include "dem/parallel/halo.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

namespace dem::tools {

namespace {

// Whole datasets and root attributes of a checkpoint, read in one process (no MPI-IO).
class CheckpointReader {
 public:
  explicit CheckpointReader(const std::string& path) : path_(path) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    file_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (file_ < 0) throw std::runtime_error("cannot open '" + path + "' as HDF5");
  }
  ~CheckpointReader() {
    if (file_ >= 0) H5Fclose(file_);
  }
  CheckpointReader(const CheckpointReader&) = delete;
  CheckpointReader& operator=(const CheckpointReader&) = delete;

  /// Dataset `name` as rows of `cols` values of type T (a missing dataset: no rows).
  template <class T>
  std::vector<T> rows(const char* name, int cols, std::size_t& n) const {
    n = 0;
    if (H5Lexists(file_, name, H5P_DEFAULT) <= 0) return {};
    const hid_t d = H5Dopen2(file_, name, H5P_DEFAULT);
    const hid_t s = H5Dget_space(d);
    hsize_t dims[2] = {0, 1};
    const int rank = H5Sget_simple_extent_dims(s, dims, nullptr);
    H5Sclose(s);
    if (rank < 1 || (rank == 1 ? 1 : (int)dims[1]) != cols) {
      H5Dclose(d);
      throw std::runtime_error(std::string("'") + path_ + "': dataset " + name + " does not have " + std::to_string(cols) + " column(s)");
    }
    n = (std::size_t)dims[0];
    std::vector<T> out(n * cols);
    const hid_t type = std::is_same_v<T, double> ? H5T_NATIVE_DOUBLE : H5T_NATIVE_INT64;
    const herr_t st = out.empty() ? 0 : H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data());
    H5Dclose(d);
    if (st < 0) throw std::runtime_error(std::string("'") + path_ + "': cannot read " + name);
    return out;
  }
  /// Root attribute `name` of `count` doubles.
  std::vector<double> attribute(const char* name, int count) const {
    if (H5Aexists(file_, name) <= 0) throw std::runtime_error("'" + path_ + "' has no root attribute " + name + " (not a checkpoint?)");
    const hid_t a = H5Aopen(file_, name, H5P_DEFAULT);
    std::vector<double> v(count);
    const herr_t st = H5Aread(a, H5T_NATIVE_DOUBLE, v.data());
    H5Aclose(a);
    if (st < 0) throw std::runtime_error("'" + path_ + "': cannot read attribute " + name);
    return v;
  }

 private:
  std::string path_;
  hid_t file_ = -1;
};

struct Scene {
  par::BlockGrid grid;
  double halo_width = 0.0, r_max = 0.0;
  std::vector<Vec3> x;                 // Verlet references
  std::vector<double> radius;          // bounding radius
  std::vector<std::int64_t> gid, pebbles;
  std::vector<std::int64_t> block;     // of each body
  struct Link {
    std::int64_t lo, hi;  // body indices; hi < 0: a wall
    std::int64_t block_lo;
  };
  std::vector<Link> contacts, bonds;
};

Scene read_scene(const std::string& path) {
  CheckpointReader f(path);
  Scene sc;
  const std::vector<double> lo = f.attribute("grid_lo", 3), hi = f.attribute("grid_hi", 3), n = f.attribute("grid_n", 3);
  sc.halo_width = f.attribute("halo_width", 1)[0];
  for (int d = 0; d < 3; ++d) {
    sc.grid.lo[d] = lo[d];
    sc.grid.hi[d] = hi[d];
    sc.grid.n[d] = (int)n[d];
    sc.grid.edge[d] = (hi[d] - lo[d]) / n[d];
  }
  std::size_t nb = 0, m = 0;
  const std::vector<double> xr = f.rows<double>("/bodies/verlet_reference", 3, nb);
  sc.radius = f.rows<double>("/bodies/radius", 1, m);
  sc.gid = f.rows<std::int64_t>("/bodies/gid", 1, m);
  const std::vector<std::int64_t> shape = f.rows<std::int64_t>("/bodies/shape", 1, m);
  if (shape.size() != nb) throw std::runtime_error("'" + path + "' has no /bodies/shape: not a scene of stones");
  std::size_t ns = 0;
  const std::vector<double> props = f.rows<double>("/shapes/properties", 7, ns);
  sc.x.resize(nb);
  sc.pebbles.resize(nb);
  sc.block.resize(nb);
  std::vector<std::pair<std::int64_t, std::int64_t>> by_gid(nb);
  for (std::size_t i = 0; i < nb; ++i) {
    sc.x[i] = Vec3(xr[3 * i], xr[3 * i + 1], xr[3 * i + 2]);
    sc.block[i] = sc.grid.block_of(sc.x[i]);
    sc.r_max = std::max(sc.r_max, sc.radius[i]);
    sc.pebbles[i] = shape[i] >= 0 && (std::size_t)shape[i] < ns ? (std::int64_t)props[7 * shape[i]] : 1;
    by_gid[i] = {sc.gid[i], (std::int64_t)i};
  }
  std::sort(by_gid.begin(), by_gid.end());
  auto body = [&](std::int64_t key) -> std::int64_t {
    if (key < 0) return -1;  // a wall
    const GlobalId g = body_of_pebble(key, kPebbleStride);
    auto it = std::lower_bound(by_gid.begin(), by_gid.end(), std::make_pair((std::int64_t)g, (std::int64_t)-1));
    if (it == by_gid.end() || it->first != g) throw std::runtime_error("'" + path + "': a record names body " + std::to_string(g) + ", not in /bodies");
    return it->second;
  };
  for (const char* group : {"/contacts", "/bonds"}) {
    std::size_t k = 0;
    const std::string g = group;
    const std::vector<std::int64_t> a = f.rows<std::int64_t>((g + "/lo").c_str(), 1, k), b = f.rows<std::int64_t>((g + "/hi").c_str(), 1, k),
                                    bl = f.rows<std::int64_t>((g + "/block_lo").c_str(), 1, k);
    std::vector<Scene::Link>& out = g == "/contacts" ? sc.contacts : sc.bonds;
    for (std::size_t r = 0; r < k; ++r) {
      std::int64_t i = body(a[r]), j = body(b[r]);
      if (i < 0) std::swap(i, j);  // a wall's key is negative: keep the stone first
      out.push_back({i, j, bl[r]});
    }
  }
  return sc;
}

struct PartTotals {
  double stones = 0, pebbles = 0, contacts = 0, bonds = 0, wall_bonds = 0, ghosts = 0, bytes = 0, peers = 0;
  double compute_ns = 0, comm_ns = 0;
};

}  // namespace

std::vector<int> other_parts(const std::vector<par::Destination>& dest, int self) {
  std::vector<int> seen;
  for (const par::Destination& d : dest)
    if (d.rank != self && std::find(seen.begin(), seen.end(), d.rank) == seen.end()) seen.push_back(d.rank);
  return seen;
}

int study_checkpoint(const std::string& path, const std::vector<double>& parts, double skin, const StepCostModel& cost,
                     const StudyPartition& how, const std::string& out) {
  Scene sc;
  try {
    sc = read_scene(path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ballast_partition: --checkpoint: %s\n", e.what());
    return 1;
  }
  if (how.span > 0) {
    // The same domain in blocks of halo width / span; every record's lo end moves with its body.
    sc.grid = par::BlockGrid::make(sc.grid.lo, sc.grid.hi, sc.halo_width, std::int64_t(1) << 40, {false, false, false}, how.span);
    for (std::size_t i = 0; i < sc.x.size(); ++i) sc.block[i] = sc.grid.block_of(sc.x[i]);
    for (std::vector<Scene::Link>* links : {&sc.contacts, &sc.bonds})
      for (Scene::Link& c : *links) c.block_lo = sc.block[(std::size_t)c.lo];
  }
  const par::BlockGrid& grid = sc.grid;
  const par::WorkWeights work = par::work_weights(true);
  long long pebbles = std::accumulate(sc.pebbles.begin(), sc.pebbles.end(), 0LL), wall_contacts = 0, wall_bonds = 0;
  for (const Scene::Link& c : sc.contacts) wall_contacts += c.hi < 0;
  for (const Scene::Link& c : sc.bonds) wall_bonds += c.hi < 0;
  // As the engine weighs them (setup.cpp, neighbor_rebuild.cpp).
  const int ncon = how.single_constraint ? 1 : par::work_constraints(true, wall_bonds);
  par::BlockWork blocks(grid.count(), ncon, work);
  for (std::int64_t b : sc.block) blocks.body(b);
  for (const Scene::Link& c : sc.contacts) blocks.contact(c.block_lo);
  for (const Scene::Link& c : sc.bonds) blocks.bond(c.block_lo, c.hi < 0);
  const std::vector<std::int64_t>& weights = blocks.w;

  cli::Report report;
  char line[2048];
  std::snprintf(line, sizeof line,
                "# The engine's partition of %s at 1-%d parts\n\n"
                "%zu stones (%lld pebbles), %zu active contacts (%lld with a wall), %zu bonds (%lld ballast-sleeper); block grid "
                "%d x %d x %d of %.4g x %.4g x %.4g m (halo width %.4g m, span %d); METIS weights per stone, contact, bond and "
                "ballast-sleeper bond %lld / %lld / %lld / %lld (par::work_weights)%s.\n\n"
                "Projection: per step, compute = stones x %.0f + ghost stones x %.0f + contacts x %.0f + bonds x %.1f + ballast-sleeper "
                "bonds x %.0f ns; communication = (peers + log2 parts) x %.1f us + halo bytes / %.1f GB/s (%.0f B per ghost); the slowest "
                "part sets the step.\n\n"
                "| parts | stones per part (max) | stone imbalance | pebble contacts max / mean | bonds max / mean | ballast-sleeper bonds max | "
                "ghosts per owned stone max / mean | halo kB per step max | peers max / mean | compute max [us/step] | comm max [us/step] | "
                "step [us] | speed-up | efficiency |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
                path.c_str(), (int)parts.back(), sc.x.size(), pebbles, sc.contacts.size(), wall_contacts, sc.bonds.size(), wall_bonds,
                grid.n[0], grid.n[1], grid.n[2], grid.edge[0], grid.edge[1], grid.edge[2], sc.halo_width, grid.span, (long long)work.body,
                (long long)work.contact, (long long)work.bond, (long long)work.wall_bond,
                ncon == 2 ? "; the ballast-sleeper bonds balanced apart as a second METIS constraint where that costs the total "
                            "little (par::engine_partition)"
                          : "; one METIS constraint",
                cost.stone, cost.ghost,
                cost.contact, cost.bond, cost.wall_bond, cost.latency_us, cost.bandwidth_gbs, cost.forward_bytes);
  report.add(line);
  double step_one = 0.0;
  for (double pd : parts) {
    const int P = (int)pd;
    std::vector<int> owner(grid.count(), 0);
    if (P > 1 && par::engine_partition(grid, weights, P, ncon, owner) != 1) {
      std::fprintf(stderr, "ballast_partition: METIS failed for %d parts\n", P);
      return 1;
    }
    std::vector<PartTotals> t(P);
    std::vector<std::vector<int>> peers(P);
    auto own = [&](std::int64_t i) { return owner[sc.block[i]]; };
    for (std::size_t i = 0; i < sc.x.size(); ++i) {
      t[own(i)].stones += 1;
      t[own(i)].pebbles += (double)sc.pebbles[i];
    }
    // Evaluated by each part that owns an end (once if both ends are its own).
    auto count = [&](const std::vector<Scene::Link>& links, double PartTotals::*pair_field, double PartTotals::*wall_field) {
      for (const Scene::Link& c : links) {
        const int a = own(c.lo);
        if (c.hi < 0) {
          t[a].*wall_field += 1;
          continue;
        }
        const int b = own(c.hi);
        t[a].*pair_field += 1;
        if (b != a) t[b].*pair_field += 1;
      }
    };
    count(sc.contacts, &PartTotals::contacts, &PartTotals::contacts);
    count(sc.bonds, &PartTotals::bonds, &PartTotals::wall_bonds);
    // The engine's rule: the blocks' sphere boxes too where no two stones are bonded (a bonded
    // scene's first rebuild after a restart, which does not know its bonds' stretch yet, keeps the
    // block boxes alone; later rebuilds allow for the widest bond and send fewer).
    const bool bonded = std::any_of(sc.bonds.begin(), sc.bonds.end(), [](const Scene::Link& c) { return c.hi >= 0; });
    const par::BlockSphereBoxes boxes =
        bonded ? par::BlockSphereBoxes{} : par::sphere_boxes(grid, sc.block, sc.x.data(), sc.radius.data(), sc.x.size());
    par::GhostRule rule = bonded ? par::GhostRule(grid, owner) : par::GhostRule(grid, owner, boxes, sc.r_max);
    std::vector<par::Destination> dest;
    for (std::size_t i = 0; i < sc.x.size(); ++i) {
      const int self = own(i);
      rule.destinations(sc.block[i], self, sc.x[i], par::ghost_reach(sc.radius[i], sc.halo_width, sc.r_max, skin), dest);
      for (int r : other_parts(dest, self)) {
        t[r].ghosts += 1;
        t[self].bytes += cost.forward_bytes;
        if (std::find(peers[self].begin(), peers[self].end(), r) == peers[self].end()) peers[self].push_back(r);
      }
    }
    double smax = 0, cmax = 0, csum = 0, bmax = 0, bsum = 0, wmax = 0, gmax = 0, gsum = 0, kbmax = 0, pmax = 0, psum = 0;
    double compute_max = 0, comm_max = 0, step = 0;
    for (int r = 0; r < P; ++r) {
      PartTotals& p = t[r];
      p.peers = (double)peers[r].size();
      p.compute_ns = p.stones * cost.stone + p.ghosts * cost.ghost + p.contacts * cost.contact + p.bonds * cost.bond + p.wall_bonds * cost.wall_bond;
      // The halo messages, and the step's allreduce (the rebuild decision) as log2(P) latencies.
      p.comm_ns = P > 1 ? (p.peers + std::ceil(std::log2((double)P))) * cost.latency_us * 1e3 + p.bytes / cost.bandwidth_gbs : 0.0;  // B / (GB/s) = ns
      smax = std::max(smax, p.stones);
      cmax = std::max(cmax, p.contacts);
      csum += p.contacts;
      bmax = std::max(bmax, p.bonds);
      bsum += p.bonds;
      wmax = std::max(wmax, p.wall_bonds);
      const double g = p.stones > 0 ? p.ghosts / p.stones : 0.0;
      gmax = std::max(gmax, g);
      gsum += g;
      kbmax = std::max(kbmax, p.bytes / 1e3);
      pmax = std::max(pmax, p.peers);
      psum += p.peers;
      compute_max = std::max(compute_max, p.compute_ns);
      comm_max = std::max(comm_max, p.comm_ns);
      step = std::max(step, p.compute_ns + p.comm_ns);
    }
    if (P == 1) step_one = step;
    const double mean_stones = (double)sc.x.size() / P;
    const double speedup = step_one > 0 ? step_one / step : 0.0;
    std::snprintf(line, sizeof line,
                  "| %d | %.0f | %.3f | %.0f / %.0f | %.0f / %.0f | %.0f | %.3f / %.3f | %.1f | %.0f / %.1f | %.1f | %.1f | %.1f | %s | %s |\n", P,
                  smax, smax / mean_stones, cmax, csum / P, bmax, bsum / P, wmax, gmax, gsum / P, kbmax, pmax, psum / P, compute_max / 1e3,
                  comm_max / 1e3, step / 1e3, step_one > 0 ? (std::to_string(speedup).substr(0, 5) + "x").c_str() : "-",
                  step_one > 0 ? (std::to_string(speedup / P).substr(0, 4)).c_str() : "-");
    report.add(line);
  }
  return report.finish("ballast_partition", out);
}

}  // namespace dem::tools
