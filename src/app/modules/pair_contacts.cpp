/*
 * Pair contacts: the Verlet list through rebuilds, the force loop (SIMD lanes for the compiled law
 * variants, the scalar kernel otherwise), stiffness, strain energy, snapshot rows and checkpoint
 * records of the sphere-sphere (pebble-pebble) contacts.
 */
#include "dem/app/modules/pair_contacts.hpp"

#include "dem/app/simulation.hpp"
#include "dem/core/prefetch.hpp"
#include "dem/io/output.hpp"
#include "dem/physics/contact_batch.hpp"
#include "dem/util/log_events.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace dem {

namespace {
/// Whether a law variant's lever arms reach from the body centroids (the lanes then gather them).
template <class Variant>
constexpr bool lever_arms_from_centroids() {
  if constexpr (std::is_same_v<Variant, phys::RuntimeVariant>) return true;
  else return Variant::arm(phys::ContactLaw{}) == phys::TorqueArm::ContactPoint;
}

}  // namespace

template <bool kTrack, class Variant, bool kBlocks>
void PairContacts::pair_forces(double* inc) {
  BodyStore& S = scene_.rows();
  // A row's body fields (centroid, velocity, spin) are read at its body's index (Scene::row_bodies).
  const std::int32_t* rb = scene_.row_bodies();
  const Vec3* c = scene_.bodies.x.data();
  // A local copy: the compiler may keep the law's constants in registers across the stores below.
  const phys::ContactLaw law = scene_.opt.contact;
  const std::size_t np = pairs_.size();
  const std::size_t no = S.n_owned;
  const double dt = scene_.dt;
  const std::int32_t* pa = pairs_.a.data();
  const std::int32_t* pb = pairs_.b.data();
  phys::ContactHistory* hist = pairs_.hist.data();
  const double* meff = pairs_.meff.data();
  const std::int8_t* img = pairs_.image.data();
  const Vec3* x = S.x.data();
  const Vec3* v = scene_.bodies.v.data();
  const Vec3* w = scene_.bodies.w.data();
  const double* r = S.radius.data();
  const double* m = S.mass.data();
  Vec3* f = S.force.data();
  Vec3* t = S.torque.data();
  double slip = 0.0, dash = 0.0, rel = 0.0;
  // The compile-time laws evaluate touching pairs kContactLanes at a time (physics/contact_batch.hpp):
  // gathered into lanes in pair order, scattered in pair order. Any other law combination runs the
  // scalar kernel one pair at a time.
  constexpr bool kInLanes = !std::is_same_v<Variant, phys::RuntimeVariant>;
  constexpr bool kCentroidArms = lever_arms_from_centroids<Variant>();
  const double inv_ks = 1.0 / law.ks;
  const bool centroids_are_centres = !scene_.clumps();  // a sphere body's centroid is its centre: not gathered
  // Tested in blocks (their histories come from memory), two sets of lanes: one is gathered while
  // the other, full, waits; it is evaluated when the next one fills, so its wide loads find the
  // gathered scalars long written, and their cache misses resolved, instead of stalling on them
  // (S2: 10 % of the loop). The one pass, whose lists stay in cache, evaluates a set as soon as it
  // fills, as it always did. Zeroed once: rows never gathered (a sphere's centroid) are copied by
  // the padding.
  phys::ContactLanes lane_sets[2]{};
  std::size_t lane_pairs[2][phys::kContactLanes];
  int cur = 0, lanes = 0;
  bool waiting = false;  // lane_sets[1 - cur] is full and not yet evaluated
  // Opening contacts met while a full set waits: their energies are booked after the set's, as
  // the one-set loop booked them (the same sums, in the same order).
  constexpr int kQueuedOpens = 64;
  double queued_rel[kQueuedOpens], queued_tail[kQueuedOpens];
  int queued = 0;
  // touched[k]: pair k touched at the last step (hist[k].active, kept beside the list so the test
  // pass reads a byte instead of the history's cache line).
  std::uint8_t* touched = touched_.data();
  // a, b: the rows; ba, bb: their bodies.
  auto gather = [&](int a, int b, int ba, int bb, const Vec3& d, double dist2, const Vec3& cb,
                    const phys::ContactHistory& h, bool touched_before) __attribute__((always_inline)) {
    phys::ContactLanes& L = lane_sets[cur];
    const int l = lanes;
    for (int k = 0; k < 3; ++k) {
      L.d[k][l] = d[k];
      L.xa[k][l] = x[a][k];
      if (kCentroidArms) {
        if (!centroids_are_centres) L.ca[k][l] = c[ba][k];
        L.cb[k][l] = cb[k];
      }
      L.va[k][l] = v[ba][k];
      L.vb[k][l] = v[bb][k];
      L.wa[k][l] = w[ba][k];
      L.wb[k][l] = w[bb][k];
      L.shear[k][l] = h.shear[k];
      L.n_old[k][l] = h.normal_old[k];
      if (kTrack) L.damp[k][l] = h.damp_force[k];
    }
    L.dist2[l] = dist2;
    L.ra[l] = r[a];
    L.rb[l] = r[b];
    L.active[l] = touched_before ? 1.0 : 0.0;
  };
  // Evaluate set `s` of n lanes and scatter it in pair order.
  auto evaluate = [&](int s, int n) __attribute__((always_inline)) {
    phys::ContactLanes& L = lane_sets[s];
    phys::lanes::pad_from_first(L, n);
    phys::step_contact_lanes<kTrack, Variant>(L, law, dt, inv_ks, centroids_are_centres);
    for (int l = 0; l < n; ++l) {
      const std::size_t k = lane_pairs[s][l];
      const int a = pa[k], b = pb[k];
      phys::ContactHistory& h = hist[k];
      const Vec3 F(L.force[0][l], L.force[1][l], L.force[2][l]);
      f[b] += F;
      f[a] -= F;
      t[a] += Vec3(L.torque_a[0][l], L.torque_a[1][l], L.torque_a[2][l]);
      t[b] += Vec3(L.torque_b[0][l], L.torque_b[1][l], L.torque_b[2][l]);
      for (int d = 0; d < 3; ++d) {
        h.shear[d] = L.shear[d][l];
        h.normal_old[d] = L.n_old[d][l];
      }
      h.fn = L.fn[l];
      h.active = 1;
      if (kBlocks) touched[k] = 1;
      if (kTrack) {
        for (int d = 0; d < 3; ++d) h.damp_force[d] = L.damp[d][l];
        h.slip_energy += L.d_slip[l];
        h.dashpot_energy += L.d_dashpot[l];
        if ((std::size_t)a < no) {
          slip += L.d_slip[l];
          dash += L.d_dashpot[l];
        }
      }
    }
  };
  // The waiting set, then the opening contacts met since it filled.
  auto evaluate_waiting = [&]() __attribute__((always_inline)) {
    if (!waiting) return;
    evaluate(1 - cur, phys::kContactLanes);
    waiting = false;
    for (int q = 0; q < queued; ++q) {
      rel += queued_rel[q];
      dash += queued_tail[q];
    }
    queued = 0;
  };
  auto book_open = [&](double e, double tail) __attribute__((always_inline)) {
    if (waiting && queued == kQueuedOpens) evaluate_waiting();  // early, still before these opens: same order
    if (waiting) {
      queued_rel[queued] = e;
      queued_tail[queued++] = tail;
    } else {
      rel += e;
      dash += tail;
    }
  };
  // The current set is full: evaluate the waiting one, and this one waits.
  auto flush = [&]() __attribute__((always_inline)) {
    if constexpr (!kBlocks) {  // in cache (the one pass's lists): evaluated at once
      evaluate(cur, phys::kContactLanes);
      lanes = 0;
      return;
    }
    evaluate_waiting();
    waiting = true;
    cur = 1 - cur;
    lanes = 0;
  };
  // Pair k's rows, their bodies, and end b as end a sees it. Across a periodic face end b is its
  // image (core/periodic.hpp): the same bits on every rank.
  struct PairEnds {
    int a, b, ba, bb;
    Vec3 xb, cb;
  };
  auto ends_of = [&](std::size_t k) __attribute__((always_inline)) {
    const int a = pa[k], b = pb[k];
    PairEnds e{a, b, body_of_row(rb, a), body_of_row(rb, b), x[b], c[body_of_row(rb, b)]};
    apply_image(scene_.grid.periodic, img[k], e.xb, e.cb);
    return e;
  };
  // One pair that touched at the last step and does not now: its history is cleared and its
  // stored and dashpot energy booked.
  auto open_pair = [&](std::size_t k, const PairEnds& pe) __attribute__((always_inline)) {
    const auto& [a, b, ba, bb, xb, cb] = pe;
    phys::ContactHistory& h = hist[k];
    const phys::ContactEnd ea{x[a], c[ba], v[ba], w[ba], r[a], m[a]};
    const phys::ContactEnd eb{xb, cb, v[bb], w[bb], r[b], m[b]};
    double tail = 0.0;
    const double e = phys::open_contact(law, h, phys::opening_velocity(ea, eb, h), dt, tail);
    if (kBlocks) touched[k] = 0;
    if (kTrack && (std::size_t)a < no) book_open(e, tail);
  };
  // One touching pair: into the lanes, or through the scalar kernel.
  auto touching_pair = [&](std::size_t k, const PairEnds& pe, const Vec3& d, double dist2) __attribute__((always_inline)) {
    const auto& [a, b, ba, bb, xb, cb] = pe;
    phys::ContactHistory& h = hist[k];
    if constexpr (kInLanes) {
      lane_pairs[cur][lanes] = k;
      lane_sets[cur].meff[lanes] = meff[k];
      gather(a, b, ba, bb, d, dist2, cb, h, kBlocks ? touched[k] != 0 : h.active != 0);
      if (++lanes == phys::kContactLanes) flush();
      return;
    }
    const double reach = r[a] + r[b];
    const double dist = std::sqrt(dist2);
    const phys::ContactEnd ea{x[a], c[ba], v[ba], w[ba], r[a], m[a]};
    const phys::ContactEnd eb{xb, cb, v[bb], w[bb], r[b], m[b]};
    const phys::ContactResult res = phys::evaluate_touching<kTrack, Variant>(law, ea, eb, d * (1.0 / dist), reach - dist, meff[k], dt, h);
    if (kBlocks) touched[k] = 1;
    f[b] += res.force_on_b;
    f[a] -= res.force_on_b;
    t[a] += res.torque_on_a;
    t[b] += res.torque_on_b;
    if (kTrack && (std::size_t)a < no) {
      slip += res.d_slip;
      dash += res.d_dashpot;
    }
  };
  constexpr std::size_t kPrefetchBodies = 8, kPrefetchHistory = 16;  // pairs ahead
  if constexpr (!kBlocks) {
    // One pass: each pair's distance, then its action. The histories stream in order (prefetched
    // ahead) and the touching test reads the flag in the history's line.
    for (std::size_t k = 0; k < np; ++k) {
      if (k + kPrefetchHistory < np) __builtin_prefetch(&hist[k + kPrefetchHistory], 1);
      if (k + kPrefetchBodies < np) prefetch_body_rows(x, f, t, pb[k + kPrefetchBodies], v, w, rb);
      const PairEnds e = ends_of(k);
      const Vec3 d = e.xb - x[e.a];
      const double reach = r[e.a] + r[e.b];
      const double dist2 = d.squaredNorm();
      if (dist2 >= reach * reach) {
        if (hist[k].active) open_pair(k, e);
        continue;
      }
      touching_pair(k, e, d, dist2);
    }
  } else {
    // Two passes over each block of kTestBlock pairs. The test pass computes every distance without
    // a branch and lists the block's touching pairs and its opening ones (apart now, touching at
    // the last step): a pair apart reads no history, and there is no hard-to-predict branch per
    // pair. The second pass walks both lists merged in pair order: the same actions in the same
    // order as the one pass, so the same bits.
    const bool periodic = scene_.grid.periodic.any();
    std::uint32_t touch_k[kTestBlock], open_k[kTestBlock];
    double touch_d[3][kTestBlock], touch_dist2[kTestBlock];
    for (std::size_t k0 = 0; k0 < np; k0 += kTestBlock) {
      const std::size_t k1 = std::min(np, k0 + kTestBlock);
      std::size_t nt = 0, nopen = 0;
      for (std::size_t k = k0; k < k1; ++k) {
        if (k + kPrefetchBodies < np) __builtin_prefetch(&x[pb[k + kPrefetchBodies]]);
        const int a = pa[k], b = pb[k];
        const Vec3 xb = periodic ? seen_from_a(&scene_.grid.periodic, img[k], x[b]) : x[b];
        const Vec3 d = xb - x[a];
        const double reach = r[a] + r[b];
        const double dist2 = d.squaredNorm();
        const bool touching = !(dist2 >= reach * reach);  // as the one pass: NaN goes on to the kernel
        touch_k[nt] = (std::uint32_t)k;
        for (int e = 0; e < 3; ++e) touch_d[e][nt] = d[e];
        touch_dist2[nt] = dist2;
        nt += touching;
        open_k[nopen] = (std::uint32_t)k;
        nopen += !touching & (touched[k] != 0);
      }
      std::size_t io = 0;
      auto open_until = [&](std::size_t before) __attribute__((always_inline)) {
        for (; io < nopen && open_k[io] < before; ++io) {
          open_pair(open_k[io], ends_of(open_k[io]));
        }
      };
      for (std::size_t i = 0; i < nt; ++i) {
        // Only the touching pairs' histories and body rows are needed now: ask for them ahead.
        if (i + kPrefetchBodies < nt) {
          const std::size_t ahead = touch_k[i + kPrefetchBodies];
          __builtin_prefetch(&hist[ahead], 1);
          prefetch_body_rows(x, f, t, pb[ahead], v, w, rb);
        }
        const std::size_t k = touch_k[i];
        open_until(k);
        touching_pair(k, ends_of(k), Vec3(touch_d[0][i], touch_d[1][i], touch_d[2][i]), touch_dist2[i]);
      }
      open_until(k1);
    }
  }
  if (kInLanes) {
    evaluate_waiting();
    if (lanes > 0) evaluate(cur, lanes);
  }
  inc[0] += slip;
  inc[1] += dash;
  inc[2] += rel;
}

