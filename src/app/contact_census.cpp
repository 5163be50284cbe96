#include "dem/app/contact_census.hpp"

#include "dem/util/error.hpp"

#include "dem/physics/bond_law.hpp"

#include <algorithm>
#include <cmath>

namespace dem {

namespace {

/// One contact or bond entry of a pair: its force on B, summed per pair below.
struct PairForce {
  std::int32_t a, b;  ///< local rows (sphere pairs) or row and wall index (sphere-wall)
  Vec3 force;
  bool operator<(const PairForce& o) const { return a != o.a ? a < o.a : b < o.b; }
};

Vec3 contact_force(const phys::ContactHistory& h) {
  return h.fn * Vec3(h.normal_old[0], h.normal_old[1], h.normal_old[2]) + Vec3(h.shear[0], h.shear[1], h.shear[2]);
}

/// Sorts `e` and visits each pair once with its summed force.
template <class Visit> void for_each_pair(std::vector<PairForce>& e, Visit&& visit) {
  std::sort(e.begin(), e.end());
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    Vec3 f = Vec3::Zero();
    for (; j < e.size() && e[j].a == e[i].a && e[j].b == e[i].b; ++j) f += e[j].force;
    visit(e[i].a, e[i].b, f);
    i = j;
  }
}

}  // namespace

ContactCensus census_contacts(const BodyStore& rows, const std::int32_t* body_of_row, const nbr::PairList& pairs,
                              const nbr::WallPairList& wall_pairs, const nbr::BondLists& bonds, int sleeper) {
  ContactCensus c;
  const auto owned = [&rows](std::int32_t k) { return (std::size_t)k < rows.n_owned; };
  const auto body = [body_of_row](std::int32_t k) { return body_of_row ? body_of_row[k] : k; };
  std::vector<PairForce> e;
  for (std::size_t k = 0; k < pairs.size(); ++k)
    if (owned(pairs.a[k]) && pairs.hist[k].active && body(pairs.a[k]) != body(pairs.b[k]))
      e.push_back({pairs.a[k], pairs.b[k], contact_force(pairs.hist[k])});
  const nbr::BondList& bp = bonds.pairs;
  for (std::size_t k = 0; k < bp.size(); ++k)
    if (owned(bp.a[k]) && !bp.broken(k)) e.push_back({bp.a[k], bp.b[k], phys::bond_load(bp.bond(k)).force_on_b});
  std::vector<std::pair<std::int32_t, std::int32_t>> stones;
  for_each_pair(e, [&](std::int32_t a, std::int32_t b, const Vec3& f) {
    ++c.ballast_ballast;
    c.max_force_ballast_ballast = std::max(c.max_force_ballast_ballast, f.norm());
    stones.emplace_back(body(a), body(b));
  });
  std::sort(stones.begin(), stones.end());
  c.stone_pairs = (long long)(std::unique(stones.begin(), stones.end()) - stones.begin());

  e.clear();
  for (std::size_t k = 0; k < wall_pairs.size(); ++k) {
    if (!wall_pairs.hist[k].active) continue;
    if (wall_pairs.wall[k] != sleeper) ++c.box_wall;
    else e.push_back({wall_pairs.body[k], sleeper, contact_force(wall_pairs.hist[k])});
  }
  const nbr::BondList& bw = bonds.walls;  // owned rows only; a BS-N group's sub-bonds sum onto its row
  for (std::size_t k = 0; k < bw.size(); ++k)
    if (bw.b[k] == sleeper && !bw.broken(k)) e.push_back({bw.a[k], sleeper, phys::bond_load(bw.bond(k)).force_on_b});
  for_each_pair(e, [&](std::int32_t, std::int32_t, const Vec3& f) {
    ++c.sleeper_ballast;
    c.max_force_sleeper_ballast = std::max(c.max_force_sleeper_ballast, f.norm());
  });
  return c;
}

PetscErrorCode reduce_contact_census(MPI_Comm comm, const ContactCensus& mine, ContactCensus& all) {
  PetscFunctionBeginUser;
  long long n[4] = {mine.ballast_ballast, mine.stone_pairs, mine.sleeper_ballast, mine.box_wall}, ng[4];
  double f[2] = {mine.max_force_ballast_ballast, mine.max_force_sleeper_ballast}, fg[2];
  PetscCallMPI(MPI_Allreduce(n, ng, 4, MPI_LONG_LONG, MPI_SUM, comm));
  PetscCallMPI(MPI_Allreduce(f, fg, 2, MPI_DOUBLE, MPI_MAX, comm));
  all.ballast_ballast = ng[0];
  all.stone_pairs = ng[1];
  all.sleeper_ballast = ng[2];
  all.box_wall = ng[3];
  all.max_force_ballast_ballast = fg[0];
  all.max_force_sleeper_ballast = fg[1];
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
