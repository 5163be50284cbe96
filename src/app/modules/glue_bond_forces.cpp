/*
 * The bond loop: sphere-sphere bonds a block of eight at a time in SIMD lanes, then the
 * sphere-face bonds of the sleeper, with the carried pair dashpot and breakage.
 */
#include "dem/app/modules/glue_bonds.hpp"

#include "dem/core/prefetch.hpp"
#include "dem/physics/bond_batch.hpp"
#include "dem/util/log_events.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

namespace dem {

template <bool kTrack>
void GlueBonds::bond_forces(double* inc, std::vector<FixedVec3>& wf, std::vector<FixedVec3>& wt) {
  BodyStore& S = scene_.rows();
  const Vec3* __restrict c = scene_.centroids();
  const phys::ContactLaw law = scene_.opt.contact;
  const phys::BondStrength strength = scene_.opt.bond.strength;
  const bool breakable = strength.breakable();
  const std::size_t no = S.n_owned;
  const double dt = scene_.dt;
  // Restrict: bond states, body fields and sums never alias, so the compiler may keep values in
  // registers across the stores.
  const Vec3* __restrict x = S.x.data();
  const Vec3* __restrict v = S.v.data();
  const Vec3* __restrict w = S.w.data();
  const Quat* __restrict q = S.q.data();
  const double* __restrict r = S.radius.data();
  Vec3* __restrict f = S.force.data();
  Vec3* __restrict t = S.torque.data();
  double dash = 0.0, brk = 0.0;
  long long broken = 0;
  // The pair dashpot stays on while bonded (spec A14). While the spheres touch the pair loop applies
  // it; otherwise the entry that carries it (the centre of a BS-N group) does, here. Its energy is
  // booked as in the contact law (half with this step's velocity, half with the next one's).
  // A flag (kBondDashpotPending) says whether damp_force holds a force whose second half is unbooked.
  auto dashpot = [&](phys::BondState& s, const Vec3& n, const Vec3& v_rel, double mc, bool touching, Vec3& force) {
    double booked = 0.0;
    if (touching || s.broken() || !(s.flags & phys::kBondCarriesDashpot)) {
      if (kTrack && (s.flags & phys::kBondDashpotPending)) {
        const Vec3 fd_old(s.damp_force[0], s.damp_force[1], s.damp_force[2]);
        booked = -0.5 * dt * fd_old.dot(v_rel);
        s.damp_force[0] = s.damp_force[1] = s.damp_force[2] = 0.0;
        s.dashpot_energy += booked;
        s.flags &= ~phys::kBondDashpotPending;
      }
      return booked;
    }
    const Vec3 fd_old(s.damp_force[0], s.damp_force[1], s.damp_force[2]);
    double cn, cs;
    phys::dashpot_coefficients(law.dashpot, law, mc, cn, cs);
    const double vn = v_rel.dot(n);
    const Vec3 vt = v_rel - vn * n;
    const Vec3 fd = -cn * vn * n - cs * vt;
    force += fd;
    if (kTrack) {
      booked = 0.5 * dt * ((cn * vn * vn + cs * vt.squaredNorm()) - fd_old.dot(v_rel));
      for (int d = 0; d < 3; ++d) s.damp_force[d] = fd[d];
      s.dashpot_energy += booked;
      s.flags |= phys::kBondDashpotPending;
    }
    return booked;
  };
  // A bond that fails at this step applies no force now. Its strain energy before the step's
  // increment was paid for in full; the increment only half (the force that would have paid the
  // other half is never applied): book the mean of the two, which keeps the balance second order.
  auto maybe_break = [&](phys::BondState& s, phys::BondLoad& load, double e_before) {
    if (!breakable || phys::bond_failure(s, strength) == phys::BondFailure::None) return 0.0;
    load.force_on_b = load.moment_on_b = Vec3::Zero();
    return 0.5 * (e_before + phys::break_bond(s));
  };

  // Sphere-sphere bonds, a block of kBondLanes consecutive bonds at a time (physics/bond_batch.hpp):
  // gather the ends into lanes, advance the block's hot state in place in SIMD registers, then
  // scatter in bond order, so every body sums its contributions in the same order as one bond at a
  // time would. A block with a broken bond advances a copy of its active lanes instead (a broken
  // bond's state must stay as break_bond left it).
  nbr::BondList& bp = bonds_.pairs;
  std::uint32_t* __restrict flags = bp.flags();
  const phys::BondState* __restrict records = bp.records();  // read only to test a breakable bond
  phys::BondHotLanes* __restrict blocks = bp.hot_blocks();
  const std::int32_t* __restrict ia = bp.a.data();
  const std::int32_t* __restrict ib = bp.b.data();
  const double* __restrict meff = bp.meff.data();
  const std::int8_t* __restrict img = bp.image.data();
  const std::size_t nb = bp.size();
  const bool centroids_are_centres = !scene_.clumps();  // a sphere body's centroid is its centre: not gathered
  constexpr int kLanes = phys::kBondLanes;
  constexpr std::size_t kPrefetchBodies = 16, kPrefetchBlocks = 3;  // bonds, blocks ahead
  phys::BondLanes L{};  // zeroed once: rows never gathered (a sphere's centroid) are copied by the padding
  phys::BondHotLanes compact{};  // the active lanes of a block with a broken bond
  std::size_t lane_bond[kLanes];
  double lane_energy_before[kLanes] = {};
  // Bond k, whole, from its record and lane l of the state st it is being advanced in.
  auto whole_bond = [&](std::size_t k, const phys::BondHotLanes& st, int l) {
    phys::BondState s = records[k];
    st.store_advanced(l, s);
    s.flags = flags[k];
    return s;
  };
  auto gather = [&](int l, std::size_t k, const phys::BondHotLanes& st) __attribute__((always_inline)) {
    const int a = ia[k], b = ib[k];
    // Across a periodic face end b is its image (core/periodic.hpp): the same bits on every rank.
    Vec3 xb = x[b], cb = c[b];
    apply_image(scene_.grid.periodic, img[k], xb, cb);
    for (int d = 0; d < 3; ++d) {
      L.xa[d][l] = x[a][d];
      L.xb[d][l] = xb[d];
      if (!centroids_are_centres) {
        L.ca[d][l] = c[a][d];
        L.cb[d][l] = cb[d];
      }
      L.va[d][l] = v[a][d];
      L.vb[d][l] = v[b][d];
      L.wa[d][l] = w[a][d];
      L.wb[d][l] = w[b][d];
    }
    L.ra[l] = r[a];
    L.rb[l] = r[b];
    L.meff[l] = meff[k];
    L.carries[l] = (flags[k] & phys::kBondCarriesDashpot) ? 1.0 : 0.0;
    if (breakable) lane_energy_before[l] = phys::bond_strain_energy(whole_bond(k, st, l));
  };
  auto scatter = [&](int l, phys::BondHotLanes& st) __attribute__((always_inline)) {
    const std::size_t k = lane_bond[l];
    const int a = ia[k], b = ib[k];
    Vec3 F(L.force[0][l], L.force[1][l], L.force[2][l]);
    Vec3 ta(L.torque_a[0][l], L.torque_a[1][l], L.torque_a[2][l]);
    Vec3 tb(L.torque_b[0][l], L.torque_b[1][l], L.torque_b[2][l]);
    double released = 0.0;
    // A bond that fails at this step applies no force now, its carried dashpot included (see
    // maybe_break).
    if (breakable) {
      phys::BondState s = whole_bond(k, st, l);
      if (phys::bond_failure(s, strength) != phys::BondFailure::None) {
        released = 0.5 * (lane_energy_before[l] + phys::break_bond(s));
        st.load_advanced(l, s);
        flags[k] = s.flags;
        F = ta = tb = Vec3::Zero();
      }
    }
    std::uint32_t& fl = flags[k];
    const bool is_broken = (fl & phys::kBondBroken) != 0;
    double booked = 0.0;
    if (kTrack) {
      const Vec3 v_rel(L.v_rel[0][l], L.v_rel[1][l], L.v_rel[2][l]);
      if (!is_broken && L.carries[l] != 0.0 && L.touching[l] == 0.0) {
        const Vec3 fd_old(st.damp_force[0][l], st.damp_force[1][l], st.damp_force[2][l]);
        booked = 0.5 * dt * (L.damp_power[l] - fd_old.dot(v_rel));
        for (int d = 0; d < 3; ++d) st.damp_force[d][l] = L.damp[d][l];
        st.dashpot_energy[l] += booked;
        fl |= phys::kBondDashpotPending;
      } else if (fl & phys::kBondDashpotPending) {
        const Vec3 fd_old(st.damp_force[0][l], st.damp_force[1][l], st.damp_force[2][l]);
        booked = -0.5 * dt * fd_old.dot(v_rel);
        st.damp_force[0][l] = st.damp_force[1][l] = st.damp_force[2][l] = 0.0;
        st.dashpot_energy[l] += booked;
        fl &= ~phys::kBondDashpotPending;
      }
    }
    f[b] += F;
    f[a] -= F;
    t[a] -= ta;
    t[b] += tb;
    if ((std::size_t)a < no) {
      if (kTrack) {
        dash += booked;
        brk += released;
      }
      broken += is_broken;
    }
  };
  for (std::size_t k0 = 0; k0 < nb; k0 += kLanes) {
    phys::BondHotLanes& block = blocks[k0 / kLanes];
    const std::size_t k1 = std::min(nb, k0 + kLanes);
    if (k0 / kLanes + kPrefetchBlocks < bp.blocks()) {  // several streams at once: ask for the states ahead
      const char* p = (const char*)&blocks[k0 / kLanes + kPrefetchBlocks];
      for (std::size_t line = 0; line < sizeof(phys::BondHotLanes); line += 64) __builtin_prefetch(p + line, 1);
    }
    int lanes = 0;
    for (std::size_t k = k0; k < k1; ++k) {
      // End b's rows are scattered: ask for them ahead (the blocks and flags stream in order).
      if (k + kPrefetchBodies < nb) {
        prefetch_body_rows(x, v, w, f, t, (std::size_t)ib[k + kPrefetchBodies]);
      }
      if (!(flags[k] & phys::kBondBroken)) lane_bond[lanes++] = k;
    }
    if (lanes == 0) continue;
    const bool in_place = lanes == (int)(k1 - k0);  // no broken bond in the block
    phys::BondHotLanes& st = in_place ? block : compact;
    if (!in_place) {
      for (int l = 0; l < lanes; ++l) phys::lanes::copy_lane(compact, l, block, (int)(lane_bond[l] - k0));
      phys::lanes::pad_from_first(compact, lanes);
    }
    for (int l = 0; l < lanes; ++l) gather(l, lane_bond[l], st);
    phys::lanes::pad_from_first(L, lanes);
    phys::step_bond_lanes(L, st, dt, law, centroids_are_centres);
    for (int l = 0; l < lanes; ++l) scatter(l, st);
    if (!in_place)
      for (int l = 0; l < lanes; ++l) phys::lanes::copy_lane(block, (int)(lane_bond[l] - k0), compact, l);
  }

  nbr::BondList& bw = bonds_.walls;
  std::optional<ScopedEvent> wall_event;  // DEMBondWall, only where there are wall bonds
  if (bw.size() > 0) wall_event.emplace(log_events().bond_walls);
  // The sub-bonds of a BS-N group are consecutive entries with one sphere and one wall: they share
  // its closest feature, found once per group.
  phys::ClosestFeature cf{};
  int cf_body = -1, cf_wall = -1;
  SleeperFaceEnergy* const sleeper_faces = scene_.sleeper_faces;
  const int sleeper = kTrack && sleeper_faces ? sleeper_faces->wall() : -1;  // its bonds' dashpot energy is binned by face too
  for (std::size_t k = 0; k < bw.size(); ++k) {
    if (bw.broken(k)) continue;
    phys::BondState s = bw.bond(k);  // advanced whole here (wall bonds are few), stored back below
    const int i = bw.a[k];
    const Wall& wall = scene_.walls[bw.b[k]];
    if (i != cf_body || bw.b[k] != cf_wall) {
      cf = wall.closest(x[i]);
      cf_body = i;
      cf_wall = bw.b[k];
    }
    const Vec3& n = cf.normal;
    const Vec3 xc = x[i] + (r[i] + 0.5 * (cf.distance - r[i])) * n;
    // A sub-bond's offset is fixed in the stone's frame and kept in the contact plane.
    Vec3 off = q[i] * Vec3(s.offset_body[0], s.offset_body[1], s.offset_body[2]);
    off -= off.dot(n) * n;
    const Vec3 xk = xc + off;
    const Vec3 arm_a = xk - c[i], arm_b = xk - wall.x;
    const Vec3 v_rel = (wall.v + wall.w.cross(arm_b)) - (v[i] + w[i].cross(arm_a));
    const phys::FrameRotation rot(Vec3(s.normal_old[0], s.normal_old[1], s.normal_old[2]), n,
                                  (0.5 * dt * (w[i] + wall.w).dot(n)) * n);
    const double e_before = breakable ? phys::bond_strain_energy(s) : 0.0;
    phys::BondLoad load = phys::update_bond(s, rot, n, v_rel * dt, (wall.w - w[i]) * dt);
    const double released = maybe_break(s, load, e_before);
    const double booked = dashpot(s, n, v_rel, bw.meff[k], cf.distance < r[i], load.force_on_b);
    if (bw.b[k] == sleeper) sleeper_faces->add(wall, bw.face[k], xk, 0.0, booked);
    const Vec3& F = load.force_on_b;
    f[i] -= F;
    t[i] -= arm_a.cross(F) + load.moment_on_b;
    wf[bw.b[k]].add(F);
    wt[bw.b[k]].add(arm_b.cross(F) + load.moment_on_b);
    if (kTrack) {
      dash += booked;
      brk += released;
    }
    broken += s.broken();
    bw.set_bond(k, s);
  }
  inc[1] += dash;
  inc[3] += brk;
  broken_local_ += broken;
}

// add_row_forces (glue_bonds.cpp) calls both.
template void GlueBonds::bond_forces<true>(double*, std::vector<FixedVec3>&, std::vector<FixedVec3>&);
template void GlueBonds::bond_forces<false>(double*, std::vector<FixedVec3>&, std::vector<FixedVec3>&);

}  // namespace dem