void PairContacts::add_row_forces(ForceContext& c) {
  ScopedEvent e(log_events().contacts);
  // One dispatch per step: the spec's law and the benchmark law run branch-free kernels.
  const phys::ContactLaw& law = scene_.opt.contact;
  const bool track = c.track;
  if (phys::SpecVariant::matches(law)) dispatch_pair_forces<phys::SpecVariant>(track, c.increments);
  else if (phys::BenchVariant::matches(law)) dispatch_pair_forces<phys::BenchVariant>(track, c.increments);
  else dispatch_pair_forces<phys::RuntimeVariant>(track, c.increments);
}

template <class Variant>
void PairContacts::dispatch_pair_forces(bool track, double* inc) {
  if (track) {
    if (test_in_blocks_) pair_forces<true, Variant, true>(inc);
    else pair_forces<true, Variant, false>(inc);
  } else {
    if (test_in_blocks_) pair_forces<false, Variant, true>(inc);
    else pair_forces<false, Variant, false>(inc);
  }
}

void PairContacts::keep_contacts() { kept_ = nbr::keep_histories(scene_.rows(), pairs_); }

void PairContacts::collect_leaving_records(const std::function<bool(GlobalId body)>& leaves,
                                           std::vector<nbr::HistoryRecord>& out) const {
  const GlobalId stride = scene_.pebble_stride();
  for (const nbr::KeptHistories::Entry& e : kept_.entries)
    if (leaves(body_of_pebble(e.lo, stride)) || leaves(body_of_pebble(e.hi, stride)))
      out.push_back({nbr::sphere_key(e.lo, e.hi), pairs_.hist[e.slot]});
}

