// Neighbour search (nbr::build_pairs): the hierarchical grid gives exactly the pair list of a
// brute-force O(n^2) search (same pairs, ends and canonical order, history merged) on polydisperse
// sets with ghosts, keeps the work per body bounded when radii span two orders of magnitude, and
// does the same work as the former single uniform grid when the radii are uniform.
#include "dem/neighbor/order_key.hpp"
#include "dem/neighbor/pair_list.hpp"
#include "dem/util/memory_release.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <utility>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <cstdio>
#include <numeric>
#include <random>
#include <string>
#include <vector>

using namespace dem;

namespace {

struct Scene {
  std::vector<Vec3> x;
  std::vector<double> r;
};

/// A BodyStore as a rebuild leaves it: the first n_owned bodies owned, the rest ghosts, global ids
/// a random permutation (so that local order, id order and key order all differ), order keys from
/// x_ref on the grid the simulation uses (cell / 8).
BodyStore make_store(const Scene& s, std::size_t n_owned, double skin, unsigned seed) {
  const std::size_t n = s.x.size();
  BodyStore b;
  b.resize(n);
  b.n_owned = n_owned;
  std::vector<GlobalId> ids(n);
  std::iota(ids.begin(), ids.end(), GlobalId{1});
  std::mt19937_64 g(seed);
  std::shuffle(ids.begin(), ids.end(), g);
  double rmax = 0.0;
  Vec3 lo = s.x[0];
  for (std::size_t i = 0; i < n; ++i) {
    rmax = std::max(rmax, s.r[i]);
    lo = lo.cwiseMin(s.x[i]);
  }
  const double key_cell = (2.0 * rmax + skin) / 8.0;
  for (std::size_t i = 0; i < n; ++i) {
    b.gid[i] = ids[i];
    b.x[i] = b.x_ref[i] = s.x[i];
    b.radius[i] = s.r[i];
    b.mass[i] = 1000.0 * s.r[i] * s.r[i] * s.r[i];
    b.order_key[i] = nbr::morton_key(s.x[i], lo, key_cell);
  }
  return b;
}

double largest_cell(const BodyStore& b, double skin) {
  double rmax = 0.0;
  for (double r : b.radius) rmax = std::max(rmax, r);
  return 2.0 * rmax + skin;
}

/// The contract, by brute force: every pair with an owned end within r_i + r_j + skin at x_ref,
/// end a the lower id, sorted by (key of the first end, key of the second end).
void brute_force(const BodyStore& b, double skin, std::vector<std::int32_t>& ra, std::vector<std::int32_t>& rb) {
  struct P {
    std::uint64_t k1, k2;
    GlobalId g1, g2;
    std::int32_t a, b;
  };
  std::vector<P> ps;
  const std::size_t n = b.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (i >= b.n_owned && j >= b.n_owned) continue;
      const double reach = b.radius[i] + b.radius[j] + skin;
      if ((b.x_ref[j] - b.x_ref[i]).squaredNorm() >= reach * reach) continue;
      const std::int32_t lo = b.gid[i] < b.gid[j] ? (std::int32_t)i : (std::int32_t)j;
      const std::int32_t hi = b.gid[i] < b.gid[j] ? (std::int32_t)j : (std::int32_t)i;
      if (nbr::key_less(b.order_key[i], b.gid[i], b.order_key[j], b.gid[j]))
        ps.push_back({b.order_key[i], b.order_key[j], b.gid[i], b.gid[j], lo, hi});
      else
        ps.push_back({b.order_key[j], b.order_key[i], b.gid[j], b.gid[i], lo, hi});
    }
  std::sort(ps.begin(), ps.end(), [](const P& p, const P& q) {
    if (p.k1 != q.k1 || p.g1 != q.g1) return nbr::key_less(p.k1, p.g1, q.k1, q.g1);
    return nbr::key_less(p.k2, p.g2, q.k2, q.g2);
  });
  ra.clear();
  rb.clear();
  for (const P& p : ps) {
    ra.push_back(p.a);
    rb.push_back(p.b);
  }
}

