#include "dem/neighbor/pair_list.hpp"

#include "dem/neighbor/order_key.hpp"

#include <algorithm>
#include <cmath>

namespace dem::nbr {

std::size_t active_count(const std::vector<phys::ContactHistory>& histories) {
  std::size_t n = 0;
  for (const phys::ContactHistory& h : histories) n += h.active != 0;
  return n;
}

void append_records(const BodyStore& bodies, const WallPairList& wall_pairs, std::vector<HistoryRecord>& out) {
  for (std::size_t k = 0; k < wall_pairs.size(); ++k) {
    if (!wall_pairs.hist[k].active) continue;
    out.push_back({wall_contact_key(bodies.gid[wall_pairs.body[k]], wall_pairs.wall[k]), wall_pairs.hist[k]});
  }
}

std::vector<GlobalId> touching_lo_ends(const BodyStore& bodies, const PairList& pairs, const Periodicity* periodic) {
  std::vector<GlobalId> out;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const int a = pairs.a[k], b = pairs.b[k];
    const double reach = bodies.radius[a] + bodies.radius[b];
    if ((pairs.end_b(k, bodies.x_ref[b], periodic) - bodies.x_ref[a]).squaredNorm() < reach * reach)
      out.push_back(sphere_key(bodies.gid[a], bodies.gid[b]).lo);
  }
  return out;
}

namespace {
bool ends_less(const KeptHistories::Entry& x, const KeptHistories::Entry& y) {
  return x.lo != y.lo ? x.lo < y.lo : x.hi < y.hi;
}
}  // namespace

KeptHistories keep_histories(const BodyStore& bodies, const PairList& pairs) {
  KeptHistories kept;
  kept.entries.reserve(active_count(pairs.hist));
  for (std::size_t k = 0; k < pairs.size(); ++k)
    if (pairs.hist[k].active) kept.entries.push_back({bodies.gid[pairs.a[k]], bodies.gid[pairs.b[k]], (std::uint32_t)k});
  std::sort(kept.entries.begin(), kept.entries.end(), ends_less);
  return kept;
}

std::int64_t KeptHistories::find(GlobalId lo, GlobalId hi) const {
  const auto it = std::lower_bound(entries.begin(), entries.end(), Entry{lo, hi, 0}, ends_less);
  return it != entries.end() && it->lo == lo && it->hi == hi ? (std::int64_t)it->slot : -1;
}

void sort_unique(std::vector<HistoryRecord>& recs) {
  std::sort(recs.begin(), recs.end());
  recs.erase(std::unique(recs.begin(), recs.end(),
                         [](const HistoryRecord& x, const HistoryRecord& y) { return x.key == y.key; }),
             recs.end());
}