void PairContacts::visit_kept_contact_lo_ends(const std::function<void(GlobalId lo)>& visit) const {
  for (const nbr::KeptHistories::Entry& e : kept_.entries) visit(e.lo);
}

void PairContacts::list_contacts(const std::vector<nbr::HistoryRecord>& records) {
  nbr::build_pairs(scene_.rows(), scene_.engine.halo_width(), scene_.opt.neighbor.skin, records, pairs_, nullptr,
                   scene_.pebble_stride(), &scene_.grid.periodic, &kept_);
  kept_ = nbr::KeptHistories{};
  const io::PairTest test = scene_.opt.neighbor.pair_test;
  test_in_blocks_ = test == io::PairTest::Blocks ||
                    (test == io::PairTest::Auto && pairs_.size() * sizeof(phys::ContactHistory) > kBlockedTestHistoryBytes);
  // The blocked test reads the flags, and keeps them, until the next build; the one pass reads
  // the histories' own.
  touched_.assign(test_in_blocks_ ? pairs_.size() : 0, 0);
  if (test_in_blocks_)
    for (std::size_t k = 0; k < pairs_.size(); ++k) touched_[k] = pairs_.hist[k].active != 0;
}

void PairContacts::after_setup_evaluation() {
  for (phys::ContactHistory& h : pairs_.hist) restart_contact_history(h);
}

