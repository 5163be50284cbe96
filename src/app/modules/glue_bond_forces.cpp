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
#include <cstddef>
#include <optional>

namespace dem {

namespace {
/// Breakage of bond k of a list (its records and flags) in lane l of the state st it is advanced in,
/// once the lanes' test (failing_lanes) has picked it: the bond's own test decides. A bond that fails
/// applies no force at this step, its carried dashpot included; `released` takes the strain energy
/// booked (the mean of before and after the step's increment, GlueBonds::bond_forces). Returns
/// whether it broke.
bool break_if_failing(const phys::BondState* rec, std::uint32_t* fl, std::size_t k, phys::BondHotLanes& st, int l,
                      const phys::BondStrength& strength, double energy_before, double& released) {
  phys::BondState s = rec[k];
  st.store_advanced(l, s);
  s.flags = fl[k];
  if (phys::bond_failure(s, strength) == phys::BondFailure::None) return false;
  released = 0.5 * (energy_before + phys::break_bond(s));
  st.load_advanced(l, s);
  fl[k] = s.flags;
  return true;
}
}  // namespace

template <bool kTrack>
void GlueBonds::bond_forces(double* inc, std::vector<FixedVec3>& wf, std::vector<FixedVec3>& wt) {
  BodyStore& S = scene_.rows();
  // A row's centroid, velocity, spin and orientation: at its body's index (Scene::row_bodies).
  const BodyStore& B = scene_.bodies;
  const std::int32_t* __restrict rb = scene_.row_bodies();
  const Vec3* __restrict c = B.x.data();
  const phys::ContactLaw law = scene_.opt.contact;
  const phys::BondStrength strength = scene_.opt.bond.strength;
  const bool breakable = strength.breakable();
  const std::size_t no = S.n_owned;
  const double dt = scene_.dt;
  // Restrict: bond states, body fields and sums never alias, so the compiler may keep values in
  // registers across the stores.
  const Vec3* __restrict x = S.x.data();
  const Vec3* __restrict v = B.v.data();
  const Vec3* __restrict w = B.w.data();
  const Quat* __restrict q = B.q.data();
  const double* __restrict r = S.radius.data();
  Vec3* __restrict f = S.force.data();
  Vec3* __restrict t = S.torque.data();
  double dash = 0.0, brk = 0.0;
  long long broken = 0;
  // The pair dashpot stays on while bonded (spec A14). While the spheres touch the pair loop applies
  // it; otherwise the entry that carries it (the centre of a BS-N group) does, here. Its energy is
  // booked as in the contact law (half with this step's velocity, half with the next one's).
  // A flag (kBondDashpotPending) says whether damp_force holds a force whose second half is unbooked.
  // Booking of lane l's carried dashpot (energy tracking on): the force `fd` it applied at this step
  // with power `power` (cn vn^2 + cs |vt|^2), or, where none applied, the pending second half of the
  // last one. Returns the energy booked.
  auto book_dashpot = [&](phys::BondHotLanes& st, int l, std::uint32_t& fl, bool applied, const Vec3& fd, double power,
                          const Vec3& v_rel) {
    const Vec3 fd_old(st.damp_force[0][l], st.damp_force[1][l], st.damp_force[2][l]);
    double booked;
    if (applied) {
      booked = 0.5 * dt * (power - fd_old.dot(v_rel));
      for (int d = 0; d < 3; ++d) st.damp_force[d][l] = fd[d];
      fl |= phys::kBondDashpotPending;
    } else if (fl & phys::kBondDashpotPending) {
      booked = -0.5 * dt * fd_old.dot(v_rel);
      st.damp_force[0][l] = st.damp_force[1][l] = st.damp_force[2][l] = 0.0;
      fl &= ~phys::kBondDashpotPending;
    } else {
      return 0.0;
    }
    st.dashpot_energy[l] += booked;
    return booked;
  };
  // A bond that fails at this step applies no force now ("breakage" in both scatters). Its strain
  // energy before the step's increment was paid for in full; the increment only half (the force
  // that would have paid the other half is never applied): book the mean of the two, which keeps
  // the balance second order.

  // Sphere-sphere bonds, a block of kBondLanes consecutive bonds at a time (physics/bond_batch.hpp,
  // advance_in_blocks below): gather the ends into lanes, advance the block's hot state in place in
  // SIMD registers, then scatter in bond order, so every body sums its contributions in the same
  // order as one bond at a time would.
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
  // The rows of a hot block the loop reads: without breakage, not the section's.
  const std::size_t block_bytes = breakable ? sizeof(phys::BondHotLanes) : offsetof(phys::BondHotLanes, area);
  phys::BondLanes L{};  // zeroed once: rows never gathered (a sphere's centroid) are copied by the padding
  phys::BondHotLanes compact{};  // the active lanes of a block with a broken bond
  std::size_t lane_bond[kLanes];
  double lane_energy_before[kLanes] = {};
  // Breakage in lanes: the strain energy before the step (booked half if the bond fails now) and
  // which lanes fail after it, on the hot state, so that an intact bond's record is never read
  // (measured: docs/benchmarks.md); a failing lane then takes the scalar test and break_bond.
  const double tan_phi = std::tan(strength.friction_angle);
  bool lane_fails[kLanes] = {};
  // Advance `list` a block of kBondLanes consecutive bonds at a time: `ahead(k0, k1)` (prefetches),
  // gather(l, k) of each unbroken bond k into lane l, `kernel(state, lanes)` (pad and step the
  // lanes), then scatter(l, state) in bond order. A block with a broken bond advances a compact copy
  // of its unbroken lanes instead (a broken bond's state must stay as break_bond left it).
  auto advance_in_blocks = [&](nbr::BondList& list, auto&& ahead, auto&& gather_lane, auto&& kernel, auto&& scatter_lane)
      __attribute__((always_inline)) {
    const std::uint32_t* list_flags = list.flags();
    phys::BondHotLanes* list_blocks = list.hot_blocks();
    const std::size_t n = list.size();
    for (std::size_t k0 = 0; k0 < n; k0 += kLanes) {
      phys::BondHotLanes& block = list_blocks[k0 / kLanes];
      const std::size_t k1 = std::min(n, k0 + kLanes);
      ahead(k0, k1);
      int lanes = 0;
      for (std::size_t k = k0; k < k1; ++k)
        if (!(list_flags[k] & phys::kBondBroken)) lane_bond[lanes++] = k;
      if (lanes == 0) continue;
      const bool in_place = lanes == (int)(k1 - k0);  // no broken bond in the block
      phys::BondHotLanes& st = in_place ? block : compact;
      if (!in_place) {
        for (int l = 0; l < lanes; ++l) phys::lanes::copy_lane(compact, l, block, (int)(lane_bond[l] - k0));
        phys::lanes::pad_from_first(compact, lanes);
      }
      for (int l = 0; l < lanes; ++l) gather_lane(l, lane_bond[l]);
      if (breakable) phys::lanes::store(lane_energy_before, phys::strain_energy_lanes(st));
      kernel(st, lanes);
      if (breakable) {
        const auto fails = phys::failing_lanes(st, strength, tan_phi);
        for (int l = 0; l < lanes; ++l) lane_fails[l] = fails[l] != 0;
      }
      for (int l = 0; l < lanes; ++l) scatter_lane(l, st);
      if (!in_place)
        for (int l = 0; l < lanes; ++l) phys::lanes::copy_lane(block, (int)(lane_bond[l] - k0), compact, l);
    }
  };
  auto gather = [&](int l, std::size_t k) __attribute__((always_inline)) {
    const int a = ia[k], b = ib[k];
    const int ba = body_of_row(rb, a), bb = body_of_row(rb, b);  // their bodies
    // Across a periodic face end b is its image (core/periodic.hpp): the same bits on every rank.
    Vec3 xb = x[b], cb = c[bb];
    apply_image(scene_.grid.periodic, img[k], xb, cb);
    for (int d = 0; d < 3; ++d) {
      L.xa[d][l] = x[a][d];
      L.xb[d][l] = xb[d];
      if (!centroids_are_centres) {
        L.ca[d][l] = c[ba][d];
        L.cb[d][l] = cb[d];
      }
      L.va[d][l] = v[ba][d];
      L.vb[d][l] = v[bb][d];
      L.wa[d][l] = w[ba][d];
      L.wb[d][l] = w[bb][d];
    }
    L.ra[l] = r[a];
    L.rb[l] = r[b];
    L.meff[l] = meff[k];
    L.carries[l] = (flags[k] & phys::kBondCarriesDashpot) ? 1.0 : 0.0;
  };
  auto scatter = [&](int l, phys::BondHotLanes& st) __attribute__((always_inline)) {
    const std::size_t k = lane_bond[l];
    const int a = ia[k], b = ib[k];
    Vec3 F(L.force[0][l], L.force[1][l], L.force[2][l]);
    Vec3 ta(L.torque_a[0][l], L.torque_a[1][l], L.torque_a[2][l]);
    Vec3 tb(L.torque_b[0][l], L.torque_b[1][l], L.torque_b[2][l]);
    double released = 0.0;
    if (breakable && lane_fails[l] && break_if_failing(records, flags, k, st, l, strength, lane_energy_before[l], released))
      F = ta = tb = Vec3::Zero();
    std::uint32_t& fl = flags[k];
    const bool is_broken = (fl & phys::kBondBroken) != 0;
    double booked = 0.0;
    if (kTrack) {
      booked = book_dashpot(st, l, fl, !is_broken && L.carries[l] != 0.0 && L.touching[l] == 0.0,
                            Vec3(L.damp[0][l], L.damp[1][l], L.damp[2][l]), L.damp_power[l],
                            Vec3(L.v_rel[0][l], L.v_rel[1][l], L.v_rel[2][l]));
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
  advance_in_blocks(
      bp,
      [&](std::size_t k0, std::size_t k1) __attribute__((always_inline)) {
        if (k0 / kLanes + kPrefetchBlocks < bp.blocks()) {  // several streams at once: ask for the states ahead
          const char* p = (const char*)&blocks[k0 / kLanes + kPrefetchBlocks];
          for (std::size_t line = 0; line < block_bytes; line += 64) __builtin_prefetch(p + line, 1);
        }
        // End b's rows are scattered: ask for them ahead (the blocks and flags stream in order).
        for (std::size_t k = k0; k < k1; ++k)
          if (k + kPrefetchBodies < nb) prefetch_body_rows(x, f, t, ib[k + kPrefetchBodies], v, w, rb);
      },
      gather,
      [&](phys::BondHotLanes& st, int lanes) __attribute__((always_inline)) {
        phys::lanes::pad_from_first(L, lanes);
        phys::step_bond_lanes(L, st, dt, law, centroids_are_centres);
      },
      scatter);

  // Wall bonds (the sleeper's BS-C bonds and BS-N sub-bonds), through advance_in_blocks as
  // above: the geometry at each bond point in scalars, the bond and its carried dashpot in lanes
  // (physics/bond_batch.hpp step_wall_bond_lanes), then, in bond order, breakage, the dashpot's
  // booking and the sums. Measured on the full box: 82 ns per sub-bond one at a time through a
  // whole-state copy in and out, 63 ns this way, 49 ns with only the dashpot-carrying entries
  // binned on the sleeper faces (docs/benchmarks.md).
  nbr::BondList& bw = bonds_.walls;
  std::optional<ScopedEvent> wall_event;  // DEMBondWall, only where there are wall bonds
  if (bw.size() > 0) wall_event.emplace(log_events().bond_walls);
  std::uint32_t* __restrict wflags = bw.flags();
  const phys::BondState* __restrict wrecords = bw.records();
  phys::WallBondLanes W{};
  Vec3 lane_xk[kLanes], lane_arm_a[kLanes], lane_arm_b[kLanes];
  bool lane_applies[kLanes] = {};
  // The sub-bonds of a BS-N group are consecutive entries with one sphere and one wall: they share
  // its closest feature, found once per group.
  phys::ClosestFeature cf{};
  int cf_body = -1, cf_wall = -1;
  auto gather_wall = [&](int l, std::size_t k) {
    const int i = bw.a[k];
    const int bi = body_of_row(rb, i);  // its body
    const Wall& wall = scene_.walls[bw.b[k]];
    if (i != cf_body || bw.b[k] != cf_wall) {
      cf = wall.closest(x[i]);
      cf_body = i;
      cf_wall = bw.b[k];
    }
    const Vec3& n = cf.normal;
    const Vec3 xc = x[i] + (r[i] + 0.5 * (cf.distance - r[i])) * n;
    // A sub-bond's offset is fixed in the stone's frame and kept in the contact plane.
    const phys::BondState& rec = wrecords[k];
    Vec3 off = q[bi] * Vec3(rec.offset_body[0], rec.offset_body[1], rec.offset_body[2]);
    off -= off.dot(n) * n;
    const Vec3 xk = xc + off;
    const Vec3 arm_a = xk - c[bi], arm_b = xk - wall.x;
    const Vec3 v_rel = (wall.v + wall.w.cross(arm_b)) - (v[bi] + w[bi].cross(arm_a));
    const Vec3 spin = (0.5 * dt * (w[bi] + wall.w).dot(n)) * n;
    const Vec3 dtheta = (wall.w - w[bi]) * dt;
    for (int d = 0; d < 3; ++d) {
      W.n[d][l] = n[d];
      W.v_rel[d][l] = v_rel[d];
      W.dtheta[d][l] = dtheta[d];
      W.spin[d][l] = spin[d];
    }
    W.meff[l] = bw.meff[k];
    lane_xk[l] = xk;
    lane_arm_a[l] = arm_a;
    lane_arm_b[l] = arm_b;
    // The carried pair dashpot applies here while the sphere does not touch the wall.
    lane_applies[l] = (wflags[k] & phys::kBondCarriesDashpot) && !(cf.distance < r[i]);
  };
  SleeperFaceEnergy* const sleeper_faces = scene_.sleeper_faces;
  const int sleeper = kTrack && sleeper_faces ? sleeper_faces->wall() : -1;  // its bonds' dashpot energy is binned by face too
  auto scatter_wall = [&](int l, phys::BondHotLanes& st) {
    const std::size_t k = lane_bond[l];
    const int i = bw.a[k];
    const Wall& wall = scene_.walls[bw.b[k]];
    Vec3 F(W.force[0][l], W.force[1][l], W.force[2][l]);
    Vec3 M(W.moment[0][l], W.moment[1][l], W.moment[2][l]);
    double released = 0.0;
    if (breakable && lane_fails[l] && break_if_failing(wrecords, wflags, k, st, l, strength, lane_energy_before[l], released))
      F = M = Vec3::Zero();
    std::uint32_t& fl = wflags[k];
    const bool is_broken = (fl & phys::kBondBroken) != 0;
    // The carried dashpot: applied where it applies (the lanes computed it everywhere), then booked.
    const bool applied = !is_broken && lane_applies[l];
    const Vec3 fd(W.damp[0][l], W.damp[1][l], W.damp[2][l]);
    if (applied) F += fd;
    double booked = 0.0;
    if (kTrack) booked = book_dashpot(st, l, fl, applied, fd, W.damp_power[l], Vec3(W.v_rel[0][l], W.v_rel[1][l], W.v_rel[2][l]));
    // Only the entry that carries the group's dashpot books energy: the others' zero would leave
    // the bin's bits as they are (a bin starts at +0 and never becomes -0), so skip their binning.
    if (bw.b[k] == sleeper && booked != 0.0) sleeper_faces->add(wall, bw.face[k], lane_xk[l], 0.0, booked);
    f[i] -= F;
    t[i] -= lane_arm_a[l].cross(F) + M;
    wf[bw.b[k]].add(F);
    wt[bw.b[k]].add(lane_arm_b[l].cross(F) + M);
    if (kTrack) {
      dash += booked;
      brk += released;
    }
    broken += is_broken;
  };
  advance_in_blocks(
      bw, [](std::size_t, std::size_t) {}, gather_wall,
      [&](phys::BondHotLanes& st, int lanes) {
        phys::lanes::pad_from_first(W, lanes);
        phys::step_wall_bond_lanes(W, st, dt, law);
      },
      scatter_wall);
  inc[1] += dash;
  inc[3] += brk;
  broken_local_ += broken;
}

// add_row_forces (glue_bonds.cpp) calls both.
template void GlueBonds::bond_forces<true>(double*, std::vector<FixedVec3>&, std::vector<FixedVec3>&);
template void GlueBonds::bond_forces<false>(double*, std::vector<FixedVec3>&, std::vector<FixedVec3>&);

}  // namespace dem