namespace {

/// A pair found by the search: 16 bytes, where the two ends' (key, id) took 40 (S2: 4 MB instead of
/// 10 MB at the rebuild's memory peak, and a sort on one integer).
struct Candidate {
  std::uint64_t order;  // canonical ranks of the two ends, the one first in the canonical order high
  std::int32_t a, b;    // local indices, a = lower global id (the physics orientation)
};

/// Every row's place in the canonical order (order key, then global id; order_key.hpp): comparing
/// two pairs' ranks lexicographically is comparing their ends' (key, id). A row seen twice (a ghost
/// and its periodic image) keeps them apart by image code.
std::vector<std::uint32_t> canonical_ranks(const BodyStore& bodies) {
  // Sorted as one contiguous array: the comparisons read no field through an index.
  struct Row {
    std::uint64_t key;
    GlobalId gid;
    std::int32_t image;
    std::uint32_t index;
  };
  const std::size_t n = bodies.size();
  std::vector<Row> rows(n);
  for (std::size_t i = 0; i < n; ++i) rows[i] = {bodies.order_key[i], bodies.gid[i], bodies.image[i], (std::uint32_t)i};
  std::sort(rows.begin(), rows.end(), [](const Row& p, const Row& q) {
    if (p.key != q.key || p.gid != q.gid) return key_less(p.key, p.gid, q.key, q.gid);
    return p.image < q.image;
  });
  std::vector<std::uint32_t> rank(n);
  for (std::size_t r = 0; r < n; ++r) rank[rows[r].index] = (std::uint32_t)r;
  return rank;
}

/*
 * Hierarchical cell grid (after Ogarko & Luding 2012, "A fast multilevel algorithm for contact
 * detection of arbitrarily polydisperse objects").
 *
 * Why: one uniform grid needs cells as large as the largest reach 2 r_max + skin. With radii from
 * 1 mm to 100 mm in one scene a single 100 mm stone makes every cell 200 mm wide, each holding
 * thousands of small spheres, and the search degrades to all pairs.
 *
 * How: every body gets the level of its own cell need 2r + skin, by octave above the smallest need
 * (level k: need in [2^k, 2^(k+1)) x the smallest; empty octaves are dropped). Each level has its
 * own grid of edge >= 2 (largest radius in the level) + skin over the bounding box of its members,
 * so a pair within one level lies in neighbouring cells (the 27-cell stencil of the uniform grid).
 * A pair across levels is searched from the finer level only: the finer body scans, in each
 * coarser level, the cells its reach r + r_max(level) + skin overlaps. That reach is below twice
 * the coarser edge, so at most 3 cells per axis (27 cells) per coarser level: the work per body is
 * bounded by the local density and the number of levels (log2 of the size ratio), not by the size
 * of the largest body. Every pair is met once: within a level from its owned end (an owned-owned
 * pair from its lower index), across levels from its finer end, owned or ghost (a ghost end only
 * takes owned partners). With one level (uniform or mildly polydisperse radii: the largest
 * 2r + skin below twice the smallest) this is exactly the former single grid.
 *
 * Memory stays O(n): each level's dense cell array is capped at 8 n_level + 64 cells (the edge
 * grows by 1.3 until it fits, as the single grid did), and the members are stored once, sorted by
 * cell (counting sort), with a copy of what the distance test reads so that the inner loops scan
 * memory contiguously. The search structure does not affect the result: the pairs are sorted into
 * the canonical order afterwards.
 */
struct Slot {
  Vec3 x;            // x_ref of the member
  double r;          // its radius
  std::int32_t idx;  // its local index
};

struct Level {
  double rmax = 0.0;          // largest radius of the members
  double edge = 0.0;          // cell edge, >= 2 rmax + skin
  Vec3 lo, hi;                // bounding box of the members' x_ref
  long long nc[3] = {1, 1, 1};
  std::size_t n = 0, n_owned = 0;
  std::vector<std::int32_t> start;  // the slots of cell c are [start[c], start[c + 1])
  std::vector<Slot> slots;

  /// Cell coordinate of position p along d, clamped to the grid.
  long long coord(double p, int d) const {
    const double q = std::floor((p - lo[d]) / edge);
    return q <= 0.0 ? 0 : (q >= (double)(nc[d] - 1) ? nc[d] - 1 : (long long)q);
  }
  long long id(long long x, long long y, long long z) const { return (z * nc[1] + y) * nc[0] + x; }
};

// Relative margin on cell edges and search boxes: a pair that passes the distance test within a
// few ulps of its reach must not be lost to the rounding of the cell coordinates.
constexpr double kMargin = 1.0 + 1e-9;
constexpr int kMaxOctaves = 64;

}  // namespace