void PairContacts::add_stiffness(StiffnessContext& c) const {
  // Spec T12: k_n into the translational sum of both ends, k_s |arm|^2 into the rotational one.
  const phys::ContactLaw& law = scene_.opt.contact;
  const BodyStore& S = scene_.rows();
  const Periodicity* per = &scene_.grid.periodic;
  const bool clumps = scene_.clumps();
  std::vector<phys::BodyStiffness>& s = c.rows;
  for (std::size_t k = 0; k < pairs_.size(); ++k) {
    const int a = pairs_.a[k], b = pairs_.b[k];
    const double reach = S.radius[a] + S.radius[b];
    const Vec3 xb = pairs_.end_b(k, S.x[b], per);
    const double dist = (xb - S.x[a]).norm();
    if (dist >= reach) continue;
    const double delta = reach - dist;
    const Vec3 xc = S.x[a] + (S.radius[a] - 0.5 * delta) / dist * (xb - S.x[a]);
    for (int e : {a, b}) {
      const Vec3& cen = scene_.centroid_of_row((std::size_t)e);
      const Vec3 ce = e == b ? pairs_.end_b(k, cen, per) : cen;
      const double arm = clumps ? (xc - ce).norm() : S.radius[e] - 0.5 * delta;
      s[e].k_tran += law.kn;
      s[e].k_rot += law.ks * arm * arm;
    }
  }
}

