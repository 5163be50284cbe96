#include "dem/neighbor/pair_list.hpp"

#include "dem/neighbor/order_key.hpp"

#include <algorithm>
#include <cmath>

namespace dem::nbr {

void collect_records(const BodyStore& bodies, const PairList& pairs, const WallPairList& wall_pairs,
                     std::vector<HistoryRecord>& out) {
  out.clear();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!pairs.hist[k].active) continue;
    out.push_back({sphere_key(bodies.gid[pairs.a[k]], bodies.gid[pairs.b[k]]), pairs.hist[k]});
  }
  for (std::size_t k = 0; k < wall_pairs.size(); ++k) {
    if (!wall_pairs.hist[k].active) continue;
    out.push_back({wall_contact_key(bodies.gid[wall_pairs.body[k]], wall_pairs.wall[k]), wall_pairs.hist[k]});
  }
}

void collect_contact_keys(const BodyStore& bodies, const PairList& pairs, std::vector<HistoryRecord>& out) {
  out.clear();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const int a = pairs.a[k], b = pairs.b[k];
    const double reach = bodies.radius[a] + bodies.radius[b];
    if ((bodies.x_ref[b] - bodies.x_ref[a]).squaredNorm() < reach * reach)
      out.push_back({sphere_key(bodies.gid[a], bodies.gid[b]), phys::ContactHistory{}});
  }
}

void sort_unique(std::vector<HistoryRecord>& recs) {
  std::sort(recs.begin(), recs.end());
  recs.erase(std::unique(recs.begin(), recs.end(),
                         [](const HistoryRecord& x, const HistoryRecord& y) { return x.key == y.key; }),
             recs.end());
}

namespace {

struct Candidate {
  std::uint64_t k1;  // Morton code of the end that comes first in the canonical order
  std::uint64_t k2;
  GlobalId g1, g2;   // ids of those ends
  std::int32_t a, b; // local indices, a = lower global id (the physics orientation)
};

}  // namespace

void build_pairs(const BodyStore& bodies, double cell, double skin, const std::vector<HistoryRecord>& recs,
                 PairList& out) {
  const std::size_t n = bodies.size();
  out.a.clear();
  out.b.clear();
  out.hist.clear();
  out.meff.clear();
  if (bodies.n_owned == 0 || n < 2) return;
  Vec3 lo = bodies.x_ref[0], hi = bodies.x_ref[0];
  for (std::size_t i = 1; i < n; ++i) {
    lo = lo.cwiseMin(bodies.x_ref[i]);
    hi = hi.cwiseMax(bodies.x_ref[i]);
  }
  // Cells no smaller than the reach, and not many more cells than bodies.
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
  auto cell_of = [&](const Vec3& p, long long c[3]) {
    for (int d = 0; d < 3; ++d) {
      long long k = (long long)std::floor((p[d] - lo[d]) / edge);
      c[d] = k < 0 ? 0 : (k >= nc[d] ? nc[d] - 1 : k);
    }
  };
  const long long ncell = nc[0] * nc[1] * nc[2];
  std::vector<std::int32_t> head(ncell, -1), next(n, -1);
  for (std::size_t i = n; i-- > 0;) {
    long long c[3];
    cell_of(bodies.x_ref[i], c);
    const long long id = (c[2] * nc[1] + c[1]) * nc[0] + c[0];
    next[i] = head[id];
    head[id] = (std::int32_t)i;
  }
  std::vector<Candidate> cand;
  cand.reserve(bodies.n_owned * 8);
  for (std::size_t i = 0; i < bodies.n_owned; ++i) {
    long long c[3];
    cell_of(bodies.x_ref[i], c);
    const Vec3 xi = bodies.x_ref[i];
    const double ri = bodies.radius[i];
    const GlobalId gi = bodies.gid[i];
    for (long long dz = -1; dz <= 1; ++dz) {
      const long long z = c[2] + dz;
      if (z < 0 || z >= nc[2]) continue;
      for (long long dy = -1; dy <= 1; ++dy) {
        const long long y = c[1] + dy;
        if (y < 0 || y >= nc[1]) continue;
        for (long long dx = -1; dx <= 1; ++dx) {
          const long long x = c[0] + dx;
          if (x < 0 || x >= nc[0]) continue;
          for (std::int32_t j = head[(z * nc[1] + y) * nc[0] + x]; j >= 0; j = next[j]) {
            if ((std::size_t)j == i) continue;
            const GlobalId gj = bodies.gid[j];
            // An owned-owned pair is found twice: keep it once (from its lower id).
            if ((std::size_t)j < bodies.n_owned && gj < gi) continue;
            const double reach = ri + bodies.radius[j] + skin;
            if ((bodies.x_ref[j] - xi).squaredNorm() >= reach * reach) continue;
            const std::int32_t lo_idx = gi < gj ? (std::int32_t)i : j, hi_idx = gi < gj ? j : (std::int32_t)i;
            const std::uint64_t ki = bodies.order_key[i], kj = bodies.order_key[j];
            if (key_less(ki, gi, kj, gj)) cand.push_back({ki, kj, gi, gj, lo_idx, hi_idx});
            else cand.push_back({kj, ki, gj, gi, lo_idx, hi_idx});
          }
        }
      }
    }
  }
  // Canonical order: lexicographic in (key of the first end, key of the second end), so every body
  // meets its partners in ascending key order whatever the rank count.
  std::sort(cand.begin(), cand.end(), [](const Candidate& p, const Candidate& q) {
    if (p.k1 != q.k1 || p.g1 != q.g1) return key_less(p.k1, p.g1, q.k1, q.g1);
    return key_less(p.k2, p.g2, q.k2, q.g2);
  });
  out.a.resize(cand.size());
  out.b.resize(cand.size());
  out.hist.assign(cand.size(), phys::ContactHistory{});
  out.meff.resize(cand.size());
  for (std::size_t k = 0; k < cand.size(); ++k) {
    out.a[k] = cand[k].a;
    out.b[k] = cand[k].b;
    out.meff[k] = phys::effective_mass(bodies.mass[cand[k].a], bodies.mass[cand[k].b]);
    const HistoryRecord key{sphere_key(bodies.gid[cand[k].a], bodies.gid[cand[k].b]), {}};
    auto it = std::lower_bound(recs.begin(), recs.end(), key);
    if (it != recs.end() && it->key == key.key) out.hist[k] = it->h;
  }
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