void build_pairs(const BodyStore& bodies, double /*cell*/, double skin, const std::vector<HistoryRecord>& recs,
                 PairList& out, PairSearchStats* stats, GlobalId pebble_stride, const Periodicity* periodic,
                 const KeptHistories* kept) {
  const std::size_t n = bodies.size();
  const std::size_t previous_pairs = out.a.size();
  // The old list goes before the new one is allocated (a list that grew past its capacity had held
  // both at the rebuild's peak: S2 +24 MB); the histories `kept` names stay, to be moved in place.
  if (kept && kept->empty()) kept = nullptr;
  std::vector<phys::ContactHistory> old_hist;
  if (kept) old_hist.swap(out.hist);
  out = PairList{};
  // Where the search sees a row: an image ghost at its shifted reference position.
  const auto ref = [&](std::size_t i) { return seen_from_a(periodic, bodies.image[i], bodies.x_ref[i]); };
  if (stats) *stats = PairSearchStats{};
  if (bodies.n_owned == 0 || n < 2) return;
  const std::size_t n_owned = bodies.n_owned;

  // --- levels: octave of each body's cell need 2r + skin above the smallest need.
  double need_min = 2.0 * bodies.radius[0] + skin;
  for (std::size_t i = 1; i < n; ++i) need_min = std::min(need_min, 2.0 * bodies.radius[i] + skin);
  std::vector<std::uint8_t> level_of(n, 0);
  int octave_count[kMaxOctaves] = {};
  for (std::size_t i = 0; i < n; ++i) {
    int o = 0;
    if (need_min > 0.0) {
      o = std::ilogb((2.0 * bodies.radius[i] + skin) / need_min);
      o = o < 0 ? 0 : (o >= kMaxOctaves ? kMaxOctaves - 1 : o);
    }
    level_of[i] = (std::uint8_t)o;
    ++octave_count[o];
  }
  int level_of_octave[kMaxOctaves];
  int n_levels = 0;
  for (int o = 0; o < kMaxOctaves; ++o) level_of_octave[o] = octave_count[o] > 0 ? n_levels++ : -1;
  std::vector<Level> lv(n_levels);
  for (std::size_t i = 0; i < n; ++i) {
    Level& L = lv[level_of_octave[level_of[i]]];
    level_of[i] = (std::uint8_t)level_of_octave[level_of[i]];
    const Vec3 p = ref(i);
    if (L.n == 0) L.lo = L.hi = p;
    L.lo = L.lo.cwiseMin(p);
    L.hi = L.hi.cwiseMax(p);
    L.rmax = std::max(L.rmax, bodies.radius[i]);
    ++L.n;
    if (i < n_owned) ++L.n_owned;
  }

  // --- grids: cells no smaller than the level's reach, and not many more cells than members.
  std::size_t cells_total = 0;
  for (Level& L : lv) {
    L.edge = (2.0 * L.rmax + skin) * kMargin;
    if (!(L.edge > 0.0)) L.edge = 1.0;  // zero reach: no pair can pass, any grid will do
    for (;;) {
      double total = 1.0;
      for (int d = 0; d < 3; ++d) total *= std::floor((L.hi[d] - L.lo[d]) / L.edge) + 1.0;
      if (total <= 8.0 * (double)L.n + 64.0) break;
      L.edge *= 1.3;
    }
    for (int d = 0; d < 3; ++d) L.nc[d] = (long long)std::floor((L.hi[d] - L.lo[d]) / L.edge) + 1;
    L.start.assign(L.nc[0] * L.nc[1] * L.nc[2] + 1, 0);
    L.slots.resize(L.n);
    cells_total += L.start.size() - 1;
  }
  // Counting sort of every level's members by cell (members of one cell in ascending index).
  std::vector<long long> cell_id(n);
  for (std::size_t i = 0; i < n; ++i) {
    Level& L = lv[level_of[i]];
    const Vec3 p = ref(i);
    cell_id[i] = L.id(L.coord(p[0], 0), L.coord(p[1], 1), L.coord(p[2], 2));
    ++L.start[cell_id[i] + 1];
  }
  for (Level& L : lv)
    for (std::size_t c = 1; c < L.start.size(); ++c) L.start[c] += L.start[c - 1];
  {
    std::vector<std::vector<std::int32_t>> fill(n_levels);
    for (int k = 0; k < n_levels; ++k) fill[k].assign(lv[k].start.begin(), lv[k].start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const int k = level_of[i];
      lv[k].slots[fill[k][cell_id[i]]++] = Slot{ref(i), bodies.radius[i], (std::int32_t)i};
    }
  }

  // --- search
  const std::vector<std::uint32_t> rank = canonical_ranks(bodies);
  std::vector<Candidate> cand;
  // Room for the last list's pairs and some more (a dense bed has ~3.4 per body): the vector grows
  // if a list ever grows by more.
  cand.reserve(previous_pairs > 0 ? previous_pairs + previous_pairs / 8 : 4 * n_owned);
  std::size_t tests = 0;
  auto add = [&](std::size_t i, std::int32_t j) {
    const GlobalId gi = bodies.gid[i], gj = bodies.gid[j];
    if (pebble_stride > 1 && gi / pebble_stride == gj / pebble_stride) return;  // one rigid body
    const std::int32_t lo_idx = gi < gj ? (std::int32_t)i : j, hi_idx = gi < gj ? j : (std::int32_t)i;
    const std::uint64_t ri = rank[i], rj = rank[j];
    cand.push_back({ri < rj ? ri << 32 | rj : rj << 32 | ri, lo_idx, hi_idx});
  };
  // Body i (of level k) against the members of every coarser level; a ghost i only looks for
  // owned partners (a pair needs one owned end).
  auto search_coarser = [&](std::size_t i, int k) {
    const bool owned = i < n_owned;
    const Vec3 xi = ref(i);
    const double ri = bodies.radius[i];
    for (int K = k + 1; K < n_levels; ++K) {
      const Level& C = lv[K];
      if (!owned && C.n_owned == 0) continue;
      const double reach = (ri + C.rmax + skin) * kMargin;
      long long c0[3], c1[3];
      bool outside = false;
      for (int d = 0; d < 3; ++d) {
        const double q0 = std::floor((xi[d] - reach - C.lo[d]) / C.edge);
        const double q1 = std::floor((xi[d] + reach - C.lo[d]) / C.edge);
        if (q1 < 0.0 || q0 > (double)(C.nc[d] - 1)) {
          outside = true;
          break;
        }
        c0[d] = q0 <= 0.0 ? 0 : (long long)q0;
        c1[d] = q1 >= (double)(C.nc[d] - 1) ? C.nc[d] - 1 : (long long)q1;
      }
      if (outside) continue;
      for (long long z = c0[2]; z <= c1[2]; ++z)
        for (long long y = c0[1]; y <= c1[1]; ++y) {
          const std::int32_t s1 = C.start[C.id(c1[0], y, z) + 1];
          for (std::int32_t s = C.start[C.id(c0[0], y, z)]; s < s1; ++s) {
            const Slot& o = C.slots[s];
            if (!owned && (std::size_t)o.idx >= n_owned) continue;
            ++tests;
            const double rr = ri + o.r + skin;
            if ((o.x - xi).squaredNorm() >= rr * rr) continue;
            add(i, o.idx);
          }
        }
    }
  };
  for (std::size_t i = 0; i < n_owned; ++i) {
    const int k = level_of[i];
    const Level& L = lv[k];
    const Vec3 xi = ref(i);
    const double ri = bodies.radius[i];
    const long long cx = L.coord(xi[0], 0), cy = L.coord(xi[1], 1), cz = L.coord(xi[2], 2);
    const long long x0 = std::max(cx - 1, 0LL), x1 = std::min(cx + 1, L.nc[0] - 1);
    for (long long z = std::max(cz - 1, 0LL); z <= std::min(cz + 1, L.nc[2] - 1); ++z)
      for (long long y = std::max(cy - 1, 0LL); y <= std::min(cy + 1, L.nc[1] - 1); ++y) {
        // The three cells x0..x1 of a row are contiguous in the slots.
        const std::int32_t s1 = L.start[L.id(x1, y, z) + 1];
        for (std::int32_t s = L.start[L.id(x0, y, z)]; s < s1; ++s) {
          const Slot& o = L.slots[s];
          // Same level: from the owned end; an owned-owned pair only from its lower index.
          if ((std::size_t)o.idx <= i) continue;
          ++tests;
          const double rr = ri + o.r + skin;
          if ((o.x - xi).squaredNorm() >= rr * rr) continue;
          add(i, o.idx);
        }
      }
    search_coarser(i, k);
  }
  if (n_levels > 1)
    for (std::size_t i = n_owned; i < n; ++i) search_coarser(i, level_of[i]);
  if (stats) {
    stats->distance_tests = tests;
    stats->levels = n_levels;
    stats->cells = cells_total;
  }

  // Canonical order: lexicographic in (key of the first end, key of the second end), so every body
  // meets its partners in ascending key order whatever the rank count.
  std::sort(cand.begin(), cand.end(), [](const Candidate& p, const Candidate& q) { return p.order < q.order; });
  const std::size_t np = cand.size();
  out.a.resize(np);
  out.b.resize(np);
  for (std::size_t k = 0; k < np; ++k) {
    out.a[k] = cand[k].a;
    out.b[k] = cand[k].b;
  }
  std::vector<Candidate>().swap(cand);  // gone before the histories are allocated
  out.meff.resize(np);
  out.image.resize(np);
  for (std::size_t k = 0; k < np; ++k) {
    const std::int32_t a = out.a[k], b = out.b[k];
    // End b seen from end a (one of them is owned, image 0): code_b - code_a, see core/periodic.hpp.
    out.image[k] = (std::int8_t)(bodies.image[b] - bodies.image[a]);
    out.meff[k] = phys::effective_mass(bodies.mass[a], bodies.mass[b]);
  }
  const auto from_records = [&](std::size_t k, phys::ContactHistory& h) {
    const HistoryRecord key{sphere_key(bodies.gid[out.a[k]], bodies.gid[out.b[k]]), {}};
    auto it = std::lower_bound(recs.begin(), recs.end(), key);
    h = it != recs.end() && it->key == key.key ? it->h : phys::ContactHistory{};
  };
  // Room to grow: the next rebuild permutes in place unless its list is 1/16 longer (the pages
  // of unused room are never touched, so they cost no resident memory).
  if (!kept) {
    out.hist.reserve(np + np / 16);
    out.hist.resize(np);
    for (std::size_t k = 0; k < np; ++k) from_records(k, out.hist[k]);
    return;
  }
  // The kept histories move to their new places inside the old storage: new pair k takes slot
  // from[k], a permutation of [0, m) completed with the unused slots; it is applied cycle by
  // cycle, and the pairs that had no kept history then take theirs from `recs` (or none).
  const std::size_t m = std::max(old_hist.size(), np);
  if (m > old_hist.capacity()) old_hist.reserve(m + m / 16);  // a list that grew past its room
  old_hist.resize(m);
  // A contact listed twice on one rank (across a periodic face, both ends owned: each end's copy
  // gives its own end the force) has one history, which the second copy takes after the moves.
  constexpr std::uint32_t kUnset = ~0u;
  std::vector<std::uint32_t> from(m, kUnset), claimed_by(m, kUnset);
  std::vector<std::pair<std::size_t, std::size_t>> second_copies;  // (pair, pair whose history it copies)
  std::vector<char> fresh(np, 0);
  for (std::size_t k = 0; k < np; ++k) {
    const std::int64_t slot = kept->find(bodies.gid[out.a[k]], bodies.gid[out.b[k]]);
    if (slot < 0) continue;
    if (claimed_by[(std::size_t)slot] != kUnset) {
      second_copies.emplace_back(k, claimed_by[(std::size_t)slot]);
      continue;
    }
    from[k] = (std::uint32_t)slot;
    claimed_by[(std::size_t)slot] = (std::uint32_t)k;
  }
  for (std::size_t k = 0, spare = 0; k < m; ++k) {
    if (from[k] != kUnset) continue;
    while (claimed_by[spare] != kUnset) ++spare;
    from[k] = (std::uint32_t)spare;
    claimed_by[spare] = (std::uint32_t)k;
    if (k < np) fresh[k] = 1;
  }
  for (const auto& c : second_copies) fresh[c.first] = 0;
  std::vector<char> placed(m, 0);
  for (std::size_t start = 0; start < m; ++start) {
    if (placed[start]) continue;
    const phys::ContactHistory first = old_hist[start];
    for (std::size_t k = start;;) {
      placed[k] = 1;
      const std::size_t j = from[k];
      if (j == start) {
        old_hist[k] = first;
        break;
      }
      old_hist[k] = old_hist[j];
      k = j;
    }
  }
  old_hist.resize(np);
  for (const auto& c : second_copies) old_hist[c.first] = old_hist[c.second];
  for (std::size_t k = 0; k < np; ++k)
    if (fresh[k]) from_records(k, old_hist[k]);
  out.hist.swap(old_hist);
}

void build_wall_pairs(const BodyStore& bodies, const std::vector<Wall>& walls, double skin,
                      const std::vector<HistoryRecord>& recs, WallPairList& out) {
  out.body.clear();
  out.wall.clear();
  out.hist.clear();
  for (std::size_t i = 0; i < bodies.n_owned; ++i) {
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const phys::ClosestFeature f = walls[w].closest_at_reference(bodies.x_ref[i]);
      if (f.distance >= bodies.radius[i] + skin) continue;
      out.body.push_back((std::int32_t)i);
      out.wall.push_back((std::int32_t)w);
      const HistoryRecord key{wall_contact_key(bodies.gid[i], (int)w), {}};
      auto it = std::lower_bound(recs.begin(), recs.end(), key);
      if (it != recs.end() && it->key == key.key) out.hist.push_back(it->h);
      else out.hist.push_back(phys::ContactHistory{});
    }
  }
}

}  // namespace dem::nbr