/// Distance tests the former single uniform grid (edge = the largest reach `cell`, at most
/// 8n + 64 cells, 27-cell stencil from every owned body) makes on the same bodies.
std::size_t uniform_grid_tests(const BodyStore& b, double cell) {
  const std::size_t n = b.size();
  Vec3 lo = b.x_ref[0], hi = b.x_ref[0];
  for (std::size_t i = 1; i < n; ++i) {
    lo = lo.cwiseMin(b.x_ref[i]);
    hi = hi.cwiseMax(b.x_ref[i]);
  }
  double edge = cell;
  long long nc[3];
  for (;;) {
    long long total = 1;
    for (int d = 0; d < 3; ++d) {
      nc[d] = std::max(1LL, (long long)std::floor((hi[d] - lo[d]) / edge) + 1);
      total *= nc[d];
    }
    if (total <= 8 * (long long)n + 64) break;
    edge *= 1.3;
  }
  auto coord = [&](const Vec3& p, int d) {
    const long long k = (long long)std::floor((p[d] - lo[d]) / edge);
    return k < 0 ? 0 : (k >= nc[d] ? nc[d] - 1 : k);
  };
  // From owned i the former build_pairs tested every other body of its 27 cells except the owned
  // ones of lower id (found from their side). The stencil relation is symmetric, so that is
  // sum over owned i of (all - 1) - (owned - 1) / 2, with all / owned the bodies in i's stencil.
  std::vector<long long> all(nc[0] * nc[1] * nc[2], 0), owned(all.size(), 0);
  auto cell_id = [&](const Vec3& p) { return (coord(p, 2) * nc[1] + coord(p, 1)) * nc[0] + coord(p, 0); };
  for (std::size_t i = 0; i < n; ++i) {
    ++all[cell_id(b.x_ref[i])];
    if (i < b.n_owned) ++owned[cell_id(b.x_ref[i])];
  }
  long long s_all = 0, s_owned = 0;
  for (std::size_t i = 0; i < b.n_owned; ++i) {
    const long long cx = coord(b.x_ref[i], 0), cy = coord(b.x_ref[i], 1), cz = coord(b.x_ref[i], 2);
    for (long long z = std::max(cz - 1, 0LL); z <= std::min(cz + 1, nc[2] - 1); ++z)
      for (long long y = std::max(cy - 1, 0LL); y <= std::min(cy + 1, nc[1] - 1); ++y)
        for (long long x = std::max(cx - 1, 0LL); x <= std::min(cx + 1, nc[0] - 1); ++x) {
          s_all += all[(z * nc[1] + y) * nc[0] + x];
          s_owned += owned[(z * nc[1] + y) * nc[0] + x];
        }
    s_all -= 1;
    s_owned -= 1;
  }
  const std::size_t tests = (std::size_t)(s_all - s_owned / 2);
  return tests;
}

/// Radii log-uniform in [rmin, rmax]; positions uniform in a box of edge `box`, a third of them
/// packed into a corner cube of edge box/6 (so that small spheres also meet small spheres).
Scene polydisperse(std::size_t n, double rmin, double rmax, double box, unsigned seed) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Scene s;
  for (std::size_t i = 0; i < n; ++i) {
    const double r = rmin * std::pow(rmax / rmin, u(g));
    const double e = i % 3 == 0 ? box / 6.0 : box;
    s.x.emplace_back(e * u(g), e * u(g), e * u(g));
    s.r.push_back(r);
  }
  return s;
}

