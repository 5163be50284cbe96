#pragma once
/*
 * Critical time step estimates (physics spec T12).
 *
 * Closed form for one undamped linear spring with velocity Verlet: dt_c = 2/omega = 2 sqrt(m/k).
 * With a viscous ratio beta evaluated on the lagged (half-step) velocity, as this code does:
 * dt_c = (2/omega)(sqrt(1 + beta^2) - beta).
 * Production estimate per body (PFC style): dt = f min(sqrt(m/k_tran), sqrt(I_min/k_rot)), with
 * k_tran = sum_c (k_n + K_n) and k_rot = sum_c [(k_s + K_s)|r_c|^2 + max(kbar_n I, kbar_s J)], and a
 * floor of one nominal contact per body so that a body without contacts gets a finite step.
 */
#include <cmath>

namespace dem::phys {

/// dt_c of one linear spring (stiffness k) on mass m with damping ratio beta (lagged dashpot).
inline double critical_step_spring(double m, double k, double beta) {
  return 2.0 * std::sqrt(m / k) * (std::sqrt(1.0 + beta * beta) - beta);
}

/// Stiffness sums of one body, accumulated over its contacts (and later its bonds).
struct BodyStiffness {
  double k_tran = 0.0;  ///< sum of normal stiffnesses [N/m]
  double k_rot = 0.0;   ///< sum of rotational stiffnesses [N m/rad]
};

/// The production estimate with safety factor 1 for one body (multiply by f outside).
inline double body_step_estimate(double mass, double inertia_min, BodyStiffness s, double kn_nominal,
                                 double ks_nominal, double radius_nominal) {
  const double kt = s.k_tran > kn_nominal ? s.k_tran : kn_nominal;
  const double kr_floor = ks_nominal * radius_nominal * radius_nominal;
  const double kr = s.k_rot > kr_floor ? s.k_rot : kr_floor;
  const double t1 = std::sqrt(mass / kt);
  const double t2 = std::sqrt(inertia_min / kr);
  return t1 < t2 ? t1 : t2;
}

}  // namespace dem::phys
