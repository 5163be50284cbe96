#include "dem/app/modules/clumps.hpp"

#include "dem/app/simulation.hpp"
#include "dem/io/output.hpp"
#include "dem/neighbor/order_key.hpp"

namespace dem {

void Clumps::after_drift(const DriftContext& c) {
  c.max_displacement2 = scene_.pebbles.update(scene_.bodies, 0, scene_.bodies.n_owned);
}

void Clumps::after_halo_build(double key_cell) {
  PebbleStore& P = scene_.pebbles;
  P.build(scene_.bodies, scene_.shapes);
  BodyStore& rows = P.rows;
  for (std::size_t k = 0; k < rows.size(); ++k) rows.order_key[k] = nbr::morton_key(rows.x_ref[k], scene_.grid.lo, key_cell);
}

void Clumps::after_halo_forward(const std::vector<std::int32_t>& refreshed) {
  scene_.pebbles.update_positions(scene_.bodies, refreshed);
}

void Clumps::stiffness_per_body(std::vector<phys::BodyStiffness>& per_row) const {
  const BodyStore& B = scene_.bodies;
  const PebbleStore& P = scene_.pebbles;
  std::vector<phys::BodyStiffness> per_body(B.n_owned);
  for (std::size_t i = 0; i < B.n_owned; ++i)
    for (std::int32_t k = P.first[i]; k < P.first[i + 1]; ++k) {
      per_body[i].k_tran += per_row[k].k_tran;
      per_body[i].k_rot += per_row[k].k_rot;
    }
  per_row.swap(per_body);
}

PetscErrorCode Clumps::add_snapshot_fields(SnapshotContext& c) {
  PetscFunctionBeginUser;
  io::SnapshotData& s = c.data;
  const BodyStore& B = scene_.bodies;
  const std::size_t n = B.n_owned;
  s.with_clumps = true;
  s.orientation.resize(4 * n);
  s.shape.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Quat& q = B.q[i];
    s.orientation[4 * i] = q.w();
    s.orientation[4 * i + 1] = q.x();
    s.orientation[4 * i + 2] = q.y();
    s.orientation[4 * i + 3] = q.z();
    s.shape[i] = B.shape[i];
  }
  // Each stone's pebbles, where the contacts act: its look in ParaView.
  const PebbleStore& P = scene_.pebbles;
  const std::size_t np = P.rows.n_owned;
  s.pebble_body.resize(np);
  s.pebble_radius.resize(np);
  s.pebble_position.resize(3 * np);
  s.pebble_velocity.resize(3 * np);
  const Simulation& engine = scene_.engine;
  for (std::size_t r = 0; r < np; ++r) {
    const int b = P.body[r];
    const Vec3 v = engine.full_velocity(b) + engine.full_spin(b).cross(P.rows.x[r] - B.x[b]);
    s.pebble_body[r] = B.gid[b];
    s.pebble_radius[r] = P.rows.radius[r];
    for (int d = 0; d < 3; ++d) {
      s.pebble_position[3 * r + d] = P.rows.x[r][d];
      s.pebble_velocity[3 * r + d] = v[d];
    }
  }
  PetscFunctionReturn(PETSC_SUCCESS);
}

}  // namespace dem
