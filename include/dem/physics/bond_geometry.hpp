#pragma once
/*
 * Geometry and stiffness of the revised parallel bond (physics spec §4, seed paper eqs 20-53), in
 * the clean closed forms of the spec. Pure functions: no state, no MPI.
 *
 * Notation (spec §0, §4): t_g glue-layer thickness, D = 2 t_g the critical bonding size, delta the
 * overlap of a contact pair (g = -delta <= 0), g the gap of a noncontact pair (0 < g < D).
 * The kernel is the intersection of two spheres brought together by a real or virtual overlap
 * lambda (centres at L = R1 + R2 - lambda):
 *   a1(l) = l (2 R2 - l) / (2 L),  a2(l) = l (2 R1 - l) / (2 L),  rho^2(l) = 2 R1 a1 - a1^2,
 * and, against a plane (R2 -> infinity), rho_p^2(l) = 2 R1 l - l^2.
 *
 * | type | condition | S_bond | L_b | kbar_n |
 * | BB-C | g <= 0    | pi [rho^2(D + delta) - rho^2(delta)]   | D/2     | 2E_s/D     |
 * | BB-N | 0 < g < D | pi rho^2(D - g)                        | (D+g)/2 | 2E_s/(D+g) |
 * | BS-C | g <= 0    | pi [rho_p^2(D + delta) - rho_p^2(delta)] | D/2   | 2E_s/D     |
 * | BS-N | 0 < g < D | 7 sub-bonds of radius rho_p(D - g)/3   | (D+g)/2 | 2E_s/(D+g) |
 * kbar_s = kbar_n / eta. The paper's "modified normal bonding stiffness" is the total K_n =
 * kbar_n S (A5). Section: a disk of radius sqrt(S/pi) (paper, A7) or, as an option, the annulus
 * between the overlap circle and the bond rim.
 */
#include "dem/core/types.hpp"

#include <array>
#include <cmath>