/// Pair list equals the brute force, and history from `recs` is merged by key.
void expect_brute_force(const BodyStore& b, double cell, double skin, nbr::PairSearchStats* stats = nullptr) {
  std::vector<std::int32_t> ra, rb;
  brute_force(b, skin, ra, rb);
  // History for every third listed pair, plus keys of pairs that are not listed (dropped).
  std::vector<nbr::HistoryRecord> recs;
  for (std::size_t k = 0; k < ra.size(); k += 3) {
    nbr::HistoryRecord h{nbr::sphere_key(b.gid[ra[k]], b.gid[rb[k]]), phys::ContactHistory{}};
    h.h.fn = 1.0 + (double)k;
    h.h.active = 1;
    recs.push_back(h);
  }
  recs.push_back({nbr::sphere_key(-5, -4), phys::ContactHistory{}});
  nbr::sort_unique(recs);
  nbr::PairList pl;
  nbr::build_pairs(b, cell, skin, recs, pl, stats);
  ASSERT_EQ(pl.size(), ra.size());
  ASSERT_EQ(pl.hist.size(), ra.size());
  ASSERT_EQ(pl.meff.size(), ra.size());
  std::size_t mismatches = 0;
  for (std::size_t k = 0; k < ra.size(); ++k) {
    if (pl.a[k] != ra[k] || pl.b[k] != rb[k]) {
      if (++mismatches <= 5)
        ADD_FAILURE() << "pair " << k << ": got (" << pl.a[k] << "," << pl.b[k] << ") want (" << ra[k] << "," << rb[k]
                      << ")";
      continue;
    }
    EXPECT_LT(b.gid[pl.a[k]], b.gid[pl.b[k]]);
    const double want = k % 3 == 0 ? 1.0 + (double)k : 0.0;
    EXPECT_EQ(pl.hist[k].fn, want) << "history of pair " << k;
  }
  EXPECT_EQ(mismatches, 0u);
}

}  // namespace

TEST(NeighborSearch, PolydisperseMatchesBruteForce) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE(seed);
    const double skin = seed % 2 ? 0.0005 : 0.01;  // skin well below and comparable to the small radii
    const Scene s = polydisperse(3000, 0.001, 0.1, 0.8, seed);
    const BodyStore b = make_store(s, 2000, skin, seed);  // a third ghosts
    nbr::PairSearchStats st;
    expect_brute_force(b, largest_cell(b, skin), skin, &st);
    const std::size_t single = uniform_grid_tests(b, largest_cell(b, skin));
    std::printf("[          ] seed %u: %d levels, distance tests per body: hierarchical %.1f, single uniform grid %.1f\n",
                seed, st.levels, (double)st.distance_tests / (double)b.size(), (double)single / (double)b.size());
    EXPECT_GE(st.levels, 3);
    EXPECT_LE(st.cells, 8 * b.size() + 64 * (std::size_t)st.levels);
  }
}