void PairContacts::add_stored_energy(StoredEnergySums& sums) const {
  const BodyStore& S = scene_.rows();
  const phys::ContactLaw& law = scene_.opt.contact;
  pairs_.for_each_owned_active(S.n_owned, [&](std::size_t k, int a, int b) {
    const double overlap = S.radius[a] + S.radius[b] - (pairs_.end_b(k, S.x[b], &scene_.grid.periodic) - S.x[a]).norm();
    sums.contact_strain += to_fixed(phys::strain_energy(law, pairs_.hist[k], overlap), kReportFixedScale);
  });
}

void PairContacts::count_contacts(ContactCount& c) const {
  pairs_.for_each_owned_active(scene_.rows().n_owned, [&](std::size_t k, int, int) {
    ++c.pairs;
    c.max_force2 = std::max(c.max_force2, contact_force2(pairs_.hist[k]));
  });
}

PetscErrorCode PairContacts::add_snapshot_fields(SnapshotContext& c) {
  PetscFunctionBeginUser;
  if (!c.with_contacts) PetscFunctionReturn(PETSC_SUCCESS);
  const BodyStore& S = scene_.rows();
  pairs_.for_each_owned_active(S.n_owned, [&](std::size_t k, int a, int b) {
    const Vec3 d = pairs_.end_b(k, S.x[b], &scene_.grid.periodic) - S.x[a];
    const double dist = d.norm();
    const double overlap = S.radius[a] + S.radius[b] - dist;
    const Vec3 nrm = d / dist;
    const Vec3 point = S.x[a] + (S.radius[a] - 0.5 * overlap) * nrm;
    if (c.in_region(point))
      append_contact_row(scene_, c.data, S.gid[a], S.gid[b], point, nrm, pairs_.hist[k], overlap, S.x[a], S.x[a] + d);
  });
  PetscFunctionReturn(PETSC_SUCCESS);
}

