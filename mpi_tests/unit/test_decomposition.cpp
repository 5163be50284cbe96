// The decomposition's rules without MPI: the ghost rule on grids of span 1 and 2 (every block of
// another rank within a body's reach is a destination), and the engine's METIS partition with a
// second constraint (a work concentrated in a few blocks, as the sleeper's bonds are, is shared
// out where that costs the total little, and left alone where it does not).
#include "dem/parallel/decomposition.hpp"
#include "dem/parallel/halo.hpp"

#include <gtest/gtest.h>
#include <metis.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace {

using dem::Vec3;
namespace par = dem::par;

double distance_to_block(const par::BlockGrid& g, std::int64_t b, const Vec3& x) {
  const auto c = g.coords(b);
  double s = 0.0;
  for (int d = 0; d < 3; ++d) {
    const double lo = g.lo[d] + c[d] * g.edge[d], hi = lo + g.edge[d];
    const double e = x[d] < lo ? lo - x[d] : x[d] > hi ? x[d] - hi : 0.0;
    s += e * e;
  }
  return std::sqrt(s);
}

// Random bodies, random block owners: the rule must name every other rank that owns a block within
// the body's reach (brute force over all blocks), for reaches up to the halo width.
void check_ghost_rule(int span) {
  const double halo = 0.25;
  const par::BlockGrid grid = par::BlockGrid::make({0, 0, 0}, {1, 1, 1}, halo, 1 << 20, {false, false, false}, span);
  ASSERT_EQ(grid.span, span);
  for (int d = 0; d < 3; ++d) EXPECT_GE(grid.edge[d] * span, halo * (1 - 1e-12));
  std::mt19937_64 rng(20261224 + span);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<int> owner(grid.count());
  for (int& o : owner) o = (int)(rng() % 5);
  par::GhostRule rule(grid, owner);
  std::vector<par::Destination> dest;
  int checked = 0;
  for (int k = 0; k < 4000; ++k) {
    const Vec3 x(u(rng), u(rng), u(rng));
    const double reach = halo * u(rng);
    const std::int64_t b = grid.block_of(x);
    const int self = owner[b];
    rule.destinations(b, self, x, reach, dest);
    for (std::int64_t o = 0; o < grid.count(); ++o) {
      if (owner[o] == self || distance_to_block(grid, o, x) > reach) continue;
      ++checked;
      const bool named = std::any_of(dest.begin(), dest.end(), [&](const par::Destination& d) { return d.rank == owner[o]; });
      ASSERT_TRUE(named) << "span " << span << ": a body at (" << x[0] << ", " << x[1] << ", " << x[2] << ") with reach " << reach
                         << " misses rank " << owner[o] << " of block " << o;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(GhostRule, NamesEveryRankWithinReachOnASpanOneGrid) { check_ghost_rule(1); }
TEST(GhostRule, NamesEveryRankWithinReachOnASpanTwoGrid) { check_ghost_rule(2); }

TEST(BlockGrid, SpanTwoHalvesTheEdgesAndWidensTheNeighbourhood) {
  const par::BlockGrid one = par::BlockGrid::make({0, 0, 0}, {1, 1, 1}, 0.25, 1 << 20, {false, false, false}, 1);
  const par::BlockGrid two = par::BlockGrid::make({0, 0, 0}, {1, 1, 1}, 0.25, 1 << 20, {false, false, false}, 2);
  EXPECT_EQ(one.n[0], 4);
  EXPECT_EQ(two.n[0], 8);
  int visited = 0;
  two.for_each_neighbour({4, 4, 4}, [&](const std::array<int, 3>& off, const std::array<int, 3>&, std::int8_t) {
    ++visited;
    for (int d = 0; d < 3; ++d) EXPECT_LE(std::abs(off[d]), 2);
  });
  EXPECT_EQ(visited, 125);
}

// Blocks of unit work, and a "sleeper" of heavy work in the top layer's blocks with x index in
// [sleeper_x0, sleeper_x1), booked in the total and as constraint 1.
std::vector<std::int64_t> sleeper_scene(const par::BlockGrid& grid, int sleeper_x0, int sleeper_x1) {
  std::vector<std::int64_t> w((std::size_t)grid.count() * 2, 0);
  for (std::int64_t b = 0; b < grid.count(); ++b) {
    const auto c = grid.coords(b);
    w[(std::size_t)b * 2 + par::kTotalWork] = 100;
    if (c[2] == grid.n[2] - 1 && c[0] >= sleeper_x0 && c[0] < sleeper_x1) {
      w[(std::size_t)b * 2 + par::kTotalWork] += 300;
      w[(std::size_t)b * 2 + par::kSleeperBondWork] = 300;
    }
  }
  return w;
}

std::vector<double> shares(const std::vector<std::int64_t>& w, const std::vector<int>& owner, int parts, int c) {
  std::vector<double> s(parts, 0.0);
  double total = 0.0;
  for (std::size_t b = 0; b < owner.size(); ++b) {
    s[owner[b]] += (double)w[b * 2 + c];
    total += (double)w[b * 2 + c];
  }
  for (double& x : s) x /= total;
  return s;
}

TEST(EnginePartition, SharesTheSleepersWorkOutOnTwoParts) {
  // A tall box: the total alone is cut across z, with the whole sleeper (its top layer) on one part.
  const par::BlockGrid grid = par::BlockGrid::make({0, 0, 0}, {0.6, 0.6, 1.6}, 0.0999, 1 << 20);
  ASSERT_EQ(grid.count(), 6 * 6 * 16);
  const std::vector<std::int64_t> w = sleeper_scene(grid, 1, 5);
  const std::vector<std::int64_t> total = par::constraint_column(w, 2, par::kTotalWork);
  std::vector<int> alone;
  ASSERT_EQ(par::metis_partition(grid, total, 2, alone, 1), METIS_OK);
  std::vector<double> sleeper = shares(w, alone, 2, par::kSleeperBondWork);
  ASSERT_GT(std::max(sleeper[0], sleeper[1]), 0.9) << "the total's partition already shares the sleeper: the test checks nothing";
  std::vector<int> owner;
  ASSERT_EQ(par::engine_partition(grid, w, 2, 2, owner), METIS_OK);
  sleeper = shares(w, owner, 2, par::kSleeperBondWork);
  EXPECT_GT(std::min(sleeper[0], sleeper[1]), 0.35) << "the sleeper's work sits on one part: " << sleeper[0] << " / " << sleeper[1];
  EXPECT_LE(par::partition_imbalance(2, w, owner, 2), par::partition_imbalance(2, total, alone) + par::kSharedWorkTolerance);
}

TEST(EnginePartition, KeepsTheTotalsPartitionWhereSharingCostsIt) {
  // One heavy block and 64 parts: a second constraint cannot be met without wrecking the total,
  // so the partition is the total's alone, block for block.
  const par::BlockGrid grid = par::BlockGrid::make({0, 0, 0}, {1.2, 0.6, 0.8}, 0.0999, 1 << 20);
  const std::vector<std::int64_t> w = sleeper_scene(grid, 6, 7);
  const std::vector<std::int64_t> total = par::constraint_column(w, 2, par::kTotalWork);
  std::vector<int> owner, alone, both;
  ASSERT_EQ(par::engine_partition(grid, w, 64, 2, owner), METIS_OK);
  ASSERT_EQ(par::metis_partition(grid, total, 64, alone, 1), METIS_OK);
  ASSERT_EQ(par::metis_partition(grid, w, 64, both, 2), METIS_OK);
  ASSERT_GT(par::partition_imbalance(64, w, both, 2), par::partition_imbalance(64, total, alone) + par::kSharedWorkTolerance)
      << "the scene no longer makes the two-constraint partition worse: the test checks nothing";
  EXPECT_EQ(owner, alone);
}

TEST(NewWorkBalance, TheSleepersBondsOnOneRankAloneAskForAPartition) {
  // After the bonding of the full glued box on 2 ranks (docs/bench/20261224e-rows): the total at
  // 1.039, every ballast-sleeper bond on one rank (2.0).
  const double limit = 1.02;
  EXPECT_TRUE(par::new_work_needs_partition({1.039, 2.0}, limit));
  EXPECT_TRUE(par::new_work_needs_partition({1.01, 2.0}, limit)) << "the shared bonds alone";
  EXPECT_TRUE(par::new_work_needs_partition({1.03, 1.0}, limit)) << "the total alone";
  EXPECT_FALSE(par::new_work_needs_partition({1.01, 1.2}, limit));
  EXPECT_FALSE(par::new_work_needs_partition({1.02, par::kSharedWorkImbalance}, limit)) << "both at their limits";
}

TEST(NewWorkBalance, ANewPartitionIsKeptWhereItHalvesAnExcess) {
  const double limit = 1.02;
  // The full box: 1.039 -> 1.027 does not halve the total's excess, but the bonds' 2.0 -> 1.0 does.
  EXPECT_TRUE(par::keep_new_work_partition({1.039, 2.0}, {1.027, 1.0}, limit));
  EXPECT_FALSE(par::keep_new_work_partition({1.039, 1.0}, {1.027, 1.0}, limit)) << "no sleeper bonds: as before";
  EXPECT_TRUE(par::keep_new_work_partition({1.05, 1.0}, {1.02, 1.0}, limit)) << "the total's excess halved";
  EXPECT_FALSE(par::keep_new_work_partition({1.039, 2.0}, {1.027, 1.6}, limit)) << "the bonds' excess not halved";
  // Sharing the bonds may not cost the total more than kSharedWorkTolerance above max(now, limit).
  EXPECT_TRUE(par::keep_new_work_partition({1.01, 2.0}, {1.02 + par::kSharedWorkTolerance, 1.1}, limit));
  EXPECT_FALSE(par::keep_new_work_partition({1.01, 2.0}, {1.02 + par::kSharedWorkTolerance + 1e-3, 1.1}, limit));
  EXPECT_FALSE(par::keep_new_work_partition({1.01, 1.4}, {1.01, 1.0}, limit)) << "the bonds did not trigger: the total decides";
}

}  // namespace

// The engine's tighter ghost rule (the blocks' sphere boxes): every body another rank's body can
// touch before the next rebuild (references within r_i + r_j + skin) is still sent to that rank,
// and fewer bodies are sent than by the block boxes alone; with `extra`, so is every body a glue
// bond stretched past the room reaches (without it, this scene loses five).
TEST(GhostRule, SphereBoxesKeepEveryGhostAContactOrAStretchedBondNeedsAndSendFewer) {
  const double r_max = 0.05, skin = 0.01, halo_width = 2.0 * r_max + skin;
  // Blocks as the engine makes them (edge >= the halo width), three parts.
  const par::BlockGrid grid = par::BlockGrid::make({0, 0, 0}, {1, 1, 1}, halo_width, 1 << 20, {false, false, false}, 1);
  std::vector<int> owner(grid.count());
  for (std::int64_t b = 0; b < grid.count(); ++b)
    owner[b] = 2 * grid.coords(b)[0] < grid.n[0] ? 0 : (2 * grid.coords(b)[1] < grid.n[1] ? 1 : 2);
  std::mt19937_64 rng(18);
  std::uniform_real_distribution<double> u(0.0, 1.0), ur(0.02, r_max);
  std::vector<Vec3> x;
  std::vector<double> r;
  std::vector<std::int64_t> block;
  for (int i = 0; i < 3000; ++i) {
    x.emplace_back(u(rng), u(rng), u(rng));
    r.push_back(i % 7 == 0 ? r_max : ur(rng));
    block.push_back(grid.block_of(x.back()));
  }
  const par::BlockSphereBoxes boxes = par::sphere_boxes(grid, block, x.data(), r.data(), x.size());
  par::GhostRule by_blocks(grid, owner), by_spheres(grid, owner, boxes, r_max);
  std::vector<par::Destination> dest;
  std::vector<std::vector<int>> sent(x.size());
  long long ghosts_blocks = 0, ghosts_spheres = 0;
  for (std::size_t j = 0; j < x.size(); ++j) {
    const double reach = par::ghost_reach(r[j], halo_width, r_max, skin);
    by_blocks.destinations(block[j], owner[block[j]], x[j], reach, dest);
    ghosts_blocks += (long long)dest.size();
    by_spheres.destinations(block[j], owner[block[j]], x[j], reach, dest);
    ghosts_spheres += (long long)dest.size();
    for (const par::Destination& d : dest) sent[j].push_back(d.rank);
  }
  long long needed = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = 0; j < x.size(); ++j) {
      if (owner[block[i]] == owner[block[j]] || (x[i] - x[j]).norm() >= r[i] + r[j] + skin) continue;
      ++needed;
      EXPECT_NE(std::find(sent[j].begin(), sent[j].end(), owner[block[i]]), sent[j].end())
          << "body " << j << " must be a ghost on rank " << owner[block[i]] << " (it can touch body " << i << ")";
    }
  EXPECT_GT(needed, 20) << "the scene must have pairs across ranks";
  EXPECT_LT(ghosts_spheres, ghosts_blocks) << "the sphere boxes must send fewer ghosts";
  // Glue bonds stretched to a surface gap of 3 cm, past the room (the skin here): with `extra` =
  // gap - room every such pair keeps its ghost too.
  const double gap = 0.03, room = halo_width - 2.0 * r_max;
  par::GhostRule bonded(grid, owner, boxes, r_max, gap - room);
  long long stretched = 0;
  for (std::size_t j = 0; j < x.size(); ++j) {
    bonded.destinations(block[j], owner[block[j]], x[j], par::ghost_reach(r[j], halo_width, r_max, skin), dest);
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (owner[block[i]] == owner[block[j]] || (x[i] - x[j]).norm() >= r[i] + r[j] + gap) continue;
      ++stretched;
      EXPECT_TRUE(std::any_of(dest.begin(), dest.end(), [&](const par::Destination& d) { return d.rank == owner[block[i]]; }))
          << "body " << j << " must be a ghost on rank " << owner[block[i]] << " (bonded to body " << i << ")";
    }
  }
  EXPECT_GT(stretched, needed) << "the stretched bonds must reach pairs that contacts do not";
  // A block without bodies asks for no ghost.
  par::BlockSphereBoxes none;
  par::GhostRule empty(grid, owner, none, r_max);
  empty.destinations(block[0], owner[block[0]], x[0], par::ghost_reach(r[0], halo_width, r_max, skin), dest);
  EXPECT_TRUE(dest.empty());
}
