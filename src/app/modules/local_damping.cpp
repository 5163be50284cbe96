/*
 * Local damping: the force on each owned body and both halves of its work.
 */
#include "dem/app/modules/local_damping.hpp"

#include <cmath>

namespace dem {

void LocalDamping::after_drift(const DriftContext& c) {
  // The force of the last evaluation (force_damp, a body field: migrated and checkpointed) works
  // on the first half of this step's displacement dt v.
  if (!c.track) return;
  const BodyStore& B = scene_.bodies;
  const double dt = scene_.dt;
  double work = 0.0;
  for (std::size_t i = 0; i < B.n_owned; ++i) {
    const Vec3 dx = dt * B.v[i];
    work -= 0.5 * B.force_damp[i].dot(dx);
  }
  c.acc.local_damping += c.mask[4] * work;
}

void LocalDamping::add_body_forces(ForceContext& c) {
  BodyStore& B = scene_.bodies;
  const double alpha = alpha_, dt = scene_.dt;
  double work = 0.0;
  for (std::size_t i = 0; i < B.n_owned; ++i) {
    if (B.inv_mass[i] == 0.0) {  // fixed or moved (-fix_*, -move_*): no force moves it
      B.force_damp[i] = Vec3::Zero();
      continue;
    }
    Vec3 fd, td;
    for (int d = 0; d < 3; ++d) {
      const double sv = B.v[i][d] > 0 ? 1.0 : (B.v[i][d] < 0 ? -1.0 : 0.0);
      const double sw = B.w[i][d] > 0 ? 1.0 : (B.w[i][d] < 0 ? -1.0 : 0.0);
      fd[d] = -alpha * std::abs(B.force[i][d]) * sv;
      td[d] = -alpha * std::abs(B.torque[i][d]) * sw;
    }
    B.force[i] += fd;
    B.torque[i] += td;
    B.force_damp[i] = fd;
    // Rotational damping work is booked at once (the torque part is small and not stored).
    work -= 0.5 * fd.dot(dt * B.v[i]) + td.dot(dt * B.w[i]);
  }
  if (c.track) c.acc.local_damping += c.mask[4] * work;
}

}  // namespace dem
