#pragma once
/*
 * Module Clumps, in a scene of stones (-input_stones, or a checkpoint of stones): the pebble rows
 * the contact loops see (core/pebble_store.hpp). They are built from the bodies after every halo
 * build, moved with their stones after the drift (the rebuild then watches the pebbles, rotation
 * included) and after every halo forward (the ghosts'), and their forces are summed onto the
 * stones after the row and boundary forces; the time step sums a stone's pebble stiffness on the
 * stone; snapshots get the stones' orientation and shape and the pebbles. A sphere scene builds no
 * Clumps module: its bodies are the contact rows, and they store and ship no clump fields.
 *
 * What stays with the bodies (a stone is a body style, as a LAMMPS atom style): the clump fields of
 * BodyStore, the template table the set-up reads, and the stones' rotation in the integrator.
 */
#include "dem/app/module.hpp"

namespace dem {

class Clumps final : public Module {
 public:
  explicit Clumps(Scene& scene) : scene_(scene) {}
  /// The owned stones' pebbles to their stones' new pose; their largest displacement decides the rebuild.
  void after_drift(const DriftContext& c) override;
  /// Rows for every owned and ghost body, keyed like spheres (Morton keys of cell `key_cell`).
  void after_halo_build(double key_cell) override;
  /// The refreshed ghost stones' pebbles to their pose.
  void after_halo_forward(const std::vector<std::int32_t>& refreshed) override;
  void reset_row_forces() override { scene_.pebbles.clear_forces(); }
  /// Each owned stone's pebble forces and torques onto the stone, in pebble order.
  void reduce_row_forces() override { scene_.pebbles.reduce(scene_.bodies); }
  /// A clump is rigid: only its mass and inertia count (spec T12), with its pebbles' stiffness summed.
  void stiffness_per_body(std::vector<phys::BodyStiffness>& per_row) const override;
  PetscErrorCode add_snapshot_fields(SnapshotContext& c) override;
  double bytes() const override { return (double)scene_.pebbles.bytes(); }

 private:
  Scene& scene_;
};

}  // namespace dem
