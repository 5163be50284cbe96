/*
 * Time integration: the kick and drift of bodies and walls in one pass, and the full-step
 * velocities formed on demand (the second half kick is left pending between steps).
 */
#include "dem/app/simulation.hpp"

#include "dem/physics/rigid_rotation.hpp"
#include "dem/physics/rigid_rotation_lanes.hpp"
#include "dem/util/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace dem {

void Simulation::kick_walls(double half_dt) {
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    Wall& w = walls_[k];
    if (!w.dynamic()) continue;
    const Vec3 f = w.force + applied_force(k, time_);
    for (int d = 0; d < 3; ++d) {
      if (w.free[d]) w.v[d] += half_dt * f[d] / w.mass;
      if (w.free[3 + d]) w.w[d] += half_dt * w.torque[d] / w.inertia[d];
    }
  }
}

template <bool kClumps>
double Simulation::kick_drift(double kick_dt) {
  // One pass over the owned bodies: first half kick, drift, orientation, energy of body forces,
  // fault checks, the displacement for the rebuild decision, and the reset of the force to gravity
  // (memory traffic, not arithmetic, bounds this loop).
  const std::size_t n = bodies_.n_owned;
  // kick_dt = the pending half kick of the last step + half of this one (leapfrog form of velocity
  // Verlet: one pass over the bodies per step instead of two).
  const double dt = dt_, half_dt = kick_dt;
  // Gravity of this step's kick (its forces were reset to it), and of the next force evaluation;
  // their mean works on the step's displacement. Equal unless the box is shaken.
  const Vec3 g = opt_.time.gravity_at(time_), g_next = opt_.time.gravity_at(time_ + dt), g_work = 0.5 * (g + g_next);
  const bool track = opt_.energy.track;
  const bool turn_spheres = opt_.time.sphere_orientation;
  double body_work = 0.0, boundary = 0.0, disp2 = 0.0;
  Vec3* __restrict xs = bodies_.x.data();
  Vec3* __restrict vs = bodies_.v.data();
  Vec3* __restrict ws = bodies_.w.data();
  Vec3* __restrict fs = bodies_.force.data();
  Vec3* __restrict ts = bodies_.torque.data();
  Quat* __restrict qs = bodies_.q.data();
  const Vec3* __restrict xr = bodies_.x_ref.data();
  const double* __restrict ms = bodies_.mass.data();
  const double* __restrict im = bodies_.inv_mass.data();
  const double* __restrict ii = bodies_.inv_inertia.data();
  const std::int64_t* __restrict shape = bodies_.shape.data();
  Vec3* __restrict am = bodies_.angmom.data();
  const Vec3* __restrict inertia = bodies_.inertia.data();
  // Along a periodic axis a body may overshoot the period until the next rebuild wraps it (by less
  // than skin / 2); a whole period is the bound, which still stops NaN and runaway bodies.
  const Vec3 lo = grid_.lo - grid_.periodic.length, hi = grid_.hi + grid_.periodic.length;
  long long bad = -1;
  // Bodies a block of kRotationLanes at a time: translation and the kicks of spin and angular
  // momentum one body at a time; then the block's stones rotate together in SIMD lanes, and its
  // spheres' orientations advance together (physics/rigid_rotation_lanes.hpp, each lane bit for
  // bit rotate_free / advance_sphere_orientation); then the checks.
  constexpr int kLanes = phys::kRotationLanes;
  phys::RotationLanes rot{};
  phys::SphereOrientationLanes turn{};
  std::size_t lane_body[kLanes], sphere_body[kLanes];
  for (std::size_t i0 = 0; i0 < n; i0 += kLanes) {
    const std::size_t i1 = std::min(n, i0 + kLanes);
    int stones = 0, spheres = 0;
    for (std::size_t i = i0; i < i1; ++i) {
      const Vec3 v = vs[i] + (half_dt * im[i]) * fs[i];
      vs[i] = v;
      const Vec3 dx = dt * v;
      const Vec3 x = xs[i] + dx;
      xs[i] = x;
      if (kClumps && shape[i] >= 0) {
        // An asymmetric body: kick the world angular momentum; the torque-free rotation of the
        // step (implicit midpoint + Cayley) then gives the spin it used.
        const Vec3 L = ii[i] == 0.0 ? Vec3::Zero() : Vec3(am[i] + half_dt * ts[i]);
        am[i] = L;
        const int l = stones++;
        lane_body[l] = i;
        for (int d = 0; d < 4; ++d) rot.q[d][l] = qs[i].coeffs()[d];
        for (int d = 0; d < 3; ++d) {
          rot.L[d][l] = L[d];
          rot.inertia[d][l] = inertia[i][d];
        }
      } else {
        const Vec3 w = ws[i] + (half_dt * ii[i]) * ts[i];
        ws[i] = w;
        if (turn_spheres) {  // output only (-time_sphere_orientation)
          const int l = spheres++;
          sphere_body[l] = i;
          for (int d = 0; d < 4; ++d) turn.q[d][l] = qs[i].coeffs()[d];
          for (int d = 0; d < 3; ++d) turn.w[d][l] = w[d];
        }
      }
      if (track) body_work += ms[i] * g_work.dot(dx);
      // With clumps the rebuild watches the pebbles instead (the Clumps module's after_drift).
      if (!kClumps) {
        const double d2 = (x - xr[i]).squaredNorm();
        disp2 = d2 > disp2 ? d2 : disp2;
      }
      fs[i] = ms[i] * g_next;
      ts[i] = Vec3::Zero();
    }
    if (kClumps && stones > 0) {
      phys::lanes::pad_from_first(rot, stones);
      phys::rotate_free_lanes(rot, dt);
      for (int l = 0; l < stones; ++l) {
        const std::size_t i = lane_body[l];
        for (int d = 0; d < 4; ++d) qs[i].coeffs()[d] = rot.q[d][l];
        ws[i] = Vec3(rot.w[0][l], rot.w[1][l], rot.w[2][l]);
      }
    }
    if (spheres > 0) {
      phys::lanes::pad_from_first(turn, spheres);
      phys::advance_sphere_orientation_lanes(turn, dt);
      for (int l = 0; l < spheres; ++l)
        for (int d = 0; d < 4; ++d) qs[sphere_body[l]].coeffs()[d] = turn.q[d][l];
    }
    // NaN fails every comparison, so this one test catches non-finite states and lost bodies.
    for (std::size_t i = i0; i < i1; ++i) {
      const Vec3& x = xs[i];
      if (!(x.x() >= lo.x() && x.x() <= hi.x() && x.y() >= lo.y() && x.y() <= hi.y() && x.z() >= lo.z() && x.z() <= hi.z() &&
            ws[i].squaredNorm() < 1e300))
        bad = (long long)i;
    }
  }
  // A fault is reported collectively after the step's rebuild decision (step()), where every rank
  // learns of it: the run then stops with exit code 1 and a message, not an MPI abort.
  drift_fault_.clear();
  if (bad >= 0) {
    const Vec3 x = xs[bad];
    const bool finite = std::isfinite(x.squaredNorm()) && std::isfinite(ws[bad].squaredNorm());
    drift_fault_.gid = (long long)bodies_.gid[bad];
    if (!finite)
      std::snprintf(drift_fault_.message, sizeof drift_fault_.message,
                    "body %lld has a non-finite state at step %lld (x = %g %g %g): the run is unstable (time step %g s)",
                    drift_fault_.gid, step_ + 1, x.x(), x.y(), x.z(), dt);
    else
      std::snprintf(drift_fault_.message, sizeof drift_fault_.message,
                    "body %lld left the domain at step %lld: x = (%g %g %g), domain [%g %g %g] - [%g %g %g]", drift_fault_.gid,
                    step_ + 1, x.x(), x.y(), x.z(), lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
  }
  kick_walls(half_dt);
  for (std::size_t k = 0; k < walls_.size(); ++k) {
    Wall& w = walls_[k];
    const Vec3 dx = dt * w.v;
    if (dx.squaredNorm() == 0.0 && w.w.squaredNorm() == 0.0) continue;
    w.x += dx;
    const Vec3 dth = dt * w.w;
    const double angle = dth.norm();
    if (angle > 0.0) w.q = (Quat(Eigen::AngleAxisd(angle, dth / angle)) * w.q).normalized();
    if (track && rank_ == 0) {
      // Walls are replicated: rank 0 books their work once.
      if (w.dynamic()) body_work += 0.5 * applied_force(k, time_).dot(dx);
      else boundary -= 0.5 * w.force.dot(dx);
    }
    wall_dx_[k] = dx;
  }
  time_ += dt;
  budget_.book_work(body_work, boundary);
  return disp2;
}

Vec3 Simulation::full_velocity(std::size_t i) const {
  return bodies_.v[i] + (pending_half_dt_ * bodies_.inv_mass[i]) * bodies_.force[i];
}

Vec3 Simulation::full_spin(std::size_t i) const {
  if (clumps() && bodies_.shape[i] >= 0)
    return phys::world_spin(bodies_.q[i], bodies_.inertia[i], bodies_.angmom[i] + pending_half_dt_ * bodies_.torque[i]);
  return bodies_.w[i] + (pending_half_dt_ * bodies_.inv_inertia[i]) * bodies_.torque[i];
}

Vec3 Simulation::full_angular_momentum(std::size_t i) const {
  if (clumps() && bodies_.shape[i] >= 0) return bodies_.angmom[i] + pending_half_dt_ * bodies_.torque[i];
  return bodies_.inertia[i].cwiseProduct(full_spin(i));  // a sphere: isotropic inertia
}

Vec3 Simulation::wall_full_velocity(std::size_t k) const {
  const Wall& w = walls_[k];
  Vec3 v = w.v;
  const Vec3 f = w.force + applied_force(k, time_);
  for (int d = 0; d < 3; ++d)
    if (w.dynamic() && w.free[d]) v[d] += pending_half_dt_ * f[d] / w.mass;
  return v;
}

Vec3 Simulation::wall_full_spin(std::size_t k) const {
  const Wall& w = walls_[k];
  Vec3 om = w.w;
  for (int d = 0; d < 3; ++d)
    if (w.dynamic() && w.free[3 + d]) om[d] += pending_half_dt_ * w.torque[d] / w.inertia[d];
  return om;
}

// step() (simulation.cpp) calls both.
template double Simulation::kick_drift<true>(double);
template double Simulation::kick_drift<false>(double);

}  // namespace dem
