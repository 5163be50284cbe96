// ballast_partition: the quality of the engine's METIS partition of a large track, offline
// (docs/scaling.md). Generates the spherical ballast of a periodic track section as ballast_track
// does, builds the block grid the engine would (edge >= 2 r_max + skin, at most -domain_max_blocks
// blocks, METIS on at most 2^15 super-blocks, weight 10 per body as at set-up) and partitions it
// into each requested number of parts with the engine's own code (par::metis_partition). Per part
// count it reports:
//   imbalance      max / mean bodies per part
//   edge cut       block-graph edges (26-neighbourhood) between parts
//   ghost ratio    bodies a part holds as ghosts (by the engine's rule, par::GhostRule: a body of
//                  another part whose reach r + r_max + 2 skin comes to one of this part's blocks
//                  around its own, images included) / bodies it owns: max and mean over parts;
//                  the halo traffic per step is proportional to it. "whole blocks" is the rule
//                  before 2026-12-23: every body of an adjacent block of another part
//   neighbours     halo peers per part: max and mean
// usage: ballast_partition [--sleepers N] [--radius RMIN,RMAX] [--parts P1,P2,...] [--skin S]
//                          [--max-blocks B] [--out FILE.md]
//        ballast_partition --checkpoint FILE.h5 [--parts ...] [--skin S] [--costs STONE,GHOST,CONTACT,BOND,WALL_BOND]
//                          [--latency US] [--bandwidth GBS] [--forward-bytes B] [--span K] [--single-constraint] [--out FILE.md]
// The second form studies a checkpointed scene of stones (the glued box after its bonding) and
// projects strong scaling from per-item costs (partition_scene.cpp). No MPI: one process, any part
// count.
#include "dem/parallel/decomposition.hpp"
#include "dem/parallel/halo.hpp"
#include "dem/shapes/track_profile.hpp"
#include "dem/util/memory_release.hpp"
#include "cli.hpp"
#include "partition_scene.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace dem;

namespace {

constexpr const char* kUsage =
    "usage: ballast_partition [--sleepers N] [--radius RMIN,RMAX] [--parts P1,P2,...] [--skin S] [--max-blocks B] [--out FILE.md]\n"
    "       ballast_partition --checkpoint FILE.h5 [--parts P1,P2,...] [--skin S] [--costs STONE,GHOST,CONTACT,BOND,WALL_BOND]\n"
    "                         [--latency US] [--bandwidth GBS] [--forward-bytes B] [--span K] [--single-constraint] [--out FILE.md]\n"
    "  --span K         re-grid the checkpoint's domain in blocks of halo width / K (default: its own grid)\n"
    "  --single-constraint  METIS balances the cost model's total alone (the engine also balances the\n"
    "                   ballast-sleeper bonds apart where that costs the total little)\n";

[[noreturn]] void bad(const char* name, const std::string& v, const char* expected) {
  std::fprintf(stderr, "ballast_partition: %s: bad value '%s' (%s)\n", name, v.c_str(), expected);
  std::exit(2);
}

std::vector<double> numbers(const char* name, const std::string& v) {
  std::vector<double> out;
  std::size_t b = 0;
  for (;;) {
    const std::size_t e = v.find(',', b);
    const std::string t = v.substr(b, e == std::string::npos ? std::string::npos : e - b);
    char* end = nullptr;
    double unit = 1.0;
    std::string u = t;
    if (u.size() > 2 && u.compare(u.size() - 2, 2, "mm") == 0) {
      unit = 1e-3;
      u.resize(u.size() - 2);
    }
    const double x = std::strtod(u.c_str(), &end) * unit;
    if (u.empty() || *end || !(x > 0)) bad(name, v, "comma-separated numbers > 0");
    out.push_back(x);
    if (e == std::string::npos) return out;
    b = e + 1;
  }
}

}  // namespace

