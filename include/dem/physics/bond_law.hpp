#pragma once
/*
 * Parallel bond mechanics (physics spec §2; Potyondy & Cundall 2004, PFC `linearpbond`), the state
 * of one bond or one BS-N sub-bond, its stored energy and its breakage test. Pure: no MPI, no
 * PETSc, no allocation. The geometry and stiffness a bond is created with come from
 * bond_geometry.hpp (revised model, spec §4) or classic_bond_geometry() below (spec §2.1).
 *
 * Conventions (spec §0): n points from end A (a sphere) to end B (a sphere or a sleeper face);
 * forces and moments are those ON B; F_n is tension-positive. Per step, with the relative
 * displacement increment dU = v_rel dt at the bond point and the relative rotation increment
 * dtheta = (w_B - w_A) dt (spec §2.2):
 *   F_n  <- F_n + kn A dU.n                   M_t <- M_t - ks J dtheta.n
 *   F_s  <- Rot(F_s) - ks A dU_s              M_b <- Rot(M_b) - kn I dtheta_b
 *   force on B = -F_n n + F_s,   moment on B = M_t n + M_b,
 * where Rot is the tilt + spin rotation of spec §2.3 (rotate_tangential in contact_law.hpp).
 */
#include "dem/physics/bond_geometry.hpp"
#include "dem/physics/contact_law.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