TEST(NeighborSearch, ExtremeSizeRatiosAndDegenerateInputs) {
  // Six decades of radii: many levels, most with a handful of bodies.
  {
    const Scene s = polydisperse(800, 1e-6, 1.0, 3.0, 11);
    const BodyStore b = make_store(s, 500, 1e-6, 11);
    nbr::PairSearchStats st;
    expect_brute_force(b, largest_cell(b, 1e-6), 1e-6, &st);
    EXPECT_GE(st.levels, 15);
  }
  // No skin; a `cell` larger than needed (the halo width of a glued run) changes nothing.
  {
    const Scene s = polydisperse(1000, 0.002, 0.05, 0.5, 12);
    const BodyStore b = make_store(s, 1000, 0.0, 12);
    expect_brute_force(b, largest_cell(b, 0.0), 0.0);
    expect_brute_force(b, 3.0 * largest_cell(b, 0.0), 0.0);
  }
  // All bodies at one point (empty bounding box), and coincident pairs across levels.
  {
    Scene s;
    for (int i = 0; i < 50; ++i) {
      s.x.emplace_back(0.1, 0.2, 0.3);
      s.r.push_back(i % 2 ? 0.001 : 0.05);
    }
    const BodyStore b = make_store(s, 30, 0.0001, 13);
    expect_brute_force(b, largest_cell(b, 0.0001), 0.0001);
  }
  // Ghosts only, or a single body: no pairs.
  {
    const Scene s = polydisperse(20, 0.001, 0.1, 0.1, 14);
    nbr::PairList pl;
    nbr::build_pairs(make_store(s, 0, 0.001, 14), 0.3, 0.001, {}, pl);
    EXPECT_EQ(pl.size(), 0u);
    Scene one;
    one.x.push_back(Vec3(0, 0, 0));
    one.r.push_back(0.01);
    nbr::build_pairs(make_store(one, 1, 0.001, 14), 0.03, 0.001, {}, pl);
    EXPECT_EQ(pl.size(), 0u);
  }
  // Two owned spheres within reach only through the skin, in different levels.
  {
    Scene s;
    s.x = {Vec3(0, 0, 0), Vec3(0.1 + 0.001 + 0.0004, 0, 0)};
    s.r = {0.1, 0.001};
    const BodyStore b = make_store(s, 2, 0.0005, 15);
    nbr::PairSearchStats st;
    expect_brute_force(b, largest_cell(b, 0.0005), 0.0005, &st);
    EXPECT_EQ(st.levels, 2);
  }
}

// 20,000 spheres of 1 mm (a jittered lattice, 2.2 mm apart) and 10 of 100 mm in a 0.5 m box. The
// single grid needs 200 mm cells: every small sphere would test every small sphere of its 27 huge
// cells, O(n^2). The hierarchical grid must stay at a few tens of tests per body.
TEST(NeighborSearch, WideSizeRangeKeepsWorkPerBodyBounded) {
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Scene s;
  s.x.emplace_back(0.23, 0.23, 0.23);  // one stone inside the cloud of small spheres
  s.r.push_back(0.1);
  for (int k = 1; k < 10; ++k) {
    s.x.emplace_back(0.5 * u(g), 0.5 * u(g), 0.5 * u(g));
    s.r.push_back(0.1);
  }
  const double a = 0.0022;
  for (int i = 0; i < 28 && s.x.size() < 20010; ++i)
    for (int j = 0; j < 28 && s.x.size() < 20010; ++j)
      for (int k = 0; k < 28 && s.x.size() < 20010; ++k) {
        s.x.emplace_back(0.2 + a * i + 0.0004 * u(g), 0.2 + a * j + 0.0004 * u(g), 0.2 + a * k + 0.0004 * u(g));
        s.r.push_back(0.001);
      }
  const double skin = 0.0002;
  const std::size_t n = s.x.size(), n_owned = n - 2000;  // the last 2,000 small spheres are ghosts
  const BodyStore b = make_store(s, n_owned, skin, 7);
  nbr::PairSearchStats st;
  expect_brute_force(b, largest_cell(b, skin), skin, &st);
  EXPECT_EQ(st.levels, 2);
  const double per_body = (double)st.distance_tests / (double)n;
  const double uniform_per_body = (double)uniform_grid_tests(b, largest_cell(b, skin)) / (double)n;
  RecordProperty("tests_per_body", std::to_string(per_body));
  RecordProperty("uniform_grid_tests_per_body", std::to_string(uniform_per_body));
  std::printf("[          ] distance tests per body: hierarchical %.1f, single uniform grid %.1f\n", per_body,
              uniform_per_body);
  EXPECT_LT(per_body, 100.0);
  EXPECT_GT(uniform_per_body, 100.0 * per_body);  // what the single grid would have done
}