int main(int argc, char** argv) {
  dem::release_freed_memory_to_the_system();  // links PETSc (memory_release.hpp)
  int sleepers = 200;
  shapes::TrackSphereOptions so;
  std::vector<double> parts = {2, 4, 8, 16, 32, 64, 128, 256, 512, 1024};
  double skin = 0.5e-3;
  std::int64_t max_blocks = 1 << 21;
  std::string out, checkpoint;
  tools::StudyPartition how;
  // Per-item step costs on 1 rank of the full glued box (docs/scaling.md, "The stone box").
  tools::StepCostModel cost{61, 44, 50, 29.5, 100, 2.0, 5.0, 104};
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") {
      std::printf("ballast_partition: METIS partitions of a track section or a checkpointed scene, their balance and halo "
                  "(docs/scaling.md)\n%s", kUsage);
      return 0;
    }
    auto value = [&]() -> std::string {
      if (k + 1 >= argc) bad(a.c_str(), "", "a value is missing");
      return argv[++k];
    };
    if (a == "--sleepers") {
      const std::string v = value();
      sleepers = std::atoi(v.c_str());
      if (sleepers < 3 || sleepers > 100000) bad("--sleepers", v, "an integer in [3, 100000]");
    } else if (a == "--radius") {
      const auto r = numbers("--radius", value());
      if (r.size() != 2 || r[0] > r[1]) bad("--radius", argv[k], "RMIN,RMAX with RMIN <= RMAX");
      so.r_min = r[0];
      so.r_max = r[1];
    } else if (a == "--parts") {
      parts = numbers("--parts", value());
    } else if (a == "--skin") {
      skin = numbers("--skin", value()).at(0);
    } else if (a == "--max-blocks") {
      max_blocks = (std::int64_t)numbers("--max-blocks", value()).at(0);
    } else if (a == "--out") {
      out = value();
    } else if (a == "--checkpoint") {
      checkpoint = value();
    } else if (a == "--span") {
      const std::string v = value();
      how.span = std::atoi(v.c_str());
      if (how.span < 1 || how.span > 8) bad("--span", v, "an integer in [1, 8]");
    } else if (a == "--single-constraint") {
      how.single_constraint = true;
    } else if (a == "--costs") {
      const auto c = numbers("--costs", value());
      if (c.size() != 5) bad("--costs", argv[k], "STONE,GHOST,CONTACT,BOND,WALL_BOND in ns");
      cost.stone = c[0];
      cost.ghost = c[1];
      cost.contact = c[2];
      cost.bond = c[3];
      cost.wall_bond = c[4];
    } else if (a == "--latency") {
      cost.latency_us = numbers("--latency", value()).at(0);
    } else if (a == "--bandwidth") {
      cost.bandwidth_gbs = numbers("--bandwidth", value()).at(0);
    } else if (a == "--forward-bytes") {
      cost.forward_bytes = numbers("--forward-bytes", value()).at(0);
    } else {
      std::fprintf(stderr, "ballast_partition: unknown argument '%s'\n%s", a.c_str(), kUsage);
      return 2;
    }
  }
  if (!checkpoint.empty()) {
    if (std::find(parts.begin(), parts.end(), 1.0) == parts.end()) parts.insert(parts.begin(), 1.0);
    std::sort(parts.begin(), parts.end());
    return tools::study_checkpoint(checkpoint, parts, skin, cost, how, out);
  }
  // The default section of ballast_track, periodic along the track.
  shapes::TrackProfile p;
  p.sleepers = sleepers;
  p.sleeper_bottom = 0.3;
  p.crest_height = 0.5;
  p.crest_halfwidth = 1.3 + 0.4;
  p.centre_y = p.toe_halfwidth();
  so.fill_top = p.crest_height;
  so.periodic_x = true;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<shapes::Sphere> spheres = shapes::track_spheres(p, so);
  const double t_gen = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Vec3 lo(0, 0, 0), hi(p.length(), 2 * p.toe_halfwidth(), p.crest_height + 0.1);
  const par::BlockGrid grid = par::BlockGrid::make(lo, hi, 2 * so.r_max + skin, max_blocks, {true, false, false});
  std::vector<std::int64_t> bodies(grid.count(), 0), weights(grid.count(), 0);
  for (const auto& s : spheres) ++bodies[grid.block_of(s.centre)];
  for (std::int64_t b = 0; b < grid.count(); ++b) weights[b] = 10 * bodies[b];

  cli::Report report;
  char line[512];
  std::snprintf(line, sizeof line,
                "# METIS partition quality of a periodic track, %d sleepers\n\n%zu spheres (radius %.3g-%.3g m, generated in %.1f s); "
                "block grid %d x %d x %d = %lld blocks of %.4g x %.4g x %.4g m (halo width %.4g m); weights 10 per body.\n\n"
                "| parts | bodies per part | imbalance | edge cut | ghost ratio max | ghost ratio mean | ghost ratio max, whole blocks | halo peers max | halo peers mean | METIS [s] |\n"
                "|---|---|---|---|---|---|---|---|---|---|\n",
                sleepers, spheres.size(), so.r_min, so.r_max, t_gen, grid.n[0], grid.n[1], grid.n[2], (long long)grid.count(),
                grid.edge[0], grid.edge[1], grid.edge[2], 2 * so.r_max + skin);
  report.add(line);
  for (double pd : parts) {
    const int P = (int)pd;
    std::vector<int> owner;
    const auto t1 = std::chrono::steady_clock::now();
    const int status = par::metis_partition(grid, weights, P, owner);
    const double t_metis = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    if (status != 1) {
      std::fprintf(stderr, "ballast_partition: METIS failed (status %d) for %d parts\n", status, P);
      return 1;
    }
    std::vector<double> own(P, 0.0), ghost(P, 0.0), ghost_blocks(P, 0.0);
    std::vector<std::vector<int>> peers(P);
    std::vector<par::Destination> dest;
    for (std::int64_t b = 0; b < grid.count(); ++b) {
      own[owner[b]] += (double)bodies[b];
      // Whole blocks (the rule before 2026-12-23) and the halo peers, which still follow blocks.
      par::block_destinations(grid, owner, b, owner[b], dest);
      for (int r : tools::other_parts(dest, owner[b])) {
        ghost_blocks[r] += (double)bodies[b];
        if (std::find(peers[r].begin(), peers[r].end(), owner[b]) == peers[r].end()) peers[r].push_back(owner[b]);
      }
    }
    par::GhostRule rule(grid, owner);
    for (const auto& s : spheres) {
      const std::int64_t b = grid.block_of(s.centre);
      rule.destinations(b, owner[b], s.centre, par::ghost_reach(s.radius, 2 * so.r_max + skin, so.r_max, skin), dest);
      for (int r : tools::other_parts(dest, owner[b])) ghost[r] += 1.0;
    }
    double total = 0, omax = 0, gmax = 0, gsum = 0, bmax = 0, pmax = 0, psum = 0;
    for (int r = 0; r < P; ++r) {
      total += own[r];
      omax = std::max(omax, own[r]);
      const double g = own[r] > 0 ? ghost[r] / own[r] : 0.0;
      gmax = std::max(gmax, g);
      gsum += g;
      bmax = std::max(bmax, own[r] > 0 ? ghost_blocks[r] / own[r] : 0.0);
      pmax = std::max(pmax, (double)peers[r].size());
      psum += (double)peers[r].size();
    }
    std::snprintf(line, sizeof line, "| %d | %.0f | %.3f | %lld | %.3f | %.3f | %.3f | %.0f | %.1f | %.2f |\n", P, total / P,
                  omax / (total / P), (long long)par::edge_cut_of(grid, owner), gmax, gsum / P, bmax, pmax, psum / P, t_metis);
    report.add(line);
  }
  return report.finish("ballast_partition", out);
}
