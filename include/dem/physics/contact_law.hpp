#pragma once
/*
 * Linear contact with dashpots: PFC `linear` (physics spec §1, seed paper eqs 1-10), with the
 * frame rotation of stored tangential vectors of spec §2.3, and the small variants that LAMMPS
 * `gran/hooke/history` and LIGGGHTS `hooke/stiffness` use (for benchmark scenes S1, S2).
 *
 * Conventions (spec §0): end A is a sphere, end B a sphere or a wall feature; n points from A to
 * B; every force is the force ON B; v_rel is B relative to A; g is the surface gap (< 0: overlap).
 * The kernel is pure: no MPI, no PETSc, no allocation. It updates the contact's history and
 * returns force, torques and energy increments; the caller sums them onto bodies.
 *
 * History slots (ContactHistory): shear = the linear shear force F^l_s (on B), normal_old = n of
 * the previous step (for the tilt rotation), fn = last total normal force (output only),
 * slip_energy and dashpot_energy = energy dissipated in this contact since it formed,
 * damp_force = the dashpot force of the last step (see the energy note below).
 *
 * Dashpot energy: a force evaluated at step m acts on the bodies during the half kicks on both
 * sides of m, so its work is F_d(m) . (v_rel(m-1/2) + v_rel(m+1/2))/2 dt. Booking it that way
 * (half now with the current half-step velocity, half at the next step) makes the dashpot term
 * match the kinetic energy it removes to second order; the plain spec form -F_d . v_rel dt with the
 * lagged velocity leaves a first-order residual (about beta*omega*dt of the dashpot energy).
 *
 * Limits: linear springs only (no Hertz); rolling resistance none; the shear spring is incremental
 * and reset when the contact opens.
 */
#include "dem/core/types.hpp"

#include <cmath>

