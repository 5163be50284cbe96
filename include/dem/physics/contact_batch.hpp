#pragma once
/*
 * The touching sphere-sphere contact of contact_law.hpp (evaluate_touching) for kContactLanes
 * pairs at once, in structure-of-arrays form evaluated in SIMD registers (simd_lanes.hpp), and the
 * lane form of FrameRotation that the bond kernel (bond_batch.hpp) shares.
 *
 * Why: a contact is ~150 dependent operations and a square root; one pair at a time the loop waits
 * on latencies, eight independent pairs fill the vector units. The caller (Simulation::pair_forces)
 * tests distances, books opening contacts one by one, gathers the touching pairs into lanes and
 * scatters the results in pair order, so every body still sums its contributions in canonical
 * order (docs/ARCHITECTURE.md, determinism).
 *
 * Same formulas as evaluate_touching, operation for operation, for the compile-time law variants
 * (SpecVariant, BenchVariant); with -ffp-contract=off a lane rounds as the scalar kernel does,
 * whatever lane a pair lands in (test_lane_kernels checks them bit for bit). Pure: no MPI, no PETSc.
 */
#include "dem/physics/contact_law.hpp"
#include "dem/physics/simd_lanes.hpp"


namespace dem::phys {

inline constexpr int kContactLanes = lanes::kLanes;

/// FrameRotation (contact_law.hpp) of eight lanes: from n_old to n, spun by a = wbar dt about n.
/// Both arms of each choice are computed and one selected; an unselected arm's inf is dropped.
struct FrameRotationLanes {
  lanes::V3 n, w, a;
  lanes::Vd c, tilt_k, spin_c, spin_inv;
  decltype(lanes::Vd{} > lanes::Vd{}) tilt;
  __attribute__((always_inline)) FrameRotationLanes(const lanes::V3& n_old, const lanes::V3& n_new, const lanes::V3& wbar_dt)
      : n(n_new), w(lanes::cross(n_old, n_new)), a(wbar_dt) {
    using namespace lanes;
    const Vd one = splat(1.0), half = splat(0.5);
    c = dot(n_old, n_new);
    tilt = c > splat(-0.5);
    const Vd e = one - c;
    tilt_k = tilt ? (e < splat(1e-6) ? half + e * (splat(0.25) + splat(0.125) * e) : one / (one + c)) : splat(0.0);
    const Vd t = splat(0.25) * dot(a, a);
    spin_c = one - t;
    spin_inv = t < splat(1e-6) ? one - t * (one - t) : one / (one + t);
  }
  __attribute__((always_inline)) lanes::V3 apply(const lanes::V3& v) const {
    using namespace lanes;
    const V3 tilted = (c * v + cross(w, v)) + (tilt_k * dot(w, v)) * w;
    const V3 projected = v - dot(v, n) * n;
    const V3 v1 = select(tilt, tilted, projected);
    return (spin_c * v1 + cross(a, v1)) * spin_inv;
  }
};

/// Inputs and outputs of kContactLanes touching sphere-sphere pairs; component d of lane l is v[d][l].
struct alignas(64) ContactLanes {
  static constexpr int N = kContactLanes;
  // ---- in: the two ends (b already shifted by its periodic image)
  double d[3][N];             ///< x_b - x_a [m]
  double dist2[N];            ///< |d|^2 [m^2] (the caller's touching test computed it)
  double xa[3][N];            ///< sphere A's centre [m]
  double ca[3][N], cb[3][N];  ///< body centroids [m] (contact-point lever arms only; ca: clumps only)
  double va[3][N], vb[3][N];  ///< body velocities [m/s]
  double wa[3][N], wb[3][N];  ///< body spins [rad/s]
  double ra[N], rb[N];        ///< sphere radii [m]
  double meff[N];             ///< effective mass [kg]
  // ---- in and out: the contact history (ContactHistory)
  double shear[3][N];   ///< in: shear force of the last step; out: this step's
  double n_old[3][N];   ///< in: normal of the last step; out: this step's
  double active[N];     ///< in: 1 where the contact touched at the last step
  double damp[3][N];    ///< in: the last dashpot force (energy tracking); out: this step's [N]
  // ---- out
  double force[3][N];     ///< total contact force on B [N]
  double torque_a[3][N];  ///< torque on A's body [N m]
  double torque_b[3][N];  ///< torque on B's body [N m]
  double fn[N];           ///< total normal force (history, output) [N]
  double d_slip[N];       ///< slip energy of the step [J] (tracking)
  double d_dashpot[N];    ///< dashpot energy of the step [J] (tracking)
};

/// evaluate_touching<kTrack, Variant> of every lane of L (the caller pads a short batch).
/// `inv_ks` = 1 / law.ks, as the scalar kernel's hoisted division. `centroids_are_centres`: every
/// body is its sphere (no clumps), so ca is not gathered and xa stands for it (cb is end b's centre
/// then, already shifted by its image).
template <bool kTrack, class Variant>
__attribute__((always_inline)) inline void step_contact_lanes(ContactLanes& L, const ContactLaw& law, double dt_s, double inv_ks,
                                                              bool centroids_are_centres) {
  using namespace lanes;
  const Vd dt = splat(dt_s), zero = splat(0.0), one = splat(1.0), half = splat(0.5);
  const Vd ra = load(L.ra), rb = load(L.rb);
  const Vd dist = lanes::sqrt(load(L.dist2));
  const V3 n = load3(L.d) * (one / dist);
  const Vd overlap = (ra + rb) - dist;
  const V3 xa = load3(L.xa);
  const V3 xc = xa + (ra - half * overlap) * n;
  V3 arm_a, arm_b;
  if (Variant::arm(law) == TorqueArm::ContactPoint) {
    arm_a = xc - (centroids_are_centres ? xa : load3(L.ca));
    arm_b = xc - load3(L.cb);
  } else {  // sphere pairs: b has a radius
    arm_a = ra * n;
    arm_b = (-rb) * n;
  }
  const V3 wa = load3(L.wa), wb = load3(L.wb);
  const V3 v_rel = (load3(L.vb) + cross(wb, arm_b)) - (load3(L.va) + cross(wa, arm_a));
  const Vd vn = dot(v_rel, n);
  const V3 vt = v_rel - vn * n;
  const Vd mc = load(L.meff);
  Vd cn, cs;
  dashpot_coefficients(Variant::dashpot(law), law, mc, cn, cs, lanes::splat, lanes::sqrt);
  const Vd fn_spring = splat(law.kn) * overlap;
  const Vd fn_dashpot = (-cn) * vn;
  const V3 shear = load3(L.shear);
  V3 carried;
  if (Variant::rotation(law) == ShearRotation::Rotate) {
    const FrameRotationLanes rot(load3(L.n_old), n, (half * dt * dot(wa + wb, n)) * n);
    carried = rot.apply(shear);
  } else {
    carried = shear - dot(shear, n) * n;
  }
  const V3 fs_old = select(load(L.active) != zero, carried, shear);
  const V3 du_s = vt * dt;
  V3 fs = fs_old - splat(law.ks) * du_s;
  const Vd fn_for_limit = Variant::coulomb(law) == CoulombBase::Spring ? fn_spring : lanes::abs(fn_spring + fn_dashpot);
  const Vd limit = splat(law.friction) * fn_for_limit;
  const Vd fs2 = dot(fs, fs);
  const auto slips = fs2 > limit * limit;
  const V3 fs_slip = select(fs2 > zero, fs * (limit / lanes::sqrt(fs2)), fs);
  if constexpr (kTrack) {
    const V3 du_elastic = (fs_old - fs_slip) * splat(inv_ks);
    const V3 du_slip = du_s - du_elastic;
    store(L.d_slip, slips ? splat(-0.5) * dot(fs_slip + fs_old, du_slip) : zero);
  }
  fs = select(slips, fs_slip, fs);
  const V3 f_damp = fn_dashpot * n - cs * vt;
  const V3 F = (fn_spring * n + fs) + f_damp;
  const V3 ta = cross(arm_a, F);
  store3(L.force, F);
  store3(L.torque_b, cross(arm_b, F));
  store3(L.torque_a, V3{-ta.x, -ta.y, -ta.z});
  if constexpr (kTrack) {
    const V3 fd_old = load3(L.damp);
    store(L.d_dashpot, half * dt * ((cn * vn * vn + cs * dot(vt, vt)) - dot(fd_old, v_rel)));
    store3(L.damp, f_damp);
  }
  store3(L.shear, fs);
  store3(L.n_old, n);
  store(L.fn, fn_spring + fn_dashpot);
}

}  // namespace dem::phys