namespace dem::phys {

/// Which parallel-bond model gives a bond its geometry and stiffness.
enum class BondModel : int {
  None = 0,     ///< no bonds, no bond data
  Revised = 1,  ///< the seed paper's four bond types (spec §4)
  Classic = 2,  ///< Potyondy-Cundall / PFC: r = lambda min(R), kbar_n = Ebar/L (spec §2.1)
};

/// Strength of the glue (spec §2.4, A19: unbreakable unless set).
struct BondStrength {
  double tensile = std::numeric_limits<double>::infinity();   ///< sigma_c [Pa]
  double cohesion = std::numeric_limits<double>::infinity();  ///< c [Pa]
  double friction_angle = 0.0;                                ///< phi [rad]
  double moment_factor = 1.0;                                 ///< beta_bar, moment contribution [-]
  bool breakable() const { return std::isfinite(tensile) || std::isfinite(cohesion); }
};

/// Bond state flags.
enum BondFlag : std::uint32_t {
  kBondCarriesDashpot = 1u << 0,  ///< this entry carries the pair's dashpot while the spheres do not touch
  kBondBroken = 1u << 1,          ///< broken: no force, kept only until the next list build
  kBondDashpotPending = 1u << 2,  ///< damp_force holds a dashpot force whose second half is not booked yet
};

/// One bond (or BS-N sub-bond): constants from creation, then its incremental state. A POD: it
/// migrates and checkpoints as bytes. What every update reads and writes (state and total
/// stiffnesses) comes first, what only output, the strength test or a bonded gap's dashpot reads
/// after. In the time loop a BondList keeps the hot fields apart, in lane blocks (bond_list.hpp).
struct alignas(64) BondState {
  std::int32_t type;       ///< BondType
  std::uint32_t flags;     ///< BondFlag bits
  double fn;               ///< normal force, tension-positive [N]
  double fs[3];            ///< shear force on B [N]
  double mt;               ///< twisting moment about n [N m]
  double mb[3];            ///< bending moment on B [N m]
  double normal_old[3];    ///< contact normal of the last update
  double k_normal, k_shear, k_bend, k_twist;  ///< kbar_n A, kbar_s A, kbar_n I, kbar_s J (set_totals)
  // ---- cold
  double area;             ///< A [m^2]
  double radius;           ///< r_bar [m]
  double kn, ks;           ///< stiffness per unit area [Pa/m]
  double inertia, polar;   ///< I, J [m^4]
  double offset_body[3];   ///< sub-bond offset from the contact point, in A's body frame [m] (0: single bond)
  double gap0;             ///< surface gap at creation [m] (< 0: overlap)
  double damp_force[3];    ///< the pair dashpot force of the last step, when this entry carried it [N]
  double dashpot_energy;   ///< dashpot energy dissipated by this entry while the spheres did not touch [J]
  double Kn() const { return k_normal; }
  double Ks() const { return k_shear; }
  double Kbend() const { return k_bend; }
  double Ktwist() const { return k_twist; }
  /// Derive the total stiffnesses from the section and the stiffness per area.
  void set_totals() {
    k_normal = kn * area;
    k_shear = ks * area;
    k_bend = kn * inertia;
    k_twist = ks * polar;
  }
  bool broken() const { return (flags & kBondBroken) != 0; }
};
static_assert(sizeof(BondState) == 256, "BondState: four cache lines");

/// A bond at rest (zero force and moment, spec A13) with the given geometry and normal.
inline BondState make_bond(const BondGeometry& g, const Vec3& n, double gap, const Vec3& offset_body) {
  BondState s{};
  s.type = (std::int32_t)g.type;
  s.area = g.area;
  s.radius = g.radius;
  s.kn = g.kn;
  s.ks = g.ks;
  s.inertia = g.inertia;
  s.polar = g.polar;
  for (int d = 0; d < 3; ++d) {
    s.offset_body[d] = offset_body[d];
    s.normal_old[d] = n[d];
  }
  s.gap0 = gap;
  s.set_totals();
  return s;
}

/// Classic parallel bond (spec §2.1): r_bar = lambda min(R_A, R_B) (lambda R_A against a face),
/// kbar_n = Ebar / L with L = R_A + R_B (R_A against a face), kbar_s = kbar_n / kappa. The type
/// records the same contact / noncontact class as the revised model would (for counts), but a
/// classic BS-N bond is one bond, not seven.
inline BondGeometry classic_bond_geometry(double r1, double r2, double gap, double D, double lambda, double Ebar,
                                          double kappa, bool plane) {
  BondGeometry b{};
  bond_type(gap, D, plane, b.type);
  b.sub_bonds = 1;
  b.radius = lambda * (plane ? r1 : std::min(r1, r2));
  b.area = M_PI * b.radius * b.radius;
  b.length = plane ? r1 : r1 + r2;
  b.kn = Ebar / b.length;
  b.ks = b.kn / kappa;
  b.inertia = 0.25 * M_PI * b.radius * b.radius * b.radius * b.radius;
  b.polar = 2.0 * b.inertia;
  b.sub_offset = 0.0;
  return b;
}

/// Force and moment of a bond on B after its update.
struct BondLoad {
  Vec3 force_on_b;
  Vec3 moment_on_b;
};

/// Advance a bond by one step (spec §2.2-2.3) with the frame rotation `rot` from its stored normal
/// to the current unit normal n; du = v_rel(x_k) dt at the bond point; dtheta = (w_B - w_A) dt.
/// (The sub-bonds of a BS-N group share one normal, so they could share one FrameRotation.)
__attribute__((always_inline)) inline BondLoad update_bond(BondState& s, const FrameRotation& rot, const Vec3& n,
                                                           const Vec3& du, const Vec3& dtheta) {
  const Vec3 fs_old = rot.apply(Vec3(s.fs[0], s.fs[1], s.fs[2]));
  const Vec3 mb_old = rot.apply(Vec3(s.mb[0], s.mb[1], s.mb[2]));
  const double du_n = du.dot(n);
  const Vec3 du_s = du - du_n * n;
  const double dth_t = dtheta.dot(n);
  const Vec3 dth_b = dtheta - dth_t * n;
  s.fn += s.k_normal * du_n;
  const Vec3 fs = fs_old - s.k_shear * du_s;
  s.mt -= s.k_twist * dth_t;
  const Vec3 mb = mb_old - s.k_bend * dth_b;
  for (int d = 0; d < 3; ++d) {
    s.fs[d] = fs[d];
    s.mb[d] = mb[d];
    s.normal_old[d] = n[d];
  }
  return {-s.fn * n + fs, s.mt * n + mb};
}

/// The same with the rotation built from the bond's stored normal; wbar_dt = dt ((w_A + w_B).n / 2) n.
inline BondLoad update_bond(BondState& s, const Vec3& n, const Vec3& du, const Vec3& dtheta, const Vec3& wbar_dt) {
  const FrameRotation rot(Vec3(s.normal_old[0], s.normal_old[1], s.normal_old[2]), n, wbar_dt);
  return update_bond(s, rot, n, du, dtheta);
}

/// Force and moment on B of the bond's present state (no update), e.g. for output.
inline BondLoad bond_load(const BondState& s) {
  const Vec3 n(s.normal_old[0], s.normal_old[1], s.normal_old[2]);
  return {-s.fn * n + Vec3(s.fs[0], s.fs[1], s.fs[2]), s.mt * n + Vec3(s.mb[0], s.mb[1], s.mb[2])};
}

/// Stored bond strain energy (spec §3, the paper's eq 15 "viscous strain energy"):
/// 1/2 [F_n^2/(kn A) + |F_s|^2/(ks A) + M_t^2/(ks J) + |M_b|^2/(kn I)]. A term whose stiffness is
/// zero (D -> 0 makes I and J vanish) stores nothing: its state stays zero.
inline double bond_strain_energy(const BondState& s) {
  auto term = [](double f2, double k) { return k > 0.0 ? f2 / k : 0.0; };
  const double fs2 = s.fs[0] * s.fs[0] + s.fs[1] * s.fs[1] + s.fs[2] * s.fs[2];
  const double mb2 = s.mb[0] * s.mb[0] + s.mb[1] * s.mb[1] + s.mb[2] * s.mb[2];
  return 0.5 * (term(s.fn * s.fn, s.Kn()) + term(fs2, s.Ks()) + term(s.mt * s.mt, s.Ktwist()) + term(mb2, s.Kbend()));
}

/// Rim stresses (spec §2.4): sigma = F_n/A + beta |M_b| r/I, tau = |F_s|/A + beta |M_t| r/J.
struct BondStress {
  double sigma, tau;
};
inline BondStress bond_stress(const BondState& s, double moment_factor) {
  const double mb = std::sqrt(s.mb[0] * s.mb[0] + s.mb[1] * s.mb[1] + s.mb[2] * s.mb[2]);
  const double fs = std::sqrt(s.fs[0] * s.fs[0] + s.fs[1] * s.fs[1] + s.fs[2] * s.fs[2]);
  BondStress out;
  out.sigma = s.fn / s.area + (s.inertia > 0.0 ? moment_factor * mb * s.radius / s.inertia : 0.0);
  out.tau = fs / s.area + (s.polar > 0.0 ? moment_factor * std::abs(s.mt) * s.radius / s.polar : 0.0);
  return out;
}

/// How a bond failed.
enum class BondFailure : int { None = 0, Tension = 1, Shear = 2 };

/// Breakage test (spec §2.4): tension if sigma >= sigma_c; otherwise shear if
/// tau >= c - sigma_0 tan(phi), sigma_0 = F_n/A (tension lowers the shear strength).
inline BondFailure bond_failure(const BondState& s, const BondStrength& st) {
  const BondStress x = bond_stress(s, st.moment_factor);
  if (x.sigma >= st.tensile) return BondFailure::Tension;
  const double shear_strength = st.cohesion - (s.fn / s.area) * std::tan(st.friction_angle);
  if (x.tau >= shear_strength) return BondFailure::Shear;
  return BondFailure::None;
}

/// Break a bond: zero its load, mark it, and return the strain energy it released (spec §2.4:
/// that energy goes to the bond-break counter).
inline double break_bond(BondState& s) {
  const double e = bond_strain_energy(s);
  s.fn = s.mt = 0.0;
  for (int d = 0; d < 3; ++d) s.fs[d] = s.mb[d] = 0.0;
  s.flags |= kBondBroken;
  return e;
}

}  // namespace dem::phys