// Uniform radii (and a size spread below a factor 2 in 2r + skin): one level, i.e. the former
// single grid, with the same number of distance tests.
TEST(NeighborSearch, UniformRadiiDoTheWorkOfTheSingleGrid) {
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int spread = 0; spread < 2; ++spread) {
    SCOPED_TRACE(spread);
    Scene s;
    const double a = 0.011;  // lattice of 5 mm spheres, 1 mm gaps, jittered
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 20; ++j)
        for (int k = 0; k < 15; ++k) {
          s.x.emplace_back(a * i + 0.001 * u(g), a * j + 0.001 * u(g), a * k + 0.001 * u(g));
          s.r.push_back(spread ? 0.003 + 0.002 * u(g) : 0.005);
        }
    const double skin = 0.0015;
    const BodyStore b = make_store(s, s.x.size() * 3 / 4, skin, 3);
    const double cell = largest_cell(b, skin);
    nbr::PairSearchStats st;
    expect_brute_force(b, cell, skin, &st);
    EXPECT_EQ(st.levels, 1);
    const double single = (double)uniform_grid_tests(b, cell);
    std::printf("[          ] distance tests: hierarchical %zu, single uniform grid %.0f\n", st.distance_tests, single);
    EXPECT_NEAR((double)st.distance_tests, single, 1e-3 * single);
  }
}

// The rebuild keeps the sphere pairs' histories in the old list's storage (nbr::KeptHistories) and
// moves them in place; the result must be the records path's, the reference: every new pair takes
// the history of its key (kept here, or arrived with a migrated body), none otherwise. The bodies
// move, so pairs come and go, and are stored in a new order; two ghost copies make one contact
// appear twice (as across a periodic face with both ends owned), both copies taking one history.
TEST(NeighborSearch, KeptHistoriesMoveInPlaceAsRecordsWould) {
  for (unsigned seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE(seed);
    const double skin = 0.002;
    Scene s = polydisperse(2500, 0.004, 0.01, 0.5, seed);
    const std::size_t n_owned = 1800;
    // Ghost copies i' of owned body i and j' of owned body j, each touching the other's original.
    const std::size_t i = 0, j = n_owned - 1;
    const Vec3 offset(s.r[i] + s.r[j] - 0.001, 0.0, 0.0);
    s.x.push_back(s.x[i] + offset);  // j' beside i
    s.r.push_back(s.r[j]);
    s.x.push_back(s.x[j] - offset);  // i' beside j
    s.r.push_back(s.r[i]);
    BodyStore b = make_store(s, n_owned, skin, seed);
    b.gid[s.x.size() - 2] = b.gid[j];
    b.gid[s.x.size() - 1] = b.gid[i];
    const double cell = largest_cell(b, skin);
    nbr::PairList old_list;
    nbr::build_pairs(b, cell, skin, {}, old_list);
    // Histories: 3 in 4 pairs touching, every field random; one contact has one history.
    std::mt19937_64 g(seed + 100);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<nbr::HistoryRecord> local, arrived;
    std::map<std::pair<GlobalId, GlobalId>, phys::ContactHistory> of_contact;
    for (std::size_t k = 0; k < old_list.size(); ++k) {
      const GlobalId lo = b.gid[old_list.a[k]], hi = b.gid[old_list.b[k]];
      const auto seen = of_contact.find({lo, hi});
      phys::ContactHistory h{};
      if (seen != of_contact.end()) {
        h = seen->second;
      } else {
        for (int d = 0; d < 3; ++d) h.shear[d] = u(g), h.normal_old[d] = u(g), h.damp_force[d] = u(g);
        h.fn = u(g), h.slip_energy = u(g), h.dashpot_energy = u(g);
        h.active = u(g) < 0.5 || std::min(lo, hi) == std::min(b.gid[i], b.gid[j]);
        of_contact[{lo, hi}] = h;
      }
      old_list.hist[k] = h;
      if (h.active) local.push_back({nbr::sphere_key(lo, hi), h});
      else if (u(g) < -0.8) arrived.push_back({nbr::sphere_key(lo, hi), h});  // as if a body brought it
    }
    ASSERT_EQ(std::count_if(local.begin(), local.end(),
                            [&](const nbr::HistoryRecord& r) { return r.key == nbr::sphere_key(std::min(b.gid[i], b.gid[j]), std::max(b.gid[i], b.gid[j])); }),
              2);
    const nbr::KeptHistories kept = nbr::keep_histories(b, old_list);
    // The bodies move by up to a skin (the twice-listed contact stays) and are stored in another order.
    const nbr::ContactKey twice_listed = nbr::sphere_key(std::min(b.gid[i], b.gid[j]), std::max(b.gid[i], b.gid[j]));
    for (std::size_t r = 0; r < b.size(); ++r)
      if (r != i && r != j && r + 2 < b.size())
        for (int d = 0; d < 3; ++d) b.x_ref[r][d] += skin * u(g);
    std::vector<std::size_t> order(b.size());  // the owned shuffled, the ghosts after them
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::shuffle(order.begin(), order.begin() + (std::ptrdiff_t)n_owned, g);
    b.permute_owned(order);
    std::vector<nbr::HistoryRecord> all = local;
    all.insert(all.end(), arrived.begin(), arrived.end());
    nbr::sort_unique(all);
    nbr::sort_unique(arrived);
    nbr::PairList reference, in_place = old_list;
    nbr::build_pairs(b, cell, skin, all, reference);
    nbr::build_pairs(b, cell, skin, arrived, in_place, nullptr, 1, nullptr, &kept);
    ASSERT_EQ(in_place.a, reference.a);
    ASSERT_EQ(in_place.b, reference.b);
    ASSERT_EQ(in_place.hist.size(), reference.hist.size());
    std::size_t carried = 0, twice = 0;
    for (std::size_t k = 0; k < reference.size(); ++k) {
      EXPECT_EQ(std::memcmp(&in_place.hist[k], &reference.hist[k], sizeof(phys::ContactHistory)), 0) << "pair " << k;
      carried += reference.hist[k].active != 0;
      twice += nbr::sphere_key(b.gid[reference.a[k]], b.gid[reference.b[k]]) == twice_listed;
    }
    EXPECT_EQ(twice, 2u);
    EXPECT_GT(carried, reference.size() / 3);  // most touching pairs stayed listed
    EXPECT_LT(carried, reference.size());      // and some new ones came
  }
}