namespace dem::phys {

/// Dashpot coefficient form.
enum class DashpotForm : int {
  Ratio = 0,             ///< c = 2 beta sqrt(m_c k) (spec §1, PFC)
  MassProportional = 1,  ///< c = m_c gamma (LAMMPS/LIGGGHTS hooke; BENCH.md)
};
/// Which normal force the Coulomb limit uses.
enum class CoulombBase : int {
  Spring = 0,  ///< mu * k_n delta (spec §1, PFC)
  Total = 1,   ///< mu * |k_n delta + dashpot| (LAMMPS/LIGGGHTS)
};
/// Lever arm of the contact force and of the relative velocity.
enum class TorqueArm : int {
  ContactPoint = 0,  ///< x_c - X, the middle of the overlap (spec §0, PFC, LIGGGHTS)
  Radius = 1,        ///< R n (LAMMPS)
};
/// How the stored shear force follows the turning contact plane.
enum class ShearRotation : int {
  Rotate = 0,   ///< tilt + spin with rescale (spec §2.3): objective
  Project = 1,  ///< project onto the new plane, no rescale (LAMMPS/LIGGGHTS)
};

/// Parameters of the linear law; one instance per run (pebble-pebble and pebble-wall alike).
struct ContactLaw {
  double kn = 5.0e7;          ///< normal stiffness [N/m]
  double ks = 3.3e7;          ///< shear stiffness [N/m]
  double friction = 0.5;      ///< Coulomb coefficient mu [-]
  double beta_n = 0.01;       ///< normal damping ratio (DashpotForm::Ratio) [-]
  double beta_s = 0.01;       ///< shear damping ratio (DashpotForm::Ratio) [-]
  double gamma_n = 0.0;       ///< normal dashpot rate (DashpotForm::MassProportional) [1/s]
  double gamma_s = 0.0;       ///< shear dashpot rate (DashpotForm::MassProportional) [1/s]
  DashpotForm dashpot = DashpotForm::Ratio;
  CoulombBase coulomb = CoulombBase::Spring;
  TorqueArm arm = TorqueArm::ContactPoint;
  ShearRotation rotation = ShearRotation::Rotate;
};

/// Per-contact state that survives from step to step (a POD: it migrates and checkpoints as bytes).
struct ContactHistory {
  double shear[3];       ///< linear shear force on B [N]
  double normal_old[3];  ///< contact normal of the previous step
  double fn;             ///< last total normal force on B along n [N] (output)
  double slip_energy;    ///< friction energy dissipated since the contact formed [J]
  double dashpot_energy; ///< dashpot energy dissipated since the contact formed [J]
  double damp_force[3];  ///< dashpot force on B of the last evaluation (energy booking) [N]
  std::uint32_t active;  ///< 1 while the contact is touching
  std::uint32_t pad_;
};

/// Kinematic state of one contact end as the kernel needs it.
struct ContactEnd {
  Vec3 x;        ///< sphere centre (A) or closest point on the wall (B of a wall contact)
  Vec3 centroid; ///< body centroid (lever arm reference)
  Vec3 v;        ///< body velocity (half-step)
  Vec3 w;        ///< body spin (half-step)
  double radius; ///< sphere radius; 0 for a wall feature
  double mass;   ///< body mass; +inf for a wall of infinite mass
};

/// What one evaluation produces.
struct ContactResult {
  Vec3 force_on_b = Vec3::Zero();   ///< total contact force on B
  Vec3 torque_on_a = Vec3::Zero();  ///< torque on A's body about its centroid
  Vec3 torque_on_b = Vec3::Zero();  ///< torque on B's body about its centroid
  Vec3 point = Vec3::Zero();        ///< contact point x_c
  double d_slip = 0.0;              ///< slip energy increment of this step [J]
  double d_dashpot = 0.0;           ///< dashpot energy increment of this step [J]
  double released = 0.0;            ///< strain energy released because the contact opened [J]
  bool touching = false;
};

/// Stored strain energy of a contact (spec §3, eq 6): 1/2 [Fn^2/kn + |Fs|^2/ks], spring part only.
double strain_energy(const ContactLaw& law, const ContactHistory& h, double overlap);

/// Effective mass m_A m_B/(m_A + m_B); m_A when B has infinite mass.
inline double effective_mass(double ma, double mb) {
  if (!(mb < 1e300)) return ma;
  if (!(ma < 1e300)) return mb;
  return ma * mb / (ma + mb);
}

/// The rotation of stored tangential vectors from the last step's contact frame to this one
/// (spec §2.3), built once per contact and applied to each stored vector (shear force, bending
/// moment):
/// 1. tilt: the exact rotation taking n_old onto n (the spec's "exact alternative"), without
///    trigonometry: with w = n_old x n and c = n_old . n, R v = c v + w x v + (w.v) w/(1+c). The
///    PFC3D 3.x form v - v x (n_old x n) stretches the component along the tilt by 1 + alpha^2/2
///    per step and fails T9 (4.6e-4 in direction after 90 deg in 1000 steps, test_bond_law).
/// 2. no projection onto the new plane: the rotation maps the old plane onto the new one, and the
///    increments added afterwards lie in it, so a stored vector leaves the plane by rounding only
///    (a random walk of 1e-16 per step); a projection would lengthen every update's critical path.
///    (Only the fallback below, a normal that flipped, projects.)
/// 3. spin about n by a = dt wbar (wbar = the mean spin about n), in the Cayley form
///    ((1 - |a|^2/4) v + a x v) / (1 + |a|^2/4): exactly length-preserving for v in the plane, no
///    square root, angle 2 atan(|a|/2) = |a| - |a|^3/12 (3e-10 rad per step in T9).
/// Every step is orthogonal, so no rescale is needed: magnitudes are kept to rounding.
struct FrameRotation {
  Vec3 n, w, a;
  double c = 1.0, tilt_k = 0.0, spin_c = 1.0, spin_inv = 1.0;
  bool tilt = false;
  __attribute__((always_inline)) FrameRotation(const Vec3& n_old, const Vec3& n_new, const Vec3& wbar_dt)
      : n(n_new), w(n_old.cross(n_new)), a(wbar_dt) {
    c = n_old.dot(n_new);
    // A normal that turned by more than 120 deg in one step is not a rotating contact: keep v.
    tilt = c > -0.5;
    // 1/(1+c) and 1/(1+t) by their series where the step's rotation is small (always, in practice:
    // the terms left out are below 1e-16 relative), saving two divisions per contact and step.
    const double e = 1.0 - c;  // = |w|^2/(1+c): the tilt angle^2/2
    tilt_k = !tilt ? 0.0 : (e < 1e-6 ? 0.5 + e * (0.25 + 0.125 * e) : 1.0 / (1.0 + c));
    const double t = 0.25 * a.squaredNorm();
    spin_c = 1.0 - t;
    spin_inv = t < 1e-6 ? 1.0 - t * (1.0 - t) : 1.0 / (1.0 + t);
  }
  __attribute__((always_inline)) Vec3 apply(const Vec3& v) const {
    Vec3 v1;
    if (tilt) {
      v1 = c * v + w.cross(v) + (tilt_k * w.dot(v)) * w;
    } else {
      v1 = v - v.dot(n) * n;
    }
    return (spin_c * v1 + a.cross(v1)) * spin_inv;
  }
};

/// Rotate one stored tangential vector from the old contact plane (normal n_old) to the new one
/// (normal n) and spin it by wbar_dt about n (spec §2.3; see FrameRotation).
__attribute__((always_inline)) inline Vec3 rotate_tangential(const Vec3& v, const Vec3& n_old, const Vec3& n, const Vec3& wbar_dt) {
  return FrameRotation(n_old, n, wbar_dt).apply(v);
}

/// Law switches read at run time (any combination).
struct RuntimeVariant {
  static TorqueArm arm(const ContactLaw& l) { return l.arm; }
  static DashpotForm dashpot(const ContactLaw& l) { return l.dashpot; }
  static ShearRotation rotation(const ContactLaw& l) { return l.rotation; }
  static CoulombBase coulomb(const ContactLaw& l) { return l.coulomb; }
};
/// Compile-time switches: the spec's PFC law and the LAMMPS/LIGGGHTS benchmark law are
/// instantiated so the pair loop carries no per-pair branches on them.
template <TorqueArm A, DashpotForm D, ShearRotation R, CoulombBase C>
struct FixedVariant {
  static constexpr TorqueArm arm(const ContactLaw&) { return A; }
  static constexpr DashpotForm dashpot(const ContactLaw&) { return D; }
  static constexpr ShearRotation rotation(const ContactLaw&) { return R; }
  static constexpr CoulombBase coulomb(const ContactLaw&) { return C; }
  static bool matches(const ContactLaw& l) { return l.arm == A && l.dashpot == D && l.rotation == R && l.coulomb == C; }
};
using SpecVariant = FixedVariant<TorqueArm::ContactPoint, DashpotForm::Ratio, ShearRotation::Rotate, CoulombBase::Spring>;
using BenchVariant = FixedVariant<TorqueArm::Radius, DashpotForm::MassProportional, ShearRotation::Project, CoulombBase::Total>;

/// The pair dashpot's coefficients c_n, c_s for the effective mass `mc` (spec §1): 2 beta sqrt(mc k)
/// in the damping-ratio form, mc gamma in the mass-proportional form. The one place of the formula:
/// the contact law, the dashpot a bond carries and both lane kernels use it, `Real` being double or
/// a lane vector (`lift` makes a Real of a constant, `root` takes the square root).
template <class Real, class Lift, class Root>
__attribute__((always_inline)) inline void dashpot_coefficients(DashpotForm form, const ContactLaw& law, const Real& mc, Real& cn,
                                                                Real& cs, Lift lift, Root root) {
  if (form == DashpotForm::Ratio) {
    cn = lift(2.0 * law.beta_n) * root(mc * lift(law.kn));
    cs = lift(2.0 * law.beta_s) * root(mc * lift(law.ks));
  } else {
    cn = mc * lift(law.gamma_n);
    cs = mc * lift(law.gamma_s);
  }
}
inline void dashpot_coefficients(DashpotForm form, const ContactLaw& law, double mc, double& cn, double& cs) {
  dashpot_coefficients(form, law, mc, cn, cs, [](double c) { return c; }, [](double x) { return std::sqrt(x); });
}

/// Energy a contact still stores in its shear spring when it opens (the normal spring is zero at
/// separation). Clears the history. Returns the released energy (spec §3, energy-release).
/// `v_rel` is the relative velocity of this step (for the last half of the dashpot work, which is
/// returned in `dashpot_tail`).
inline double open_contact(const ContactLaw& law, ContactHistory& h, const Vec3& v_rel, double dt, double& dashpot_tail) {
  const double fs2 = h.shear[0] * h.shear[0] + h.shear[1] * h.shear[1] + h.shear[2] * h.shear[2];
  dashpot_tail = -0.5 * dt * (h.damp_force[0] * v_rel.x() + h.damp_force[1] * v_rel.y() + h.damp_force[2] * v_rel.z());
  h = ContactHistory{};
  return 0.5 * fs2 / law.ks;
}

/// Relative velocity of B against A at their contact, estimated from the stored normal (used only
/// when a contact opens, to book the tail of its dashpot work).
inline Vec3 opening_velocity(const ContactEnd& a, const ContactEnd& b, const ContactHistory& h) {
  const Vec3 n(h.normal_old[0], h.normal_old[1], h.normal_old[2]);
  // A sphere's arm is r n exactly; a pebble's reaches from its body's centroid.
  const Vec3 arm_a = a.centroid == a.x ? Vec3(a.radius * n) : Vec3(a.x + a.radius * n - a.centroid);
  const Vec3 arm_b = b.radius > 0.0 ? (b.centroid == b.x ? Vec3(-b.radius * n) : Vec3(b.x - b.radius * n - b.centroid))
                                    : Vec3(a.x + a.radius * n - b.centroid);
  return (b.v + b.w.cross(arm_b)) - (a.v + a.w.cross(arm_a));
}

/// Evaluate a touching contact for one step, given its unit normal n (A to B), overlap > 0 and the
/// effective mass mc = effective_mass(a.mass, b.mass) (callers cache it per pair). Updates the
/// history in place.
/// Variant fixes the law's switches at compile time for the common combinations (the default
/// reads them from `law`): see LawVariant.
template <bool kTrackEnergy, class Variant>
__attribute__((always_inline)) inline ContactResult evaluate_touching(const ContactLaw& law, const ContactEnd& a,
                                                                      const ContactEnd& b, const Vec3& n, double overlap,
                                                                      double mc, double dt, ContactHistory& h) {
  const TorqueArm arm_kind = Variant::arm(law);
  const DashpotForm dashpot = Variant::dashpot(law);
  const ShearRotation rotation = Variant::rotation(law);
  const CoulombBase coulomb = Variant::coulomb(law);
  ContactResult out;
  out.touching = true;
  const Vec3 xc = a.x + (a.radius - 0.5 * overlap) * n;
  out.point = xc;
  Vec3 arm_a, arm_b;
  if (arm_kind == TorqueArm::ContactPoint) {
    arm_a = xc - a.centroid;
    arm_b = xc - b.centroid;
  } else {
    arm_a = a.radius * n;
    arm_b = (b.radius > 0.0) ? Vec3(-b.radius * n) : Vec3(xc - b.centroid);
  }
  const Vec3 v_rel = (b.v + b.w.cross(arm_b)) - (a.v + a.w.cross(arm_a));
  const double vn = v_rel.dot(n);
  const Vec3 vt = v_rel - vn * n;

  double cn, cs;
  dashpot_coefficients(dashpot, law, mc, cn, cs);

  // Linear springs: the normal one in absolute mode (k_n delta >= 0 while touching).
  const double fn_spring = law.kn * overlap;
  const double fn_dashpot = -cn * vn;
  Vec3 fs_old(h.shear[0], h.shear[1], h.shear[2]);
  if (h.active) {
    if (rotation == ShearRotation::Rotate) {
      const Vec3 n_old(h.normal_old[0], h.normal_old[1], h.normal_old[2]);
      const Vec3 wbar_dt = (0.5 * dt * (a.w + b.w).dot(n)) * n;
      fs_old = rotate_tangential(fs_old, n_old, n, wbar_dt);
    } else {
      fs_old -= fs_old.dot(n) * n;
    }
  }
  const Vec3 du_s = vt * dt;
  Vec3 fs = fs_old - law.ks * du_s;
  const double fn_for_limit =
      (coulomb == CoulombBase::Spring) ? fn_spring : std::abs(fn_spring + fn_dashpot);
  const double limit = law.friction * fn_for_limit;
  const double fs2 = fs.squaredNorm();
  if (fs2 > limit * limit) {
    const Vec3 fs_slip = fs2 > 0.0 ? Vec3(fs * (limit / std::sqrt(fs2))) : Vec3(fs);
    if constexpr (kTrackEnergy) {
      // Spec §3: the elastic part of the shear increment; the rest is slip.
      const Vec3 du_elastic = (fs_old - fs_slip) * (1.0 / law.ks);  // 1/ks hoisted out of the pair loop
      const Vec3 du_slip = du_s - du_elastic;
      out.d_slip = -0.5 * (fs_slip + fs_old).dot(du_slip);
    }
    fs = fs_slip;
  }
  const double fn_total = fn_spring + fn_dashpot;
  const Vec3 f_damp = fn_dashpot * n - cs * vt;
  out.force_on_b = fn_spring * n + fs + f_damp;
  out.torque_on_b = arm_b.cross(out.force_on_b);
  out.torque_on_a = -arm_a.cross(out.force_on_b);
  if constexpr (kTrackEnergy) {
    const Vec3 fd_old(h.damp_force[0], h.damp_force[1], h.damp_force[2]);
    out.d_dashpot = 0.5 * dt * ((cn * vn * vn + cs * vt.squaredNorm()) - fd_old.dot(v_rel));
    h.damp_force[0] = f_damp.x(); h.damp_force[1] = f_damp.y(); h.damp_force[2] = f_damp.z();
    h.slip_energy += out.d_slip;
    h.dashpot_energy += out.d_dashpot;
  }
  h.shear[0] = fs.x(); h.shear[1] = fs.y(); h.shear[2] = fs.z();
  h.normal_old[0] = n.x(); h.normal_old[1] = n.y(); h.normal_old[2] = n.z();
  h.fn = fn_total;
  h.active = 1;
  return out;
}

/// Sphere-sphere contact: `d` = x_B - x_A. Not touching: clears the history and reports the
/// released energy.
template <bool kTrackEnergy>
inline ContactResult evaluate_contact(const ContactLaw& law, const ContactEnd& a, const ContactEnd& b, const Vec3& d,
                                      double dt, ContactHistory& h) {
  const double dist2 = d.squaredNorm();
  const double reach = a.radius + b.radius;
  if (dist2 >= reach * reach || dist2 == 0.0) {
    ContactResult out;
    if (h.active) out.released = open_contact(law, h, opening_velocity(a, b, h), dt, out.d_dashpot);
    return out;
  }
  const double dist = std::sqrt(dist2);
  return evaluate_touching<kTrackEnergy, RuntimeVariant>(law, a, b, d * (1.0 / dist), reach - dist, effective_mass(a.mass, b.mass), dt, h);
}

}  // namespace dem::phys
