#pragma once
/*
 * The sphere-sphere bond step of bond_law.hpp (update_bond with the FrameRotation of
 * contact_law.hpp, plus the pair dashpot that a bond carries while its spheres do not touch) for
 * kBondLanes bonds at once, in structure-of-arrays form, so that the compiler evaluates the lanes
 * in SIMD registers.
 *
 * Why: one bond is about 200 dependent floating-point operations and a square root; evaluated one
 * bond at a time the loop waits on latencies. Lanes are independent bonds, so eight of them fill
 * the vector units. The caller gathers the lanes' body fields, calls step_bond_lanes on them and
 * on the bonds' hot state (a BondList block, advanced in place) and scatters the results in bond
 * order, which keeps every body's sum in its fixed order (determinism, docs/ARCHITECTURE.md).
 *
 * Same formulas as the scalar path, operation for operation; with -ffp-contract=off (CMakeLists)
 * a lane rounds as update_bond does, whatever lane a bond lands in (test_lane_kernels checks the two
 * against each other bit for bit). Pure: no MPI, no PETSc, no allocation.
 */
#include "dem/physics/bond_law.hpp"
#include "dem/physics/contact_batch.hpp"

#include <cmath>

namespace dem::phys {

inline constexpr int kBondLanes = lanes::kLanes;

/// The part of kBondLanes bonds' states that the time loop reads and writes, one row per field:
/// the loads, the normal, the stiffnesses, the section that the breakage test reads, and the pair
/// dashpot force and energy that a bond carries while its spheres do not touch. A BondList keeps its
/// bonds' hot state in these blocks (bond k in block k / kBondLanes, lane k % kBondLanes), so the
/// loop advances a block of consecutive bonds in place and never reads the rest of a BondState
/// (measured: the bond phase of the glued S2 bed took 16 % less time than with states copied into
/// lanes and back; the breakage test in lanes instead of on a whole-state copy per bond and step,
/// docs/benchmarks.md).
struct alignas(64) BondHotLanes {
  static constexpr int N = kBondLanes;
  double fn[N], fs[3][N], mt[N], mb[3][N];  ///< normal force, shear force, twisting and bending moment
  double n_old[3][N];                       ///< in: normal of the last update; out: this step's normal
  double k_normal[N], k_shear[N], k_bend[N], k_twist[N];  ///< constants (BondState::set_totals)
  double damp_force[3][N];  ///< the carried pair dashpot force of the last step (BondState::damp_force)
  double dashpot_energy[N]; ///< BondState::dashpot_energy
  /// Constants that only the breakage test reads (bond_stress), last: an unbreakable bed's loop
  /// leaves their cache lines (from offsetof(BondHotLanes, area) on) alone.
  double area[N], radius[N], inertia[N], polar[N];
  /// Lane l takes bond s's hot state.
  __attribute__((always_inline)) void load(int l, const BondState& s) {
    load_advanced(l, s);
    k_normal[l] = s.k_normal;
    k_shear[l] = s.k_shear;
    k_bend[l] = s.k_bend;
    k_twist[l] = s.k_twist;
    area[l] = s.area;
    radius[l] = s.radius;
    inertia[l] = s.inertia;
    polar[l] = s.polar;
  }
  /// Lane l takes what a step changes (loads, normal, dashpot force and energy) from s; its
  /// stiffnesses stay.
  __attribute__((always_inline)) void load_advanced(int l, const BondState& s) {
    for (int d = 0; d < 3; ++d) {
      fs[d][l] = s.fs[d];
      mb[d][l] = s.mb[d];
      n_old[d][l] = s.normal_old[d];
    }
    fn[l] = s.fn;
    mt[l] = s.mt;
    for (int d = 0; d < 3; ++d) damp_force[d][l] = s.damp_force[d];
    dashpot_energy[l] = s.dashpot_energy;
  }
  /// What lane l changed to (loads, the normal they now refer to, dashpot force and energy) into s.
  __attribute__((always_inline)) void store_advanced(int l, BondState& s) const {
    s.fn = fn[l];
    s.mt = mt[l];
    for (int d = 0; d < 3; ++d) {
      s.fs[d] = fs[d][l];
      s.mb[d] = mb[d][l];
      s.normal_old[d] = n_old[d][l];
      s.damp_force[d] = damp_force[d][l];
    }
    s.dashpot_energy = dashpot_energy[l];
  }
};
static_assert(sizeof(BondHotLanes) == 23 * kBondLanes * sizeof(double), "BondHotLanes: rows of kBondLanes doubles only");

/// bond_strain_energy (bond_law.hpp) of every lane's present state, operation for operation.
__attribute__((always_inline)) inline lanes::Vd strain_energy_lanes(const BondHotLanes& st) {
  using namespace lanes;
  const Vd zero = splat(0.0);
  auto term = [zero](Vd f2, Vd k) __attribute__((always_inline)) { return k > zero ? f2 / k : zero; };
  const V3 fs = load3(st.fs), mb = load3(st.mb);
  const Vd fn = load(st.fn), mt = load(st.mt);
  return splat(0.5) * (term(fn * fn, load(st.k_normal)) + term(dot(fs, fs), load(st.k_shear)) + term(mt * mt, load(st.k_twist)) +
                       term(dot(mb, mb), load(st.k_bend)));
}

/// Lane-wise bond_failure(state, strength) != BondFailure::None (bond_law.hpp: tension, then shear
/// with the strength lowered by tension), operation for operation; tan_phi is
/// std::tan(strength.friction_angle). Nonzero (all bits) where the lane's bond fails.
__attribute__((always_inline)) inline auto failing_lanes(const BondHotLanes& st, const BondStrength& strength,
                                         double tan_phi) {
  using namespace lanes;
  const Vd zero = splat(0.0), beta = splat(strength.moment_factor);
  const V3 fs3 = load3(st.fs), mb3 = load3(st.mb);
  const Vd mb = lanes::sqrt(dot(mb3, mb3));
  const Vd fs = lanes::sqrt(dot(fs3, fs3));
  const Vd fn = load(st.fn), area = load(st.area), radius = load(st.radius);
  const Vd inertia = load(st.inertia), polar = load(st.polar);
  const Vd sigma = fn / area + (inertia > zero ? beta * mb * radius / inertia : zero);
  const Vd tau = fs / area + (polar > zero ? beta * lanes::abs(load(st.mt)) * radius / polar : zero);
  const Vd shear_strength = splat(strength.cohesion) - (fn / area) * splat(tan_phi);
  return (sigma >= splat(strength.tensile)) | (tau >= shear_strength);
}

/// Inputs and outputs of kBondLanes sphere-sphere bonds; component d of lane l is v[d][l]. Their
/// state is a separate BondHotLanes (in a BondList, the bonds' own block).
struct alignas(64) BondLanes {
  static constexpr int N = kBondLanes;
  // ---- in: the two ends (b already shifted by its periodic image)
  double xa[3][N], xb[3][N];  ///< sphere centres [m]
  double ca[3][N], cb[3][N];  ///< body centroids [m] (clumps only: a sphere's is its centre)
  double va[3][N], vb[3][N];  ///< body velocities [m/s]
  double wa[3][N], wb[3][N];  ///< body spins [rad/s]
  double ra[N], rb[N];        ///< sphere radii [m]
  double meff[N];             ///< effective mass of the pair [kg]
  double carries[N];          ///< 1: the bond carries the pair dashpot while the spheres do not touch
  // ---- out
  double force[3][N];     ///< force on b: bond plus the carried dashpot [N]
  double torque_a[3][N];  ///< torque on a's body is minus this [N m]
  double torque_b[3][N];  ///< torque on b's body [N m]
  double v_rel[3][N];     ///< relative velocity at the bond point [m/s]
  double damp[3][N];      ///< the dashpot force applied, 0 where none [N]
  double damp_power[N];   ///< cn vn^2 + cs |vt|^2 of the applied dashpot [W]
  double touching[N];     ///< 1 where the spheres overlap (the pair loop then applies the dashpot)
};



/// Force and moment on B of kBondLanes bonds (BondLoad).
struct BondLoadLanes {
  lanes::V3 force, moment;
};

/// update_bond (bond_law.hpp) of every lane: the loads of `st` advanced in place by du = v_rel dt
/// and dtheta = (w_B - w_A) dt with the frame rotation `rot` to the unit normal n, the stored
/// normal set to n. The same operations in the same order as the scalar function.
__attribute__((always_inline)) inline BondLoadLanes advance_bond_lanes(BondHotLanes& st, const FrameRotationLanes& rot,
                                                                       const lanes::V3& n, const lanes::V3& du,
                                                                       const lanes::V3& dth) {
  using namespace lanes;
  const V3 fs_old = rot.apply(load3(st.fs));
  const V3 mb_old = rot.apply(load3(st.mb));
  const Vd du_n = dot(du, n);
  const V3 du_s = du - du_n * n;
  const Vd dth_t = dot(dth, n);
  const V3 dth_b = dth - dth_t * n;
  const Vd fn = load(st.fn) + load(st.k_normal) * du_n;
  const V3 fs = fs_old - load(st.k_shear) * du_s;
  const Vd mt = load(st.mt) - load(st.k_twist) * dth_t;
  const V3 mb = mb_old - load(st.k_bend) * dth_b;
  store(st.fn, fn);
  store(st.mt, mt);
  store3(st.fs, fs);
  store3(st.mb, mb);
  store3(st.n_old, n);
  return {(-fn) * n + fs, mt * n + mb};
}

/// One step of every lane of L with the bond states `st` (all lanes are evaluated; the caller pads
/// a short batch). Every expression has the operand order of the scalar code it mirrors (named in
/// the comments).
/// `centroids_are_centres`: every body is its sphere (no clumps), so ca and cb are not gathered
/// and xa, xb stand for them (the same values).
__attribute__((always_inline)) inline void step_bond_lanes(BondLanes& L, BondHotLanes& st, double dt_s, const ContactLaw& law,
                                                           bool centroids_are_centres) {
  using namespace lanes;
  const Vd dt = splat(dt_s), zero = splat(0.0), one = splat(1.0), half = splat(0.5);
  // Geometry at the bond point (Simulation::bond_forces).
  const V3 xa = load3(L.xa), xb = load3(L.xb), wa = load3(L.wa), wb = load3(L.wb);
  const Vd ra = load(L.ra), rb = load(L.rb);
  const V3 d = xb - xa;
  const Vd reach = ra + rb;
  const Vd dist2 = dot(d, d);
  const Vd dist = lanes::sqrt(dist2);
  const V3 n = d * (one / dist);
  const V3 xc = xa + (ra + half * (dist - reach)) * n;
  const V3 arm_a = xc - (centroids_are_centres ? xa : load3(L.ca));
  const V3 arm_b = xc - (centroids_are_centres ? xb : load3(L.cb));
  const V3 vr = (load3(L.vb) + cross(wb, arm_b)) - (load3(L.va) + cross(wa, arm_a));
  // Frame rotation from the stored normal to n, spun about n (contact_law.hpp FrameRotation).
  const FrameRotationLanes rot(load3(st.n_old), n, (half * dt * dot(wa + wb, n)) * n);
  // Bond update (bond_law.hpp update_bond): du = v_rel dt, dtheta = (w_b - w_a) dt.
  const BondLoadLanes load_b = advance_bond_lanes(st, rot, n, vr * dt, (wb - wa) * dt);
  // The pair dashpot (spec A14), applied here only while the spheres do not touch.
  const auto touching = dist2 < reach * reach;
  const auto applies = (load(L.carries) != zero) & ~touching;
  const Vd mc = load(L.meff);
  Vd cn, cs;
  dashpot_coefficients(law.dashpot, law, mc, cn, cs, splat, lanes::sqrt);
  const Vd vn = dot(vr, n);
  const V3 vt = vr - vn * n;
  const V3 fd = select(applies, (-cn) * vn * n - cs * vt, V3{zero, zero, zero});
  const Vd power = cn * vn * vn + cs * dot(vt, vt);
  const V3 F = load_b.force + fd;  // force_on_b, then += fd
  const V3& M = load_b.moment;
  store3(L.force, F);
  store3(L.damp, fd);
  store3(L.v_rel, vr);
  store(L.damp_power, applies ? power : zero);
  store(L.touching, touching ? one : zero);
  store3(L.torque_a, cross(arm_a, F) + M);
  store3(L.torque_b, cross(arm_b, F) + M);
}

/// Inputs and outputs of kBondLanes sphere-wall bonds (the sleeper's BS-C bonds and BS-N sub-bonds).
/// The caller finds the geometry at each bond point in scalars (the wall's closest feature, a
/// sub-bond's offset; glue_bond_forces.cpp); the lanes advance the bond and its carried dashpot.
struct alignas(64) WallBondLanes {
  static constexpr int N = kBondLanes;
  // ---- in
  double n[3][N];       ///< unit normal at the bond point, sphere to wall
  double v_rel[3][N];   ///< velocity of the wall's point minus the sphere's body's point [m/s]
  double dtheta[3][N];  ///< (w_wall - w_sphere) dt [rad]
  double spin[3][N];    ///< dt ((w_sphere + w_wall).n / 2) n: the frame's spin about n [rad]
  double meff[N];       ///< effective mass of the pair [kg]
  // ---- out
  double force[3][N];   ///< bond force on the wall [N] (the dashpot apart)
  double moment[3][N];  ///< bond moment on the wall [N m]
  double damp[3][N];    ///< the pair dashpot force, -cn vn n - cs vt [N]: the caller applies it where it applies
  double damp_power[N]; ///< cn vn^2 + cs |vt|^2 [W]
};

/// One step of every lane of L with the wall bonds' states `st` (update_bond with the
/// FrameRotation from the stored normal, and the pair dashpot of GlueBonds::bond_forces' scalar
/// lambda), operation for operation as the scalar code; the caller pads a short batch.
__attribute__((always_inline)) inline void step_wall_bond_lanes(WallBondLanes& L, BondHotLanes& st, double dt_s,
                                                                const ContactLaw& law) {
  using namespace lanes;
  const V3 n = load3(L.n), vr = load3(L.v_rel);
  const FrameRotationLanes rot(load3(st.n_old), n, load3(L.spin));
  const BondLoadLanes load_b = advance_bond_lanes(st, rot, n, vr * splat(dt_s), load3(L.dtheta));
  Vd cn, cs;
  dashpot_coefficients(law.dashpot, law, load(L.meff), cn, cs, splat, lanes::sqrt);
  const Vd vn = dot(vr, n);
  const V3 vt = vr - vn * n;
  store3(L.force, load_b.force);
  store3(L.moment, load_b.moment);
  store3(L.damp, (-cn) * vn * n - cs * vt);
  store(L.damp_power, cn * vn * vn + cs * dot(vt, vt));
}

}  // namespace dem::phys