namespace dem::phys {

enum class BondType : int { BallastBallastContact = 0, BallastBallastNoncontact = 1, BallastSleeperContact = 2,
                            BallastSleeperNoncontact = 3 };
enum class BondSection : int { Disk = 0, Annulus = 1 };

/// Cap heights and intersection-circle radius of two spheres overlapping by lambda.
struct LensGeometry {
  double a1, a2;  ///< cap heights in sphere 1 and 2 (a1 + a2 = lambda)
  double rho2;    ///< squared radius of the intersection circle
};

inline LensGeometry lens(double r1, double r2, double lambda) {
  const double L = r1 + r2 - lambda;
  LensGeometry g;
  g.a1 = lambda * (2.0 * r2 - lambda) / (2.0 * L);
  g.a2 = lambda * (2.0 * r1 - lambda) / (2.0 * L);
  g.rho2 = 2.0 * r1 * g.a1 - g.a1 * g.a1;
  return g;
}

/// Squared radius of the circle where a plane cuts a sphere of radius r1 at depth lambda.
inline double plane_rho2(double r1, double lambda) { return 2.0 * r1 * lambda - lambda * lambda; }

/// Everything a bond (or one BS-N sub-bond) needs, from the glue and the pair geometry.
struct BondGeometry {
  BondType type;
  int sub_bonds;      ///< 1, or 7 for BS-N
  double area;        ///< S of one (sub-)bond [m^2]
  double radius;      ///< r_bar = sqrt(S/pi) [m]
  double length;      ///< L_b, mean glue thickness [m]
  double kn, ks;      ///< stiffness per unit area [Pa/m]
  double inertia;     ///< I about an in-plane axis of one (sub-)bond [m^4]
  double polar;       ///< J [m^4]
  double sub_offset;  ///< distance of the outer sub-bond centres from the contact point [m] (BS-N)
  double Kn() const { return kn * area; }        ///< total normal stiffness [N/m]
  double Ks() const { return ks * area; }        ///< total shear stiffness [N/m]
  double Kbend() const { return kn * inertia; }  ///< [N m/rad]
  double Ktwist() const { return ks * polar; }   ///< [N m/rad]
};

/// Which bond a pair with gap g (< 0: overlap) forms for critical size D; false if g >= D.
/// `plane` = ballast-sleeper (R2 is ignored).
inline bool bond_type(double gap, double D, bool plane, BondType& type) {
  if (!(gap < D)) return false;
  if (plane) type = gap <= 0.0 ? BondType::BallastSleeperContact : BondType::BallastSleeperNoncontact;
  else type = gap <= 0.0 ? BondType::BallastBallastContact : BondType::BallastBallastNoncontact;
  return true;
}

/// Bond geometry of spec §4.2 for radii r1, r2 (r2 unused for a plane), gap g (< 0: overlap),
/// critical size D > 0, effective modulus E_s (E*) and stiffness ratio eta. Requires g < D.
inline BondGeometry bond_geometry(double r1, double r2, double gap, double D, double E, double eta, bool plane,
                                  BondSection section = BondSection::Disk) {
  BondGeometry b{};
  bond_type(gap, D, plane, b.type);
  b.sub_bonds = 1;
  const bool contact = gap <= 0.0;
  const double delta = contact ? -gap : 0.0;
  double inner2 = 0.0, outer2 = 0.0;  // squared radii of the overlap circle and the bond rim
  if (contact) {
    outer2 = plane ? plane_rho2(r1, D + delta) : lens(r1, r2, D + delta).rho2;
    inner2 = plane ? plane_rho2(r1, delta) : lens(r1, r2, delta).rho2;
    b.area = M_PI * (outer2 - inner2);
    b.length = 0.5 * D;
  } else {
    outer2 = plane ? plane_rho2(r1, D - gap) : lens(r1, r2, D - gap).rho2;
    b.length = 0.5 * (D + gap);
    if (plane) {
      // BS-N: seven touching circles of radius rho_c/3 fill the glue disk (spec §4.3).
      const double rk = std::sqrt(outer2) / 3.0;
      b.sub_bonds = 7;
      b.area = M_PI * rk * rk;
      b.sub_offset = 2.0 * rk;
      outer2 = rk * rk;
    } else {
      b.area = M_PI * outer2;
    }
  }
  b.kn = E / b.length;
  b.ks = b.kn / eta;
  b.radius = std::sqrt(b.area / M_PI);
  if (section == BondSection::Annulus && contact) {
    b.inertia = 0.25 * M_PI * (outer2 * outer2 - inner2 * inner2);
  } else {
    const double r4 = b.radius * b.radius * b.radius * b.radius;
    b.inertia = 0.25 * M_PI * r4;
  }
  b.polar = 2.0 * b.inertia;
  return b;
}

/// In-plane offsets of the 7 BS-N sub-bonds from the contact point, in a basis (e1, e2) of the
/// contact plane: the centre, and six at 2r on a hexagon, phi_k = (k-1) 60 deg (spec §4.3, A9).
inline std::array<Vec3, 7> sub_bond_offsets(const Vec3& n, double offset) {
  Vec3 e1 = Vec3::UnitX() - Vec3::UnitX().dot(n) * n;
  if (e1.norm() < 1e-8) e1 = Vec3::UnitY() - Vec3::UnitY().dot(n) * n;
  e1.normalize();
  const Vec3 e2 = n.cross(e1);
  std::array<Vec3, 7> out;
  out[0] = Vec3::Zero();
  for (int k = 1; k <= 6; ++k) {
    const double phi = (k - 1) * M_PI / 3.0;
    out[k] = offset * (std::cos(phi) * e1 + std::sin(phi) * e2);
  }
  return out;
}

/// Glue layer (spec §6): thickness t_g = M / (rho_g S_total) with M = c_g V_bed, and D = 2 t_g.
struct GlueLayer {
  double mass;       ///< glue mass [kg]
  double thickness;  ///< t_g [m]
  double critical;   ///< D [m]
};
inline GlueLayer glue_layer(double glue_per_m3, double bed_volume, double glue_density, double total_area) {
  GlueLayer g;
  g.mass = glue_per_m3 * bed_volume;
  g.thickness = total_area > 0.0 ? g.mass / (glue_density * total_area) : 0.0;
  g.critical = 2.0 * g.thickness;
  return g;
}

}  // namespace dem::phys
