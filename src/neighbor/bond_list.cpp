#include "dem/neighbor/bond_list.hpp"

#include "dem/neighbor/order_key.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace dem::nbr {

void BondList::resize(std::size_t n) {
  a.resize(n);
  b.resize(n);
  face.resize(n);
  sub.resize(n);
  meff.resize(n);
  image.resize(n);
  cold_.resize(n);
  flags_.resize(n);
  hot_.resize((n + kBlock - 1) / kBlock);
}

void BondList::pad_last_block() {
  const int used = (int)(size() % kBlock);
  if (used != 0) phys::lanes::pad_from_first(hot_.back(), used);
}

void collect_bond_records(const BodyStore& bodies, const BondLists& lists, std::vector<BondRecord>& out) {
  out.clear();
  const BondList& p = lists.pairs;
  for (std::size_t k = 0; k < p.size(); ++k)
    if (!p.broken(k)) out.push_back({bond_key(bodies.gid[p.a[k]], bodies.gid[p.b[k]], p.sub[k]), p.bond(k)});
  const BondList& w = lists.walls;
  for (std::size_t k = 0; k < w.size(); ++k)
    if (!w.broken(k)) out.push_back({wall_bond_key(bodies.gid[w.a[k]], w.b[k], w.face[k], w.sub[k]), w.bond(k)});
}

void sort_unique(std::vector<BondRecord>& recs) {
  std::sort(recs.begin(), recs.end());
  recs.erase(std::unique(recs.begin(), recs.end(), [](const BondRecord& x, const BondRecord& y) { return x.key == y.key; }),
             recs.end());
}

namespace {

struct Entry {
  std::uint64_t k1, k2;  // canonical keys of the ends (wall bonds: the body's, then the wall index)
  GlobalId g1, g2;
  std::int32_t a, b, face;
  std::uint16_t sub;
  std::size_t rec;
};

bool entry_less(const Entry& p, const Entry& q) {
  if (p.k1 != q.k1 || p.g1 != q.g1) return key_less(p.k1, p.g1, q.k1, q.g1);
  if (p.k2 != q.k2 || p.g2 != q.g2) return key_less(p.k2, p.g2, q.k2, q.g2);
  if (p.face != q.face) return p.face < q.face;
  return p.sub < q.sub;
}

}  // namespace

bool build_bond_lists(const BodyStore& bodies, const std::vector<double>& wall_mass, const std::vector<BondRecord>& recs,
                      BondLists& out, GlobalId& orphan_body, GlobalId& orphan_partner, const Periodicity* periodic) {
  out.pairs.clear();
  out.walls.clear();
  if (recs.empty()) return true;
  // Rows by id: an owned body first, then its copies (ghosts and images).
  std::unordered_multimap<GlobalId, std::int32_t> local;
  local.reserve(bodies.size() * 2);
  for (std::size_t i = 0; i < bodies.size(); ++i) local.emplace(bodies.gid[i], (std::int32_t)i);
  const auto at = [&](std::size_t i) { return seen_from_a(periodic, bodies.image[i], bodies.x[i]); };
  const auto owned_row = [&](GlobalId g) {
    auto range = local.equal_range(g);
    for (auto it = range.first; it != range.second; ++it)
      if ((std::size_t)it->second < bodies.n_owned) return it->second;
    return (std::int32_t)-1;
  };
  // The copy of body g nearest to row `from` (other than `from` itself), or -1.
  const auto nearest = [&](GlobalId g, std::int32_t from) {
    std::int32_t best = -1;
    double d2 = INFINITY;
    const Vec3 xf = at((std::size_t)from);
    auto range = local.equal_range(g);
    for (auto it = range.first; it != range.second; ++it) {
      if (it->second == from) continue;
      const double e = (at((std::size_t)it->second) - xf).squaredNorm();
      if (e < d2 || (e == d2 && it->second < best)) { d2 = e; best = it->second; }
    }
    return best;
  };
  std::vector<Entry> pairs, walls;
  const auto add_pair = [&](const BondRecord& rec, std::int32_t ia, std::int32_t ib, std::size_t r) {
    const std::uint64_t ka = bodies.order_key[ia], kb = bodies.order_key[ib];
    if (key_less(ka, rec.key.lo, kb, rec.key.hi))
      pairs.push_back({ka, kb, rec.key.lo, rec.key.hi, ia, ib, 0, rec.key.sub, r});
    else
      pairs.push_back({kb, ka, rec.key.hi, rec.key.lo, ia, ib, 0, rec.key.sub, r});
  };
  for (std::size_t r = 0; r < recs.size(); ++r) {
    const BondRecord& rec = recs[r];
    if (rec.s.broken()) continue;
    const std::int32_t oa = owned_row(rec.key.lo);
    if (rec.key.kind == ContactKind::BondSphereWall) {
      if (oa < 0) continue;
      const int wall = (int)(-rec.key.hi - 1);
      walls.push_back({bodies.order_key[oa], (std::uint64_t)wall, rec.key.lo, rec.key.hi, oa, wall, rec.key.part_hi, rec.key.sub, r});
      continue;
    }
    const std::int32_t ob = owned_row(rec.key.hi);
    if (oa < 0 && ob < 0) continue;  // not ours (a copy that came along with a migrating body)
    // From each owned end, the nearest copy of its partner: the two owned rows themselves when
    // they are the nearest copies of each other (one entry), otherwise an entry per owned end.
    const std::int32_t pb = oa >= 0 ? nearest(rec.key.hi, oa) : -1;
    const std::int32_t pa = ob >= 0 ? nearest(rec.key.lo, ob) : -1;
    if ((oa >= 0 && pb < 0) || (ob >= 0 && pa < 0)) {
      orphan_body = oa >= 0 && pb < 0 ? rec.key.lo : rec.key.hi;
      orphan_partner = oa >= 0 && pb < 0 ? rec.key.hi : rec.key.lo;
      return false;
    }
    if (oa >= 0 && ob >= 0 && pb == ob) {
      add_pair(rec, oa, ob, r);
      continue;
    }
    if (oa >= 0) add_pair(rec, oa, pb, r);
    if (ob >= 0) add_pair(rec, pa, ob, r);
  }
  // Canonical order (as pairs): every body meets its bonds in ascending partner key.
  std::sort(pairs.begin(), pairs.end(), entry_less);
  std::sort(walls.begin(), walls.end(), entry_less);
  const double inf = std::numeric_limits<double>::infinity();
  auto fill = [&](const std::vector<Entry>& es, BondList& l, bool wall) {
    const std::size_t n = es.size();
    l.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const Entry& e = es[k];
      l.a[k] = e.a;
      l.b[k] = e.b;
      l.face[k] = e.face;
      l.sub[k] = e.sub;
      const double mb = wall ? (wall_mass[e.b] > 0.0 ? wall_mass[e.b] : inf) : bodies.mass[e.b];
      l.meff[k] = phys::effective_mass(bodies.mass[e.a], mb);
      l.set_bond(k, recs[e.rec].s);
      l.image[k] = wall ? 0 : (std::int8_t)(bodies.image[e.b] - bodies.image[e.a]);
    }
    l.pad_last_block();
  };
  fill(pairs, out.pairs, false);
  fill(walls, out.walls, true);
  return true;
}

}  // namespace dem::nbr