namespace {
long resident_kib() {
  long pages = 0, resident = 0;
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return -1;
  const int got = std::fscanf(f, "%ld %ld", &pages, &resident);
  std::fclose(f);
  return got == 2 ? resident * 4 : -1;  // 4 KiB pages (x86-64 Linux)
}
}  // namespace

// A rebuild's transients (history records, candidates, the old lists: S2 ~25 MB) must leave the
// process when freed. This binary links PETSc, and so SuperLU_DIST, whose static initializer
// disables glibc's mmap (memory_release.hpp): without the call below a freed block under a live
// one stays resident, and this test fails on both assertions.
TEST(RebuildMemory, FreedLargeBlocksGoBackToTheSystem) {
  dem::release_freed_memory_to_the_system();
  constexpr std::size_t kBlock = 64u << 20;
  const long before = resident_kib();
  ASSERT_GT(before, 0);
  char* big = static_cast<char*>(std::malloc(kBlock));
  ASSERT_NE(big, nullptr);
  std::memset(big, 1, kBlock);
  EXPECT_GE(mallinfo2().hblkhd, kBlock) << "a 64 MiB block is not mapped on its own";
  void* pin = std::malloc(64);  // a live block allocated after it, as the rebuild's new lists are
  const long touched = resident_kib();
  std::free(big);
  const long after = resident_kib();
  std::free(pin);
  EXPECT_GT(touched - before, 60 * 1024) << "the block was not resident while in use";
  EXPECT_LT(after - before, 8 * 1024) << "freeing 64 MiB returned only " << (touched - after) << " KiB";
}
