/*
 * The force phase: pair contacts (in SIMD lanes for the compiled laws), the modules' forces on
 * contact rows (bonds), wall contacts, the modules' forces on bodies (local damping) and the exact
 * reduction of the wall forces.
 */
#include "dem/app/simulation.hpp"

#include "dem/core/prefetch.hpp"
#include "dem/physics/contact_batch.hpp"
#include "dem/util/log_events.hpp"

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

template <bool kTrack, class Variant>
void Simulation::pair_forces(double* inc) {
  BodyStore& S = rows();
  const Vec3* c = centroids();
  // A local copy: the compiler may keep the law's constants in registers across the stores below.
  const phys::ContactLaw law = opt_.contact;
  const std::size_t np = pairs_.size();
  const std::size_t no = S.n_owned;
  const double dt = dt_;
  const std::int32_t* pa = pairs_.a.data();
  const std::int32_t* pb = pairs_.b.data();
  phys::ContactHistory* hist = pairs_.hist.data();
  const double* meff = pairs_.meff.data();
  const std::int8_t* img = pairs_.image.data();
  const Vec3* x = S.x.data();
  const Vec3* v = S.v.data();
  const Vec3* w = S.w.data();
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
  const bool centroids_are_centres = !clumps();  // a sphere body's centroid is its centre: not gathered
  phys::ContactLanes L{};  // zeroed once: rows never gathered (a sphere's centroid) are copied by the padding
  std::size_t lane_pair[phys::kContactLanes];
  int lanes = 0;
  auto gather = [&](int l, int a, int b, const Vec3& d, double dist2, const Vec3& cb, const phys::ContactHistory& h)
      __attribute__((always_inline)) {
    for (int k = 0; k < 3; ++k) {
      L.d[k][l] = d[k];
      L.xa[k][l] = x[a][k];
      if (kCentroidArms) {
        if (!centroids_are_centres) L.ca[k][l] = c[a][k];
        L.cb[k][l] = cb[k];
      }
      L.va[k][l] = v[a][k];
      L.vb[k][l] = v[b][k];
      L.wa[k][l] = w[a][k];
      L.wb[k][l] = w[b][k];
      L.shear[k][l] = h.shear[k];
      L.n_old[k][l] = h.normal_old[k];
      if (kTrack) L.damp[k][l] = h.damp_force[k];
    }
    L.dist2[l] = dist2;
    L.ra[l] = r[a];
    L.rb[l] = r[b];
    L.active[l] = h.active ? 1.0 : 0.0;
  };
  auto flush = [&]() __attribute__((always_inline)) {
    phys::lanes::pad_from_first(L, lanes);
    phys::step_contact_lanes<kTrack, Variant>(L, law, dt, inv_ks, centroids_are_centres);
    for (int l = 0; l < lanes; ++l) {
      const std::size_t k = lane_pair[l];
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
    lanes = 0;
  };
  constexpr std::size_t kPrefetchHistory = 16, kPrefetchBodies = 8;  // pairs ahead
  for (std::size_t k = 0; k < np; ++k) {
    // The histories stream from memory and end b's rows are scattered: ask for them ahead.
    if (k + kPrefetchHistory < np) __builtin_prefetch(&hist[k + kPrefetchHistory], 1);
    if (k + kPrefetchBodies < np) prefetch_body_rows(x, v, w, f, t, (std::size_t)pb[k + kPrefetchBodies]);
    const int a = pa[k], b = pb[k];
    // Across a periodic face end b is its image (core/periodic.hpp): the same bits on every rank.
    Vec3 xb = x[b], cb = c[b];
    apply_image(grid_.periodic, img[k], xb, cb);
    const Vec3 d = xb - x[a];
    const double reach = r[a] + r[b];
    const double dist2 = d.squaredNorm();
    phys::ContactHistory& h = hist[k];
    if (dist2 >= reach * reach) {
      if (h.active) {
        const phys::ContactEnd ea{x[a], c[a], v[a], w[a], r[a], m[a]};
        const phys::ContactEnd eb{xb, cb, v[b], w[b], r[b], m[b]};
        double tail = 0.0;
        const double e = phys::open_contact(law, h, phys::opening_velocity(ea, eb, h), dt, tail);
        if (kTrack && (std::size_t)a < no) {
          rel += e;
          dash += tail;
        }
      }
      continue;
    }
    if constexpr (kInLanes) {
      lane_pair[lanes] = k;
      L.meff[lanes] = meff[k];
      gather(lanes++, a, b, d, dist2, cb, h);
      if (lanes == phys::kContactLanes) flush();
      continue;
    }
    const double dist = std::sqrt(dist2);
    const phys::ContactEnd ea{x[a], c[a], v[a], w[a], r[a], m[a]};
    const phys::ContactEnd eb{xb, cb, v[b], w[b], r[b], m[b]};
    const phys::ContactResult res = phys::evaluate_touching<kTrack, Variant>(law, ea, eb, d * (1.0 / dist), reach - dist, meff[k], dt, h);
    f[b] += res.force_on_b;
    f[a] -= res.force_on_b;
    t[a] += res.torque_on_a;
    t[b] += res.torque_on_b;
    if (kTrack && (std::size_t)a < no) {
      slip += res.d_slip;
      dash += res.d_dashpot;
    }
  }
  if (kInLanes && lanes > 0) flush();
  inc[0] += slip;
  inc[1] += dash;
  inc[2] += rel;
}

template <bool kTrack>
void Simulation::wall_forces(double* inc, std::vector<FixedVec3>& wf, std::vector<FixedVec3>& wt) {
  BodyStore& S = rows();
  const Vec3* c = centroids();
  const phys::ContactLaw& law = opt_.contact;
  // Energy of sleeper contacts also goes into its face bins (output only; -1: nothing to bin).
  SleeperFaceEnergy* const bins = sleeper_bins_;
  const int sleeper = kTrack && bins ? bins->wall() : -1;
  double slip = 0.0, dash = 0.0, rel = 0.0;
  for (std::size_t k = 0; k < wall_pairs_.size(); ++k) {
    const int i = wall_pairs_.body[k];
    const Wall& wall = walls_[wall_pairs_.wall[k]];
    phys::ContactHistory& h = wall_pairs_.hist[k];
    const phys::ClosestFeature cf = wall.closest(S.x[i]);
    const double overlap = S.radius[i] - cf.distance;
    const phys::ContactEnd ea{S.x[i], c[i], S.v[i], S.w[i], S.radius[i], S.mass[i]};
    const phys::ContactEnd eb{cf.point, wall.x, wall.v, wall.w, 0.0, wall.dynamic() ? wall.mass : kInf};
    if (overlap <= 0.0) {
      if (h.active) {
        double tail = 0.0;
        rel += phys::open_contact(law, h, phys::opening_velocity(ea, eb, h), dt_, tail);
        dash += tail;
        if (wall_pairs_.wall[k] == sleeper) bins->add(wall, cf.face, cf.point, 0.0, tail);
      }
      continue;
    }
    const phys::ContactResult res =
        phys::evaluate_touching<kTrack, phys::RuntimeVariant>(law, ea, eb, cf.normal, overlap, phys::effective_mass(ea.mass, eb.mass), dt_, h);
    S.force[i] -= res.force_on_b;
    S.torque[i] += res.torque_on_a;
    wf[wall_pairs_.wall[k]].add(res.force_on_b);
    wt[wall_pairs_.wall[k]].add(res.torque_on_b);
    slip += res.d_slip;
    dash += res.d_dashpot;
    if (wall_pairs_.wall[k] == sleeper) bins->add(wall, cf.face, res.point, res.d_slip, res.d_dashpot);
  }
  inc[0] += slip;
  inc[1] += dash;
  inc[2] += rel;
}

PetscErrorCode Simulation::compute_forces(bool accumulate, bool reset_owned) {
  PetscFunctionBeginUser;
  const LogEvents& ev = log_events();
  const std::size_t n = bodies_.size(), no = bodies_.n_owned;
  const Vec3 g = opt_.time.gravity_at(time_);
  // Owned bodies start from gravity (kick_drift already reset them inside a step); ghosts from 0.
  for (std::size_t i = reset_owned ? 0 : no; i < n; ++i) {
    bodies_.force[i] = i < no ? Vec3(bodies_.mass[i] * g) : Vec3::Zero();
    bodies_.torque[i] = Vec3::Zero();
  }
  // Pebbles sum their own contacts; reduce() below adds them onto the bodies.
  if (clumps()) pebbles_.clear_forces();
  const bool track = accumulate && opt_.energy.track;
  double inc[4] = {0, 0, 0, 0};  // slip, dashpot, release, bond break
  {
    ScopedEvent e(ev.contacts);
    // One dispatch per step: the spec's law and the benchmark law run branch-free kernels.
    const phys::ContactLaw& law = opt_.contact;
    if (phys::SpecVariant::matches(law)) {
      if (track) pair_forces<true, phys::SpecVariant>(inc);
      else pair_forces<false, phys::SpecVariant>(inc);
    } else if (phys::BenchVariant::matches(law)) {
      if (track) pair_forces<true, phys::BenchVariant>(inc);
      else pair_forces<false, phys::BenchVariant>(inc);
    } else {
      if (track) pair_forces<true, phys::RuntimeVariant>(inc);
      else pair_forces<false, phys::RuntimeVariant>(inc);
    }
  }
  std::vector<FixedVec3>& wf = wall_force_fixed_;
  std::vector<FixedVec3>& wt = wall_torque_fixed_;
  wf.assign(walls_.size(), FixedVec3{});
  wt.assign(walls_.size(), FixedVec3{});
  ForceContext fc{track, inc, acc_, acc_mask_, wf, wt};
  // Modules' forces on contact rows (bonds): after the pairs, before the walls.
  for (const std::unique_ptr<Module>& m : modules_) m->add_row_forces(fc);
  {
    ScopedEvent e(ev.walls);
    if (track) wall_forces<true>(inc, wf, wt);
    else wall_forces<false>(inc, wf, wt);
  }
  if (clumps()) pebbles_.reduce(bodies_);
  // Modules' forces on the bodies (local damping reads each body's total force).
  for (const std::unique_ptr<Module>& m : modules_) m->add_body_forces(fc);
  // Exact totals of the wall forces: they drive the sleeper identically on every rank. Static
  // walls only need them for output, where reduce_wall_forces() is called on demand.
  wall_forces_current_ = false;
  if (has_dynamic_wall_ || any_moving_wall()) PetscCall(reduce_wall_forces());
  if (track) {
    acc_.slip += acc_mask_[2] * inc[0];
    acc_.dashpot += acc_mask_[3] * inc[1];
    acc_.release += acc_mask_[5] * inc[2];
    acc_.bond_break += acc_mask_[6] * inc[3];
    // Second half of the trapezoidal work of applied wall loads and kinematic walls.
    if (rank_ == 0) {
      double body_work = 0.0, boundary = 0.0;
      for (std::size_t w = 0; w < walls_.size(); ++w) {
        const Vec3& dx = wall_dx_[w];
        if (walls_[w].dynamic()) body_work += 0.5 * applied_force(w, time_).dot(dx);
        else boundary -= 0.5 * walls_[w].force.dot(dx);
      }
      acc_.body_work += acc_mask_[0] * body_work;
      acc_.boundary_work += acc_mask_[1] * boundary;
    }
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

bool Simulation::any_moving_wall() const {
  for (const Wall& w : walls_)
    if (!w.dynamic() && (w.v.squaredNorm() > 0.0 || w.w.squaredNorm() > 0.0)) return true;
  return false;
}

PetscErrorCode Simulation::reduce_wall_forces() {
  PetscFunctionBeginUser;
  if (wall_forces_current_ || walls_.empty()) PetscFunctionReturn(PETSC_SUCCESS);
  // Integer sums: exact and independent of the order and of how contacts spread over ranks.
  std::vector<Fixed128> buf(walls_.size() * 6, 0);
  for (std::size_t w = 0; w < walls_.size() && w < wall_force_fixed_.size(); ++w)
    for (int d = 0; d < 3; ++d) {
      buf[w * 6 + d] = wall_force_fixed_[w].c[d];
      buf[w * 6 + 3 + d] = wall_torque_fixed_[w].c[d];
    }
  PetscCallMPI(allreduce_fixed(comm_, buf.data(), (int)buf.size()));
  for (std::size_t w = 0; w < walls_.size(); ++w) {
    FixedVec3 F, T;
    for (int d = 0; d < 3; ++d) {
      F.c[d] = buf[w * 6 + d];
      T.c[d] = buf[w * 6 + 3 + d];
    }
    walls_[w].force = F.value();
    walls_[w].torque = T.value();
  }
  wall_forces_current_ = true;
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