void PairContacts::add_checkpoint_contacts(CheckpointContacts& c) const {
  const BodyStore& S = scene_.rows();
  pairs_.for_each_owned_active(S.n_owned, [&](std::size_t k, int a, int b) {
    c.records.push_back({nbr::sphere_key(S.gid[a], S.gid[b]), pairs_.hist[k]});
    c.block_lo.push_back(scene_.block_of_row((std::size_t)a));
    c.block_hi.push_back(scene_.block_of_row((std::size_t)b));
  });
}

void restart_contact_history(phys::ContactHistory& h) {
  const std::uint32_t active = h.active;
  const double n[3] = {h.normal_old[0], h.normal_old[1], h.normal_old[2]};
  const double fd[3] = {h.damp_force[0], h.damp_force[1], h.damp_force[2]};
  h = phys::ContactHistory{};
  h.active = active;
  for (int d = 0; d < 3; ++d) {
    h.normal_old[d] = n[d];
    h.damp_force[d] = fd[d];
  }
}

void append_contact_row(const Scene& scene, io::SnapshotData& s, GlobalId lo, GlobalId hi, const Vec3& point,
                        const Vec3& normal, const phys::ContactHistory& h, double overlap, const Vec3& end_lo,
                        const Vec3& end_hi) {
  const GlobalId stride = scene.pebble_stride();
  s.contact_lo.push_back(body_of_pebble(lo, stride));
  s.contact_hi.push_back(body_of_pebble(hi, stride));
  if (scene.clumps()) {
    s.contact_pebble_lo.push_back((std::int32_t)(lo % stride));
    s.contact_pebble_hi.push_back(hi >= 0 ? (std::int32_t)(hi % stride) : 0);
  }
  for (int d = 0; d < 3; ++d) s.contact_ends.push_back(end_lo[d]);
  for (int d = 0; d < 3; ++d) s.contact_ends.push_back(end_hi[d]);
  for (int d = 0; d < 3; ++d) {
    s.contact_point.push_back(point[d]);
    s.contact_normal.push_back(normal[d]);
    s.contact_fs.push_back(h.shear[d]);
  }
  s.contact_fn.push_back(h.fn);
  s.contact_strain.push_back(phys::strain_energy(scene.opt.contact, h, overlap));
  s.contact_slip.push_back(h.slip_energy);
  s.contact_dashpot.push_back(h.dashpot_energy);
}

}  // namespace dem
